"""Withheld inputs on real logs: the gap diagnosis proven on real windows, not on twins (artifact
``gap:real_withheld``).

A twin is the engine's own simulator plus its own noise model. Here the data are real AGC logs,
with their real model error and noise; what is withheld is a known part of one *logged input*,
chosen so that exactly one library effect compensates it:

* ``vent``: the replay is given the logged vent openings × f (f = 0.6 and 0.3,
  :data:`FACTORS`). GreenLight's vent flow is proportional to the discharge coefficient times
  the opening, so ``vent_discharge`` at 1 / f × its intact value puts back the same flow;
* ``co2_dose``: the replay is given the logged CO2 dose × f (windows that log the dose, not a
  setpoint); ``co2_injection``, the CO2 delivered per logged dose, at 1 / f × its intact value
  puts back the same CO2.

Each withheld window is diagnosed beside the intact one (the season study's diagnosis, grounded
inputs, cached in ``runs/diagnoses/``). The truth is the compensating effect, and its magnitude
relative to the intact window's fit: the compensating candidate, fitted alone on the withheld
window, should be its intact fit / f. A case counts for **top-1** when the withheld diagnosis
selects the compensating effect (or names an alias group that holds it); its magnitude is
**within 20 %** when |withheld fit / (intact fit / f) − 1| ≤ 0.2, counted where neither fit
lies at a bound of the physical range (at a bound a fit does not measure the window). Top-1 is
counted on the *evident* cases: those where, on the withheld window, the truth (the intact
selection with the compensating effect at intact fit / f, clipped to its range) fits the
held-out half better by more than the noise J than the same selection with the compensating
effect at its default (``compensation_evidence``). The diagnosis starts from the default model,
so that is what it can see of the withheld part; elsewhere the log holds no evidence of it
(where intact fit / f lands near the default, the withheld window looks like the default model
and the right answer is to name nothing). Until 2026-12-25 a case was evident when the intact
selection replayed on the withheld window fitted worse than on the intact one by more than the
noise J (``evident_intact_selection``, still tabulated and summarised): that also counts
withheld parts that take the window *toward* the default. The summary also counts the evident
cases whose intact fit / f lies inside the physical range (``compensable``: one library
effect can compensate exactly). The
machinery is checked on the intact window: passed through it with the factor 1, its data
fingerprint and so its diagnosis are the intact ones.

Each withheld window's diagnosis is cached under ``runs/gap_real_withheld/`` (committed) by a
hash of the case, the withheld window's data, the settings and the engine's source, so an
interrupted run resumes and a fresh clone re-tabulates without re-running.

Windows (declared before any case ran): two per edition for AGC1, AGC2, AGC3-exp1 and AGC4,
among the season windows whose inputs close and whose selection leaves room for one more effect
(at most two of ``max_effects`` = 3 selected); and a second set of eight, declared after the
first set's results (:data:`EXTRA_WINDOWS`, at 0.3 only); and a ``targeted`` set whose factor
per case is chosen from the intact fit so that the compensating magnitude lies inside the
physical range and well away from the default (:data:`TARGET_SHARE`). The headline pools every
set (each case's ``set`` is in the table, and the summary gives each set's own counts).

    GLAUDIT_AGC_MIRROR=../shared/data/agc python benchmarks/gap_real_withheld.py

With ``--closure`` it also asks, of every case whose window logs daily energy, what the energy
closure becomes when the replay carries each candidate at its fitted magnitude
(:mod:`glaudit.gap.studies.closure`; table ``gap_real_withheld_closure``, artifact
``gap:real_withheld_closure``): does the compensating effect close a closure the withheld
input opened, and does any other candidate. It reads the cached diagnoses and replays; the
engine's verdicts are unchanged.

Last lines: ``real-withheld top-1:`` and ``magnitude within 20 %:``.
"""
from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from glaudit import paths, provenance, runcache
from glaudit.data.contract import Context
from glaudit.data.store import open_store
from glaudit.gap import cells
from glaudit.gap import effects as E
from glaudit.gap.diagnose import Settings, diagnose
from glaudit.gap.fitting import evaluate, fingerprint
from glaudit.gap.record import Diagnosis
from glaudit.gap.settings import SELECT_ON
from glaudit.gap.studies import closure as C
from glaudit.gap.studies import engines
from glaudit.gap.studies import season as S
from glaudit.safeio import atomic_write_text
from glaudit.stats import wilson_ci

