"""The sim-to-real gap of the real AGC greenhouses across the season (``11_sim2real_gap``).

Three steps, each on top of :func:`glaudit.gap.diagnose.diagnose` with the thresholds fixed on
the twin benchmark (nothing here is tuned on real data):

1. :func:`windows` picks diagnosis windows across each trace, not one per team: AGC2 Reference
   every ``every_days`` days, and ``per_team`` windows (early, middle, late) of every other
   team or compartment, under one missing-data policy.
2. :func:`diagnose_window` diagnoses one window and keeps its ``diagnosis.json`` under
   ``runs/diagnoses/`` (:mod:`glaudit.runcache`, beside the finished PPO runs and calibration
   searches, committed) by a hash of the window's data, the settings and the source of the
   replay and the gap engine, so an interrupted season run resumes and a finished one is not re-run;
   :func:`window_row` and :func:`pooled_gap_map` summarise them per window and per edition.
3. :func:`discoveries` runs the discovery stage (:mod:`glaudit.gap.discover`) on every window
   whose selection leaves more than noise, cached apart (``runs/discoveries/``) by the window's
   diagnosis key and the stage's own source.
4. :func:`transfer` tells a facility effect from window noise: the effects selected anywhere
   in a facility are fitted *jointly* on the scoring halves of some of its windows
   (:func:`joint_fit`) and judged on the held-out halves of the others (folds of windows).
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar
from scipy.stats import spearmanr
from tqdm.auto import tqdm

from glaudit import provenance, runcache
from glaudit.data import grounding
from glaudit.data.contract import Context, load_context
from glaudit.data.listing import contexts as listed
from glaudit.errors import ConfigError
from glaudit.executor import parallel_map
from glaudit.gap import cells
from glaudit.gap import effects as E
from glaudit.gap.diagnose import Diagnosis, diagnose
from glaudit.gap.fitting import PENALTY, evaluate, fingerprint, frame_hash
from glaudit.gap.settings import Settings

#: The module whose computation a diagnosis is: its source and that of every package module it
#: imports (:func:`glaudit.provenance.code_fingerprint`) key the cached diagnoses.
ENGINE = "glaudit.gap.diagnose"


@dataclass(frozen=True)
class SeasonSpec:
    """Which windows of the real logs are diagnosed."""

    policy: str = "impute"
    every_days: int = 14          # AGC2 Reference: one window per this many days
    dense: tuple = (("agc2", "Reference"),)
    per_team: int = 3             # every other team / compartment: early, middle, late
    sources: tuple = ("agc1", "agc2", "agc3-exp1", "agc3-exp2", "agc4")
    inputs: str = "grounded"      # the replay's inputs (glaudit.data.grounding.MODES)


def season_context(store, cid: str, spec: SeasonSpec = SeasonSpec()) -> Context:
    """One window's context with the season's replay inputs and its facility facts."""
    return grounding.with_inputs(load_context(store, cid), spec.inputs, store)


POSITIONS = {1: ("middle",), 2: ("early", "late"), 3: ("early", "middle", "late")}


def windows(listing: pd.DataFrame, spec: SeasonSpec = SeasonSpec()) -> pd.DataFrame:
    """The windows to diagnose, from ``glaudit contexts --all`` (:func:`glaudit.data.listing.
    contexts` with ``every=True``): one row per window with its ``position`` in the trace."""
    df = listing[(listing["policy"] == spec.policy) & listing["source"].isin(spec.sources)]
    out = []
    for (source, team), g in df.groupby(["source", "team"], sort=True):
        g = g.sort_values("start_day")
        days = g["start_day"].to_numpy()
        if (source, team) in spec.dense:
            picks, want = [], days[0]
            while want <= days[-1]:
                k = int(np.searchsorted(days, want))
                if k < len(days) and (not picks or days[k] > days[picks[-1]]):
                    picks.append(k)
                want += spec.every_days
            labels = [f"day {days[k]}" for k in picks]
        else:
            n = min(spec.per_team, len(g))
            picks = sorted({int(round(q * (len(g) - 1))) for q in np.linspace(0, 1, n)}) \
                if n > 1 else [len(g) // 2]
            labels = list(POSITIONS.get(len(picks), [f"#{k}" for k in picks]))
        rows = g.iloc[picks].assign(position=labels)
        out.append(rows)
    return pd.concat(out, ignore_index=True) if out else df.iloc[:0]


def cache_config(ctx: Context, settings: Settings) -> dict:
    """What a window's diagnosis depends on: its data, split, settings and the engine's source
    (the configuration that names its :mod:`glaudit.runcache` entry)."""
    return {"context": ctx.id, "data": fingerprint(ctx),
            "indoor": frame_hash(ctx.indoor),
            "split": str(ctx.split_time), "settings": settings.identity(),
            "code": provenance.code_fingerprint(ENGINE)}


def diagnose_window(ctx: Context, settings: Settings = Settings(), *, cache: Path | None = None,
                    progress: bool = False) -> Diagnosis:
    """The diagnosis of one window, from the run cache (``diagnoses/<key>.json``) when its
    data, settings and code are unchanged; written there atomically otherwise."""
    config = cache_config(ctx, settings)
    cached = runcache.load("diagnoses", config, cache)
    if cached is not None:
        return Diagnosis.from_json(cached, f"run cache entry diagnoses/{runcache.key(config)}")
    record = diagnose(ctx, settings, progress=progress).to_json()
    runcache.save("diagnoses", config, record, cache)
    return Diagnosis.from_json(record)


def discover_window(ctx: Context, diag: Diagnosis, settings: Settings = Settings(), *,
                    cache: Path | None = None) -> dict:
    """The discovery record of one diagnosed window (:func:`glaudit.gap.discover.
    with_discovery`), from the run cache (``discoveries/<key>.json``) when the window, the
    diagnosis's settings and the stage's source are unchanged."""
    from glaudit.gap import discover as D

    config = {**cache_config(ctx, settings),
              "stage": provenance.code_fingerprint("glaudit.gap.discover"),
              "stage_settings": asdict(D.DiscoverySettings())}
    cached = runcache.load("discoveries", config, cache)
    if cached is not None:
        return cached
    record = D.with_discovery(ctx, diag).discovered
    runcache.save("discoveries", config, runcache.jsonable(record), cache)
    return record


DISCOVERY_COLUMNS = ["context", "source", "verdict", "heldout_J_after", "J_noise", "ran", "found",
                     "terms", "selected_refit", "heldout_shrinkage", "ci_low", "ci_high", "note"]


def discoveries(ctxs: dict, diags: dict, settings: Settings = Settings(), *,
                cache: Path | None = None, progress: bool = True) -> pd.DataFrame:
    """One row per window: whether the discovery stage ran, what it found (``balance~driver=
    coefficient`` in the balance's units per driver unit) and the held-out shrinkage on top of
    the selection; each diagnosis gets its ``discovered`` record."""
    rows = []
    for cid in tqdm(list(diags), desc="discovery", disable=not progress):
        diag = diags[cid]
        rec = discover_window(ctxs[cid], diag, settings, cache=cache)
        diag.discovered = rec
        rows.append({"context": cid, "source": cid.split("/")[0],
                     "verdict": diag.verdict.effect,
                     "heldout_J_after": diag.heldout_J["after"],
                     "J_noise": diag.noise["J_noise"], "ran": bool(rec.get("ran")),
                     "found": bool(rec.get("found")),
                     "terms": ";".join(f"{t['balance']}~{t['driver']}={t['coefficient']:.3g}"
                                       for t in rec.get("terms", [])),
                     "selected_refit": ";".join(f"{k}={v:.4g}" for k, v in
                                                (rec.get("selected_refit") or {}).items()),
                     "heldout_shrinkage": rec.get("heldout_shrinkage"),
                     "ci_low": rec.get("ci_low"), "ci_high": rec.get("ci_high"),
                     "note": rec.get("note", "")})
    return pd.DataFrame(rows, columns=DISCOVERY_COLUMNS)


def _hourly_weather_mean(ctx: Context, column: str) -> float:
    return float(np.nanmean(cells.hourly_weather(ctx, column)))


def window_row(ctx: Context, diag: Diagnosis) -> dict:
    """One window's diagnosis in one row: conditions, input tracking, gap, verdict."""
    v, top = diag.verdict, diag.candidates[0]
    pipe = [r for r in diag.input_tracking if r.get("input") == "t_pipe"]
    heating = [r for r in diag.input_tracking if r.get("input") == "heating"]
    source, team = ctx.id.split("/")[:2]
    lamp = ctx.actions["lamp"].to_numpy(float) if "lamp" in ctx.actions else np.array([np.nan])
    t_air_bias = next((c["bias"] for c in diag.gap_map
                       if c["channel"] == "t_air" and c["regime"] == cells.ALL), np.nan)
    return {"context": ctx.id, "source": source, "team": team,
            "start": diag.window["start"], "t_out_mean": _hourly_weather_mean(ctx, "t_out"),
            "radiation_mean": _hourly_weather_mean(ctx, "radiation"),
            "lamp_hours_per_day": float(np.nansum(lamp >= cells.LAMP_ON)) / (len(lamp) / 24),
            "inputs": "heating not logged (boiler off)" if heating else "reproduced",
            "pipe_rmse": pipe[0]["rmse"] if pipe else np.nan,
            "t_air_bias": t_air_bias,
            "J_noise": diag.noise["J_noise"], "heldout_J_before": diag.heldout_J["before"],
            "heldout_J_after": diag.heldout_J["after"], "verdict": v.effect,
            "where": f"{v.where['channel']}/{v.where['regime']}",
            "shrinkage": v.shrinkage, "explained_above_noise": v.explained_above_noise,
            "selected": "+".join(f"{s.effect}={s.magnitude:.4g}" for s in diag.selected),
            # effects this window cannot tell from the first selected one (its alias group)
            "aliases": ",".join(v.aliases), "ambiguous": ",".join(v.ambiguous),
            "top_candidate": top.effect, "top_shrinkage": top.heldout_shrinkage,
            "top_ci_low": top.ci_low, "top_ci_high": top.ci_high,
            "support": diag.support, **inputs_columns(diag)}


def inputs_columns(diag: Diagnosis) -> dict:
    """A window's replay inputs in columns: mode, lamp power and its basis, the baseline's
    held-out J and air-temperature bias under gl-gym inputs, the energy closure (relative
    error, replayed − logged over logged), the effects fitted at a bound, those of them whose
    bound both halves ask for (``beyond_library``, :func:`glaudit.gap.diagnose.beyond_bounds`)
    and the failed closures."""
    base = diag.inputs.get("baseline") or {}
    closure = {r["input"]: r["relative_error"] for r in diag.input_tracking
               if "relative_error" in r}
    base_closure = {r["input"]: r["relative_error"] for r in base.get("energy_closure", [])}
    return {"replay_inputs": diag.inputs["mode"],
            "lamp_power": diag.inputs.get("lamp_power_W_m2"),
            "lamp_power_basis": diag.inputs.get("lamp_power_basis"),
            "grow_pipe": bool(diag.inputs.get("grow_pipe_prescribed")),
            "gl_gym_heldout_J": base.get("heldout_J", np.nan),
            "gl_gym_t_air_bias": (base.get("bias") or {}).get("t_air", np.nan),
            "closure_lamp": closure.get("lamp_electricity", np.nan),
            "closure_heat": closure.get("heating_energy", np.nan),
            "gl_gym_closure_lamp": base_closure.get("lamp_electricity", np.nan),
            "gl_gym_closure_heat": base_closure.get("heating_energy", np.nan),
            "at_bound": ",".join(f"{s.effect}:{s.at_bound}" for s in diag.selected
                                 if s.at_bound),
            "beyond_library": ",".join(b["effect"] for b in diag.verdict.beyond_bounds
                                       if b.get("replicated", True)),
            "input_problems": ",".join(diag.verdict.input_problems)}


def pooled_gap_map(rows: pd.DataFrame, diags: dict) -> pd.DataFrame:
    """Per edition, channel and regime: the mean share of the squared gap over its windows
    (windows whose inputs are not reproduced left out), the mean bias and how many windows
    rank the cell first."""
    recs = []
    for _, r in rows[rows["inputs"] == "reproduced"].iterrows():
        gm = [c for c in diags[r["context"]].gap_map if c["regime"] != cells.ALL]
        first = max(gm, key=lambda c: c["share"]) if gm else None
        for c in gm:
            recs.append({"source": r["source"], "context": r["context"], "channel": c["channel"],
                         "regime": c["regime"], "share": c["share"], "bias": c["bias"],
                         "first": c is first})
    df = pd.DataFrame(recs, columns=["source", "context", "channel", "regime", "share", "bias",
                                     "first"])
    if df.empty:
        return df.rename(columns={"share": "mean_share", "bias": "mean_bias"})
    out = df.groupby(["source", "channel", "regime"]).agg(
        windows=("context", "nunique"), mean_share=("share", "mean"),
        mean_bias=("bias", "mean"), ranked_first=("first", "sum")).reset_index()
    return out.sort_values(["source", "mean_share"], ascending=[True, False], ignore_index=True)


def run(store, spec: SeasonSpec = SeasonSpec(), settings: Settings = Settings(), *,
        listing: pd.DataFrame | None = None, limit: int | None = None, cache: Path | None = None,
        progress: bool = True) -> tuple[pd.DataFrame, dict, dict]:
    """Diagnose every window of :func:`windows` (the first ``limit`` only, when given): the
    per-window table, the diagnoses and the contexts, by context id."""
    chosen = windows(listing if listing is not None else
                     listed(store, list(spec.sources), every=True), spec)
    ids = list(chosen["id"])[:limit]
    rows, diags, ctxs = [], {}, {}
    for cid in tqdm(ids, desc="season windows", disable=not progress):
        ctx = season_context(store, cid, spec)
        diags[cid] = diagnose_window(ctx, settings, cache=cache)
        ctxs[cid] = ctx
        rows.append(window_row(ctx, diags[cid]))
    table = pd.DataFrame(rows).merge(chosen[["id", "position"]].rename(columns={"id": "context"}),
                                     on="context")
    return table, diags, ctxs


POLICY_COLUMNS = ["window", "verdict_impute", "verdict_exclude", "selected_impute",
                  "selected_exclude", "shrinkage_impute", "shrinkage_exclude"]


def policy_check(store, table: pd.DataFrame, settings: Settings = Settings(), *,
                 source: str = "agc2", limit: int = 0, cache: Path | None = None,
                 progress: bool = False, spec: SeasonSpec = SeasonSpec()
                 ) -> tuple[pd.DataFrame, list[str]]:
    """The first ``limit`` ``source`` windows of the season table re-diagnosed under the
    ``exclude`` missing-data policy beside their ``impute`` verdicts, with whether the first
    selected effect is the same; and the windows that do not qualify under ``exclude``
    (their messages)."""
    rows, skipped = [], []
    mine = table.set_index("context")
    for cid in table[table.source == source].head(limit)["context"]:
        window = cid.rsplit("/", 1)[0]
        try:
            ctx = season_context(store, f"{window}/exclude", spec)
        except ConfigError as why:   # the window does not qualify under exclude
            skipped.append(str(why))
            continue
        r = window_row(ctx, diagnose_window(ctx, settings, cache=cache, progress=progress))
        m = mine.loc[cid]
        rows.append({"window": window, "verdict_impute": m.verdict,
                     "verdict_exclude": r["verdict"], "selected_impute": m.selected,
                     "selected_exclude": r["selected"], "shrinkage_impute": m.shrinkage,
                     "shrinkage_exclude": r["shrinkage"]})
    out = pd.DataFrame(rows, columns=POLICY_COLUMNS)
    if len(out):
        out["same_first_effect"] = [a.split("=")[0] == b.split("=")[0]
                                    for a, b in zip(out.selected_impute, out.selected_exclude)]
    return out, skipped

# ----------------------------------------------------------------- transfer across windows
def _mean_j(contexts: list[Context], frames: list[cells.Frame], values: dict, half: str) -> float:
    js = []
    for ctx, fr in zip(contexts, frames):
        res = evaluate(ctx, fingerprint(ctx), values)
        j = cells.objective(fr, cells.simulated(res.hourly), half)["J"] if res.ok else PENALTY
        js.append(j if np.isfinite(j) else PENALTY)
    return float(np.mean(js))


def joint_fit(contexts: list[Context], effects: list[str], settings: Settings = Settings(),
              sweeps: int = 1) -> dict:
    """Magnitudes of ``effects`` minimising the mean scoring-half J over ``contexts`` (one
    bounded scalar fit per effect in turn, ``sweeps`` coordinate sweeps, each effect kept at
    its default when that is no worse)."""
    frames = [cells.frame(c, settings.block_hours) for c in contexts]
    values = {n: E.get(n).default for n in effects}
    for _ in range(sweeps):
        for n in effects:
            e = E.get(n)

            def score(z, n=n, e=e):
                return _mean_j(contexts, frames, {**values, n: e.from_unit(z)}, "scoring")

            r = minimize_scalar(score, bounds=(0.0, 1.0), method="bounded",
                                options={"xatol": settings.fit_xatol})
            if r.fun < _mean_j(contexts, frames, {**values, n: e.default}, "scoring"):
                values[n] = float(e.from_unit(r.x))
            else:
                values[n] = e.default
    return values


def heldout_shrinkage(ctx: Context, values: dict, settings: Settings = Settings()) -> dict:
    """Held-out J of one window before and after ``values``, and the shrinkage."""
    fr = cells.frame(ctx, settings.block_hours)
    before = _mean_j([ctx], [fr], {}, "heldout")
    after = _mean_j([ctx], [fr], values, "heldout")
    return {"J_before": before, "J_after": after, "shrinkage": 1.0 - after / before}


def _fold(task) -> list[dict]:
    train, test, effects, settings, facility, fold = task
    values = joint_fit(train, effects, settings)
    out = []
    for ctx in test:
        out.append({"facility": facility, "fold": fold, "context": ctx.id,
                    "trained_on": len(train), "effects": "+".join(effects),
                    "magnitudes": json.dumps({k: round(v, 6) for k, v in values.items()}),
                    **heldout_shrinkage(ctx, values, settings)})
    return out


def transfer_tasks(contexts: dict[str, Context], rows: pd.DataFrame, diags: dict,
                   settings: Settings = Settings(), max_folds: int = 2) -> list[tuple]:
    """Fold tasks per facility (edition and team) with at least two windows whose inputs are
    reproduced: the effects selected in any of its windows (most often selected first, at most
    ``settings.max_effects``); windows dealt round-robin into ``min(n, max_folds)`` folds, each
    fitted on the other folds."""
    tasks = []
    ok = rows[rows["inputs"] == "reproduced"]
    for (source, team), g in ok.groupby(["source", "team"], sort=True):
        ids = list(g.sort_values("start")["context"])
        if len(ids) < 2:
            continue
        counts: dict = {}
        for cid in ids:
            for s in diags[cid].selected:
                counts[s.effect] = counts.get(s.effect, 0) + 1
        effects = sorted(counts, key=lambda n: (-counts[n], n))[:settings.max_effects]
        if not effects:
            continue
        k = min(len(ids), max_folds)
        folds = [ids[i::k] for i in range(k)]
        for f, test in enumerate(folds):
            train = [contexts[c] for c in ids if c not in test]
            tasks.append((train, [contexts[c] for c in test], effects, settings,
                          f"{source}/{team}", f))
    return tasks


TRANSFER_COLUMNS = ["facility", "fold", "context", "trained_on", "effects", "magnitudes",
                    "J_before", "J_after", "shrinkage"]
TREND_COLUMNS = ["facility", "effect", "driver", "windows", "rho", "p", "magnitude_min",
                 "magnitude_max"]


def transfer(contexts: dict[str, Context], rows: pd.DataFrame, diags: dict,
             settings: Settings = Settings(), *, max_folds: int = 2, n_jobs: int | None = None,
             progress: bool = True) -> pd.DataFrame:
    """Cross-window transfer (see module doc), one row per withheld window, with the shrinkage
    the window's own diagnosis reached beside it. Two folds by default: windows alternate
    between them in time, so each is judged on a fit to windows from across the season
    (measured: a three-window facility costs about 6 min in three folds, half that in two)."""
    tasks = transfer_tasks(contexts, rows, diags, settings, max_folds)
    out = [r for rs in parallel_map(_fold, [(t,) for t in tasks], n_jobs=n_jobs,
                                    desc="transfer folds", progress=progress) for r in rs]
    df = pd.DataFrame(out, columns=TRANSFER_COLUMNS)
    own = rows.set_index("context")["shrinkage"]
    df["own_shrinkage"] = df["context"].map(own)
    return df


TRANSFER_SUMMARY_COLUMNS = ["facility", "effects", "windows", "transfer_shrinkage_median",
                            "ci_low", "ci_high", "positive", "own_shrinkage_median"]


def transfer_summary(xfer: pd.DataFrame, *, level: float = 0.95) -> pd.DataFrame:
    """Per facility the median transfer shrinkage on its withheld windows with a bootstrap CI
    over them (:func:`median_ci`; none for fewer than three), how many are positive and the
    median of the windows' own shrinkage; the last row, ``season``, pools every withheld window
    of every facility."""
    if not len(xfer):
        return pd.DataFrame(columns=TRANSFER_SUMMARY_COLUMNS)
    out = []
    groups = [((f, e), g) for (f, e), g in xfer.groupby(["facility", "effects"], sort=True)]
    for (facility, effects), g in groups + [(("season", "each facility's own"), xfer)]:
        med, lo, hi = median_ci(g["shrinkage"], level=level)
        out.append({"facility": facility, "effects": effects, "windows": len(g),
                    "transfer_shrinkage_median": med, "ci_low": lo, "ci_high": hi,
                    "positive": int((g["shrinkage"] > 0).sum()),
                    "own_shrinkage_median": float(g["own_shrinkage"].median())})
    return pd.DataFrame(out, columns=TRANSFER_SUMMARY_COLUMNS)


def seasonal_trend(rows: pd.DataFrame, diags: dict, min_windows: int = 5) -> pd.DataFrame:
    """Per facility with at least ``min_windows`` reproduced windows and per effect selected
    there: Spearman ρ of the window's own fitted magnitude (its single-effect candidate fit)
    with the window's mean outdoor temperature and lamp hours per day."""
    recs = []
    ok = rows[rows["inputs"] == "reproduced"]
    for (source, team), g in ok.groupby(["source", "team"], sort=True):
        if len(g) < min_windows:
            continue
        effects = {s.effect for cid in g["context"] for s in diags[cid].selected}
        for n in sorted(effects):
            mags = [_magnitude(diags[cid], n) for cid in g["context"]]
            for driver in ("t_out_mean", "lamp_hours_per_day"):
                x = g[driver].to_numpy(float)
                rho, p = spearmanr(x, mags) if np.ptp(x) > 0 else (np.nan, np.nan)
                recs.append({"facility": f"{source}/{team}", "effect": n, "driver": driver,
                             "windows": len(g), "rho": float(rho), "p": float(p),
                             "magnitude_min": float(np.min(mags)),
                             "magnitude_max": float(np.max(mags))})
    return pd.DataFrame(recs, columns=TREND_COLUMNS)


def _magnitude(diag: Diagnosis, effect: str) -> float:
    """The window's own single-effect fit of ``effect`` (NaN where it was not a candidate)."""
    try:
        value = diag.candidate(effect).magnitude
    except KeyError:
        return np.nan
    return np.nan if value is None else float(value)


FACILITY_CHANNELS = ("t_air", "rh_air", "co2_air")
FACILITY_COLUMNS = ["source", "quantity", "channel", "windows", "gl_gym", "gl_gym_ci_low",
                    "gl_gym_ci_high", "grounded", "grounded_ci_low", "grounded_ci_high",
                    "after_effects", "after_effects_ci_low", "after_effects_ci_high"]


def median_ci(values, *, level: float = 0.95, seed: int = 0) -> tuple[float, float, float]:
    """The median of ``values`` (NaN dropped) with its percentile-bootstrap CI (9,999
    resamples, :func:`scipy.stats.bootstrap`); NaN CI for fewer than three values."""
    from scipy.stats import bootstrap

    x = np.asarray(values, float)
    x = x[np.isfinite(x)]
    if not len(x):
        return np.nan, np.nan, np.nan
    if len(x) < 3 or np.ptp(x) == 0:
        return float(np.median(x)), np.nan, np.nan
    ci = bootstrap((x,), np.median, confidence_level=level, n_resamples=9999,
                   method="percentile", random_state=np.random.default_rng(seed))
    return float(np.median(x)), float(ci.confidence_interval.low), \
        float(ci.confidence_interval.high)


def _per_window(rows: pd.DataFrame, diags: dict) -> pd.DataFrame:
    """Per window: held-out J and per channel bias (all hours) and held-out RMSE under gl-gym
    inputs, grounded inputs and after the selected effects."""
    recs = []
    for _, r in rows.iterrows():
        d = diags[r["context"]]
        base = d.inputs.get("baseline") or {}
        rec = {"source": r["source"], "context": r["context"],
               ("J", "all", "gl_gym"): base.get("heldout_J", np.nan),
               ("J", "all", "grounded"): d.heldout_J["before"],
               ("J", "all", "after_effects"): d.heldout_J["after"]}
        bias = {c["channel"]: c["bias"] for c in d.channels}
        rmse = {c["channel"]: c for c in d.shrinkage["channels"]}
        for ch in FACILITY_CHANNELS:
            rec[("bias", ch, "gl_gym")] = (base.get("bias") or {}).get(ch, np.nan)
            rec[("bias", ch, "grounded")] = bias.get(ch, np.nan)
            rec[("heldout_rmse", ch, "grounded")] = rmse.get(ch, {}).get("rmse_before", np.nan)
            rec[("heldout_rmse", ch, "after_effects")] = rmse.get(ch, {}).get("rmse_after",
                                                                              np.nan)
        recs.append(rec)
    return pd.DataFrame(recs)


def facility_table(rows: pd.DataFrame, diags: dict, *, level: float = 0.95) -> pd.DataFrame:
    """What each edition's gap is, window medians with bootstrap CIs (:func:`median_ci`): the
    held-out J, and per channel the bias (simulated − logged, all hours) and the held-out
    RMSE, under gl-gym inputs (the preprint's replay), under grounded inputs
    (:mod:`glaudit.data.grounding`) and after the selected effects. Windows whose heating is
    not logged are left out. ``quantity`` is ``J``, ``J_reduction`` (1 − J_after / J_gl-gym,
    in ``after_effects``), ``bias`` or ``heldout_rmse``."""
    ok = rows[rows["inputs"] == "reproduced"]
    per = _per_window(ok, diags)
    out = []
    for source, g in per.groupby("source", sort=True):
        order = (["J", "bias", "heldout_rmse"], ["all", *FACILITY_CHANNELS])
        keys = sorted({k[:2] for k in g.columns if isinstance(k, tuple)},
                      key=lambda k: (order[0].index(k[0]), order[1].index(k[1])))
        for quantity, channel in keys:
            rec = {"source": source, "quantity": quantity, "channel": channel,
                   "windows": len(g)}
            for col in ("gl_gym", "grounded", "after_effects"):
                vals = g.get((quantity, channel, col))
                m, lo, hi = median_ci(vals if vals is not None else [], level=level)
                rec.update({col: m, f"{col}_ci_low": lo, f"{col}_ci_high": hi})
            out.append(rec)
        reduction = 1.0 - g[("J", "all", "after_effects")] / g[("J", "all", "gl_gym")]
        m, lo, hi = median_ci(reduction, level=level)
        out.append({"source": source, "quantity": "J_reduction", "channel": "all",
                    "windows": len(g), "after_effects": m, "after_effects_ci_low": lo,
                    "after_effects_ci_high": hi})
    return pd.DataFrame(out, columns=FACILITY_COLUMNS)
