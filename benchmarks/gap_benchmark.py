"""Withheld-effect validation of the gap diagnosis (artifact ``gap:benchmark``).

Twins of real AGC contexts carry known effects that the diagnosis is not told about; the
benchmark reports how often it names the right one, finds the right cell, recovers the
magnitude and predicts the shrinkage that the true effect at its true magnitude gives (the
oracle), and how it behaves on null twins and on twins whose effect lies outside the library.

Splits (each fixed before it was run; :data:`SPLITS` holds them): **tuning** (the thresholds
of ``glaudit.gap.diagnose.Settings`` were set there), **development** … **development_10**
(each was the reported split once; having been seen, each is development data) and
**reported**, declared with the current default engine (cross-fitted selection with the
energy gate) before any of its cases ran. A split's own tables are its reporting engine's
(``glaudit.gap.studies.engines.declared``); another engine's run writes tables with that
engine's name (``_scoring``, ``_crossfit``, ``_crossfit_energy``). How each split
came to be, what it showed and what it changed is the benchmark's history page,
``benchmarks/README.md``.

Top-1 counts a hit when the verdict names the withheld effect, or names an alias group
(``verdict.aliases``: candidates the window cannot tell from the named one, decided by the
diagnosis from the data alone) that holds it; the strict count, the first-named effect only,
is printed and tabulated beside it, with the number and size of the alias groups.

Each case's result is cached under ``runs/gap_benchmark/<split>/`` by a hash of the case, the
settings and the source of every package module the engine and the twins import, so an
interrupted run resumes. The rows are committed, so a fresh clone pools the splits run with the
current engine (``--pool``) without re-running them; ``--prune`` removes the rows no current
case can hit (an earlier engine's).

    GLAUDIT_AGC_MIRROR=../shared/data/agc python benchmarks/gap_benchmark.py --split reported

Last lines: ``top-1 accuracy``, ``where accuracy``, ``null false positives``,
``out-of-library attributed``, ``seconds per diagnosis``. Top-1 and where accuracy in those lines
are over the library cases whose withheld effect is *observable* — the true effect at its true
magnitude removes at least 5 % of the held-out J (the oracle shrinkage; a property of the case,
not of the method). The line above them gives both over all library cases; on unobservable cases
the right answer is ``none`` and the summary counts how often it is given. (This split was added
after the first reported run showed AGC4 windows in which several withheld effects leave no
trace.) The summary also gives top-1 over the *evident* cases: those whose oracle passes the
diagnosis's evidence bar on the held-out half (shrinkage ≥ ``min_shrinkage`` with a block-bootstrap
CI excluding zero) — declared before the current reported split was run.
"""
from __future__ import annotations

import argparse
import functools
import json
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from glaudit import paths, runcache
from glaudit import replay as R
from glaudit.data.contract import load_context
from glaudit.data.store import open_store
from glaudit.gap import cells
from glaudit.gap import effects as E
from glaudit.gap.diagnose import Settings, diagnose
from glaudit.gap.settings import SELECT_ON
from glaudit.gap.studies import engines
from glaudit.gap.twin import make_twin
from glaudit.reproduce import committed_table
from glaudit.safeio import atomic_write_text

TUNING_PAIRS = (("vent_discharge", "sensor_offset_co2"), ("lamp_power", "sensor_lag_t"))
REPORTED_PAIRS = (("leakage", "sensor_offset_rh"), ("cover_heat_transfer", "sensor_lag_co2"),
                  ("co2_injection", "crop_transpiration"))


@dataclass(frozen=True)
class Split:
    """One split of the benchmark: its contexts, magnitudes (fractions of the way from each
    effect's default toward its farther bound), pairs, first noise seed and which
    out-of-library amplitude it uses."""

    contexts: tuple
    fractions: tuple
    pairs: tuple
    first_seed: int
    ool_amplitude: str  # "tuning" | "reported": the column of OUT_OF_LIBRARY


SPLITS = {
    "tuning": Split(("agc3-exp1/Reference/d001/impute",), (0.6,), TUNING_PAIRS, 1000,
                    "tuning"),
    "development": Split(("agc2/Reference/d001/impute", "agc4/Trigger/d001/impute"),
                         (0.4, 0.8), REPORTED_PAIRS, 1, "reported"),
    "development_2": Split(("agc1/Sonoma/d058/impute", "agc4/Trigger/d039/impute"),
                           (0.4, 0.8), REPORTED_PAIRS, 5001, "reported"),
    "development_3": Split(("agc2/Reference/d083/impute", "agc3-exp2/Koala/d022/impute"),
                           (0.4, 0.8), REPORTED_PAIRS, 9001, "reported"),
    "development_4": Split(("agc1/Croperators/d058/impute", "agc3-exp1/CVA/d023/impute"),
                           (0.4, 0.8), REPORTED_PAIRS, 13001, "reported"),
    "development_5": Split(("agc1/iGrow/d058/impute", "agc3-exp1/MondayLettuce/d022/impute"),
                           (0.4, 0.8), REPORTED_PAIRS, 17001, "reported"),
    "development_6": Split(("agc1/deep_greens/d058/impute",
                            "agc3-exp1/DigitalCucumbers/d018/impute"),
                           (0.4, 0.8), REPORTED_PAIRS, 21001, "reported"),
    "development_7": Split(("agc1/Reference(Growers)/d058/impute",
                            "agc3-exp1/VeggieMight/d026/impute"),
                           (0.4, 0.8), REPORTED_PAIRS, 25001, "reported"),
    "development_8": Split(("agc2/Reference/d120/impute", "agc3-exp1/Koala/d034/impute"),
                           (0.4, 0.8), REPORTED_PAIRS, 29001, "reported"),
    "development_9": Split(("agc2/Reference/d050/impute", "agc4/Trigger/d020/impute"),
                           (0.4, 0.8), REPORTED_PAIRS, 33001, "reported"),
    # declared as the reported split with the engine that ranks and selects on the scoring
    # half (issue 34), before any of its cases ran; then read under it and under the
    # cross-fitted engine
    "development_10": Split(("agc2/Reference/d065/impute", "agc4/Trigger/d030/impute"),
                            (0.4, 0.8), REPORTED_PAIRS, 37001, "reported"),
    # declared with the engine that cross-fits and gates on the logged energy
    # (glaudit.gap.studies.engines.REPORTED_ENGINE), before any of its cases ran: per facility
    # the fully logged window (heating and CO2 dosing throughout) farthest in the season from
    # every earlier split's
    "reported": Split(("agc2/Reference/d164/impute", "agc4/Trigger/d077/impute"),
                      (0.4, 0.8), REPORTED_PAIRS, 41001, "reported"),
    # declared with the engine of fa0953d (a bound is beyond the library only when both halves'
    # fits lie at it), before any of its cases ran, by the rule of "reported": per facility the
    # fully logged window (boiler and CO2 support 1 over the window) whose start lies farthest
    # from every earlier split's window start (ties: the earlier day)
    "reported_2": Split(("agc2/Reference/d025/impute", "agc4/Trigger/d058/impute"),
                        (0.4, 0.8), REPORTED_PAIRS, 45001, "reported"),
}
#: The artifact id and file stem of each split's tables and figure.
ARTIFACTS = {"reported": ("gap:benchmark", "gap_benchmark"),
             "tuning": ("gap:benchmark_tuning", "gap_benchmark_tuning"),
             "development": ("gap:benchmark_development", "gap_benchmark_development"),
             "development_2": ("gap:benchmark_development_2", "gap_benchmark_development_2"),
             "development_3": ("gap:benchmark_development_3", "gap_benchmark_development_3"),
             "development_4": ("gap:benchmark_development_4", "gap_benchmark_development_4"),
             "development_5": ("gap:benchmark_development_5", "gap_benchmark_development_5"),
             "development_6": ("gap:benchmark_development_6", "gap_benchmark_development_6"),
             "development_7": ("gap:benchmark_development_7", "gap_benchmark_development_7"),
             "development_8": ("gap:benchmark_development_8", "gap_benchmark_development_8"),
             "development_9": ("gap:benchmark_development_9", "gap_benchmark_development_9"),
             "development_10": ("gap:benchmark_development_10",
                                "gap_benchmark_development_10"),
             "reported_2": ("gap:benchmark_reported_2", "gap_benchmark_reported_2")}
