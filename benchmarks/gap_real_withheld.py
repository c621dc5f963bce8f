"""Withheld inputs on real logs: the gap diagnosis proven on real windows, not on twins (artifact
``gap:real_withheld``).

A twin is the engine's own simulator plus its own noise model. Here the data are real AGC logs,
with their real model error and noise; what is withheld is a known part of one *logged input*,
chosen so that exactly one library effect compensates it:

* ``vent``: the replay is given the logged vent openings × 0.6. GreenLight's vent flow is
  proportional to the discharge coefficient times the opening, so ``vent_discharge`` at
  1 / 0.6 × its intact value puts back the same flow;
* ``co2_dose``: the replay is given the logged CO2 dose × 0.6 (windows that log the dose, not a
  setpoint); ``co2_injection``, the CO2 delivered per logged dose, at 1 / 0.6 × its intact value
  puts back the same CO2.

Each withheld window is diagnosed beside the intact one (the season study's diagnosis, grounded
inputs, cached in ``runs/diagnoses/``). The truth is the compensating effect, and its magnitude
relative to the intact fit: intact value / 0.6 (the default where the intact diagnosis did not
select it). A case counts for **top-1** when the compensating effect is the first effect that
the withheld diagnosis selects beyond the intact selection (or is in both selections); its
magnitude is **within 20 %** when |fitted / expected − 1| ≤ 0.2. Cases whose withheld part
moves the held-out J (the intact selection replayed on the withheld window, against the intact
window) by less than the noise J are reported apart: there the log holds no evidence of it. The
machinery is checked on the intact window: passed through it with the factor 1, its data
fingerprint and so its diagnosis are the intact ones.

Windows (declared before any case ran): two per edition for AGC1, AGC2, AGC3-exp1 and AGC4,
among the season windows whose inputs close and whose selection leaves room for one more effect
(at most two of ``max_effects`` = 3 selected).

    GLAUDIT_AGC_MIRROR=../shared/data/agc python benchmarks/gap_real_withheld.py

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
from glaudit.gap.studies import season as S
from glaudit.safeio import atomic_write_text
from glaudit.stats import wilson_ci

FACTOR = 0.6
#: kind -> (logged action columns scaled, the effect that compensates)
KINDS = {"vent": (("vent_lee", "vent_wind"), "vent_discharge"),
         "co2_dose": (("co2_dos",), "co2_injection")}
WINDOWS = ("agc1/Sonoma/d058/impute", "agc1/AiCU/d057/impute",
           "agc2/Reference/d015/impute", "agc2/Reference/d071/impute",
           "agc3-exp1/Koala/d021/impute", "agc3-exp1/Reference/d021/impute",
           "agc4/Trigger/d001/impute", "agc4/Trigger/d039/impute")
TOLERANCE = 0.2


def withheld(ctx: Context, kind: str, factor: float = FACTOR) -> Context:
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


def heldout_j(ctx: Context, values: dict) -> float:
    res = evaluate(ctx, fingerprint(ctx), values)
    fr = cells.frame(ctx)
    return cells.objective(fr, cells.simulated(res.hourly), "heldout")["J"] if res.ok else np.nan


def run_case(cid: str, kind: str, store, settings: Settings, cache: Path) -> dict:
    ctx = S.season_context(store, cid)
    intact = S.diagnose_window(ctx, settings)   # the season study's, from runs/diagnoses/
    effect = KINDS[kind][1]
    row = {"context": cid, "source": cid.split("/")[0], "kind": kind, "factor": FACTOR,
           "compensating_effect": effect}
    why = applies(ctx, kind)
    if why:
        return {**row, "skipped": why}
    same = fingerprint(withheld(ctx, kind, 1.0)) == fingerprint(ctx)
    w = withheld(ctx, kind)
    config = {"case": [cid, kind, FACTOR], "data": fingerprint(w),
              "settings": settings.identity(),
              "code": provenance.code_fingerprint(S.ENGINE)}
    target = cache / f"{runcache.key(config)}.json"
    if target.is_file():
        diag = Diagnosis.from_json(json.loads(target.read_text()))
    else:
        diag = diagnose(w, settings, progress=False)
        cache.mkdir(parents=True, exist_ok=True)
        atomic_write_text(target, json.dumps(diag.to_json()) + "\n")
    base = intact.selected_values
    e = E.get(effect)
    expected = float(np.clip(base.get(effect, e.default) / FACTOR, e.low, e.high))
    moved = heldout_j(w, base) - intact.heldout_J["after"]
    chosen = diag.selected_values
    new = [k for k in chosen if k not in base]
    top1 = effect in chosen and (effect in base or (new and new[0] == effect))
    fitted = chosen.get(effect, np.nan)
    return {**row, "skipped": "", "machinery_unchanged": bool(same),
            "intact_verdict": intact.verdict.effect,
            "intact_selected": ";".join(f"{k}={v:.4g}" for k, v in base.items()),
            "withheld_verdict": diag.verdict.effect,
            "withheld_selected": ";".join(f"{k}={v:.4g}" for k, v in chosen.items()),
            "J_noise": intact.noise["J_noise"], "heldout_J_moved": moved,
            "evident": bool(moved > intact.noise["J_noise"]), "top1": bool(top1),
            "expected_magnitude": expected, "fitted_magnitude": fitted,
            "magnitude_ratio": fitted / expected if np.isfinite(fitted) else np.nan,
            "magnitude_within": bool(np.isfinite(fitted)
                                     and abs(fitted / expected - 1) <= TOLERANCE),
            "at_bound": next((s.at_bound or "" for s in diag.selected if s.effect == effect), ""),
            "withheld_heldout_J_after": diag.heldout_J["after"],
            "intact_heldout_J_after": intact.heldout_J["after"]}


def summarise(df: pd.DataFrame) -> pd.DataFrame:
    ran = df[df.skipped == ""]
    ev = ran[ran.evident.astype(bool)]
    out = []
    for label, part, col in (("top-1, evident cases", ev, "top1"),
                             ("magnitude within 20 %, evident cases", ev, "magnitude_within"),
                             ("top-1, all cases", ran, "top1"),
                             ("intact window unchanged by the machinery", ran,
                              "machinery_unchanged")):
        k, n = int(part[col].astype(bool).sum()), len(part)
        lo, hi = wilson_ci(k, n)
        out.append({"metric": label, "count": k, "cases": n, "share": k / n if n else np.nan,
                    "wilson_low": lo, "wilson_high": hi})
    out.append({"metric": "editions", "count": ran.source.nunique(), "cases": len(ran),
                "share": np.nan, "wilson_low": np.nan, "wilson_high": np.nan})
    return pd.DataFrame(out)


def main() -> None:
    from tqdm import tqdm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument("--cache", default=str(paths.BUILD / "gap_real_withheld"))
    ap.add_argument("--no-artifacts", action="store_true")
    a = ap.parse_args()
    settings = Settings(n_jobs=a.n_jobs)
    store = open_store()
    todo = [(c, k) for c in WINDOWS for k in KINDS]
    rows = [run_case(c, k, store, settings, Path(a.cache))
            for c, k in tqdm(todo, desc="withheld real windows")]
    df = pd.DataFrame(rows)
    summary = summarise(df)
    if not a.no_artifacts:
        from glaudit.reproduce import Artifacts

        art = Artifacts(paths.FIGURES, paths.TABLES, "benchmarks/gap_real_withheld.py", "paper")
        art.table(df, "gap:real_withheld", "gap_real_withheld",
                  caption="Real windows with a known part of one logged input withheld")
        art.table(summary, "gap:real_withheld", "gap_real_withheld_summary",
                  caption="Withheld inputs on real logs: top-1 and magnitude, with Wilson CIs")
    cols = ["context", "kind", "skipped", "withheld_selected", "heldout_J_moved", "J_noise",
            "top1", "magnitude_ratio"]
    print(df[[c for c in cols if c in df]].to_string(index=False))
    print(summary.to_string(index=False))
    s = summary.set_index("metric")
    t, m = s.loc["top-1, evident cases"], s.loc["magnitude within 20 %, evident cases"]
    print(f"real-withheld top-1: {int(t['count'])}/{int(t['cases'])} = {t['share']:.2f} "
          f"(Wilson 95 % CI {t['wilson_low']:.2f}-{t['wilson_high']:.2f})")
    print(f"magnitude within 20 %: {int(m['count'])}/{int(m['cases'])} = {m['share']:.2f}")


if __name__ == "__main__":
    main()
