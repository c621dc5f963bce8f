"""A static HTML report of the executed notebooks of one profile, readable without running
anything (``glaudit report``; the paper profile's site is committed under ``docs/``).

Pages:

* ``index.html`` — every notebook with the question it answers (its title and first
  paragraph), its artifacts and its claims with their verdicts (:mod:`glaudit.claims`);
* ``notebooks/<stem>.html`` — the executed notebook (nbconvert's ``basic`` template inside the
  site's one stylesheet, no scripts: the page loads offline), with its figures embedded;
* ``artifacts/<id>.html`` — one page per artifact id: the figure (PNG) or the table, and a link
  back to the notebook that made it.

Machine paths (the checkout, the build folder, the AGC mirror, the home folder) are replaced,
and tables above :data:`MAX_TABLE_BYTES` are linked
rather than embedded. The site is written to a folder beside the target and renamed into
place when complete.
"""
from __future__ import annotations

import html
import os
import re
import shutil
from pathlib import Path

import pandas as pd

from glaudit import claims as CL
from glaudit import paths
from glaudit.errors import DataError
from glaudit.profiles import get_profile
from glaudit.reproduce import output_dirs, read_manifest
from glaudit.safeio import output_directory

MAX_TABLE_BYTES = 1_000_000
MAX_TABLE_ROWS = 200
_NO_ICON = "<link rel='icon' href='data:,'>"  # no favicon request (a 404 in the console)
_STYLE = """
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
table{border-collapse:collapse;font-size:0.85em}td,th{border:1px solid #ccc;padding:2px 6px}
th{background:#f3f3f3}.holds{color:#1b7837;font-weight:600}.contradicted{color:#b2182b;font-weight:600}.inconclusive{color:#8c6d1f;font-weight:600}
.untestable{color:#666;font-weight:600}nav{margin-bottom:1em}img{max-width:100%}
.output_stderr{display:none}
.cell{margin:0.6em 0;max-width:100%}.input_area pre{background:#f7f7f7;padding:0.5em;
overflow-x:auto;font-size:0.85em}.output_text pre{font-size:0.8em;overflow-x:auto;
white-space:pre-wrap;word-break:break-word}.output_subarea,.output_html{max-width:100%;
overflow-x:auto}.rendered_html table,.artifact-table{display:block;max-width:100%;
overflow:auto;max-height:40em}.notebook{max-width:100%;overflow-wrap:anywhere}
figure{margin:1em 0}figcaption{font-size:0.9em;color:#444;max-width:50em;margin-top:0.4em}
"""


def _slug(aid: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", aid)


def _page(title: str, body: str, depth: int = 0) -> str:
    up = "../" * depth
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>{_NO_ICON}<title>"
            f"{html.escape(title)}</title><link rel='stylesheet' href='{up}style.css'></head>"
            f"<body><nav><a href='{up}index.html'>glaudit report</a></nav>{body}</body></html>\n")


def _stylesheet() -> str:
    """The site's one stylesheet: page layout, verdict colours, notebook cells, and pygments'
    syntax colours for the code cells."""
    from pygments.formatters import HtmlFormatter

    cells = (".jp-Cell{margin:0.6em 0}.jp-InputArea pre,.highlight pre{background:#f7f7f7;"
             "padding:0.5em;overflow-x:auto;font-size:0.85em}.jp-OutputArea pre{font-size:0.8em;"
             "overflow-x:auto;white-space:pre-wrap}.jp-RenderedHTMLCommon table{margin:0.5em 0}"
             ".jp-OutputArea-output[data-mime-type='application/vnd.jupyter.stderr']{display:none}")
    return _STYLE + cells + HtmlFormatter().get_style_defs(".highlight")


def _question(nb) -> tuple[str, str]:
    """The notebook's title (its first heading) and first paragraph."""
    for c in nb.cells:
        if c.cell_type == "markdown" and c.source.strip():
            lines = c.source.strip().splitlines()
            title = lines[0].lstrip("# ").strip()
            para = []
            for line in lines[1:]:
                if not line.strip():
                    if para:
                        break
                    continue
                para.append(line.strip())
            return title, " ".join(para)
    return "", ""


def _scrub(text: str, prefixes: list[tuple[str, str]]) -> str:
    for p, by in prefixes:
        text = text.replace(p + "/", by + "/" if by != "." else "").replace(p, by)
    return _strip_checkouts(text)