OUT_OF_LIBRARY = {  # name -> (description, channel, amplitude tuning, amplitude reported)
    "drift_t": ("air temperature sensor drifting linearly from 0 over the window", "t_air",
                1.5, 2.0),
    "night_humidity": ("humidity source 01:00-05:00 (e.g. night misting), added to the log",
                       "rh_air", 6.0, 8.0),
    "evening_co2": ("CO2 source 18:00-22:00 not in the logged dosing, added to the log",
                    "co2_air", 150.0, 200.0),
}


#: Regime cells overlap (night, screen closed and heating on share most hours), so several cells
#: hold nearly the largest share. The named cell counts as the right place when, in the
#: noise-free twin, it holds at least this fraction of the largest cell's share (``where_ok``);
#: ``where_strict`` asks for the very same cell.
WHERE_TOLERANCE = 0.9


@dataclass(frozen=True)
class Case:
    split: str
    context: str
    kind: str                 # single | pair | null | ool
    effects: tuple = ()       # ((name, magnitude), ...)
    ool: str = ""             # out-of-library change
    amplitude: float = 0.0
    seed: int = 0

    def key(self, settings: Settings) -> str:
        """The row's cache name: the case (magnitudes to 10 significant digits, so that the
        last bit of a machine's log and exp does not rename it), settings and engine code."""
        case = {**asdict(self), "amplitude": float(f"{self.amplitude:.10g}"),
                "effects": [[n, float(f"{v:.10g}")] for n, v in self.effects]}
        return runcache.key({"case": case, "settings": settings.identity(), "code": code_hash()})

    @property
    def label(self) -> str:
        if self.kind == "null":
            return "null"
        if self.kind == "ool":
            return f"out-of-library:{self.ool}"
        return "+".join(n for n, _ in self.effects)


@functools.lru_cache(maxsize=1)
def code_hash() -> str:
    """Fingerprint of the gap engine, the twins and every package module they import: a change
    to any of them re-runs every case. Read once per process (the source does not change while
    it runs)."""
    from glaudit.gap.studies.season import ENGINE
    from glaudit.provenance import code_fingerprint

    return code_fingerprint(ENGINE, "glaudit.gap.twin")


def cases(split: str) -> list[Case]:
    """The cases of a split, in a fixed order, each with its own noise seed."""
    sp = SPLITS[split]
    out = []
    seed = sp.first_seed
    for ctx in sp.contexts:
        for name, e in E.EFFECTS.items():
            for f in sp.fractions:
                out.append(Case(split, ctx, "single", ((name, e.toward_bound(f)),), seed=seed))
                seed += 1
        for a, b in sp.pairs:
            out.append(Case(split, ctx, "pair", ((a, E.get(a).toward_bound(0.6)),
                                                 (b, E.get(b).toward_bound(0.6))), seed=seed))
            seed += 1
        for _ in range(3):
            out.append(Case(split, ctx, "null", seed=seed))
            seed += 1
        for name, (_, _, amp_t, amp_r) in OUT_OF_LIBRARY.items():
            out.append(Case(split, ctx, "ool", ool=name,
                            amplitude=amp_t if sp.ool_amplitude == "tuning" else amp_r,
                            seed=seed))
            seed += 1
    return out


def log_change(case: Case):
    if case.kind != "ool":
        return None
    _, channel, _, _ = OUT_OF_LIBRARY[case.ool]
    amp = case.amplitude

    def change(indoor: pd.DataFrame) -> pd.DataFrame:
        t = pd.DatetimeIndex(indoor["time"])
        hour = t.hour.to_numpy()
        if case.ool == "drift_t":
            add = amp * (t - t[0]).total_seconds().to_numpy() / (t[-1] - t[0]).total_seconds()
        elif case.ool == "night_humidity":
            add = np.where((hour >= 1) & (hour < 5), amp, 0.0)
        else:
            add = np.where((hour >= 18) & (hour < 22), amp, 0.0)
        indoor[channel] = indoor[channel].to_numpy(float) + add
        return indoor
    return change


def oracle_evidence(fr: cells.Frame, base_sim: dict, oracle_sim: dict, settings: Settings) -> dict:
    """The held-out shrinkage of the true effects at their true magnitudes on the twin (frame
    ``fr``; ``base_sim`` and ``oracle_sim`` the replays without and with them), with the
    diagnosis's own block-bootstrap CI: whether the held-out half holds evidence of the withheld
    effect at all (a property of the case; no fitted magnitude can do better)."""
    heldout_blocks = np.unique(fr.block[fr.heldout])
    weights = cells.bootstrap_weights(len(heldout_blocks), settings.n_boot, settings.seed + 1)
    base = cells.block_sse(fr, base_sim, fr.heldout)
    oracle = cells.block_sse(fr, oracle_sim, fr.heldout)
    _, lo, hi = cells.shrinkage_ci(base, oracle, weights, heldout_blocks, settings.level)
    return {"oracle_ci_low": lo, "oracle_ci_high": hi}