#: The withheld fractions: what the replay is given of the logged input. 0.3 was added after
#: 0.6 was run and moved no window's held-out J by more than its noise J.
FACTORS = (0.6, 0.3)
#: kind -> (logged action columns scaled, the effect that compensates)
KINDS = {"vent": (("vent_lee", "vent_wind"), "vent_discharge"),
         "co2_dose": (("co2_dos",), "co2_injection")}
WINDOWS = ("agc1/Sonoma/d058/impute", "agc1/AiCU/d057/impute",
           "agc2/Reference/d015/impute", "agc2/Reference/d071/impute",
           "agc3-exp1/Koala/d021/impute", "agc3-exp1/Reference/d021/impute",
           "agc4/Trigger/d001/impute", "agc4/Trigger/d039/impute")
#: A second set of windows, declared after the first set's results (4 of its 24 cases showed
#: above noise, all at 0.3), run at the factor that shows: one more AGC1 window, four AGC2
#: (which log their CO2 dose), two AGC3-exp1 and one AGC3-exp2, each with at most two effects
#: selected and its inputs closing.
EXTRA_WINDOWS = ("agc1/deep_greens/d058/impute", "agc2/Reference/d029/impute",
                 "agc2/Reference/d099/impute", "agc2/Reference/d113/impute",
                 "agc2/Reference/d127/impute", "agc3-exp1/CVA/d023/impute",
                 "agc3-exp1/MondayLettuce/d043/impute", "agc3-exp2/Reference/d019/impute")
EXTRA_FACTORS = (0.3,)
TOLERANCE = 0.2
#: The library effects of the same physics as each kind's compensating effect: every effect
#: that changes the air exchange with the outside (a withheld vent opening is compensated
#: exactly by the discharge coefficient, and in part by either other). Defined after the three
#: sets' results (2026-12-25), as a second reading beside the headline, which stays the
#: compensating effect itself.
FAMILY = {"vent": ("vent_discharge", "wind_ventilation", "leakage"),
          "co2_dose": ("co2_injection",)}
#: A third set (``targeted``), declared before any of its cases ran, after the first two sets
#: showed that a fixed factor mostly asks for a compensating magnitude beyond the physical range
#: (clipped at the bound, so no library effect compensates exactly) or near the default (so the
#: withheld window looks like the default model). Each case's factor is chosen from the intact
#: window's fit so that the compensating magnitude lands at :data:`TARGET_SHARE` of the way
#: from the effect's default to its upper bound (in the fitting coordinate): vent_discharge
#: 0.805, co2_injection 2.16. Windows: every season window (``tables/gap_season_windows.csv``)
#: not in the first two sets, whose inputs close (verdict not ``input_problem``), with at most
#: two effects selected, whose intact compensating fit lies off its bounds, and whose factor
#: (rounded to 0.01) withholds at least 20 % and leaves at least 5 % of the input.
TARGET_SHARE = 0.7
TARGET_FACTORS = (0.05, 0.8)
SEASON_TABLE = "gap_season_windows.csv"


def withheld(ctx: Context, kind: str, factor: float) -> Context:
    """``ctx`` with the logged action columns of ``kind`` multiplied by ``factor``."""
    columns, _ = KINDS[kind]
    actions = ctx.actions.copy()
    for c in columns:
        if c in actions:
            actions[c] = actions[c] * factor
    name = f"{ctx.id}/withheld-{kind}-{factor:g}"
    return replace(ctx, id=name, actions=actions, meta={**ctx.meta, "id": name})


def applies(ctx: Context, kind: str) -> str:
    """'' when the kind applies to the window, else why not."""
    columns, _ = KINDS[kind]
    logged = [c for c in columns if c in ctx.actions and ctx.actions[c].notna().any()
              and float(ctx.actions[c].abs().max()) > 0]
    if not logged:
        return f"{', '.join(columns)} not logged (or never above zero)"
    if kind == "co2_dose" and "co2_sp" in ctx.actions and ctx.actions["co2_sp"].notna().any() \
            and ctx.actions["co2_dos"].isna().all():
        return "CO2 follows a setpoint"
    return ""


