"""Discovery of terms outside the library, on twins with a known driver (artifact
``gap:discovery``).

Each *driver twin* keeps a real window's weather and logged actions and adds one physical
source that the effect library cannot express, driven by one entry of the discovery
dictionary (:data:`glaudit.gap.discover.DRIVERS`), computed from the window's default replay:

* ``solar_heat``: unlogged heat into the air proportional to outside radiation (for example
  absorbed by structures and released to the air), 0.1 W per W m-2;
* ``night_humidifier``: a night-time vapour source (misting at night), 2e-5 kg m-2 s-1;
* ``lamp_co2``: an unlogged CO2 source that runs with the lamps (exhaust of a lamp-linked
  heater), 0.004 mg m-2 s-1 per W m-2 of lamp power.
The three are the issue's examples. Two more were tried on the tuning windows and dropped before
the reported run, because a library effect stands in for them: an unlogged heating loop (heat
proportional to pipe − air) is the library's ``pipe_coupling`` under gl-gym inputs, which the
diagnosis names; an extra radiative loss to the sky (heat proportional to T_air − T_sky) was
absorbed by the selected envelope effects and never found.

The twin is diagnosed (``glaudit.gap.diagnose``, told nothing) and the discovery stage
(``glaudit.gap.discover``) runs on top of its selection. A case is **right** when discovery
finds a term set and its first term (the largest out-of-fold contribution) names the twin's
balance and driver. Null twins (no effect, measurement noise only) must give no term. Discovery
is run on every twin; the pipeline runs it only where what the selection leaves exceeds
``residual_factor`` × the noise J (column ``asked``), and the summary gives both counts.

The magnitudes were set on the tuning windows (:data:`TUNING`, used while the stage was
written). Each later split's windows were declared before any of its cases ran, with the engine
and the discovery stage it reports (:data:`DECLARED`; the stage's judge is
``glaudit.gap.discover.DiscoverySettings.judge``):

* **development** (AGC2 d050, AGC4 d020, AGC1 Sonoma d058): first reported with the engine
  that selects on the scoring half and the stage judged on the held-out half;
* **development_2** (AGC1 Croperators d113, AGC2 Reference d015, AGC3-exp1 CVA d023, AGC4
  Trigger d077): first reported with the default engine (cross-fitted selection with the
  energy gate) and the stage judged on the held-out half;
* **reported** (:data:`REPORTED`), declared with the default engine and the cross-fitted
  discovery judge: per edition that runs lamps (AGC1, AGC2, AGC3-exp1, AGC4), the season window
  with the most lamp hours per day (ties: the first in the season table), none used by an
  earlier discovery split (the rule development_2 was declared with);
* **reported_2** (:data:`REPORTED_2`), declared with the default engine and the stage that
  prunes its weakest term at a time, also weighs each half's strongest single term and orders
  the terms by their out-of-fold contribution (stage fingerprint in the commit after this
  declaration), before any of its cases ran: the same rule once more (AGC1 Reference(Growers)
  d113, AGC2 Reference d043, AGC3-exp1 DigitalCucumbers d036, AGC4 Trigger d001; seeds from
  44001). The stage's changes were made looking at the misses of the three splits before, so
  on those splits its result is in-sample; reported_2 is the one it has not seen.

The headline is the pool of every split run with the current stage and engine (tuning aside):
``gap:discovery_pooled``, with each split's first report read from git
(:data:`REPORTED_AT`, table ``gap_discovery_history``). A split's own tables are its declared
engine's; another engine's run writes tables with that engine's name
(``glaudit.gap.studies.engines.name``).
Each case's row is cached under ``runs/gap_discovery/`` (committed) by a hash of the case, the
engine's settings and the source of every package module it runs, so an interrupted run
resumes. The twin's diagnosis is cached apart (``<split>/diagnoses/``, keyed as a season
window's, :func:`glaudit.gap.studies.season.diagnose_window`: the twin's data, the settings and
the engine's source, not the stage's), so a new stage re-runs only itself; ``seconds`` is the
time of a row's diagnosis (near zero when cached) and discovery.

    GLAUDIT_AGC_MIRROR=../shared/data/agc python benchmarks/gap_discovery.py

Last lines: ``discovery right:`` (driver twins) and ``null twins with a term:``.

**The oracle** (``--oracle``, table ``gap_discovery_oracle``; defined in this commit after the
pooled splits had run, and before any oracle was computed): on each driver twin of the pooled
splits, the true term is weighed on top of the diagnosis's selection exactly as the stage weighs
the sets its lasso proposes (:func:`glaudit.gap.discover.judge_terms`). A twin is *observable*
when the true term passes the stage's bar; where it does not (a source within noise, or one a
library effect reproduces on that window, such as a lamp CO2 source where the logged dose runs
with the lamps), the right answer is "nothing found" and the stage cannot be faulted for it.
The headline stays the pool over all driver twins; the oracle says which misses the data could
have settled. Last line with ``--oracle``: ``discovery right (observable, pooled):``.
"""
from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from glaudit import paths, provenance, runcache
from glaudit.data.contract import load_context
from glaudit.data.store import open_store
from glaudit.gap import discover as D
from glaudit.gap.diagnose import Settings
from glaudit.gap.settings import SELECT_ON
from glaudit.gap.studies import engines
from glaudit.gap.studies.season import diagnose_window
from glaudit.gap.twin import make_twin
from glaudit.reproduce import committed_table
from glaudit.safeio import atomic_write_text
from glaudit.stats import wilson_ci