#: An absolute path into some checkout of the repository (another machine's, or another
#: folder's): what precedes one of the repository's own top-level folders.
CHECKOUT_PATH = re.compile(r"(?<![\w:/.])(?:/[\w.\-]+)+/"
                           r"(?=(?:figures|tables|src|runs|build|notebooks|docs|benchmarks)\b)")


def _strip_checkouts(text: str) -> str:
    """Paths into any checkout made relative to it (``/x/y/figures/a.png`` -> ``figures/a.png``):
    for pages built elsewhere, whose checkout the prefixes do not name."""
    return CHECKOUT_PATH.sub("", text)


def _scrub_notebook(nb, prefixes: list[tuple[str, str]]):
    """Machine paths out of sources and text outputs (images are left alone)."""
    for c in nb.cells:
        c.source = _scrub(c.source, prefixes)
        for o in c.get("outputs", []):
            if "text" in o:
                o["text"] = _scrub(o["text"], prefixes)
            data = o.get("data", {})
            for k in ("text/plain", "text/html", "text/markdown"):
                if k in data:
                    v = data[k]
                    data[k] = _scrub("".join(v) if isinstance(v, list) else v, prefixes)
    nb.metadata.pop("papermill", None)
    for c in nb.cells:
        c.metadata.pop("papermill", None)
        c.metadata.pop("execution", None)
    return nb


def _verdict_class(v: str) -> str:
    return v if v in ("holds", "contradicted", "inconclusive") else "untestable"


def build(notebooks_dir: Path, figures_dir: Path, tables_dir: Path, out: Path, *,
          force: bool = False, scrub: list[str] | None = None, keep: Path | None = None,
          log=print) -> Path:
    """Build the site from executed notebooks (``*.ipynb`` in ``notebooks_dir``) and the
    figures and tables they registered; returns ``out``.

    ``keep``: an earlier site whose page of a notebook *not* executed here is carried over
    (its title and question read from the source notebook in ``notebooks/``), marked in the
    index as a page of an earlier build; so one re-executed notebook updates the site without
    re-running the others (the PPO notebooks take hours). Artifact pages and claims are always
    rebuilt from the current figures and tables."""
    import nbformat
    from nbconvert import HTMLExporter

    notebooks_dir, figures_dir, tables_dir = map(Path, (notebooks_dir, figures_dir, tables_dir))
    executed = sorted(notebooks_dir.glob("*.ipynb"))
    if not executed:
        raise DataError(notebooks_dir, "no executed notebooks (run `glaudit reproduce` first)")
    named = {str(p): "." for p in [*(scrub or []), notebooks_dir.parent, paths.ROOT] if p}
    mirror = os.environ.get("GLAUDIT_AGC_MIRROR")
    if mirror:
        named[str(Path(mirror).resolve())] = "<AGC mirror>"
        named[mirror.rstrip("/")] = "<AGC mirror>"
    named[str(Path.home())] = "~"
    prefixes = sorted(named.items(), key=lambda kv: len(kv[0]), reverse=True)
    entries = read_manifest(figures_dir) + read_manifest(tables_dir)
    claims = CL.evaluate(tables_dir)
    exporter = HTMLExporter(template_name="basic", exclude_input_prompt=True,
                            exclude_output_prompt=True)
    with output_directory(Path(out), force=force, allow=[paths.ROOT / "docs"]) as site:
        (site / "style.css").write_text(_stylesheet())
        (site / "notebooks").mkdir()
        (site / "artifacts").mkdir()
        (site / "figures").mkdir()
        rows = []
        pages = {p.stem: p for p in executed}
        if keep is not None:
            for src in sorted(paths.NOTEBOOKS.glob("*.ipynb")):
                old_page = Path(keep) / "notebooks" / f"{src.stem}.html"
                if src.stem not in pages and old_page.is_file():
                    pages[src.stem] = old_page
        for stem, nb_path in sorted(pages.items()):
            mine = sorted({e["id"] for e in entries if e["notebook"] == stem})
            if nb_path.suffix == ".html":  # carried over from the earlier site
                (site / "notebooks" / nb_path.name).write_text(
                    _scrub(nb_path.read_text(), prefixes))
                title, question = _question(nbformat.read(paths.NOTEBOOKS / f"{stem}.ipynb",
                                                          as_version=4))
                rows.append((stem, title, f"{question} *({_built_when(entries, stem)})*",
                             mine))
                log(f"report: {stem} (page kept from {keep})")
                continue
            nb = nbformat.read(nb_path, as_version=4)
            title, question = _question(nb)
            body, _ = exporter.from_notebook_node(_scrub_notebook(nb, prefixes))
            body = body.replace('alt="No description has been provided for this image"',
                                f'alt="a figure of {html.escape(stem)}: {html.escape(title)}"')
            body = _page(f"{stem} — {title}",
                         f"<div class='notebook'>{body}</div>{_made_here(mine)}", depth=1)
            (site / "notebooks" / f"{stem}.html").write_text(body)
            rows.append((stem, title, question, mine))
            log(f"report: {stem}")
        by_id: dict[str, list[dict]] = {}
        for e in entries:
            by_id.setdefault(e["id"], []).append(e)
        scripts: dict[str, list[str]] = {}  # script path -> the artifacts it made
        for aid, es in sorted(by_id.items()):
            _artifact_page(site, aid, es, figures_dir, tables_dir, claims)
            if not _is_notebook(es[0]["notebook"]):
                scripts.setdefault(es[0]["notebook"], []).append(aid)
        (site / "index.html").write_text(_index(rows, claims, {r[0] for r in rows}, scripts,
                                                headlines(Path(tables_dir))))
    return Path(out)