def target_magnitude(effect: str) -> float:
    """The compensating magnitude a targeted case asks for: :data:`TARGET_SHARE` of the way from
    ``effect``'s default to its upper bound, in the fitting coordinate (units of the effect)."""
    e = E.get(effect)
    z0 = e.to_unit(e.default)
    return e.from_unit(z0 + TARGET_SHARE * (1.0 - z0))


def targeted_factor(intact: Diagnosis, kind: str) -> tuple[float | None, str]:
    """The factor of a targeted case on a window with diagnosis ``intact`` (intact fit / target
    magnitude, rounded to 0.01), or None with the reason the window is not eligible."""
    effect = KINDS[kind][1]
    if intact.verdict.effect == "input_problem":
        return None, "inputs do not close"
    if len(intact.selected_values) > 2:
        return None, "three effects selected"
    try:
        before = intact.candidate(effect)
    except KeyError:
        return None, f"{effect} not a candidate"
    if before.at_bound is not None:
        return None, f"intact {effect} fit at a bound"
    factor = round(before.magnitude / target_magnitude(effect), 2)
    lo, hi = TARGET_FACTORS
    if not lo <= factor <= hi:
        return None, f"factor {factor:g} outside [{lo:g}, {hi:g}]"
    return factor, ""


def targeted_cases(store, settings: Settings, cache: Path) -> list[tuple[str, str, float]]:
    """The targeted set's cases (window, kind, factor), by the rule of :data:`TARGET_SHARE`."""
    used = set(WINDOWS) | set(EXTRA_WINDOWS)
    season = pd.read_csv(paths.TABLES / SEASON_TABLE)
    out = []
    for cid in season.context:
        if cid in used:
            continue
        ctx = season_context(store, cid)
        intact = intact_diagnosis(ctx, settings, cache)
        for kind in KINDS:
            if applies(ctx, kind):
                continue
            factor, _ = targeted_factor(intact, kind)
            if factor is not None:
                out.append((cid, kind, factor))
    return out


def all_cases(store, settings: Settings, cache: Path) -> list[tuple[str, str, str, float]]:
    """Every case as (set, window, kind, factor): the ``first`` set (:data:`WINDOWS` at
    :data:`FACTORS`), the ``second`` (:data:`EXTRA_WINDOWS`) and the ``targeted`` one."""
    return [("first", c, k, f) for f in FACTORS for c in WINDOWS for k in KINDS] + \
        [("second", c, k, f) for f in EXTRA_FACTORS for c in EXTRA_WINDOWS for k in KINDS] + \
        [("targeted", c, k, f) for c, k, f in targeted_cases(store, settings, cache)]


def heldout_j(ctx: Context, values: dict) -> float:
    res = evaluate(ctx, fingerprint(ctx), values)
    fr = cells.frame(ctx)
    return cells.objective(fr, cells.simulated(res.hourly), "heldout")["J"] if res.ok else np.nan


def compensation(w: Context, base: dict, effect: str, expected: float) -> tuple[float, float]:
    """The withheld window's held-out J (−) under the truth, the intact selection ``base`` with
    the compensating ``effect`` at ``expected``, and under the same without it (``effect`` at
    its default): what the diagnosis, which starts from the default model, can see of the
    withheld part. Returned as (without, with)."""
    rest = {k: v for k, v in base.items() if k != effect}
    return heldout_j(w, rest), heldout_j(w, {**rest, effect: expected})


def cached_diagnosis(w: Context, cid: str, kind: str, factor: float, settings: Settings,
                     cache: Path) -> Diagnosis:
    """The withheld window's diagnosis, from ``cache`` or computed and cached there."""
    config = {"case": [cid, kind, factor], "data": fingerprint(w),
              "settings": settings.identity(),
              "code": provenance.code_fingerprint(S.ENGINE)}
    target = cache / f"{runcache.key(config)}.json"
    if target.is_file():
        return Diagnosis.from_json(json.loads(target.read_text()), str(target))
    diag = diagnose(w, settings, progress=False)
    cache.mkdir(parents=True, exist_ok=True)
    atomic_write_text(target, json.dumps(diag.to_json()) + "\n")
    return diag


