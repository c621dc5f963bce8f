"""Execute the notebooks headlessly with papermill and record every artifact in a manifest.

* Executed notebooks go to ``build/<profile>/notebooks/``.
* Figures (PNG and PDF) and tables (CSV and LaTeX) go to ``figures/`` and ``tables/`` for the
  ``paper`` profile and to ``build/<profile>/figures|tables`` otherwise.
* Each output folder holds ``manifest.json``: a list of ``{id, path, notebook, profile,
  commit, created}``, where ``id`` is the preprint's label (``tab:500k``, ``S1a``, ``figS1``,
  ...), ``gap:`` for the sim-to-real gap artifacts, ``ext:`` for sensitivity analyses beyond the
  preprint and ``data:`` for the data descriptions.

Notebooks register artifacts through :class:`Artifacts`; every file is written atomically.
"""
from __future__ import annotations

import ast
import contextlib
import csv
import json
import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from glaudit import paths, safeio
from glaudit.errors import ConfigError, GlauditError
from glaudit.profiles import Profile, get_profile
from glaudit.provenance import commit_id  # one definition; callers use reproduce.commit_id
from glaudit.tolerances import tolerance

KERNEL = "python3"  # the venv's own ipykernel; notebooks carry no machine-specific kernelspec


class ReproduceError(GlauditError):
    """A notebook failed; the message names the notebook and the cell."""


def output_dirs(profile: Profile, build_root: Path | None = None) -> tuple[Path, Path]:
    """(figures, tables) folders for a profile (:meth:`glaudit.profiles.Profile.output_dirs`)."""
    return profile.output_dirs(build_root)


atomic_write = safeio.atomic_write  # one definition (glaudit.safeio), kept here for callers


def _rel(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(paths.ROOT))
    except ValueError:
        return str(path.resolve())


def committed_table(commit: str, path: str):
    """The CSV table ``path`` (relative to the repository) as committed at ``commit``
    (``git show``), as a DataFrame: a result read from the commit that made it rather than from
    the working tree."""
    import io
    import subprocess

    import pandas as pd

    text = subprocess.run(["git", "show", f"{commit}:{path}"], cwd=paths.ROOT, check=True,
                          capture_output=True, text=True).stdout
    return pd.read_csv(io.StringIO(text))


def read_manifest(folder: Path) -> list[dict]:
    """The entries of ``folder/manifest.json`` (none when the folder has no manifest)."""
    mf = Path(folder) / "manifest.json"
    return json.loads(mf.read_text()) if mf.is_file() else []


def update_manifest(folder: Path, entries: list[dict]) -> Path:
    """Replace the entries with the same (id, path) in ``folder/manifest.json``; keep others."""
    mf = folder / "manifest.json"
    old = read_manifest(folder)
    keys = {(e["id"], e["path"]) for e in entries}
    merged = [e for e in old if (e["id"], e["path"]) not in keys] + entries
    merged.sort(key=lambda e: (e["notebook"], e["id"], e["path"]))
    atomic_write(mf, lambda p: p.write_text(json.dumps(merged, indent=1) + "\n"))
    return mf


SIGNIFICANT_DIGITS = 4
MIN_DECIMALS = 3


def format_number(v: float) -> str:
    """The one number format of every table: whole numbers plain; otherwise at least
    :data:`MIN_DECIMALS` decimals and at least :data:`SIGNIFICANT_DIGITS` significant digits,
    trailing zeros dropped, never scientific (3985, 3020.07, 168.82, 0.72, 0.5663, 0.00783,
    0.00002657). The preprint's values, quoted beside ours, keep every digit it printed."""
    if v != v:  # NaN
        return ""
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if float(v).is_integer() and abs(v) < 1e15:
        return str(int(v))
    decimals = max(MIN_DECIMALS, SIGNIFICANT_DIGITS - 1 - math.floor(math.log10(abs(v))))
    text = f"{v:.{decimals}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