def _caption(tex: Path) -> str:
    """The caption a table was written with (its LaTeX ``\\caption``), or ''."""
    if not tex.is_file():
        return ""
    m = re.search(r"\\caption\{(.*?)\}\n", tex.read_text())
    return m.group(1).replace("\\", "") if m else ""


def _built_when(entries: list[dict], stem: str) -> str:
    """When a carried-over notebook page was built: the commit and day of its latest artifact."""
    mine = [e for e in entries if e["notebook"] == stem]
    if not mine:
        return "page of an earlier build of this site"
    last = max(mine, key=lambda e: e["created"])
    commit = last["commit"].replace("+dirty", "")[:7]
    return (f"page built at commit {commit} on {last['created'][:10]}, when this notebook last "
            "ran; its artifacts and claims below are the ones that run made")


def _made_here(ids) -> str:
    """The links at the foot of a notebook page to the pages of the artifacts it made."""
    if not ids:
        return ""
    links = ", ".join(f"<a href='../artifacts/{_slug(a)}.html'>{html.escape(a)}</a>" for a in ids)
    return f"<h2>Artifacts made by this notebook</h2><p>{links}</p>"


def _is_notebook(maker: str) -> bool:
    """Whether a manifest's ``notebook`` field names a notebook (a file stem such as
    ``11_sim2real_gap``) rather than a script of the repository (``benchmarks/x.py``)."""
    return "/" not in maker and not maker.endswith(".py")


def _maker_link(maker: str, depth: int) -> str:
    """A link to what made an artifact: its notebook's page, or the script in the repository
    (``depth``: how many folders below the site's root the linking page lies)."""
    if _is_notebook(maker):
        href = "../" * depth + f"notebooks/{maker}.html"
    else:
        href = "../" * (depth + 1) + maker  # the site lives in the repository's docs/
    return f"<a href='{html.escape(href)}'>{html.escape(maker)}</a>"


def figure_caption(aid: str, entries: list[dict]) -> str:
    """A figure's caption (HTML): the one its maker gave (``Artifacts.figure(caption=...)``),
    else, for a notebook's figure, the first paragraph of the notebook's markdown above the cell
    that saved it (the narrative that introduces it, read from ``notebooks/``), else, for a
    script's, the first paragraph of the script's docstring; then, for a figure of the
    preprint, the preprint's own caption (:data:`glaudit.preprint.FIGURE_CAPTIONS`). '' when
    there is none."""
    from glaudit import preprint

    ours = _our_caption(aid, entries)
    theirs = preprint.FIGURE_CAPTIONS.get(aid)
    if theirs:
        ours += f"<p><em>The preprint's caption:</em> {html.escape(theirs)}</p>"
    return ours