def intact_diagnosis(ctx: Context, settings: Settings, cache: Path) -> Diagnosis:
    """The intact window's diagnosis: the season study's (``runs/diagnoses/``, the default
    engine), or under another engine cached beside the withheld cases (``<cache>/intact/``)."""
    if settings.identity() == Settings(n_jobs=settings.n_jobs).identity():
        return S.diagnose_window(ctx, settings)
    return S.diagnose_window(ctx, settings, cache=cache / "intact")


_CONTEXTS: dict[str, Context] = {}


def season_context(store, cid: str) -> Context:
    """The season study's context of a window, read once per process (each window serves
    several cases and the closure study)."""
    if cid not in _CONTEXTS:
        _CONTEXTS[cid] = S.season_context(store, cid)
    return _CONTEXTS[cid]


def run_case(cid: str, kind: str, factor: float, store, settings: Settings, cache: Path) -> dict:
    ctx = season_context(store, cid)
    intact = intact_diagnosis(ctx, settings, cache)
    effect = KINDS[kind][1]
    row = {"context": cid, "source": cid.split("/")[0], "kind": kind, "factor": factor,
           "compensating_effect": effect}
    why = applies(ctx, kind)
    if why:
        return {**row, "skipped": why}
    same = fingerprint(withheld(ctx, kind, 1.0)) == fingerprint(ctx)
    w = withheld(ctx, kind, factor)
    diag = cached_diagnosis(w, cid, kind, factor, settings, cache)
    base = intact.selected_values
    e = E.get(effect)
    before, after = intact.candidate(effect), diag.candidate(effect)
    measurable = before.at_bound is None and after.at_bound is None
    expected = float(np.clip(before.magnitude / factor, e.low, e.high))
    moved = heldout_j(w, base) - intact.heldout_J["after"]
    without, truth = compensation(w, base, effect, expected)
    chosen = diag.selected_values
    group = set(chosen) | (set(diag.verdict.aliases) if chosen else set())
    ratio = after.magnitude / expected
    return {**row, "skipped": "", "machinery_unchanged": bool(same),
            "intact_verdict": intact.verdict.effect,
            "intact_selected": ";".join(f"{k}={v:.4g}" for k, v in base.items()),
            "withheld_verdict": diag.verdict.effect,
            "withheld_selected": ";".join(f"{k}={v:.4g}" for k, v in chosen.items()),
            "withheld_aliases": ";".join(diag.verdict.aliases),
            "J_noise": intact.noise["J_noise"], "heldout_J_moved": moved,
            "evident_intact_selection": bool(moved > intact.noise["J_noise"]),
            "heldout_J_without_compensation": without, "heldout_J_with_compensation": truth,
            "compensation_evidence": without - truth,
            "evident": bool(without - truth > intact.noise["J_noise"]),
            "compensable": bool(e.low <= before.magnitude / factor <= e.high),
            "top1": bool(effect in group),
            "family_top1": bool(group & set(FAMILY[kind])),
            "intact_magnitude": before.magnitude, "intact_at_bound": before.at_bound or "",
            "withheld_magnitude": after.magnitude, "withheld_at_bound": after.at_bound or "",
            "expected_magnitude": expected, "magnitude_ratio": ratio,
            "magnitude_measurable": bool(measurable),
            "magnitude_within": bool(measurable and abs(ratio - 1) <= TOLERANCE),
            "withheld_rank": after.rank, "withheld_shrinkage": after.heldout_shrinkage,
            "withheld_heldout_J_after": diag.heldout_J["after"],
            "intact_heldout_J_after": intact.heldout_J["after"]}