def replay_pair(ctx, truth: dict) -> tuple[dict, dict]:
    """The simulated hourly channels of ``ctx`` without and with the true effects. A twin keeps
    its real context's weather, actions and first log row, so either may be passed."""
    return (cells.simulated(R.replay(ctx).hourly),
            cells.simulated(R.replay(ctx, scenario=E.scenario(truth)).hourly))


def _twin(case: Case, store):
    ctx = load_context(store, case.context)
    twin, _ = make_twin(ctx, dict(case.effects), noise="default", seed=case.seed,
                        log_change=log_change(case), log_change_note=case.ool)
    return ctx, twin


def run_case(case: Case, store, settings: Settings, cache: Path) -> dict:
    target = cache / f"{case.key(settings)}.json"
    if target.is_file():
        row = json.loads(target.read_text())
        if "oracle_ci_low" not in row and case.kind in ("single", "pair"):
            # rows of this code written before the oracle's CI was recorded: add it (cheap:
            # the twin and two replays; the diagnosis itself is not recomputed)
            _, twin = _twin(case, store)
            row.update(oracle_evidence(cells.frame(twin, settings.block_hours),
                                       *replay_pair(twin, dict(case.effects)), settings))
            atomic_write_text(target, json.dumps(row, indent=1, default=float) + "\n")
        return row
    ctx, twin = _twin(case, store)
    truth = dict(case.effects)
    t0 = time.perf_counter()
    diag = diagnose(twin, settings, progress=False)
    seconds = time.perf_counter() - t0
    fr = cells.frame(twin, settings.block_hours)
    # oracle: the true effects at their true magnitudes (library cases), judged on the twin
    base_sim, oracle_sim = replay_pair(ctx, truth)
    j_before = diag.heldout_J["before"]
    j_oracle = cells.objective(fr, oracle_sim, "heldout")["J"]
    noise_free, _ = make_twin(ctx, truth, noise="none", log_change=log_change(case))
    fr_clean = cells.frame(noise_free, settings.block_hours)
    oracle_map = cells.cell_table(fr_clean, base_sim, fr_clean.rows("all"), n_boot=10)
    oracle_where = cells.where(oracle_map)
    cells_j = oracle_map[oracle_map.in_J & (oracle_map.regime != cells.ALL)].set_index(
        ["channel", "regime"])["share"]
    verdict = diag.verdict
    tie = diag.tie_break or {}
    named = (verdict.where["channel"], verdict.where["regime"])
    named_share = float(cells_j.get(named, 0.0))
    top_share = float(cells_j.max()) if len(cells_j) else 0.0
    selected = diag.selected_values
    top = diag.candidates[0]
    rel_err = {}
    for name, m in truth.items():
        if name in selected and m != 0:
            rel_err[name] = abs(selected[name] - m) / abs(m)
    row = {"split": case.split, "context": case.context, "kind": case.kind, "label": case.label,
           "truth": truth, "ool": case.ool, "seed": case.seed, "verdict": verdict.effect,
           "selected": selected,
           "top1": verdict.effect in truth if case.kind in ("single", "pair") else None,
           # the verdict names the withheld effect, or an alias group that holds it
           "top1_group": bool(verdict.effect not in ("none", "unexplained") and
                              ({verdict.effect, *verdict.aliases} & set(truth)))
           if case.kind in ("single", "pair") else None,
           "aliases": verdict.aliases,
           "identifiability": [{k: a[k] for k in ("effect", "distance_over_noise",
                                                   "relative_distance", "alias")}
                               for a in diag.identifiability],
           "tie_alias": tie.get("alias"), "tie_relative_distance": tie.get("relative_distance"),
           "tie_distance_over_noise": tie.get("distance_over_noise"),
           # two candidates the held-out data cannot tell apart (neither supported)
           "ambiguous": verdict.ambiguous,
           # two alternatives within the margin on the held-out half, and which of them the
           # cross-fitted evidence over the whole window supports (None: neither)
           "tie": tie.get("effects", []), "tie_resolved": tie.get("resolved"),
           "where": verdict.where, "oracle_where": oracle_where,
           "where_strict": (verdict.where == oracle_where) if case.kind in ("single", "pair")
           else None,
           # the named cell carries at least WHERE_TOLERANCE of the largest oracle cell's share
           "where_ok": (named_share >= WHERE_TOLERANCE * top_share and top_share > 0)
           if case.kind in ("single", "pair") else None,
           "oracle_share_named": named_share, "oracle_share_top": top_share,
           "magnitude_rel_error": rel_err,
           "predicted_shrinkage": verdict.shrinkage,
           "oracle_shrinkage": 1 - j_oracle / j_before if case.kind != "ool" else None,
           **(oracle_evidence(fr, base_sim, oracle_sim, settings)
              if case.kind in ("single", "pair")
              else {"oracle_ci_low": None, "oracle_ci_high": None}),
           "heldout_J_before": j_before, "J_noise": diag.noise["J_noise"],
           "any_supported": any(c.supported for c in diag.candidates),
           "top_candidate": top.effect, "top_shrinkage": top.heldout_shrinkage,
           "top_ci_low": top.ci_low, "top_p_family": top.family_p,
           "selected_on": (diag.judge or {}).get("selected_on", "heldout"),
           "proposed": (diag.judge or {}).get("proposed"),
           "judge_confirmed": (diag.judge or {}).get("confirmed"),
           "seconds": seconds}
    atomic_write_text(target, json.dumps(row, indent=1, default=float) + "\n")
    return row