@dataclass
class Artifacts:
    """Where a notebook writes its figures and tables, and their manifest entries."""

    figures_dir: Path
    tables_dir: Path
    notebook: str
    profile: str

    def __post_init__(self):
        self.figures_dir, self.tables_dir = Path(self.figures_dir), Path(self.tables_dir)
        self.commit = commit_id()

    def _entry(self, aid: str, path: Path, caption: str = "") -> dict:
        return {"id": aid, "path": _rel(path), "notebook": self.notebook,
                "profile": self.profile, "commit": self.commit,
                "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
                **({"caption": caption} if caption else {})}

    def figure(self, fig, aid: str, name: str, *, caption: str = "") -> list[Path]:
        """Save a matplotlib figure as ``<name>.png`` and ``<name>.pdf``; ``caption`` goes into
        the manifest for the figure's page (without one, the page takes the notebook's
        paragraph above the cell that made it: :func:`glaudit.site.figure_caption`)."""
        out = []
        for ext in ("png", "pdf"):
            p = self.figures_dir / f"{name}.{ext}"
            atomic_write(p, lambda t, ext=ext: fig.savefig(t, format=ext, dpi=150,
                                                           bbox_inches="tight",
                                                           metadata=None if ext == "png" else
                                                           {"CreationDate": None}))
            out.append(p)
        update_manifest(self.figures_dir, [self._entry(aid, p, caption) for p in out])
        return out

    def table(self, df, aid: str, name: str, *, caption: str = "", index: bool = False
              ) -> list[Path]:
        """Save a DataFrame as ``<name>.csv`` and ``<name>.tex`` (booktabs), every float in the
        one number format of :func:`format_number`."""
        csv = self.tables_dir / f"{name}.csv"
        tex = self.tables_dir / f"{name}.tex"
        atomic_write(csv, lambda p: df.to_csv(p, index=index, float_format=format_number))

        def _tex(p: Path):
            body = df.to_latex(index=index, float_format=format_number,
                               caption=caption or None, label=aid, escape=True)
            p.write_text(body)
        atomic_write(tex, _tex)
        update_manifest(self.tables_dir, [self._entry(aid, csv), self._entry(aid, tex)])
        return [csv, tex]


def notebooks(only: list[str] | None = None, notebook_dir: Path | None = None) -> list[Path]:
    """Notebooks in ``notebooks/`` in order (the numbered paper sections, then the tutorials);
    ``only`` selects by stem or file name."""
    folder = Path(notebook_dir or paths.NOTEBOOKS)
    found = sorted(folder.glob("[0-9][0-9]_*.ipynb")) + sorted(folder.glob("tutorial_*.ipynb"))
    if not only:
        return found
    by = {p.stem: p for p in found} | {p.name: p for p in found}
    unknown = [o for o in only if o not in by]
    if unknown:
        raise ConfigError(f"unknown notebook(s) {unknown}; present: {[p.stem for p in found]}")
    return [by[o] for o in only]


def _declared(nb: Path) -> set[str]:
    """The names a notebook's ``parameters`` cell assigns."""
    import nbformat

    for cell in nbformat.read(nb, as_version=4).cells:
        if "parameters" in cell.metadata.get("tags", []):
            return {t.id for node in ast.parse(cell.source).body if isinstance(node, ast.Assign)
                    for t in node.targets if isinstance(t, ast.Name)}
    return set()


def _source_line(nb: Path, index: int) -> str:
    import nbformat

    cells = nbformat.read(nb, as_version=4).cells
    if 0 <= index < len(cells):
        return (cells[index].source.strip().splitlines() or [""])[0][:60]
    return ""