def _our_caption(aid: str, entries: list[dict]) -> str:
    given = next((e["caption"] for e in entries if e.get("caption")), "")
    if given:
        return f"<p>{html.escape(given)}</p>"
    maker = entries[0]["notebook"]
    if _is_notebook(maker):
        import nbformat

        src = paths.NOTEBOOKS / f"{maker}.ipynb"
        if not src.is_file():
            return ""
        cells = nbformat.read(src, as_version=4).cells
        made = next((k for k, c in enumerate(cells) if c.cell_type == "code"
                     and "art.figure(" in c.source and (f'"{aid}"' in c.source
                                                       or f"'{aid}'" in c.source)), None)
        if made is None:
            return ""
        text = next((c.source for c in reversed(cells[:made]) if c.cell_type == "markdown"), "")
        paragraphs = [p.strip() for p in text.split("\n\n")
                      if p.strip() and not p.lstrip().startswith("#")]
        return _markdown(paragraphs[0]) if paragraphs else ""
    script = paths.ROOT / maker
    if script.suffix == ".py" and script.is_file():
        import ast

        doc = (ast.get_docstring(ast.parse(script.read_text())) or "").split("\n\n")[0]
        return _markdown(doc.replace("``", "`")) if doc else ""
    return ""


def _artifact_page(site: Path, aid: str, entries: list[dict], figures_dir: Path,
                   tables_dir: Path, claims: pd.DataFrame) -> None:
    nb = entries[0]["notebook"]
    profile = html.escape(entries[0].get("profile", ""))
    commit = html.escape(str(entries[0].get("commit", ""))[:12])
    parts = [f"<h1>{html.escape(aid)}</h1><p>made by {_maker_link(nb, 1)} (profile "
             f"{profile}, commit <code>{commit}</code>)</p>"]
    for e in entries:
        name = Path(e["path"]).name
        if name.endswith(".png"):
            src = figures_dir / name
            if src.is_file():
                shutil.copyfile(src, site / "figures" / name)
                parts.append(f"<figure><img src='../figures/{html.escape(name)}' "
                             f"alt='{html.escape(aid)}'>")
                caption = figure_caption(aid, entries)
                parts.append((f"<figcaption>{caption}</figcaption>" if caption else "")
                             + "</figure>")
        elif name.endswith(".csv"):
            src = tables_dir / name
            if not src.is_file():
                continue
            if src.stat().st_size > MAX_TABLE_BYTES:
                parts.append(f"<p>table <code>{html.escape(name)}</code> is over 1 MB: see the "
                             "repository's tables/ folder.</p>")
                continue
            try:
                df = pd.read_csv(src)
            except pd.errors.EmptyDataError:  # a table with no columns (nothing to report)
                parts.append(f"<h2><code>{html.escape(name)}</code></h2><p>empty table</p>")
                continue
            note = f" (first {MAX_TABLE_ROWS} of {len(df)} rows)" if len(df) > MAX_TABLE_ROWS else ""
            caption = _caption(src.with_suffix(".tex"))
            parts.append(f"<h2><code>{html.escape(name)}</code>{note}</h2>"
                         + (f"<p>{html.escape(caption)}</p>" if caption else "")
                         + "<div class='artifact-table'>"
                         + df.head(MAX_TABLE_ROWS).to_html(index=False, na_rep="", border=0)
                         + "</div>")
    c = claims[claims["artifact"] == aid]
    shown = CL.SHOWS.get(aid)
    if len(c):
        parts.append("<h2>Claims</h2><div class='artifact-table'>" + _claims_table(c)
                     + "</div>")
    elif shown and (claims["artifact"] == shown).any():
        parts.append(f"<h2>Claims</h2><p>This artifact shows the numbers of <a href='"
                     f"{_slug(shown)}.html'>{html.escape(shown)}</a>; its claims:</p>"
                     "<div class='artifact-table'>"
                     + _claims_table(claims[claims["artifact"] == shown]) + "</div>")
    (site / "artifacts" / f"{_slug(aid)}.html").write_text(_page(aid, "".join(parts), depth=1))


def _markdown(text: str) -> str:
    """A paragraph of notebook markdown as HTML (mistune, nbconvert's own renderer)."""
    import mistune

    return mistune.html(text)