def summarise(rows: list[dict], settings: Settings) -> dict:
    df = pd.DataFrame(rows)
    lib = df[df.kind.isin(["single", "pair"])]
    # observable: the true effect at its true magnitude removes at least min_shrinkage of the
    # held-out J (a property of the case, not of the method); below that no method can tell
    detectable = lib[lib.oracle_shrinkage >= settings.min_shrinkage]
    unobservable = lib[lib.oracle_shrinkage < settings.min_shrinkage]
    above_noise = lib[lib.heldout_J_before > settings.none_factor * lib.J_noise]
    # evident: the oracle itself passes the support test's evidence bar on the held-out half
    # (shrinkage >= min_shrinkage, CI excluding zero)
    evident = lib[(lib.oracle_shrinkage >= settings.min_shrinkage)
                  & (lib.oracle_ci_low.astype(float) > 0)]
    null, ool = df[df.kind == "null"], df[df.kind == "ool"]
    amb = lib.ambiguous
    amb_truth = [bool(set(a or []) & set(t)) for a, t in zip(amb, lib.truth)]
    # named a library effect that was not withheld (a confusion, not a refusal)
    misattributed = lib[~lib.verdict.isin(["none", "unexplained"])
                        & ~lib.top1_group.astype(bool)]
    errs = [v for d in lib.magnitude_rel_error for v in d.values()]
    diff = (lib.predicted_shrinkage - lib.oracle_shrinkage).abs()
    hit = lib[lib.top1_group.astype(bool)]
    diff_hit = (hit.predicted_shrinkage - hit.oracle_shrinkage).abs()
    return {"cases": len(df), "library_cases": len(lib),
            "top1_accuracy": float(lib.top1_group.astype(bool).mean()) if len(lib) else np.nan,
            "top1_accuracy_strict": float(lib.top1.astype(bool).mean()) if len(lib) else np.nan,
            "where_accuracy": float(lib.where_ok.astype(bool).mean()) if len(lib) else np.nan,
            "where_strict_accuracy": float(lib.where_strict.astype(bool).mean()),
            "where_channel_accuracy": float(np.mean([w["channel"] == o["channel"] for w, o in
                                                     zip(lib["where"], lib.oracle_where)])),
            "detectable_cases": len(detectable),
            "top1_accuracy_detectable": float(detectable.top1_group.astype(bool).mean())
            if len(detectable) else np.nan,
            "top1_accuracy_detectable_strict": float(detectable.top1.astype(bool).mean())
            if len(detectable) else np.nan,
            "alias_groups": int(sum(bool(a) for a in lib.aliases)),
            # the group is the named effect and its aliases
            "alias_groups_with_truth": int(sum(bool(a) and bool(g) for a, g in
                                               zip(lib.aliases, lib.top1_group))),
            "alias_group_size_mean": float(np.mean([1 + len(a) for a in lib.aliases if a]))
            if any(bool(a) for a in lib.aliases) else np.nan,
            "where_accuracy_detectable": float(detectable.where_ok.astype(bool).mean())
            if len(detectable) else np.nan,
            "above_noise_cases": len(above_noise),
            "top1_accuracy_above_noise": float(above_noise.top1_group.astype(bool).mean())
            if len(above_noise) else np.nan,
            "evident_cases": len(evident),
            "top1_accuracy_evident": float(evident.top1_group.astype(bool).mean())
            if len(evident) else np.nan,
            "misattributed_cases": len(misattributed),
            "ambiguous_cases": int(sum(bool(a) for a in amb)),
            "ties_resolved": int(lib.tie_resolved.notna().sum()),
            "ambiguous_with_truth": int(sum(amb_truth)),
            "unobservable_cases": len(unobservable),
            "unobservable_said_none": int((unobservable.verdict == "none").sum()),
            "magnitude_rel_error_median": float(np.median(errs)) if errs else np.nan,
            "shrinkage_abs_diff_median_pp": float(100 * diff.median()),
            "shrinkage_within_10pp": float((diff <= 0.10).mean()),
            "shrinkage_within_10pp_when_named": float((diff_hit <= 0.10).mean())
            if len(hit) else np.nan,
            "null_false_positives": int(null.any_supported.sum()), "null_cases": len(null),
            "ool_attributed": int((~ool.verdict.isin(["none", "unexplained"])).sum()),
            "ool_cases": len(ool), "ool_unexplained_rate":
                float((ool.verdict == "unexplained").mean()) if len(ool) else np.nan,
            "seconds_per_diagnosis": float(df.seconds.mean())}


#: The issue's targets: (name, summary metric, comparison, threshold, what it is measured
#: over). Written down, with these scopes, before any case of the current reported split ran.
#: The printed "top-1 accuracy" line is over the observable cases and counts a named alias
#: group that holds the withheld effect; the strict and the all-cases values are kept beside
#: it as their own rows.
TARGETS = (
    ("top-1 accuracy (observable cases)", "top1_accuracy_detectable", ">=", 0.90,
     "library cases whose true effect removes >= 5 % of the held-out J; a named alias group "
     "that holds the withheld effect counts"),
    ("top-1 accuracy (observable cases, strict)", "top1_accuracy_detectable_strict", ">=",
     0.90, "as above, the first-named effect only"),
    ("top-1 accuracy (all library cases)", "top1_accuracy", ">=", 0.90,
     "every single-effect and pair case; a named alias group that holds it counts"),
    ("where accuracy (observable cases)", "where_accuracy_detectable", ">=", 0.90,
     "the named cell holds >= 90 % of the largest noise-free cell's share"),
    ("predicted shrinkage within 10 pp of the oracle", "shrinkage_within_10pp", ">=", 0.90,
     "share of library cases with |predicted - oracle| <= 10 pp"),
    ("no supported effect on a null case", "null_false_positives", "==", 0, "null twins"),
    ("no out-of-library case attributed", "ool_attributed", "==", 0, "out-of-library twins"),
    ("seconds per diagnosis", "seconds_per_diagnosis", "<=", 120.0,
     "whole library, 3-day window, 2 cores"),
)


def targets(summary: dict) -> pd.DataFrame:
    """Each target with its measured value and whether it is met (``met``: True/False), as
    committed data beside the summary."""
    ops = {">=": lambda a, b: a >= b, "<=": lambda a, b: a <= b, "==": lambda a, b: a == b}
    out = []
    for name, metric, op, threshold, scope in TARGETS:
        value = summary[metric]
        out.append({"target": name, "metric": metric, "measured": value,
                    "requirement": f"{op} {threshold:g}", "scope": scope,
                    "met": bool(np.isfinite(value) and ops[op](value, threshold))})
    return pd.DataFrame(out)