#: kind -> ((balance, driver), coefficient in the balance's units per driver unit)
KINDS = {"solar_heat": (("heat", "radiation"), 0.1),
         "night_humidifier": (("vapour", "night"), 2e-5),
         "lamp_co2": (("co2", "lamp_power"), 0.004)}
TUNING = ("agc3-exp1/Reference/d001/impute", "agc2/Reference/d120/impute")
DEVELOPMENT = ("agc2/Reference/d050/impute", "agc4/Trigger/d020/impute",
               "agc1/Sonoma/d058/impute")
DEVELOPMENT_2 = ("agc1/Croperators/d113/impute", "agc2/Reference/d015/impute",
                 "agc3-exp1/CVA/d023/impute", "agc4/Trigger/d077/impute")
REPORTED = ("agc1/Sonoma/d113/impute", "agc2/Reference/d029/impute",
            "agc3-exp1/DigitalCucumbers/d019/impute", "agc4/Trigger/d039/impute")
REPORTED_2 = ("agc1/Reference(Growers)/d113/impute", "agc2/Reference/d043/impute",
              "agc3-exp1/DigitalCucumbers/d036/impute", "agc4/Trigger/d001/impute")
WINDOWS = {"tuning": TUNING, "development": DEVELOPMENT, "development_2": DEVELOPMENT_2,
           "reported": REPORTED, "reported_2": REPORTED_2}
SEEDS_PER_KIND = 2
NULLS_PER_WINDOW = 2
FIRST_SEED = {"tuning": 40001, "development": 41001, "development_2": 42001,
              "reported": 43001, "reported_2": 44001}
#: The engine each split's own tables are written by (the one it was declared with).
DECLARED = {"tuning": engines.SCORING_ENGINE, "development": engines.SCORING_ENGINE,
            "development_2": engines.REPORTED_ENGINE, "reported": engines.REPORTED_ENGINE,
            "reported_2": engines.REPORTED_ENGINE}
#: The splits the headline pools, when each has run with the current stage and engine.
POOLED = ("development", "development_2", "reported", "reported_2")
#: The artifact id and file stem of each split's tables.
ARTIFACTS = {"reported": ("gap:discovery", "gap_discovery"),
             "development": ("gap:discovery_development", "gap_discovery_development"),
             "development_2": ("gap:discovery_development_2", "gap_discovery_development_2"),
             "reported_2": ("gap:discovery_reported_2", "gap_discovery_reported_2")}
#: Where each split's first report was committed: (split, commit, its summary table there,
#: what the run was). ``history`` reads the numbers from git; nothing here is a result.
REPORTED_AT = (
    ("development", "2c50284", "tables/gap_discovery_summary.csv",
     "first report (as the reported split; engine selecting on the scoring half, stage "
     "judged on the held-out half)"),
    ("development_2", "686e370", "tables/gap_discovery_summary.csv",
     "first report (as the reported split, run at 2efd166; cross-fit with the energy gate, "
     "stage judged on the held-out half)"),
    ("reported", "5d7b9d4", "tables/gap_discovery_summary.csv",
     "first report (run at 2de5825; cross-fit with the energy gate, the cross-fitted "
     "discovery judge)"),
    ("reported_2", "17cb5a6", "tables/gap_discovery_reported_2_summary.csv",
     "first report (run at 3f2c9d4; the stage that prunes a term at a time, weighs each "
     "half's strongest single term and orders the terms by contribution)"),
)


