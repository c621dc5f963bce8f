"""Component comparability: the seven components on default GreenLight, the calibrated
candidate and the real logs, at matched scales.

All three sides of a context are scored with :func:`glaudit.components.score_frame` on hourly
rows of the whole window: the same logged weather, the same logged controls mapped to GreenLight
(`replay.control_inputs`, hourly means), and each side's own indoor states. The boiler control,
which no AGC log records, is the same heating proxy on every side: clip((T_pipe − T_air) /
30 °C, 0, 1), from the side's own pipe and air temperatures.

Scales: *timestep* — the distribution of hourly scores; *daily sum* — the distribution of
per-day sums of hourly scores. Distances are Wasserstein-1
(:func:`glaudit.stats.wasserstein`) between the log and each simulator side. ``aggregation_artifact`` shows what matching corrects: simulator
scores summed per day at the simulator's 15-min resolution (96 values) against the one daily
AGC-log proxy per day (:func:`components.score_daily`).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from glaudit import components as C
from glaudit import greenlight as GL
from glaudit import preprint
from glaudit import replay as R
from glaudit.data.contract import Context
from glaudit.gates import GUARD_C
from glaudit.stats import wasserstein as wasserstein_distance

PIPE_SPAN = 30.0  # °C of pipe excess for a fully open boiler valve (heating proxy)


def _crop(ctx: Context) -> str:
    return C.scoring_crop(ctx.crop)


def side_frame(ctx: Context, states: pd.DataFrame, t_pipe: pd.Series) -> pd.DataFrame:
    """Hourly component inputs of one side: its states, the logged weather and controls."""
    p = GL.parameter_vector()
    u = R.control_inputs(ctx, p)
    u["radiation"] = ctx.weather.set_index("time")["radiation"].reindex(u.index).to_numpy()
    u["t_out"] = ctx.weather.set_index("time")["t_out"].reindex(u.index).to_numpy()
    h = u.resample("1h", label="left", closed="left").mean().reindex(
        pd.DatetimeIndex(ctx.indoor["time"]))
    f = pd.DataFrame({"time": ctx.indoor["time"].reset_index(drop=True),
                      "t_air": states["t_air"].to_numpy(), "rh_air": states["rh_air"].to_numpy(),
                      "co2_air": states["co2_air"].to_numpy(),
                      "radiation": h["radiation"].to_numpy(), "t_out": h["t_out"].to_numpy(),
                      "co2": h["co2"].to_numpy(), "thscr": h["thscr"].to_numpy(),
                      "vent": h["vent"].to_numpy(), "lamp": h["lamp"].to_numpy(),
                      "blscr": h["blscr"].to_numpy()})
    f["boil"] = np.clip((np.asarray(t_pipe, float) - f["t_air"]) / PIPE_SPAN, 0, 1)
    return f.dropna()


def scores(ctx: Context, candidate: dict | None) -> dict[str, pd.DataFrame]:
    """Hourly component scores of the log, default and candidate sides (``time`` + names)."""
    out = {}
    # no logged pipe temperature (AGC3 exp. 2 without Koala): no heating evidence, proxy 0
    log_pipe = ctx.actions["t_pipe"].fillna(ctx.indoor["t_air"]) if "t_pipe" in ctx.actions \
        else ctx.indoor["t_air"]
    sides = {"log": (ctx.indoor, log_pipe)}
    for name, ov in (("default", None), ("candidate", candidate)):
        res = R.replay(ctx, ov)
        if not res.ok:
            continue
        sides[name] = (res.hourly, res.hourly["t_pipe"])
    for name, (states, pipe) in sides.items():
        f = side_frame(ctx, states.reset_index(drop=True), pd.Series(np.asarray(pipe, float)))
        s = C.score_frame(f, _crop(ctx))
        s.insert(0, "time", f["time"])  # aligned on the index: keeps the time zone
        out[name] = s
    return out


def distances(ctx: Context, candidate: dict | None) -> pd.DataFrame:
    """W1 per (component, scale) between the log and each simulator side of one context."""
    sc = scores(ctx, candidate)
    rows = []
    if "default" not in sc or "candidate" not in sc or any(len(v) == 0 for v in sc.values()):
        return pd.DataFrame(rows)  # a side failed or has no complete hourly row
    day = {k: v.assign(date=v["time"].dt.floor("D")).groupby("date")[list(C.NAMES)].sum()
           for k, v in sc.items()}
    for comp in C.NAMES:
        for scale, data in (("timestep", sc), ("daily_sum", day)):
            w = {k: wasserstein_distance(data["log"][comp], data[k][comp])
                 for k in ("default", "candidate")}
            rows.append({"context": ctx.id, "component": comp, "scale": scale,
                         "w1_default": w["default"], "w1_candidate": w["candidate"],
                         "improved": w["candidate"] < w["default"]})
    return pd.DataFrame(rows)


def aggregation_artifact(ctx: Context, daily_log: pd.DataFrame) -> pd.DataFrame:
    """Per day of the window: simulator scores summed over 96 quarter-hours (hourly scores × 4,
    as a 15-min simulator would sum them), the matched daily mean, and the AGC-log daily proxy."""
    sc = scores(ctx, None)
    if "default" not in sc:
        return pd.DataFrame()
    d = sc["default"].assign(date=sc["default"]["time"].dt.tz_localize(None).dt.normalize())
    summed = d.groupby("date")[list(C.NAMES)].sum() * 4
    matched = d.groupby("date")[list(C.NAMES)].mean()
    dl = daily_log.set_index("date")
    proxy = C.score_daily(dl, _crop(ctx)).set_index(dl.index)
    rows = []
    for date in summed.index:
        if date not in proxy.index:
            continue
        for comp in C.NAMES:
            rows.append({"context": ctx.id, "date": date, "component": comp,
                         "sim_summed_96": summed.loc[date, comp],
                         "sim_daily_mean": matched.loc[date, comp],
                         "log_daily_proxy": proxy.loc[date, comp]})
    return pd.DataFrame(rows)


def original_w1(agg: pd.DataFrame) -> pd.DataFrame:
    """``S6``: per component, W1 between the AGC-log daily proxies and the simulator's daily
    scores summed over 96 quarter-hours (the preprint's *original*, aggregation-contaminated
    comparison) and the same with the simulator's matched daily mean, pooled over the days of
    every context in ``agg`` (:func:`aggregation_artifact` frames)."""
    rows = []
    for comp in C.NAMES:
        g = agg[agg["component"] == comp]
        rows.append({"component": C.component(comp).title, "days": int(len(g)),
                     "original_w1": wasserstein_distance(g["log_daily_proxy"], g["sim_summed_96"]),
                     "matched_w1": wasserstein_distance(g["log_daily_proxy"], g["sim_daily_mean"])})
    return pd.DataFrame(rows)


def calibration_first_gates(gates: pd.DataFrame, dist: pd.DataFrame, gate) -> pd.DataFrame:
    """``S7`` with the preprint's rows: state rollout, temperature guard, E1 timestep and daily
    W1, E1 row support, and the gate they make. ``gates`` is
    :func:`glaudit.calibrate.gates_table` (without its mean row), ``dist`` the per-context
    W1 rows of :func:`distances`, ``gate`` a :class:`glaudit.gates.GateResult`."""
    from glaudit.gates import window_of

    by_window = gates.assign(window=gates["context"].map(window_of),
                             worse_T=gates["candidate_T_rmse"] - gates["default_T_rmse"])
    n = by_window["window"].nunique()
    worse = int((by_window.groupby("window")["worse_T"].max() > GUARD_C).sum())
    w1 = dist.groupby("scale")[["w1_default", "w1_candidate"]].mean()
    informative = ~((dist["w1_default"] == 0) & (dist["w1_candidate"] == 0))
    imp, n_inf = int(dist.loc[informative, "improved"].sum()), int(informative.sum())
    pw = preprint.WASSERSTEIN
    pi, pn = preprint.S7_ROLLOUT_IMPROVED
    pg, pgn = preprint.S7_GUARD_DEGRADED
    rows = [
        ("C4b state rollout", "paired validation objective (J) improves on most windows",
         f"{gate.improved}/{gate.windows} windows improve", gate.improved * 2 > gate.windows,
         f"{pi}/{pn} rows improve"),
        ("C4b temperature guard", f"validation Tair RMSE degrades by > {GUARD_C:g} °C",
         f"{worse}/{n} windows degrade", worse == 0, f"{pg}/{pgn} rows degrade"),
        ("E1 timestep components", "mean real-log-simulator W1, default -> candidate",
         f"{w1.loc['timestep', 'w1_default']:.5f} -> {w1.loc['timestep', 'w1_candidate']:.5f}",
         bool(w1.loc["timestep", "w1_candidate"] < w1.loc["timestep", "w1_default"]),
         f"{pw['timestep'][0]:.5f} -> {pw['timestep'][1]:.5f}"),
        ("E1 daily components", "mean real-log-simulator W1 of daily sums, default -> candidate",
         f"{w1.loc['daily_sum', 'w1_default']:.5f} -> {w1.loc['daily_sum', 'w1_candidate']:.5f}",
         bool(w1.loc["daily_sum", "w1_candidate"] < w1.loc["daily_sum", "w1_default"]),
         f"{pw['daily_sum'][0]:.5f} -> {pw['daily_sum'][1]:.5f}"),
        ("E1 row support", "(context, component, scale) rows improved, of rows not zero vs zero",
         f"{imp}/{n_inf} rows improve", imp * 2 > n_inf,
         f"{pw['rows_improved'][0]}/{pw['rows_improved'][1]} rows improve (its own rows)"),
        ("calibration-first gate", "state rollout and temperature guard both pass",
         gate.reason, gate.passed, "passed"),
    ]
    return pd.DataFrame(rows, columns=["gate", "criterion", "ours", "passed", "preprint"])