#: Where each split's results were committed while it was the reported split, in the order they
#: were run: (split, commit, summary table at that commit, what the run was). The first row of a
#: split is its first-declared result. ``history`` reads the numbers from git; nothing here is a
#: result.
REPORTED_AT = (
    ("development", "77dfd7a", "tables/gap_benchmark_summary.csv", "first report"),
    ("development", "1c6bb98", "tables/gap_benchmark_summary.csv", "re-run: fast replay"),
    ("development", "9557719", "tables/gap_benchmark_summary.csv",
     "re-run: prescribed-pipe replay"),
    ("development_2", "cf51de5", "tables/gap_benchmark_summary.csv", "first report"),
    ("development_3", "3e46ec9", "tables/gap_benchmark_summary.csv", "first report"),
    ("development_4", "3e5d6c5", "tables/gap_benchmark_summary.csv", "first report"),
    ("development_5", "e58816b", "tables/gap_benchmark_summary.csv", "first report"),
    ("development_6", "face474", "tables/gap_benchmark_development_6_summary.csv",
     "first report (run at 5d82ecc)"),
    ("development_7", "c2aa3bf", "tables/gap_benchmark_summary.csv", "first report"),
    ("development_8", "f8a6757", "tables/gap_benchmark_summary.csv",
     "first report (as the reported split, run at 6b929e6)"),
    ("development_9", "42048e2", "tables/gap_benchmark_summary.csv",
     "first report (as the reported split, run at 2ac4512)"),
    ("development_10", "5d92884", "tables/gap_benchmark_summary.csv",
     "first report (as the reported split, run at 05bfb51, the engine that selects on the "
     "scoring half)"),
    ("reported", "09bd405", "tables/gap_benchmark_summary.csv",
     "first report (run at 14e24ff, the cross-fit with the energy gate)"),
    ("reported_2", "a820248", "tables/gap_benchmark_reported_2_summary.csv",
     "first report (run at bc5b333, the bound rule of fa0953d)"),
)


#: The same twins diagnosed by the engine that ranked and selected on the held-out half: the
#: split the engine of issue 34 is compared on, the commit whose table holds its rows and the
#: table (``--compare-select-on``).
SELECT_ON_BASELINE = ("development_9", "42048e2", "tables/gap_benchmark.csv")


def select_on_comparison(rows: list[dict], settings: Settings) -> pd.DataFrame:
    """The same twins under both engines (``Settings.select_on``): observable top-1 of each
    with its Wilson 95 % CI, the exact McNemar p of the paired difference, and how optimistic
    each engine's reported held-out shrinkage is: ``predicted_shrinkage`` (the verdict's
    held-out shrinkage) minus the oracle's, over the observable twins where the verdict names
    the withheld effect (mean and median). Selecting on the held-out half, the half that
    chose the effect also scores it."""
    from scipy.stats import binomtest

    split, commit, path = SELECT_ON_BASELINE
    old = committed_table(commit, path)
    new = pd.DataFrame(rows)
    keys = ["context", "seed", "label"]
    both = new.merge(old, on=keys, suffixes=("", "_heldout"))
    obs = both[both.kind.isin(["single", "pair"])
               & (both.oracle_shrinkage >= settings.min_shrinkage)]
    hit_new = obs.top1_group.astype(bool)
    hit_old = obs.top1_group_heldout.astype(bool)
    b, c = int((hit_old & ~hit_new).sum()), int((~hit_old & hit_new).sum())
    p = binomtest(b, b + c).pvalue if b + c else 1.0
    out = []
    for engine, hit, pred in (("heldout (ranked, selected and judged on the held-out half; "
                               f"run at 2ac4512, table of {commit})", hit_old,
                               "predicted_shrinkage_heldout"),
                              ("scoring (ranked and selected on the scoring half, judged on "
                               "the held-out half)", hit_new, "predicted_shrinkage")):
        named = obs[hit]
        gap = named[pred] - named["oracle_shrinkage"]
        out.append({**_proportion_row(split, int(hit.sum()), len(obs)), "engine": engine,
                    "only_this_engine": c if pred == "predicted_shrinkage" else b,
                    "mcnemar_p": p, "named_cases": len(named),
                    "shrinkage_optimism_mean": float(gap.mean()),
                    "shrinkage_optimism_median": float(gap.median()),
                    "null_or_ool_named": int((~both[both.kind.isin(["null", "ool"])][
                        "verdict" if pred == "predicted_shrinkage" else "verdict_heldout"]
                        .isin(["none", "unexplained"])).sum())})
    return pd.DataFrame(out)[["split", "engine", "observable_cases", "top1_hits",
                              "top1_accuracy", "wilson_low", "wilson_high", "only_this_engine",
                              "mcnemar_p", "named_cases", "shrinkage_optimism_mean",
                              "shrinkage_optimism_median", "null_or_ool_named"]]


def engine_comparison(rows: dict[str, list[dict]], settings: Settings) -> pd.DataFrame:
    """The same twins under two engines (``rows``: ``Settings.select_on`` -> the split's rows,
    in case order): observable top-1 of each with its Wilson 95 % CI, the strict count, top-1
    where the held-out gap exceeds ``none_factor`` × the noise J, the null and out-of-library
    cases named, seconds per diagnosis, and the exact McNemar p of the paired difference with
    how many cases only that engine gets right."""
    from scipy.stats import binomtest

    from glaudit.stats import wilson_ci

    (a, ra), (b, rb) = rows.items()
    da, db = pd.DataFrame(ra), pd.DataFrame(rb)
    keys = ["context", "seed", "label"]
    both = da.merge(db, on=keys, suffixes=("_a", "_b"))
    obs = both[both.kind_a.isin(["single", "pair"])
               & (both.oracle_shrinkage_a >= settings.min_shrinkage)]
    hit_a, hit_b = obs.top1_group_a.astype(bool), obs.top1_group_b.astype(bool)
    only = {a: int((hit_a & ~hit_b).sum()), b: int((hit_b & ~hit_a).sum())}
    p = binomtest(only[a], only[a] + only[b]).pvalue if only[a] + only[b] else 1.0
    out = []
    for engine, df in ((a, da), (b, db)):
        s = summarise(df.to_dict("records"), settings)
        n = s["detectable_cases"]
        m = s["above_noise_cases"]
        an_hits = int(round(s["top1_accuracy_above_noise"] * m)) if m else 0
        lo, hi = wilson_ci(an_hits, m)
        out.append({**_proportion_row(str(df.split.iloc[0]),
                                      int(round(s["top1_accuracy_detectable"] * n)), n),
                    "engine": engine,
                    "top1_strict_hits": int(round(s["top1_accuracy_detectable_strict"] * n)),
                    "above_noise_cases": m, "above_noise_hits": an_hits,
                    "above_noise_wilson_low": lo, "above_noise_wilson_high": hi,
                    "null_false_positives": s["null_false_positives"],
                    "null_cases": s["null_cases"], "ool_attributed": s["ool_attributed"],
                    "ool_cases": s["ool_cases"], "misattributed_cases": s["misattributed_cases"],
                    "seconds_per_diagnosis": s["seconds_per_diagnosis"],
                    "only_this_engine": only[engine], "mcnemar_p": p})
    return pd.DataFrame(out)[["split", "engine", "observable_cases", "top1_hits",
                              "top1_accuracy", "wilson_low", "wilson_high", "top1_strict_hits",
                              "above_noise_cases", "above_noise_hits",
                              "above_noise_wilson_low", "above_noise_wilson_high",
                              "null_false_positives", "null_cases", "ool_attributed",
                              "ool_cases", "misattributed_cases", "seconds_per_diagnosis",
                              "only_this_engine", "mcnemar_p"]]