def _from_notebook(folder: Path, nb: Path) -> str:
    """``folder`` as the notebook (run in its own folder) reaches it: relative when both lie in
    the checkout, so that no machine's path is written into an executed notebook."""
    folder = Path(folder).resolve()
    if folder.is_relative_to(paths.ROOT) and nb.resolve().is_relative_to(paths.ROOT):
        return os.path.relpath(folder, nb.resolve().parent)
    return str(folder)


#: The kernel's matplotlib backend: figures drawn in a cell are kept in the executed notebook
#: (and so on its report page) as PNG outputs; it needs no display.
KERNEL_BACKEND = "module://matplotlib_inline.backend_inline"


@contextlib.contextmanager
def _kernel_backend():
    """``MPLBACKEND`` for the kernels started inside (they inherit the environment), whatever
    the caller's (CI sets Agg for its own processes)."""
    before = os.environ.get("MPLBACKEND")
    os.environ["MPLBACKEND"] = KERNEL_BACKEND
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = before


def run(profile_name: str, only: list[str] | None = None, *, build_root: Path | None = None,
        notebook_dir: Path | None = None, parameters: dict | None = None,
        log=print) -> list[Path]:
    """Execute notebooks under a profile; return the executed notebook paths. ``parameters``
    override the profile's for every notebook that declares them (e.g. ``{"n_jobs": 1}``)."""
    import papermill as pm
    from papermill.exceptions import PapermillExecutionError

    profile = get_profile(profile_name)
    chosen = notebooks(only, notebook_dir)  # an unknown name is refused before anything is made
    figures, tables = output_dirs(profile, build_root)
    executed_dir = (build_root or paths.BUILD) / profile.name / "notebooks"
    executed_dir.mkdir(parents=True, exist_ok=True)
    done = []
    for nb in chosen:
        params = {"profile": profile.name, "figures_dir": _from_notebook(figures, nb),
                  "tables_dir": _from_notebook(tables, nb), **profile.parameters(nb.stem)}
        params |= {k: v for k, v in (parameters or {}).items() if k in _declared(nb)}
        out = executed_dir / nb.name
        log(f"[{profile.name}] {nb.name} -> {_rel(out)}")
        try:
            with _kernel_backend():
                pm.execute_notebook(str(nb), str(out), parameters=params, kernel_name=KERNEL,
                                    cwd=str(nb.parent), progress_bar=False, log_output=False)
        except PapermillExecutionError as exc:
            cell = exc.cell_index + 1 - (1 if params else 0)  # 1-based, in the source notebook
            first = _source_line(nb, cell - 1)
            raise ReproduceError(f"notebook {nb.name} failed in cell {cell} ({first!r}, "
                                 f"execution count {exc.exec_count}): {exc.ename}: "
                                 f"{exc.evalue}; executed copy at {_rel(out)}") from exc
        done.append(out)
    return done


@dataclass
class Difference:
    """A committed table that re-execution does not reproduce."""

    table: str
    detail: str

    def __str__(self) -> str:
        return f"{self.table}: {self.detail}"


def _cells(path: Path) -> list[list[str]]:
    return list(csv.reader(Path(path).read_text().splitlines()))


def _number(text: str) -> float | None:
    try:
        v = float(text)
    except ValueError:
        return None
    return v if v == v else None  # NaN never compares as a number


def _within(x: str, y: str, tol: float) -> bool:
    if x == y:
        return True
    a, b = _number(x), _number(y)
    return tol > 0 and a is not None and b is not None and abs(a - b) <= tol


