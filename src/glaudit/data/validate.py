"""Plausibility and units checks of a contract directory's context and of a scored trace.

Every reader of users' data calls these, and ``glaudit data validate DIR`` offers them
directly. A refusal is a :class:`~glaudit.errors.DataError` naming the file, the column, the
first offending row (the file's line number, the header being line 1) and the value, with a
hint where the values look like another unit (RH as a 0–1 fraction, temperatures in kelvin,
actuator positions as 0–1).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from glaudit.errors import DataError

#: Plausible ranges (inclusive) per column, in the contract's units.
RANGES = {
    "indoor": {"t_air": (-30.0, 60.0, "°C"), "rh_air": (0.0, 100.0, "%"),
               "co2_air": (0.0, 5000.0, "ppm")},
    "weather": {"radiation": (-5.0, 1500.0, "W m-2"), "t_out": (-50.0, 50.0, "°C"),
                "rh_out": (0.0, 100.0, "%"), "wind_speed": (0.0, 60.0, "m s-1"),
                "pyrgeo": (-500.0, 200.0, "W m-2"), "co2_out": (0.0, 5000.0, "ppm")},
    "actions": {"vent_lee": (0.0, 100.0, "% open"), "vent_wind": (0.0, 100.0, "% open"),
                "scr_energy": (0.0, 100.0, "% closed"),
                "scr_blackout": (0.0, 100.0, "% closed"), "lamp": (0.0, 100.0, "% on"),
                "co2_dos": (0.0, 0.1, "kg m-2 h-1"), "co2_sp": (0.0, 5000.0, "ppm"),
                "t_pipe": (-10.0, 110.0, "°C"), "t_heat_sp": (0.0, 45.0, "°C")},
}
KNOWN_CROPS = ("tomato", "cherry_tomato", "cucumber", "lettuce")
MIN_WINDOW_HOURS = 24    # valid hourly rows: two halves of at least 12 h each
PERCENT = {"rh_air", "rh_out", "vent_lee", "vent_wind", "scr_energy", "scr_blackout", "lamp"}
TEMPERATURE = {"t_air", "t_out", "t_pipe", "t_heat_sp"}


def _hint(column: str, values: np.ndarray) -> str:
    v = values[np.isfinite(values)]
    if not len(v):
        return ""
    if column in PERCENT and v.min() >= 0 and v.max() <= 1.0:
        return (" — every value lies in 0..1: this looks like a fraction; the contract wants "
                "percent (multiply by 100)")
    if column in TEMPERATURE and v.min() > 200:
        return " — this looks like kelvin; the contract wants °C (subtract 273.15)"
    return ""


def check_frame(df: pd.DataFrame, kind: str, path: str | Path) -> None:
    """Finite values inside :data:`RANGES` for every known column of a contract frame."""
    for col, (lo, hi, unit) in RANGES[kind].items():
        if col not in df:
            continue
        v = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
        inf = np.isinf(v)
        if inf.any():
            i = int(np.flatnonzero(inf)[0])
            raise DataError(path, "value is not finite", column=col, row=i + 2,
                            value=float(v[i]))
        bad = np.isfinite(v) & ((v < lo) | (v > hi))
        hint = _hint(col, v)
        if hint and col in ("rh_air", "rh_out") and np.nanmax(v) > 0:  # RH of 0..1 % is not air
            i = int(np.flatnonzero(np.isfinite(v))[0])
            raise DataError(path, f"implausible units{hint}", column=col, row=i + 2,
                            value=float(v[i]))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise DataError(path, f"{int(bad.sum())} value(s) outside the plausible range "
                                  f"{lo:g}..{hi:g} {unit}, first{hint}", column=col,
                            row=i + 2, value=float(v[i]))


def check_context(ctx, directory: str | Path) -> None:
    """Everything a replay and a split need, beyond what the readers check."""
    d = Path(directory)
    for kind, frame in (("weather", ctx.weather), ("actions", ctx.actions),
                        ("indoor", ctx.indoor)):
        check_frame(frame, kind, d / f"{kind}.csv")
    if ctx.crop not in KNOWN_CROPS:
        raise DataError(d / "context.json", "unknown crop", column="crop", value=ctx.crop)
    raw = ctx.meta.get("split_time")
    try:
        split = pd.Timestamp(raw)
    except (TypeError, ValueError):
        raise DataError(d / "context.json", "split_time is not a time (ISO 8601, e.g. "
                        "2019-12-17T12:00:00+01:00)", column="split_time", value=raw) from None
    t = pd.DatetimeIndex(ctx.indoor["time"])
    if (split.tzinfo is None) != (t.tz is None):
        raise DataError(d / "context.json", "split_time and indoor.csv times must both carry "
                        "a UTC offset or both not", column="split_time", value=raw)
    if not t[0] < split <= t[-1]:
        raise DataError(d / "context.json", f"split_time lies outside the window "
                        f"{t[0]} .. {t[-1]}", column="split_time", value=raw)
    valid = ctx.actions["valid"].to_numpy(bool) & ctx.indoor[["t_air", "rh_air", "co2_air"]] \
        .notna().all(axis=1).to_numpy()
    if valid.sum() < MIN_WINDOW_HOURS:
        raise DataError(d / "indoor.csv", f"window too short: {int(valid.sum())} valid hourly "
                        f"rows (at least {MIN_WINDOW_HOURS} are needed to split it into "
                        "scoring and validation halves)")
    for half, rows in (("scoring", t < split), ("validation", t >= split)):
        if valid[rows].sum() < MIN_WINDOW_HOURS // 2:
            raise DataError(d / "context.json", f"the {half} half before/after split_time has "
                            f"{int(valid[rows].sum())} valid hourly rows (at least "
                            f"{MIN_WINDOW_HOURS // 2} needed)", column="split_time", value=raw)