def _proportion_row(label: str, hits: int, n: int) -> dict:
    from glaudit.stats import wilson_ci

    lo, hi = wilson_ci(hits, n)
    return {"observable_cases": n, "top1_hits": hits,
            "top1_accuracy": hits / n if n else np.nan, "wilson_low": lo, "wilson_high": hi,
            "split": label}


def history() -> pd.DataFrame:
    """Every result a split gave while it was the reported split, read from the summary table
    committed at the time (``git show``), with the Wilson 95 % CI of its observable top-1; the
    last row pools each split's first report."""
    out = []
    for split, commit, path, what in REPORTED_AT:
        s = committed_table(commit, path).set_index("metric")["value"]
        n = int(float(s["detectable_cases"]))
        hits = int(round(float(s["top1_accuracy_detectable"]) * n))
        out.append({**_proportion_row(split, hits, n), "commit": commit, "run": what,
                    "null_false_positives": int(float(s["null_false_positives"])),
                    "ool_attributed": int(float(s["ool_attributed"]))})
    df = pd.DataFrame(out)
    first = df[df.run.str.startswith("first report")]
    pooled = {**_proportion_row("pooled: each split's first report",
                                int(first.top1_hits.sum()), int(first.observable_cases.sum())),
              "commit": "", "run": f"{len(first)} splits",
              "null_false_positives": int(first.null_false_positives.sum()),
              "ool_attributed": int(first.ool_attributed.sum())}
    return pd.concat([df, pd.DataFrame([pooled])], ignore_index=True)[
        ["split", "run", "commit", "observable_cases", "top1_hits", "top1_accuracy",
         "wilson_low", "wilson_high", "null_false_positives", "ool_attributed"]]


def current_rows(cache: Path, settings: Settings) -> dict[str, list[dict]]:
    """The cached rows of every split whose cases have all run with the current engine (the
    cache key holds the engine's code hash), by split."""
    out = {}
    for split in SPLITS:
        files = [cache / split / f"{c.key(settings)}.json" for c in cases(split)]
        if all(f.is_file() for f in files):
            out[split] = [json.loads(f.read_text()) for f in files]
    return out


def prune_stale(cache: Path, settings: Settings) -> list[Path]:
    """Remove the cached rows under ``cache/<split>/`` that no case of the split can hit with
    the current code and ``settings`` under any engine (every ``select_on``, with and without
    the energy gate): rows of an earlier engine's code; returns them."""
    removed = []
    variants = [replace(settings, select_on=so, energy_gate=g) for so in SELECT_ON
                for g in (False, True)]
    for split in SPLITS:
        keep = {c.key(v) for c in cases(split) for v in variants}
        folder = cache / split
        stale = sorted(f for f in folder.glob("*.json") if f.stem not in keep) \
            if folder.is_dir() else []
        for f in stale:
            f.unlink()
        removed += stale
    return removed


def pooled(rows_by_split: dict[str, list[dict]], settings: Settings) -> pd.DataFrame:
    """Observable top-1 of each split run with the current engine and of their pool (the
    benchmark's headline), each with its Wilson 95 % CI, beside the strict count, the null and
    out-of-library results and which splits had been seen when the engine was fixed. Beside
    them, top-1 over the library cases whose held-out gap exceeds ``none_factor`` × the noise J
    (``above_noise_*``, with its Wilson CI): where the log holds more than noise."""
    out = []
    for split, rows in rows_by_split.items():
        s = summarise(rows, settings)
        n = s["detectable_cases"]
        out.append({"split": split, "observable_cases": n,
                    "above_noise_cases": s["above_noise_cases"],
                    "above_noise_hits": int(round(s["top1_accuracy_above_noise"]
                                                  * s["above_noise_cases"]))
                    if s["above_noise_cases"] else 0,
                    "top1_hits": int(round(s["top1_accuracy_detectable"] * n)),
                    "top1_strict_hits": int(round(s["top1_accuracy_detectable_strict"] * n)),
                    "null_false_positives": s["null_false_positives"],
                    "null_cases": s["null_cases"], "ool_attributed": s["ool_attributed"],
                    "ool_cases": s["ool_cases"],
                    "role": split_role(split, settings)})
    counts = ["observable_cases", "top1_hits", "top1_strict_hits", "above_noise_cases",
              "above_noise_hits", "null_false_positives", "null_cases", "ool_attributed",
              "ool_cases"]
    total = pd.DataFrame(out)[counts].sum()
    out.append({"split": "pooled", **{c: int(total[c]) for c in counts},
                "role": f"current engine, {len(rows_by_split)} split"
                        f"{'s' if len(rows_by_split) != 1 else ''}"})
    from glaudit.stats import wilson_ci

    for r in out:
        r.update(_proportion_row(r["split"], r["top1_hits"], r["observable_cases"]))
        lo, hi = wilson_ci(r["above_noise_hits"], r["above_noise_cases"])
        r.update(above_noise_accuracy=r["above_noise_hits"] / r["above_noise_cases"]
                 if r["above_noise_cases"] else np.nan,
                 above_noise_wilson_low=lo, above_noise_wilson_high=hi)
    return pd.DataFrame(out)[["split", "role", "observable_cases", "top1_hits",
                              "top1_accuracy", "wilson_low", "wilson_high", "top1_strict_hits",
                              "above_noise_cases", "above_noise_hits", "above_noise_accuracy",
                              "above_noise_wilson_low", "above_noise_wilson_high",
                              "null_false_positives", "null_cases", "ool_attributed",
                              "ool_cases"]]