def closure_case(cid: str, kind: str, factor: float, store, settings: Settings,
                 cache: Path) -> list[dict]:
    """The energy closure of one case's withheld window under each of its candidates
    (:func:`glaudit.gap.studies.closure.window_closure`), one row per replay and logged
    input, with the case's verdict and whether the compensating effect is among the
    candidates that close what the default replay leaves open; beside it the intact window's
    closure, by default and with the compensating effect at the intact window's fit (what the
    withheld window's compensating fit restores)."""
    ctx = season_context(store, cid)
    if applies(ctx, kind):
        return []
    w = withheld(ctx, kind, factor)
    diag = cached_diagnosis(w, cid, kind, factor, settings, cache)
    table = C.window_closure(w, diag)
    if table.empty:
        return []
    closing = C.closing_effects(table)
    effect = KINDS[kind][1]
    fit = intact_diagnosis(ctx, settings, cache).candidate(effect).magnitude
    intact = C.closure_rows(ctx, {})                 # the intact window, default replay
    intact_fit = C.closure_rows(ctx, {effect: fit})  # ... with the compensating intact fit
    table["intact_error"] = table.input.map(intact)
    table["intact_compensating_error"] = table.input.map(intact_fit)
    case = {"context": cid, "kind": kind, "factor": factor, "compensating_effect": effect,
            "withheld_verdict": diag.verdict.effect,
            "input_problems": ";".join(diag.verdict.input_problems),
            "closing_effects": ";".join(closing),
            "compensating_closes": effect in closing,
            "only_compensating_closes": closing == [effect]}
    return [{**case, **r} for r in table.to_dict("records")]


def summarise_closure(df: pd.DataFrame) -> pd.DataFrame:
    """Per case whose withheld window fails its closure (the engine's ``input_problem``):
    the default and compensating errors of each failing input, and which candidates close."""
    if df.empty:
        return pd.DataFrame()
    out = []
    for (cid, kind, factor), g in df.groupby(["context", "kind", "factor"], sort=False):
        failing = g[(g.replay == C.DEFAULT) & ~g.closure_ok.astype(bool)]
        for inp in failing.input:
            comp = g[(g.effect == g.compensating_effect.iloc[0]) & (g.input == inp)
                     & g.replay.str.startswith("candidate")]
            sel = g[(g.replay == C.SELECTED) & (g.input == inp)]
            out.append({"context": cid, "kind": kind, "factor": factor, "input": inp,
                        "withheld_verdict": g.withheld_verdict.iloc[0],
                        "default_error": float(failing[failing.input == inp]
                                               .relative_error.iloc[0]),
                        "selected_error": float(sel.relative_error.iloc[0])
                        if len(sel) else np.nan,
                        "compensating_error": float(comp.relative_error.iloc[0])
                        if len(comp) else np.nan,
                        "intact_error": float(g[g.input == inp].intact_error.iloc[0]),
                        "intact_compensating_error":
                            float(g[g.input == inp].intact_compensating_error.iloc[0]),
                        "closing_effects": g.closing_effects.iloc[0],
                        "compensating_closes": bool(g.compensating_closes.iloc[0]),
                        "only_compensating_closes": bool(g.only_compensating_closes.iloc[0])})
    return pd.DataFrame(out)


def _share(label: str, part: pd.DataFrame, col: str) -> dict:
    """One summary row: the cases of ``part`` whose ``col`` holds, with their Wilson 95 % CI."""
    k, n = int(part[col].astype(bool).sum()), len(part)
    lo, hi = wilson_ci(k, n)
    return {"metric": label, "count": k, "cases": n, "share": k / n if n else np.nan,
            "wilson_low": lo, "wilson_high": hi}


def summarise(df: pd.DataFrame) -> pd.DataFrame:
    ran = df[df.skipped == ""]
    ev = ran[ran.evident.astype(bool)]
    mag = ran[ran.magnitude_measurable.astype(bool)]
    out = [_share("top-1, evident cases", ev, "top1"),
           _share("magnitude within 20 %, cases off the bounds", mag, "magnitude_within"),
           _share("top-1, evident cases the library compensates exactly",
                  ev[ev.compensable.astype(bool)], "top1"),
           _share("top-1, cases moving the intact selection's J above noise",
                  ran[ran.evident_intact_selection.astype(bool)], "top1"),
           _share("top-1 of the compensating effect's family (air exchange for vents), "
                  "evident cases (defined after the results)", ev, "family_top1"),
           _share("top-1, all cases", ran, "top1"),
           _share("intact window unchanged by the machinery", ran, "machinery_unchanged")]
    out.append({"metric": "editions", "count": ran.source.nunique(), "cases": len(ran),
                "share": np.nan, "wilson_low": np.nan, "wilson_high": np.nan})
    if "set" in ran:
        for name, g in ran.groupby("set", sort=False):
            out += [_share(f"top-1, evident cases, {name} set", g[g.evident.astype(bool)],
                           "top1"),
                    _share(f"magnitude within 20 %, {name} set",
                           g[g.magnitude_measurable.astype(bool)], "magnitude_within")]
    return pd.DataFrame(out)