def site_for(profile_name: str, out: Path | None = None, *, force: bool = False,
             update: bool = False, log=print) -> Path:
    """Build the site of a profile from its executed notebooks (``build/<profile>/notebooks``)
    and outputs; the default target is ``docs/`` for ``paper`` and ``build/<profile>/report``
    otherwise (a default target is replaced without ``force``: it only ever holds a site).
    ``update``: keep the target's pages of notebooks not executed (see :func:`build`)."""
    profile = get_profile(profile_name)
    figures, tables = output_dirs(profile)
    default = paths.ROOT / "docs" if profile.writes_repo_outputs else \
        paths.BUILD / profile.name / "report"
    target = Path(out) if out else default
    return build(paths.BUILD / profile.name / "notebooks", figures, tables, target,
                 force=force or out is None or update,
                 keep=target if update and target.is_dir() else None, log=log)


def _claims_table(c: pd.DataFrame) -> str:
    rows = "".join(
        f"<tr><td>{html.escape(r.claim)}</td><td>{html.escape(str(r.preprint))}</td><td>"
        f"{html.escape(str(r.ours))}</td><td class='{_verdict_class(r.verdict)}'>"
        f"{html.escape(r.verdict)}</td><td>{html.escape(r.reason)}</td></tr>"
        for r in c.itertuples())
    return ("<table><tr><th>claim</th><th>preprint</th><th>ours</th><th>verdict</th>"
            f"<th>reason</th></tr>{rows}</table>")


def _verdict_counts(c: pd.DataFrame) -> str:
    """`` — 3 holds, 2 inconclusive`` for a notebook's claims ('' without any)."""
    if c.empty:
        return ""
    return " — " + html.escape(", ".join(f"{n} {v}" for v, n in c["verdict"].value_counts()
                                          .items()))


def _artifact_links(ids) -> str:
    """Comma-separated links from the index to the pages of the artifacts ``ids``."""
    return ", ".join(f"<a href='artifacts/{_slug(a)}.html'>{html.escape(a)}</a>" for a in ids)


def headlines(tables_dir: Path) -> list[str]:
    """HTML paragraphs for the index, each from a committed table when it is there: the gap
    benchmark's pooled top-1 (``gap_benchmark_pooled``), the real greenhouses' held-out gap
    per edition (``gap_facilities``), and discovery on driver twins, pooled over its splits
    with the observable twins beside it (``gap_discovery_pooled``,
    ``gap_discovery_oracle_summary``), and withheld inputs on real logs
    (``gap_real_withheld_summary``)."""
    out = []
    pooled = tables_dir / "gap_benchmark_pooled.csv"
    if pooled.is_file():
        p = pd.read_csv(pooled).set_index("split").loc["pooled"]
        out.append(f"<p><b>Gap diagnosis on withheld-effect twins</b> "
                   f"(<a href='artifacts/{_slug('gap:benchmark_pooled')}.html'>"
                   f"gap:benchmark_pooled</a>): the right effect named on {int(p.top1_hits)} "
                   f"of {int(p.observable_cases)} observable twins, {p.top1_accuracy:.2f} "
                   f"(Wilson 95 % CI {p.wilson_low:.2f} to {p.wilson_high:.2f}; "
                   f"{html.escape(str(p.role))}); null twins with a supported effect "
                   f"{int(p.null_false_positives)} of {int(p.null_cases)}; out-of-library "
                   f"twins attributed {int(p.ool_attributed)} of {int(p.ool_cases)}.</p>")
    fac = tables_dir / "gap_facilities.csv"
    if fac.is_file():
        f = pd.read_csv(fac)
        f = f[(f["quantity"] == "J") & (f["channel"] == "all")]
        rows = "".join(f"<tr><td>{html.escape(str(r.source))}</td><td>{int(r.windows)}</td>"
                       f"<td>{r.gl_gym:.2f}</td><td>{r.grounded:.2f}</td>"
                       f"<td>{r.after_effects:.2f}</td></tr>" for r in f.itertuples())
        out.append("<p><b>The real AGC greenhouses' gap</b> (<a href='artifacts/"
                   f"{_slug('gap:facilities')}.html'>gap:facilities</a>; median held-out J "
                   "per edition: GreenLight with gl-gym's inputs, with the inputs the logs "
                   "measure, and after the selected effects)</p><table><tr><th>edition</th>"
                   "<th>windows</th><th>gl-gym inputs</th><th>grounded inputs</th>"
                   f"<th>after effects</th></tr>{rows}</table>")
    parts = []
    disc = tables_dir / "gap_discovery_pooled.csv"
    if disc.is_file():
        r = pd.read_csv(disc).iloc[-1]
        text = (f"on twins withholding a source outside the library (<a href='artifacts/"
                f"{_slug('gap:discovery_pooled')}.html'>gap:discovery_pooled</a>, "
                f"{html.escape(str(r.split))}) the first term names its balance and driver on "
                f"{int(r.right)} of {int(r.driver_twins)} ({r.share:.2f}, Wilson 95 % CI "
                f"{r.wilson_low:.2f} to {r.wilson_high:.2f}), and a term is found on "
                f"{int(r.null_with_a_term)} of {int(r.null_twins)} null twins")
        oracle = tables_dir / "gap_discovery_oracle_summary.csv"
        if oracle.is_file():
            o = pd.read_csv(oracle).iloc[-1]
            text += (f"; on the {int(o.observable)} whose true term passes the stage's judge "
                     f"(<a href='artifacts/{_slug('gap:discovery_oracle')}.html'>"
                     f"gap:discovery_oracle</a>) it is right on {int(o.observable_right)} "
                     f"({o.share:.2f}, {o.wilson_low:.2f} to {o.wilson_high:.2f})")
        parts.append(text)
    held = tables_dir / "gap_real_withheld_summary.csv"
    if held.is_file():
        h = pd.read_csv(held).set_index("metric")
        m, t = h.loc["magnitude within 20 %, cases off the bounds"], h.loc["top-1, evident cases"]
        parts.append(f"on real windows with part of a logged input withheld (<a href='artifacts/"
                     f"{_slug('gap:real_withheld')}.html'>gap:real_withheld</a>) the "
                     f"compensating effect's fit moves by the withheld factor to within 20 % on "
                     f"{int(m['count'])} of {int(m['cases'])} cases, and it is selected on "
                     f"{int(t['count'])} of the {int(t['cases'])} cases whose withheld part "
                     "shows above noise")
    if parts:
        out.append("<p><b>Beyond the library and beyond twins</b>: " + "; ".join(parts) + ".</p>")
    return out


