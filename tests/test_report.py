"""The static report: built from the smoke profile's executed notebooks and checked in a real
headless browser (Chromium from the distribution, started by the test). Without Chromium the
browser test is skipped, unless ``GLAUDIT_REQUIRE_BROWSER=1`` (set by ``.ci/run``) makes the
absence a failure."""
import functools
import http.server
import os
import re
import shutil
import threading
from pathlib import Path

import pandas as pd
import pytest

from glaudit import paths
from glaudit import site as report_site


def _browser_paths():
    chrome = shutil.which("chromium") or shutil.which("chromium-browser") or \
        shutil.which("google-chrome")
    driver = shutil.which("chromedriver")
    if not (chrome and driver):
        if os.environ.get("GLAUDIT_REQUIRE_BROWSER") == "1":
            pytest.fail("GLAUDIT_REQUIRE_BROWSER=1 but chromium and chromedriver are not both "
                        "installed (Debian: apt-get install chromium chromium-driver)")
        pytest.skip("no chromium/chromedriver on this machine")
    return chrome, driver


@pytest.fixture(scope="module")
def site(smoke_build, tmp_path_factory):
    root, _ = smoke_build
    out = tmp_path_factory.mktemp("site") / "report"
    report_site.build(root / "smoke" / "notebooks", root / "smoke" / "figures",
                 root / "smoke" / "tables", out, scrub=[str(root)], log=lambda *_: None)
    return out, root


def test_site_has_an_index_a_page_per_notebook_and_per_artifact(site):
    out, root = site
    pages = {p.stem for p in (out / "notebooks").glob("*.html")}
    assert pages == {p.stem for p in (root / "smoke" / "notebooks").glob("*.ipynb")}
    index = (out / "index.html").read_text()
    for stem in pages:
        assert f"notebooks/{stem}.html" in index
    assert (out / "artifacts" / "S13.html").is_file() and "holds" in index or "inconclusive" in index
    for p in out.rglob("*.html"):
        text = p.read_text()
        assert str(root) not in text and "/work/" not in text, f"machine path in {p}"
        assert not re.search(r"<script[^>]+src=\"https?://", text), f"network script in {p}"


def test_report_refuses_to_overwrite_without_force(site, tmp_path):
    from glaudit.errors import ConfigError

    out, root = site
    with pytest.raises(ConfigError, match="not empty"):
        report_site.build(root / "smoke" / "notebooks", root / "smoke" / "figures",
                     root / "smoke" / "tables", out, log=lambda *_: None)


def test_an_update_keeps_the_pages_of_notebooks_not_re_executed(site, tmp_path):
    """One re-executed notebook updates the site; the other notebooks' pages are carried over
    and marked as pages of an earlier build."""
    out, root = site
    earlier = tmp_path / "earlier"
    shutil.copytree(out, earlier)
    only = tmp_path / "only"
    only.mkdir()
    shutil.copy(root / "smoke" / "notebooks" / "01_components.ipynb", only)
    for stem in ("00_data", "01_components"):
        (earlier / "notebooks" / f"{stem}.html").write_text("<p>the earlier page</p>")
    report_site.build(only, root / "smoke" / "figures", root / "smoke" / "tables", earlier,
                 force=True, keep=earlier, scrub=[str(root)], log=lambda *_: None)
    pages = {p.stem for p in (earlier / "notebooks").glob("*.html")}
    assert pages == {p.stem for p in (out / "notebooks").glob("*.html")}
    assert (earlier / "notebooks" / "00_data.html").read_text() == "<p>the earlier page</p>"
    rebuilt = (earlier / "notebooks" / "01_components.html").read_text()
    assert "the earlier page" not in rebuilt and "notebook" in rebuilt
    index = (earlier / "index.html").read_text()
    # a kept page says when it was built (a notebook without artifacts: that it is earlier)
    assert (index.count("page built at commit ") + index.count("page of an earlier build")
            == len(pages) - 1)
    assert index.count("page built at commit ") >= len(pages) - 3
    assert "Artifacts made by this notebook" in rebuilt and "../artifacts/" in rebuilt