def compare_tables(committed: Path, fresh: Path) -> str | None:
    """``None`` when two CSV tables agree cell for cell (as written), a column of
    :data:`glaudit.tolerances.TOLERANCES` to its declared tolerance, else where they first
    differ: the file line (the header is line 1), the column and both values."""
    if not committed.is_file():
        return "not committed (the re-execution made a table the repository does not hold)"
    a, b = _cells(committed), _cells(fresh)
    if a[:1] != b[:1]:
        return f"columns differ: committed {a[:1]} vs re-executed {b[:1]}"
    header = a[0] if a else []
    for i, (ra, rb) in enumerate(zip(a[1:], b[1:]), start=2):
        if ra == rb:
            continue
        if len(ra) != len(rb):
            return f"line {i} has {len(ra)} vs {len(rb)} cells"
        row = dict(zip(header, ra))
        for j, (x, y) in enumerate(zip(ra, rb)):
            col = header[j] if j < len(header) else f"#{j}"
            tol = tolerance(committed.name, col, row)
            if not _within(x, y, tol):
                beyond = f" (beyond its tolerance {tol:g})" if tol else ""
                return (f"first difference at line {i}, column {col!r}: committed {x!r}, "
                        f"re-executed {y!r}{beyond}")
    if len(a) != len(b):
        return f"committed has {len(a) - 1} data rows, re-executed {len(b) - 1}"
    return None


@dataclass
class Deviation:
    """The largest numeric deviation of a re-executed table from the committed one."""

    table: str
    max_abs: float
    max_rel: float
    column: str

    def __str__(self) -> str:
        return (f"{self.table}: max |deviation| {self.max_abs:.3g} (column {self.column!r}), "
                f"max relative {self.max_rel:.3g}")


def deviation(committed: Path, fresh: Path) -> Deviation | None:
    """Max absolute and relative deviation over the numeric cells that differ (``None`` when
    every cell is identical, or the tables cannot be compared cell by cell)."""
    if not committed.is_file():
        return None
    a, b = _cells(committed), _cells(fresh)
    if a[:1] != b[:1] or len(a) != len(b):
        return None
    header = a[0] if a else []
    max_abs, max_rel, column = 0.0, 0.0, None
    for ra, rb in zip(a[1:], b[1:]):
        for j, (x, y) in enumerate(zip(ra, rb)):
            u, v = _number(x), _number(y)
            if x == y or u is None or v is None:
                continue
            d = abs(u - v)
            max_rel = max(max_rel, d / abs(u) if u else float("inf"))
            if column is None or d > max_abs:
                max_abs, column = d, header[j] if j < len(header) else f"#{j}"
    return None if column is None else Deviation(committed.name, max_abs, max_rel, column)


def check(profile_name: str, only: list[str] | None = None, *, scratch: Path | None = None,
          parameters: dict | None = None, log=print) -> list[Difference]:
    """Re-execute notebooks of a profile into a scratch folder and compare every table they
    write with the committed one (``tables/`` for ``paper``). Returns the differences."""
    profile = get_profile(profile_name)
    if not profile.writes_repo_outputs:
        raise ConfigError(f"profile {profile_name!r} commits no tables to check against")
    notebooks(only)  # an unknown name is refused before anything is made
    if scratch is None:
        scratch = Path(tempfile.mkdtemp(prefix="glaudit-check-"))
        try:
            found = check(profile_name, only, scratch=scratch, parameters=parameters, log=log)
        except ReproduceError:
            raise  # the executed copy in the scratch folder shows the failing cell
        except BaseException:
            shutil.rmtree(scratch, ignore_errors=True)
            raise
        shutil.rmtree(scratch, ignore_errors=True)
        return found
    scratch = Path(scratch)
    run(profile_name, only, build_root=scratch, parameters=parameters, log=log)
    _, fresh_tables = output_dirs(profile, scratch)
    _, committed = output_dirs(profile)
    made = read_manifest(fresh_tables)
    out = []
    for entry in made:
        name = Path(entry["path"]).name
        if not name.endswith(".csv"):
            continue
        label = f"{entry['id']} ({name}, {entry['notebook']})"
        diff = compare_tables(committed / name, fresh_tables / name)
        if diff:
            out.append(Difference(label, diff))
        dev = deviation(committed / name, fresh_tables / name)
        if dev is not None:
            log(f"{'DIFFERS' if diff else 'within tolerance'}: {label}: {dev}")
    return out