def _index(rows, claims: pd.DataFrame, stems: set[str],
           scripts: dict[str, list[str]] | None = None,
           headline: list[str] | None = None) -> str:
    """The site's front page: the claims' verdict counts and the ``headline`` paragraphs
    (:func:`headlines`), a table of contents, per notebook its question, artifacts and claims;
    then the artifacts made by scripts (``scripts``: script path -> artifact ids), e.g. the gap
    diagnosis's withheld-effect benchmark."""
    counts = claims["verdict"].value_counts()
    parts = ["<h1>glaudit — calibration-first reward-component auditing, reproduced</h1>",
             "<p>The executed notebooks of one profile, their artifacts, and every claim of the "
             "preprint with our value and its verdict. <b>"
             + html.escape(", ".join(f"{n} {v}" for v, n in counts.items()))
             + f" of {len(claims)} claims.</b></p>", *(headline or [])]
    toc = "".join(f"<li><a href='#{html.escape(stem)}'>{html.escape(title or stem)}</a>"
                  f"{_verdict_counts(claims[claims['notebook'] == stem])}</li>"
                  for stem, title, _, _ in rows)
    parts.append(f"<h2>Contents</h2><ul class='toc'>{toc}"
                 + ("<li><a href='#scripts'>Made by scripts</a></li>" if scripts else "")
                 + "</ul>")
    for stem, title, question, arts in rows:
        links = _artifact_links(arts) or "none"
        c = claims[claims["notebook"] == stem]
        parts.append(f"<h2 id='{html.escape(stem)}'><a href='notebooks/{stem}.html'>"
                     f"{html.escape(title or stem)}</a></h2>{_markdown(question)}"
                     f"<p>artifacts: {links}</p>")
        if len(c):
            parts.append(f"<p><b>Claims:{_verdict_counts(c)}</b></p><div class='artifact-table'>"
                         + _claims_table(c) + "</div>")
    if scripts:
        parts.append("<h2 id='scripts'>Made by scripts</h2><ul>")
        for script, arts in sorted(scripts.items()):
            parts.append(f"<li>{_maker_link(script, 0)}: {_artifact_links(arts)}</li>")
        parts.append("</ul>")
    orphan = claims[~claims["notebook"].isin(stems)]
    if len(orphan):
        parts.append("<h2>Claims of notebooks not in this report</h2>" + _claims_table(orphan))
    return _page("glaudit report", "".join(parts))