def _browse_site(out: Path, min_pages: int, min_images: int,
                 figures_dir: Path | None = None) -> None:
    """Open every page of the site in headless Chromium (a 1400 px wide window): no console
    error, every image shown, nothing wider than the window, no machine path; and, given the
    ``figures_dir`` the site was built from, every notebook page of a notebook that saved a
    figure shows at least one."""
    chrome, driver_path = _browser_paths()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(out))
    handler.log_message = lambda *a, **k: None
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    opts = webdriver.ChromeOptions()
    opts.binary_location = chrome
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              f"--window-size={WINDOW_PX},1000"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    with_figures = ({e["notebook"] for e in report_site.read_manifest(figures_dir)}
                    if figures_dir is not None else set())
    browser = webdriver.Chrome(service=Service(driver_path), options=opts)
    try:
        pages = sorted(p.relative_to(out).as_posix() for p in out.rglob("*.html"))
        assert len(pages) > min_pages
        images = 0
        for rel in pages:
            browser.get(f"http://127.0.0.1:{server.server_port}/{rel}")
            errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
            assert not errors, f"{rel}: console errors {errors}"
            sizes = browser.execute_script(
                "return Array.from(document.images).map(i => [i.complete, i.naturalWidth, "
                "i.getBoundingClientRect().width, i.src.slice(0, 60)])")
            for complete, natural, shown, src in sizes:
                assert complete and natural > 0 and shown > 0, f"{rel}: image {src} not shown"
            images += len(sizes)
            stem = Path(rel).stem
            if rel.startswith("notebooks/") and stem in with_figures:
                assert sizes, f"{rel}: {stem} saved a figure but its page shows none"
            width = browser.execute_script("return document.documentElement.scrollWidth")
            assert width <= WINDOW_PX, f"{rel}: {width} px wide in a {WINDOW_PX} px window"
            text = browser.execute_script("return document.body.innerText")
            assert not MACHINE_PATH.search(text), f"{rel}: a machine path on the page"
        assert images > min_images
    finally:
        browser.quit()
        server.shutdown()


WINDOW_PX = 1400
MACHINE_PATH = re.compile(r"(/work/|/home/|/tmp/|/root/|[A-Z]:\\Users)")


def test_every_page_loads_without_console_errors_and_every_image_shows(site):
    out, root = site
    _browse_site(out, 10, 10, root / "smoke" / "figures")


def test_artifacts_made_by_a_script_are_listed_and_link_to_the_script(tmp_path):
    """The gap benchmark's artifacts are made by ``benchmarks/gap_benchmark.py``, not by a
    notebook: the index lists them, and their pages link to the script in the repository
    instead of to a notebook page that does not exist."""
    import pandas as pd

    claims = pd.DataFrame(columns=["artifact", "notebook", "verdict"])
    tables = tmp_path / "tables"
    tables.mkdir()
    (tables / "gap_benchmark.csv").write_text("a,b\n1,2\n")
    site = tmp_path / "site"
    for d in ("artifacts", "figures"):
        (site / d).mkdir(parents=True)
    entries = [{"id": "gap:benchmark", "path": "tables/gap_benchmark.csv",
                "notebook": "benchmarks/gap_benchmark.py", "profile": "paper", "commit": "abc"}]
    report_site._artifact_page(site, "gap:benchmark", entries, tmp_path, tables, claims)
    page = (site / "artifacts" / "gap_benchmark.html").read_text()
    assert "href='../../benchmarks/gap_benchmark.py'" in page and "notebooks/benchmarks" not in page
    index = report_site._index([("00_data", "Data", "What data?", ["data:check"])], claims,
                          {"00_data"}, {"benchmarks/gap_benchmark.py": ["gap:benchmark"]})
    assert "Made by scripts" in index and "href='artifacts/gap_benchmark.html'" in index
    assert "href='../benchmarks/gap_benchmark.py'" in index
    assert "href='notebooks/00_data.html'" in index
    assert "<h2>Contents</h2>" in index and "href='#00_data'" in index and "id='00_data'" in index
    assert "href='#scripts'" in index
    claims = pd.DataFrame({"artifact": ["a", "b"], "notebook": ["00_data"] * 2,
                           "verdict": ["holds", "contradicted"], "claim": ["x", "y"],
                           "preprint": [1, 2], "ours": [1, 3], "reason": ["", ""]})
    assert " — 1 holds, 1 contradicted" in report_site._index(
        [("00_data", "Data", "What data?", [])], claims, {"00_data"})
    assert not report_site._is_notebook("benchmarks/gap_benchmark.py")
    assert report_site._is_notebook("11_sim2real_gap")


def test_the_committed_site_reads_in_a_browser():
    """The committed report (``docs/``, the paper profile's site) passes the same checks as a
    fresh one: it is what readers open."""
    _browse_site(paths.ROOT / "docs", 30, 20, paths.FIGURES)