#: The commit after which the reported split is no longer unseen: its misses (an effect fitted
#: at a bound on one half) were read in making the bound rule of this commit
#: (:func:`glaudit.gap.diagnose.beyond_bounds`).
REPORTED_READ_AT = "fa0953d"


def split_role(split: str, settings: Settings) -> str:
    """What a split is to the engine of ``settings``: a reported split is unseen only by the
    engine it was declared with (:data:`glaudit.gap.studies.engines.REPORTED_ENGINE`);
    ``reported`` only until :data:`REPORTED_READ_AT`."""
    if split not in ("reported", "reported_2"):
        return "development"
    if engines.engine_of(settings) == engines.REPORTED_ENGINE:
        return ("reported (unseen when the engine was fixed)" if split == "reported_2" else
                f"reported (declared unseen; its misses read for {REPORTED_READ_AT})")
    return ("reported for the engine with select_on {select_on} and energy gate "
            "{energy_gate} (declared for another engine)".format(**engines.REPORTED_ENGINE))


def confusion(rows: list[dict]) -> pd.DataFrame:
    """Single-effect, null and out-of-library cases: withheld effect × verdict. A verdict that
    names an alias group counts under its first-named effect, so a twin whose withheld effect
    is the group's second member lies off the diagonal although top-1 counts it."""
    df = pd.DataFrame(rows)
    df = df[df.kind != "pair"]
    truth = np.where(df.kind == "ool", "out-of-library", df.label)
    order = list(E.EFFECTS) + ["null", "out-of-library"]
    cols = list(E.EFFECTS) + ["none", "unexplained"]
    return pd.crosstab(pd.Series(truth, name="true"), pd.Series(df.verdict.to_numpy(),
                                                                 name="verdict")).reindex(
        index=[o for o in order if o in set(truth)], columns=cols, fill_value=0)


def confusion_figure(cm: pd.DataFrame, title: str):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.5, 6.5))
    ax.imshow(cm.to_numpy(), cmap="Blues", vmin=0)
    ax.set_xticks(range(cm.shape[1]), cm.columns, rotation=70, ha="right", fontsize=7)
    ax.set_yticks(range(cm.shape[0]), cm.index, fontsize=7)
    for i in range(cm.shape[0]):
        for j in range(cm.shape[1]):
            if cm.iat[i, j]:
                ax.text(j, i, str(cm.iat[i, j]), ha="center", va="center", fontsize=7,
                        color="white" if cm.iat[i, j] > cm.to_numpy().max() / 2 else "black")
    ax.set_xlabel("verdict of the diagnosis (cases; of an alias group, the first-named effect)")
    ax.set_ylabel("withheld effect of the twin")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def main() -> None:
    from tqdm import tqdm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", choices=list(SPLITS), default="reported")
    ap.add_argument("--max-cases", type=int, default=None, help="the first N cases only")
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--select-on", choices=list(SELECT_ON), default=Settings().select_on,
                    help="where the diagnosis ranks and selects (Settings.select_on; default "
                         "%(default)s)")
    ap.add_argument("--cache", default=str(paths.run_cache_dir() / "gap_benchmark"))
    ap.add_argument("--no-artifacts", action="store_true",
                    help="print only; do not write tables/ and figures/")
    ap.add_argument("--compare-select-on", action="store_true",
                    help=f"with --split {SELECT_ON_BASELINE[0]}: the same twins under the engine "
                    "that selected on the held-out half (gap:benchmark_select_on)")
    ap.add_argument("--compare-engines", action="store_true",
                    help="with --select-on crossfit: the same twins under the engine that "
                         "selects on the scoring half, from the cache (every case must have "
                         "run there; gap:benchmark_crossfit or gap:benchmark_crossfit_energy)")
    ap.add_argument("--pool", action="store_true",
                    help="pool every split whose cases have all run with the current engine "
                         "(no case is run) and tabulate each split's reported history")
    ap.add_argument("--prune", action="store_true",
                    help="remove the cached rows no current case can hit (an earlier "
                         "engine's) and stop")
    ap.add_argument("--energy-gate", action=argparse.BooleanOptionalAction,
                    default=Settings().energy_gate,
                    help="the engine with the energy gate (Settings.energy_gate, default on; "
                         "inert on twins, which log no daily energy, but its own rows)")
    a = ap.parse_args()
    settings = Settings(n_jobs=a.n_jobs, select_on=a.select_on, energy_gate=a.energy_gate)
    if a.prune:
        removed = prune_stale(Path(a.cache), settings)
        print(f"removed {len(removed)} stale rows under {a.cache}")
        return
    if a.pool:
        return pool_main(a, settings)
    store = open_store()
    todo = cases(a.split)[:a.max_cases]
    rows = [run_case(c, store, settings, Path(a.cache) / a.split)
            for c in tqdm(todo, desc=f"{a.split} cases")]
    s = summarise(rows, settings)
    if a.compare_select_on:
        if a.split != SELECT_ON_BASELINE[0] or a.max_cases is not None:
            raise SystemExit(f"--compare-select-on needs --split {SELECT_ON_BASELINE[0]} and "
                             "every case")
        cmp = select_on_comparison(rows, settings)
        if not a.no_artifacts:
            from glaudit.reproduce import Artifacts

            Artifacts(paths.FIGURES, paths.TABLES, "benchmarks/gap_benchmark.py", "paper").table(
                cmp, "gap:benchmark_select_on", "gap_benchmark_select_on",
                caption="The same twins under the engine that selects on the held-out half and "
                        "under the one that selects on the scoring half: top-1, McNemar p, and "
                        "how far each one's reported held-out shrinkage exceeds the oracle's")
        print(cmp.to_string(index=False))
    if a.compare_engines:
        if a.select_on != "crossfit" or a.max_cases is not None:
            raise SystemExit("--compare-engines needs --select-on crossfit and every case")
        base = engines.with_engine(settings, engines.SCORING_ENGINE)
        files = [Path(a.cache) / a.split / f"{c.key(base)}.json" for c in todo]
        missing = [f for f in files if not f.is_file()]
        if missing:
            raise SystemExit(f"{len(missing)} cases of {a.split} have not run with the engine "
                             f"that selects on the scoring half (first: {missing[0]}); run "
                             f"--split {a.split} first")
        cmp = engine_comparison({"scoring": [json.loads(f.read_text()) for f in files],
                                 engines.name(settings)[1:]: rows}, settings)
        if not a.no_artifacts:
            from glaudit.reproduce import Artifacts

            Artifacts(paths.FIGURES, paths.TABLES, "benchmarks/gap_benchmark.py", "paper").table(
                cmp, f"gap:benchmark{engines.name(settings)}",
                f"gap_benchmark{engines.name(settings)}_{a.split}",
                caption=f"The {a.split} twins under the engine that selects on the scoring "
                        "half and judges on the held-out one, and under the one that "
                        "cross-fits both ways: top-1, above noise, null and out-of-library, "
                        "McNemar p")
        print(cmp.to_string(index=False))
    ctx = load_context(store, todo[0].context)
    R.replay(ctx)
    t = time.perf_counter()
    R.replay(ctx)
    replay_s = time.perf_counter() - t
    if not a.no_artifacts and a.max_cases is None:
        from glaudit.reproduce import Artifacts

        aid, name = ARTIFACTS[a.split]
        sfx = engines.split_suffix(a.split, settings)
        if sfx:
            aid, name = f"gap:benchmark_{a.split}{sfx}", f"gap_benchmark_{a.split}{sfx}"
        art = Artifacts(paths.FIGURES, paths.TABLES, "benchmarks/gap_benchmark.py", "paper")
        table = pd.DataFrame(rows).assign(
            truth=lambda d: d.truth.map(lambda t: ";".join(f"{k}={v:.4g}" for k, v in t.items())),
            selected=lambda d: d.selected.map(lambda t: ";".join(f"{k}={v:.4g}"
                                                                for k, v in t.items())),
            where=lambda d: d["where"].map(lambda w: f"{w['channel']}/{w['regime']}"),
            oracle_where=lambda d: d.oracle_where.map(lambda w: f"{w['channel']}/{w['regime']}"),
            magnitude_rel_error=lambda d: d.magnitude_rel_error.map(
                lambda t: ";".join(f"{k}={v:.3f}" for k, v in t.items())))
        art.table(table, aid, name, caption="Withheld-effect validation of the gap diagnosis")
        summary = pd.DataFrame([{"metric": k, "value": v} for k, v in
                                {**s, "replay_seconds": replay_s}.items()])
        art.table(summary, aid, f"{name}_summary")
        art.table(targets(s), aid, f"{name}_targets",
                  caption="The gap engine's targets, measured on this split")
        cm = confusion(rows)
        fig = confusion_figure(cm, f"gap diagnosis on {a.split} twins: top-1 "
                                   f"{s['top1_accuracy_detectable']:.2f} (observable), "
                                   f"{s['top1_accuracy']:.2f} (all); null FP "
                                   f"{s['null_false_positives']}/{s['null_cases']}, "
                                   f"out-of-library attributed {s['ool_attributed']}/"
                                   f"{s['ool_cases']}")
        art.figure(fig, aid, f"{name}_confusion",
                   caption=f"The withheld effect of each {a.split} twin against the diagnosis's "
                           "verdict (cases; of an alias group, the first-named effect)")
    for k, v in s.items():
        print(f"{k}: {v}")
    for t in targets(s).itertuples():
        print(f"target {t.target}: {t.measured:.4g} ({t.requirement}) "
              f"{'met' if t.met else 'NOT met'}")
    print(f"one plain replay: {replay_s:.2f} s; "
          f"diagnosis / replay: {s['seconds_per_diagnosis'] / replay_s:.0f}x")
    print(f"top-1 accuracy over all {s['library_cases']} library cases: "
          f"{s['top1_accuracy']:.2f}; where: {s['where_accuracy']:.2f}")
    print(f"top-1 accuracy over the {s['evident_cases']} library cases whose oracle passes the "
          f"evidence bar on the held-out half: {s['top1_accuracy_evident']:.2f}")
    print(f"alias groups named: {s['alias_groups']} (holding the withheld effect: "
          f"{s['alias_groups_with_truth']}); top-1 over the {s['detectable_cases']} observable "
          f"cases, first-named effect only: {s['top1_accuracy_detectable_strict']:.2f}")
    print(f"top-1 accuracy: {s['top1_accuracy_detectable']:.2f}")
    print(f"where accuracy: {s['where_accuracy_detectable']:.2f}")
    print(f"null false positives: {s['null_false_positives']}/{s['null_cases']}")
    print(f"out-of-library attributed: {s['ool_attributed']}/{s['ool_cases']}")
    print(f"seconds per diagnosis: {s['seconds_per_diagnosis']:.0f}")