@dataclass(frozen=True)
class Case:
    split: str
    context: str
    kind: str           # a KINDS key, or "null"
    seed: int

    def key(self, settings: Settings) -> str:
        """The row's cache name: the case, the engine's settings and its code."""
        return runcache.key({"case": asdict(self), "settings": settings.identity(),
                             "code": provenance.code_fingerprint(
                                 "glaudit.gap.discover", "glaudit.gap.diagnose",
                                 "glaudit.gap.twin")})


def cases(split: str) -> list[Case]:
    seed = FIRST_SEED[split]
    out = []
    for ctx in WINDOWS[split]:
        for kind in [*KINDS, *["null"] * (NULLS_PER_WINDOW // SEEDS_PER_KIND)]:
            for _ in range(SEEDS_PER_KIND):
                out.append(Case(split, ctx, kind, seed))
                seed += 1
    return out


def case_twin(case: Case, store):
    """The case's twin: its window's weather and logged actions, measurement noise drawn with
    the case's seed and, unless it is a null twin, the kind's driver source (computed from the
    window's default replay). Raises KeyError when the window cannot compute the driver (no
    lamps, no pipe logged)."""
    ctx = load_context(store, case.context)
    truth = KINDS.get(case.kind)
    source = D.driver_source(ctx, {truth[0]: truth[1]}) if truth else None
    twin, _ = make_twin(ctx, {}, seed=case.seed, source=source, source_note=case.kind)
    return twin


def oracle_case(case: Case, store, settings: Settings, cache: Path) -> dict:
    """The case's oracle (:func:`glaudit.gap.discover.judge_terms`): the twin's true term,
    weighed on top of the diagnosis's selection as the stage weighs every set it proposes. The
    twin is *observable* when that passes the stage's bar (CI above zero, shrinkage at least
    ``min_shrinkage``): the stage could find the truth were it proposed. A property of the case
    and of the judge, not of the lasso's proposal. Cached under ``<cache>/oracle/`` by the
    case's key."""
    target = cache / "oracle" / f"{case.key(settings)}.json"
    if target.is_file():
        return json.loads(target.read_text())
    row = {"split": case.split, "context": case.context, "kind": case.kind, "seed": case.seed}
    truth = KINDS[case.kind]
    try:
        twin = case_twin(case, store)
    except KeyError as exc:
        row.update({"skipped": str(exc)})
    else:
        diag = diagnose_window(twin, settings, cache=cache)
        o = D.judge_terms(twin, diag.selected_values, [truth[0]], settings)
        row.update({"skipped": "", "selected": ";".join(
                        f"{k}={v:.4g}" for k, v in diag.selected_values.items()),
                    "oracle_shrinkage": o["shrinkage"],
                    "oracle_ci_low": o["ci_low"], "oracle_ci_high": o["ci_high"],
                    "observable": o["passes"], "oracle_note": o["note"]})
    target.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(target, json.dumps(runcache.jsonable(row), indent=1) + "\n")
    return row


def oracle_table(rows_by_split: dict[str, list[dict]], store, settings: Settings,
                 cache: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every driver twin of the pooled splits with its oracle beside its result, and per split
    and pooled: observable twins, right among them and among the rest (Wilson 95 % CIs)."""
    from tqdm import tqdm

    rows = []
    todo = [(split, r) for split, rs in rows_by_split.items() for r in rs
            if r["kind"] != "null" and not r.get("skipped")]
    for split, r in tqdm(todo, desc="oracles"):
        case = Case(split, r["context"], r["kind"], int(r["seed"]))
        o = oracle_case(case, store, settings, cache / split)
        rows.append({**{k: r[k] for k in ("split", "context", "kind", "seed", "asked",
                                          "found", "right", "terms")}, **o,
                     # the oracle reads the twin's cached diagnosis: its selection must be the row's
                     "same_selection": o.get("selected") == r.get("selected")})
    df = pd.DataFrame(rows)
    out = []
    for label, g in [*df.groupby("split", sort=False), (f"pooled: {df.split.nunique()} splits",
                                                        df)]:
        obs, rest = g[g.observable.astype(bool)], g[~g.observable.astype(bool)]
        k, n = int(obs.right.astype(bool).sum()), len(obs)
        lo, hi = wilson_ci(k, n)
        out.append({"split": label, "driver_twins": len(g), "observable": n,
                    "observable_right": k, "share": k / n if n else np.nan, "wilson_low": lo,
                    "wilson_high": hi, "unobservable": len(rest),
                    "unobservable_right": int(rest.right.astype(bool).sum()),
                    "unobservable_nothing_found": int((~rest.found.astype(bool)).sum()),
                    **{f"{kind}_observable": int((obs.kind == kind).sum()) for kind in KINDS},
                    **{f"{kind}_observable_right": int(obs[obs.kind == kind].right
                                                       .astype(bool).sum()) for kind in KINDS}})
    return df, pd.DataFrame(out)


def run_case(case: Case, store, settings: Settings, cache: Path) -> dict:
    target = cache / f"{case.key(settings)}.json"
    if target.is_file():
        return json.loads(target.read_text())
    truth = KINDS.get(case.kind)
    row = {"split": case.split, "context": case.context, "kind": case.kind, "seed": case.seed,
           "truth_balance": truth[0][0] if truth else "", "truth_driver": truth[0][1] if truth
           else "", "truth_coefficient": truth[1] if truth else np.nan}
    try:
        twin = case_twin(case, store)
    except KeyError as exc:  # the window cannot compute the driver (no lamps, no pipe logged)
        row.update({"skipped": str(exc)})
        cache.mkdir(parents=True, exist_ok=True)  # cached too: a split is complete when all are
        atomic_write_text(target, json.dumps(runcache.jsonable(row), indent=1) + "\n")
        return row
    t = time.perf_counter()
    diag = diagnose_window(twin, settings, cache=cache)
    asked, _ = D.should_run(diag)
    found = D.discover(twin, diag.selected_values)
    terms = found["terms"]
    first = terms[0] if found["found"] and terms else None
    right = bool(first and truth and (first["balance"], first["driver"]) == truth[0])
    among = bool(found["found"] and truth and any((x["balance"], x["driver"]) == truth[0]
                                                  for x in terms))
    coef = next((x["coefficient"] for x in terms if truth and
                 (x["balance"], x["driver"]) == truth[0]), np.nan)
    row.update({"skipped": "", "verdict": diag.verdict.effect,
                "selected": ";".join(f"{k}={v:.4g}" for k, v in diag.selected_values.items()),
                "heldout_J_before": diag.heldout_J["before"],
                "heldout_J_after": diag.heldout_J["after"], "J_noise": diag.noise["J_noise"],
                "asked": asked, "found": bool(found["found"]), "right": right,
                "truth_among_terms": among,
                "terms": ";".join(f"{x['balance']}~{x['driver']}={x['coefficient']:.3g}"
                                  for x in terms),
                "coefficient_ratio": coef / truth[1] if truth and np.isfinite(coef) else np.nan,
                "discovery_shrinkage": found["heldout_shrinkage"],
                "discovery_ci_low": found["ci_low"], "note": found["note"],
                "seconds": time.perf_counter() - t})
    cache.mkdir(parents=True, exist_ok=True)
    atomic_write_text(target, json.dumps(runcache.jsonable(row), indent=1) + "\n")
    return row


def summarise(rows: list[dict]) -> pd.DataFrame:
    df = pd.DataFrame(rows)
    df = df[df["skipped"] == ""]
    drv, null = df[df.kind != "null"], df[df.kind == "null"]
    asked = drv[drv.asked.astype(bool)]
    out = []
    for label, part, col in (("driver twins: right", drv, "right"),
                             ("driver twins asked: right", asked, "right"),
                             ("driver twins: truth among the terms", drv, "truth_among_terms"),
                             ("null twins: a term found", null, "found")):
        k, n = int(part[col].astype(bool).sum()), len(part)
        lo, hi = wilson_ci(k, n) if n else (np.nan, np.nan)
        out.append({"metric": label, "count": k, "cases": n,
                    "share": k / n if n else np.nan, "wilson_low": lo, "wilson_high": hi})
    for kind in KINDS:
        part = drv[drv.kind == kind]
        k, n = int(part.right.astype(bool).sum()), len(part)
        out.append({"metric": f"{kind}: right", "count": k, "cases": n,
                    "share": k / n if n else np.nan, "wilson_low": np.nan,
                    "wilson_high": np.nan})
    return pd.DataFrame(out)


def _split_row(split: str, summary: pd.DataFrame) -> dict:
    s = summary.set_index("metric")
    right, asked, null = (s.loc[m] for m in ("driver twins: right", "driver twins asked: right",
                                             "null twins: a term found"))
    lo, hi = wilson_ci(int(right["count"]), int(right["cases"]))
    return {"split": split, "driver_twins": int(right["cases"]), "right": int(right["count"]),
            "share": right["count"] / right["cases"] if right["cases"] else np.nan,
            "wilson_low": lo, "wilson_high": hi, "asked": int(asked["cases"]),
            "asked_right": int(asked["count"]), "null_twins": int(null["cases"]),
            "null_with_a_term": int(null["count"]),
            **{f"{kind}_{what}": int(s.loc[f"{kind}: right", col])
               for kind in KINDS for what, col in (("right", "count"), ("cases", "cases"))}}


def _pool_row(label: str, df: pd.DataFrame) -> dict:
    k, n = int(df.right.sum()), int(df.driver_twins.sum())
    lo, hi = wilson_ci(k, n)
    return {"split": label, "driver_twins": n, "right": k, "share": k / n if n else np.nan,
            "wilson_low": lo, "wilson_high": hi, "asked": int(df.asked.sum()),
            "asked_right": int(df.asked_right.sum()), "null_twins": int(df.null_twins.sum()),
            "null_with_a_term": int(df.null_with_a_term.sum()),
            **{f"{kind}_{what}": int(df[f"{kind}_{what}"].sum())
               for kind in KINDS for what in ("right", "cases")}}


def history() -> pd.DataFrame:
    """Each split's first report, read from the summary table committed then (``git show``),
    and their pool."""
    df = pd.DataFrame([{**_split_row(split, committed_table(commit, path)), "commit": commit,
                        "run": what} for split, commit, path, what in REPORTED_AT])
    pool = {**_pool_row("pooled: each split's first report", df), "commit": "",
            "run": f"{len(df)} splits"}
    return pd.concat([df, pd.DataFrame([pool])], ignore_index=True)


def current_rows(cache: Path, settings: Settings) -> dict[str, list[dict]]:
    """The cached rows of every pooled split whose cases have all run with the current stage,
    engine and code (the key holds them), by split."""
    out = {}
    for split in POOLED:
        files = [cache / split / f"{c.key(settings)}.json" for c in cases(split)]
        if all(f.is_file() for f in files):
            out[split] = [json.loads(f.read_text()) for f in files]
    return out


def pooled(rows_by_split: dict[str, list[dict]]) -> pd.DataFrame:
    """One row per split run with the current stage and engine, and their pool (the headline):
    driver twins whose first term is right, with Wilson 95 % CIs; null twins with a term."""
    df = pd.DataFrame([_split_row(split, summarise(rows))
                       for split, rows in rows_by_split.items()])
    return pd.concat([df, pd.DataFrame([_pool_row(f"pooled: {len(df)} splits", df)])],
                     ignore_index=True)


def write_pool(cache: Path, settings: Settings) -> pd.DataFrame | None:
    """The headline ``gap:discovery_pooled`` and the history table, when every pooled split has
    run with the current code under ``settings`` (else None, and nothing is written)."""
    from glaudit.reproduce import Artifacts

    rows = current_rows(cache, settings)
    if set(rows) != set(POOLED):
        missing = ", ".join(sorted(set(POOLED) - set(rows)))
        print(f"pool: not written, these splits have not all run with the current code: "
              f"{missing}")
        return None
    sfx = engines.suffix(settings)
    table = pooled(rows)
    art = Artifacts(paths.FIGURES, paths.TABLES, "benchmarks/gap_discovery.py", "paper")
    art.table(table, "gap:discovery_pooled" + sfx, "gap_discovery_pooled" + sfx,
              caption="Discovery of a term outside the library: every split run with the "
                      "current stage and engine" + engines.label(settings) + ", and their "
                      "pool, with Wilson 95 % CIs")
    if not sfx:
        art.table(history(), "gap:discovery_pooled", "gap_discovery_history",
                  caption="Discovery benchmark: each split's first report (read from the "
                          "commit that made it) and their pool")
    return table


def main() -> None:
    from tqdm import tqdm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", choices=list(FIRST_SEED), default="reported")
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--cache", default=str(paths.run_cache_dir() / "gap_discovery"))
    ap.add_argument("--no-artifacts", action="store_true")
    ap.add_argument("--select-on", choices=list(SELECT_ON), default=Settings().select_on,
                    help="the engine (Settings.select_on, default %(default)s)")
    ap.add_argument("--energy-gate", action=argparse.BooleanOptionalAction,
                    default=Settings().energy_gate,
                    help="the engine with the energy gate (Settings.energy_gate, default on; "
                         "inert on twins, which log no daily energy)")
    ap.add_argument("--pool", action="store_true",
                    help="run no case: write the pooled headline and the history from the "
                         "cached rows of every pooled split")
    ap.add_argument("--oracle", action="store_true",
                    help="run the true term's oracle on every driver twin of the pooled splits "
                         "(cached) and write gap_discovery_oracle; no case is run")
    a = ap.parse_args()
    settings = Settings(n_jobs=a.n_jobs, select_on=a.select_on, energy_gate=a.energy_gate)
    if a.oracle:
        rows = current_rows(Path(a.cache), settings)
        if set(rows) != set(POOLED):
            raise SystemExit("oracle: the pooled splits have not all run with the current code")
        cases_df, table = oracle_table(rows, open_store(), settings, Path(a.cache))
        if not a.no_artifacts:
            from glaudit.reproduce import Artifacts

            sfx = engines.suffix(settings)
            art = Artifacts(paths.FIGURES, paths.TABLES, "benchmarks/gap_discovery.py",
                            "paper")
            art.table(cases_df, "gap:discovery_oracle" + sfx, "gap_discovery_oracle" + sfx,
                      caption="Discovery's driver twins with the oracle of their true term "
                              "(weighed as the stage weighs a proposed set)"
                              + engines.label(settings))
            art.table(table, "gap:discovery_oracle" + sfx,
                      "gap_discovery_oracle" + sfx + "_summary",
                      caption="Discovery on the observable driver twins (the true term passes "
                              "the stage's judge), per split and pooled, with Wilson 95 % CIs"
                              + engines.label(settings))
        print(cases_df[["split", "context", "kind", "seed", "right", "oracle_shrinkage",
                        "oracle_ci_low", "observable"]].to_string(index=False))
        print(table.to_string(index=False))
        last = table.iloc[-1]
        print(f"discovery right (observable, pooled): {int(last['observable_right'])}/"
              f"{int(last['observable'])} = {last['share']:.2f} (Wilson 95 % CI "
              f"{last['wilson_low']:.2f}-{last['wilson_high']:.2f})")
        return
    if a.pool:
        table = write_pool(Path(a.cache), settings)
        if table is None:
            raise SystemExit(2)
        print(table.to_string(index=False))
        last = table.iloc[-1]
        print(f"discovery right (pooled): {int(last['right'])}/{int(last['driver_twins'])} = "
              f"{last['share']:.2f} (Wilson 95 % CI {last['wilson_low']:.2f}-"
              f"{last['wilson_high']:.2f})")
        print(f"null twins with a term (pooled): {int(last['null_with_a_term'])}/"
              f"{int(last['null_twins'])}")
        return
    store = open_store()
    rows = [run_case(c, store, settings, Path(a.cache) / a.split)
            for c in tqdm(cases(a.split), desc=f"{a.split} driver twins")]
    summary = summarise(rows)
    if not a.no_artifacts and a.split in ARTIFACTS:
        from glaudit.reproduce import Artifacts

        sfx = engines.split_suffix(a.split, settings, DECLARED[a.split])
        aid, stem = (x + sfx for x in ARTIFACTS[a.split])
        note = (f" ({engines.words(settings)}; the {a.split} split was declared for another "
                "engine)") if sfx else ""
        art = Artifacts(paths.FIGURES, paths.TABLES, "benchmarks/gap_discovery.py", "paper")
        art.table(pd.DataFrame(rows), aid, stem,
                  caption=f"Discovery of a term outside the library on the {a.split} twins "
                          "with a known driver" + note)
        art.table(summary, aid, f"{stem}_summary",
                  caption=f"Discovery on the {a.split} driver twins and null twins, with "
                          "Wilson 95 % CIs" + note)
    print(pd.DataFrame(rows)[["context", "kind", "seed", "verdict", "asked", "found", "right",
                              "terms"]].to_string(index=False))
    print(summary.to_string(index=False))
    s = summary.set_index("metric")
    r, n = s.loc["null twins: a term found", ["count", "cases"]]
    d = s.loc["driver twins: right"]
    print(f"discovery right: {int(d['count'])}/{int(d['cases'])} = {d['share']:.2f} "
          f"(Wilson 95 % CI {d['wilson_low']:.2f}-{d['wilson_high']:.2f})")
    print(f"null twins with a term: {int(r)}/{int(n)}")


if __name__ == "__main__":
    main()