def main() -> None:
    from tqdm import tqdm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--cache", default=str(paths.run_cache_dir() / "gap_real_withheld"))
    ap.add_argument("--no-artifacts", action="store_true")
    ap.add_argument("--select-on", choices=list(SELECT_ON), default=Settings().select_on,
                    help="the engine (Settings.select_on, default %(default)s); another "
                         "than the default writes gap_real_withheld_<engine> tables "
                         "(_scoring, _crossfit)")
    ap.add_argument("--closure", action="store_true",
                    help="also tabulate the energy closure of every candidate "
                         "(gap_real_withheld_closure)")
    ap.add_argument("--energy-gate", action=argparse.BooleanOptionalAction,
                    default=Settings().energy_gate,
                    help="the engine with the energy gate (Settings.energy_gate, default on; "
                         "glaudit.gap.energy); another engine than the default writes "
                         "gap_real_withheld_<engine> tables")
    ap.add_argument("--list", action="store_true",
                    help="print the cases (set, window, kind, factor) and stop")
    a = ap.parse_args()
    settings = Settings(n_jobs=a.n_jobs, select_on=a.select_on, energy_gate=a.energy_gate)
    suffix, label = engines.suffix(settings), engines.label(settings)
    store = open_store()
    sets = all_cases(store, settings, Path(a.cache))
    if a.list:
        for name, c, k, f in sets:
            print(name, c, k, f"{f:g}")
        return
    todo = [(c, k, f) for _, c, k, f in sets]
    rows = [{"set": name, "target_magnitude": target_magnitude(KINDS[k][1])
             if name == "targeted" else np.nan,
             **run_case(c, k, f, store, settings, Path(a.cache))}
            for name, c, k, f in tqdm(sets, desc="withheld real windows")]
    df = pd.DataFrame(rows)
    summary = summarise(df)
    if not a.no_artifacts:
        from glaudit.reproduce import Artifacts

        art = Artifacts(paths.FIGURES, paths.TABLES, "benchmarks/gap_real_withheld.py", "paper")
        art.table(df, f"gap:real_withheld{suffix}", f"gap_real_withheld{suffix}",
                  caption="Real windows with a known part of one logged input withheld" + label)
        art.table(summary, f"gap:real_withheld{suffix}", f"gap_real_withheld{suffix}_summary",
                  caption="Withheld inputs on real logs: top-1 and magnitude, with Wilson CIs"
                          + label)
    if a.closure:
        closure = pd.DataFrame([r for c, k, f in tqdm(todo, desc="energy closure")
                                for r in closure_case(c, k, f, store, settings, Path(a.cache))])
        failed = summarise_closure(closure)
        if not a.no_artifacts:
            art.table(closure, f"gap:real_withheld_closure{suffix}",
                      f"gap_real_withheld_closure{suffix}",
                      caption="Energy closure of the withheld windows under each candidate at "
                              "its fitted magnitude" + label)
            art.table(failed, f"gap:real_withheld_closure{suffix}",
                      f"gap_real_withheld_closure{suffix}_failed",
                      caption="Withheld windows whose default replay fails its energy "
                              "closure: which candidates close it" + label)
        print(failed.to_string(index=False))
    cols = ["context", "kind", "factor", "skipped", "withheld_selected", "heldout_J_moved",
            "J_noise", "top1", "magnitude_ratio"]
    print(df[[c for c in cols if c in df]].to_string(index=False))
    print(summary.to_string(index=False))
    s = summary.set_index("metric")
    t, m = s.loc["top-1, evident cases"], s.loc["magnitude within 20 %, cases off the bounds"]
    print(f"real-withheld top-1: {int(t['count'])}/{int(t['cases'])} = {t['share']:.2f} "
          f"(Wilson 95 % CI {t['wilson_low']:.2f}-{t['wilson_high']:.2f})")
    print(f"magnitude within 20 %: {int(m['count'])}/{int(m['cases'])} = {m['share']:.2f}")


if __name__ == "__main__":
    main()