def pool_main(a, settings: Settings) -> None:
    """``--pool``: the headline table ``gap:benchmark_pooled`` and the history table."""
    by_split = current_rows(Path(a.cache), settings)
    if not by_split:
        raise SystemExit(f"no split has all its cases cached under {a.cache} for the current "
                         "engine; run --split NAME first")
    table, hist = pooled(by_split, settings), history()
    other = bool(engines.suffix(settings))   # another engine's pool, never the headline
    if not a.no_artifacts:
        from glaudit.reproduce import Artifacts

        art = Artifacts(paths.FIGURES, paths.TABLES, "benchmarks/gap_benchmark.py", "paper")
        suffix = engines.suffix(settings)
        art.table(table, f"gap:benchmark_pooled{suffix}", f"gap_benchmark_pooled{suffix}",
                  caption="Observable top-1 of every split run with the current engine"
                          + engines.label(settings)
                          + " and their pool, with Wilson 95 % CIs")
        if not other:
            art.table(hist, "gap:benchmark_pooled", "gap_benchmark_history",
                      caption="Each split's results while it was the reported split, read "
                              "from the tables committed then")
    print(hist.to_string(index=False))
    print(table.to_string(index=False))
    first = hist.iloc[-1]
    print(f"pooled first reports: {first.top1_hits}/{first.observable_cases} = "
          f"{first.top1_accuracy:.2f} (Wilson 95 % CI {first.wilson_low:.2f}-"
          f"{first.wilson_high:.2f})")
    p = table.iloc[-1]
    print(f"pooled top-1 accuracy ({p.role}): {p.top1_hits}/"
          f"{p.observable_cases} = {p.top1_accuracy:.2f} (Wilson 95 % CI {p.wilson_low:.2f}-"
          f"{p.wilson_high:.2f})")
    print(f"pooled top-1 where the held-out gap exceeds noise: {p.above_noise_hits}/"
          f"{p.above_noise_cases} = {p.above_noise_accuracy:.2f} (Wilson 95 % CI "
          f"{p.above_noise_wilson_low:.2f}-{p.above_noise_wilson_high:.2f})")


if __name__ == "__main__":
    main()