def test_index_headlines_come_from_the_committed_tables(tmp_path):
    pd.DataFrame({"split": ["reported", "pooled"], "role": ["reported", "current engine, 2 splits"],
                  "observable_cases": [70, 147], "top1_hits": [61, 129],
                  "top1_accuracy": [0.871, 0.8776], "wilson_low": [0.77, 0.8148],
                  "wilson_high": [0.93, 0.9211], "null_false_positives": [0, 0],
                  "null_cases": [6, 12], "ool_attributed": [0, 0], "ool_cases": [6, 12]}
                 ).to_csv(tmp_path / "gap_benchmark_pooled.csv", index=False)
    h = report_site.headlines(tmp_path)
    assert len(h) == 1 and "129 of 147" in h[0] and "0.81 to 0.92" in h[0]
    assert report_site.headlines(tmp_path / "none") == []
    on_paper = " ".join(report_site.headlines(paths.TABLES))
    assert "gap:benchmark_pooled" in on_paper and "gap:facilities" in on_paper
    assert "gap:discovery" in on_paper and "gap:real_withheld" in on_paper
    # discovery's headline is the pool of its splits, with the observable twins beside it
    pool = pd.read_csv(paths.TABLES / "gap_discovery_pooled.csv").iloc[-1]
    oracle = pd.read_csv(paths.TABLES / "gap_discovery_oracle_summary.csv").iloc[-1]
    assert f"{int(pool.right)} of {int(pool.driver_twins)}" in on_paper
    assert f"right on {int(oracle.observable_right)} ({oracle.share:.2f}" in on_paper


def test_a_figure_page_lists_the_claims_of_the_artifact_it_shows(tmp_path):
    claims = pd.DataFrame({"artifact": ["S12"], "notebook": ["03_co2_timing"],
                           "verdict": ["inconclusive"], "claim": ["the CO2 contrast"],
                           "preprint": ["+0.015"], "ours": ["+0.041"], "reason": ["one replay"]})
    site = tmp_path / "site"
    for d in ("artifacts", "figures"):
        (site / d).mkdir(parents=True)
    entries = [{"id": "fig:co2_bins", "path": "figures/fig_co2_bins.png",
                "notebook": "03_co2_timing", "profile": "paper", "commit": "abc"}]
    report_site._artifact_page(site, "fig:co2_bins", entries, tmp_path, tmp_path, claims)
    page = (site / "artifacts" / "fig_co2_bins.html").read_text()
    assert "href='S12.html'" in page and "the CO2 contrast" in page and "inconclusive" in page


def test_every_figure_page_has_a_caption(tmp_path):
    """A figure's page carries its caption: the one its maker gave, else the notebook's
    paragraph that introduces it, else a script's docstring line."""
    entries = report_site.read_manifest(paths.FIGURES)
    by_id = {}
    for e in entries:
        by_id.setdefault(e["id"], []).append(e)
    missing = [aid for aid, es in by_id.items() if not report_site.figure_caption(aid, es)]
    assert not missing, f"figures without a caption: {missing}"
    given = [{"id": "x", "path": "figures/x.png", "notebook": "03_co2_timing", "caption": "A<b>"}]
    assert report_site.figure_caption("x", given) == "<p>A&lt;b&gt;</p>"
    derived = report_site.figure_caption("ext:ablation_indices", [
        {"id": "ext:ablation_indices", "notebook": "04_ablation"}])
    assert derived.startswith("<p>") and "#" not in derived
    paper = report_site.figure_caption("fig:co2_bins", [{**given[0], "caption": ""}])
    assert "The preprint's caption:</em> Two-replay CO2 action diagnostic." in paper
    script = report_site.figure_caption("gap:benchmark", [
        {"id": "gap:benchmark", "notebook": "benchmarks/gap_discovery.py"}])
    assert script.startswith("<p>Discovery of terms outside the library")
    site = tmp_path / "site"
    for d in ("artifacts", "figures"):
        (site / d).mkdir(parents=True)
    (tmp_path / "fig_co2_bins.png").write_bytes(b"png")
    claims = pd.DataFrame(columns=["artifact", "notebook", "verdict"])
    e = [{"id": "fig:co2_bins", "path": "figures/fig_co2_bins.png", "notebook": "03_co2_timing",
          "profile": "paper", "commit": "abc"}]
    report_site._artifact_page(site, "fig:co2_bins", e, tmp_path, tmp_path, claims)
    page = (site / "artifacts" / "fig_co2_bins.html").read_text()
    assert "<figure><img" in page and "<figcaption><p>Left: the day" in page
    assert "<em>The preprint's caption:</em> Two-replay CO2" in page
