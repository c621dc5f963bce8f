"""Plausibility and units checks of a contract directory's context and of a scored trace.

Every reader of users' data calls these, and ``glaudit data validate DIR`` offers them
directly. What they pass, the replay (``diagnose``, ``twin``) can run on; what they refuse is a
:class:`~glaudit.errors.DataError` naming the file, the column, the first offending row (the
file's line number, the header being line 1) and the value, with a hint where the values look
like another unit. Checked beyond the plausible ranges (:data:`RANGES`):

* the row period: weather on the replay's 5-minute grid, actions and indoor hourly, every step
  the same (a missing row is a hole in time, not a missing value: write it as an empty row);
* holes: at most :data:`MAX_WEATHER_HOLE` of required weather missing in a row; no column that
  is required, or an action the context does not declare unlogged, without a single value;
* units by their signature: percent columns written as 0–1 fractions (RH alone, vents,
  screens and the lamp each as a group), CO2 in percent or as a fraction, temperatures in
  kelvin or °F (an outdoor temperature read in °F on a cold window lies above the heated
  greenhouse's all night), radiation in J cm⁻² per step where W m⁻² is expected (a window
  whose brightest step is darker than an overcast winter noon) or with an offset (a day
  without night), CO2 dosing in kg ha⁻¹ h⁻¹;
* the crop, and ``split_time`` (an ISO 8601 text inside the window, leaving each half enough
  valid hours).
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from glaudit.data import csvio
from glaudit.data.csvio import line_of, text_to_time
from glaudit.errors import DataError

#: Plausible ranges (inclusive) per column, in the contract's units: the one table of them. A
#: contract file with a value outside is refused; in the raw AGC files the readers set values
#: outside to NaN (sensor faults: -499 ppm CO2, -1 °C air in a heated greenhouse) for the
#: columns of :data:`SCREENED`, and count them (``tables/data_repairs.csv``).
RANGES = {
    "indoor": {"t_air": (0.0, 50.0, "°C"), "rh_air": (0.0, 100.0, "%"),
               "co2_air": (150.0, 5000.0, "ppm")},
    "weather": {"radiation": (-5.0, 1500.0, "W m-2"), "t_out": (-50.0, 50.0, "°C"),
                "rh_out": (0.0, 100.0, "%"), "wind_speed": (0.0, 60.0, "m s-1"),
                "pyrgeo": (-250.0, 100.0, "W m-2"), "co2_out": (0.0, 5000.0, "ppm")},
    "actions": {"vent_lee": (0.0, 100.0, "% open"), "vent_wind": (0.0, 100.0, "% open"),
                "scr_energy": (0.0, 100.0, "% closed"),
                "scr_blackout": (0.0, 100.0, "% closed"), "lamp": (0.0, 100.0, "% on"),
                "co2_dos": (0.0, 0.1, "kg m-2 h-1"), "co2_sp": (0.0, 5000.0, "ppm"),
                "t_pipe": (-10.0, 110.0, "°C"), "t_heat_sp": (0.0, 45.0, "°C"),
                "t_pipe_low": (-10.0, 110.0, "°C"), "t_pipe_grow": (-10.0, 110.0, "°C")},
}
#: The raw AGC columns the readers screen against :data:`RANGES`.
SCREENED = ("t_air", "rh_air", "co2_air", "t_out", "rh_out", "radiation")
SCREEN_LIMITS = {c: r[:2] for ranges in RANGES.values() for c, r in ranges.items()
                 if c in SCREENED}
KNOWN_CROPS = ("tomato", "cherry_tomato", "cucumber", "lettuce")
MIN_WINDOW_HOURS = 24    # valid hourly rows: two halves of at least 12 h each
PERCENT = {"rh_air", "rh_out", "vent_lee", "vent_wind", "scr_energy", "scr_blackout", "lamp"}
TEMPERATURE = {"t_air", "t_out", "t_pipe", "t_heat_sp", "t_pipe_low", "t_pipe_grow"}
#: Percent columns judged together for the 0–1 fraction signature: a group whose largest value
#: over the window is above 0 and at most 1 was written as fractions. (Alone, a blackout screen
#: or a leeward vent barely used over three days can stay below 1 %: 144 and 10 of the 2822 AGC
#: candidate windows do; no AGC window has all its vents, all its screens or its lamp so.)
FRACTION_GROUPS = (("rh_air",), ("rh_out",), ("vent_lee", "vent_wind"),
                   ("scr_energy", "scr_blackout"), ("lamp",))
#: The step of each contract file's rows: the replay integrates weather on a 5-minute grid and
#: compares hourly means with hourly indoor rows.
ROW_STEP = {"weather": pd.Timedelta("5min"), "actions": pd.Timedelta("1h"),
            "indoor": pd.Timedelta("1h")}
#: The longest run of missing required weather (radiation, t_out, rh_out) the replay
#: interpolates over. The AGC3 second-experiment logs have a 10.75-h hole in their first window.
MAX_WEATHER_HOLE = pd.Timedelta("11h")
#: The brightest global radiation of a window of at least a day, below which the values are not
#: W m-2 of daylight (the darkest AGC window peaks at 70 W m-2; J cm-2 per 5-min step peaks
#: near 27 on a clear summer noon).
MIN_DAYLIGHT_PEAK = 30.0  # W m-2
#: The darkest global radiation of a window of at least a day, above which it has no night
#: (every AGC window reaches 0; a pyranometer's night offset is a few W m-2).
MAX_NIGHT_RADIATION = 20.0  # W m-2
#: Median (outdoor − indoor) temperature over dark hours above which t_out is not °C of the
#: outside of a greenhouse (AGC windows: at most −0.6 °C).
MAX_NIGHT_EXCESS = 3.0  # °C
#: Median CO2 below which the values are percent by volume or a fraction, not ppm (outdoor air
#: holds about 420 ppm; the lowest AGC window median is 398 ppm).
MIN_CO2_MEDIAN = 100.0  # ppm


def _hint(column: str, values: np.ndarray) -> str:
    v = values[np.isfinite(values)]
    if not len(v):
        return ""
    if column in PERCENT and v.min() >= 0 and v.max() <= 1.0:
        return (" — every value lies in 0..1: this looks like a fraction; the contract wants "
                "percent (multiply by 100)")
    if column in TEMPERATURE and v.min() > 200:
        return " — this looks like kelvin; the contract wants °C (subtract 273.15)"
    if column in TEMPERATURE and v.min() > -5 and v.max() < 140 and np.mean(v > 50) >= 0.05:
        return " — this looks like °F; the contract wants °C ((°F − 32) / 1.8)"
    if column == "co2_dos" and v.max() > 0.1:
        return (" — this looks like kg ha-1 h-1 or g m-2 h-1; the contract wants kg m-2 h-1 "
                "(divide by 10000 or by 1000)")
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
            raise DataError(path, "value is not finite", column=col, row=line_of(df, i),
                            value=float(v[i]))
        bad = np.isfinite(v) & ((v < lo) | (v > hi))
        hint = _hint(col, v)
        if hint and col in ("rh_air", "rh_out") and np.nanmax(v) > 0:  # RH of 0..1 % is not air
            i = int(np.flatnonzero(np.isfinite(v))[0])
            raise DataError(path, f"implausible units{hint}", column=col, row=line_of(df, i),
                            value=float(v[i]))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise DataError(path, f"{int(bad.sum())} value(s) outside the plausible range "
                                  f"{lo:g}..{hi:g} {unit}, first{hint}", column=col,
                            row=line_of(df, i), value=float(v[i]))


def check_rows(df: pd.DataFrame, kind: str, path: str | Path) -> None:
    """Every step between rows is :data:`ROW_STEP` of the file's kind."""
    step = ROW_STEP[kind]
    t = pd.DatetimeIndex(df["time"])
    if len(t) < 2:
        raise DataError(path, f"has {len(t)} data row(s); a window needs rows every "
                              f"{_span(step)}")
    steps = t[1:] - t[:-1]
    off = np.flatnonzero(steps != step)
    if len(off):
        i = int(off[0])
        usual = pd.Series(steps).mode().iloc[0]
        what = (f"rows are {_span(usual)} apart" if usual != step else
                f"a step of {_span(steps[i])} between {t[i]} and {t[i + 1]}")
        raise DataError(path, f"{what}, but {kind} rows must be exactly {_span(step)} apart "
                              f"({len(off)} step(s) differ; the first is between line "
                              f"{line_of(df, i)} and line {line_of(df, i + 1)}); "
                        + ("resample to a 5-minute grid" if kind == "weather" else
                           "give hourly means, one row per hour, a missing hour as an empty row"),
                        column="time", row=line_of(df, i + 1))


def _span(td: pd.Timedelta) -> str:
    minutes = td.total_seconds() / 60
    return f"{round(minutes / 60, 2):g} h" if minutes >= 60 else f"{minutes:g} min"


def check_filled(ctx, directory: Path) -> None:
    """No column that must carry data is empty throughout; required weather has no hole longer
    than :data:`MAX_WEATHER_HOLE`."""
    # local: contract imports validate
    from glaudit.data.contract import ACTIONS, REQUIRED_WEATHER, TARGETS

    for kind, frame, required in (("weather", ctx.weather, REQUIRED_WEATHER),
                                  ("indoor", ctx.indoor, tuple(TARGETS))):
        for c in required:
            if frame[c].isna().all():
                raise DataError(directory / f"{kind}.csv", "required column has no value at all",
                                column=c)
    declared = set(ctx.meta.get("unlogged_actions") or [])
    logged = [c for c in ACTIONS if c in ctx.actions and ctx.actions[c].notna().any()]
    if not logged:
        raise DataError(directory / "actions.csv", "no action column holds a value: the replay "
                        f"needs at least one logged action of {list(ACTIONS)}")
    for c in ACTIONS:
        if c in ctx.actions and c not in logged and c not in declared:
            raise DataError(directory / "actions.csv", "column has no value at all; drop it, or "
                            "list it in context.json's unlogged_actions", column=c)
    step = ROW_STEP["weather"]
    for c in REQUIRED_WEATHER:
        for start, n in csvio.nan_stretches(ctx.weather[c].isna()):
            if n * step > MAX_WEATHER_HOLE:
                t0 = ctx.weather["time"].iloc[start]
                raise DataError(directory / "weather.csv", f"{_span(n * step)} missing in a row "
                                f"from {t0} (at most {_span(MAX_WEATHER_HOLE)} is interpolated)",
                                column=c, row=line_of(ctx.weather, start))


def check_signatures(ctx, directory: Path) -> None:
    """Units recognised by their signature over the whole window (see the module doc)."""
    for kind, frame in (("weather", ctx.weather), ("actions", ctx.actions),
                        ("indoor", ctx.indoor)):
        path = directory / f"{kind}.csv"
        for group in FRACTION_GROUPS:
            cols = [c for c in group if c in frame and frame[c].notna().any()]
            if not cols:
                continue
            # RH is never low for long: its median decides (one row left in % cannot hide
            # the rest); a group of actuators, its largest value
            alone = group[0].startswith("rh_")
            top = float(frame[cols[0]].median()) if alone else \
                max(float(frame[c].max()) for c in cols)
            if 0 < top <= 1:
                c = max(cols, key=lambda c: float(frame[c].max()))
                i = int(np.nanargmax(frame[c].to_numpy(float)))
                what = "median" if alone else "largest value"
                raise DataError(path, f"implausible units — the {what} over the window is "
                                f"{top:g}: this looks like a 0..1 fraction; the contract wants "
                                f"percent (multiply {' and '.join(cols)} by 100)", column=c,
                                row=line_of(frame, i), value=top)
        for c in ("co2_air", "co2_out", "co2_sp"):
            if c in frame:
                check_co2_ppm(frame, c, path)
    w = ctx.weather
    span = w["time"].iloc[-1] - w["time"].iloc[0]
    peak = float(w["radiation"].max())
    if span >= pd.Timedelta("24h") and peak < MIN_DAYLIGHT_PEAK:
        raise DataError(directory / "weather.csv", f"the brightest radiation of a {_span(span)} "
                        f"window is {peak:g} W m-2, darker than any daylight noon: this looks like "
                        "J cm-2 per step (W m-2 = J cm-2 × 10000 / step in s) or a sensor that "
                        "logged nothing", column="radiation",
                        row=line_of(w, int(np.nanargmax(w["radiation"].to_numpy(float)))),
                        value=peak)
    rad = w.set_index("time")["radiation"]
    for day, values in rad.groupby(rad.index.normalize()):
        if values.notna().sum() * ROW_STEP["weather"] < pd.Timedelta("20h"):
            continue  # a day only partly in the window, or with long holes: no night to expect
        darkest = float(values.min())
        if darkest > MAX_NIGHT_RADIATION:
            i = int(np.flatnonzero((w["time"] == values.idxmin()).to_numpy())[0])
            raise DataError(directory / "weather.csv", f"the darkest radiation of "
                            f"{day.date()} is {darkest:g} W m-2: a day without night; is it "
                            "global radiation in W m-2, with no offset added?",
                            column="radiation", row=line_of(w, i), value=darkest)
    if "pyrgeo" in w and w["pyrgeo"].notna().any() and w["pyrgeo"].median() > 10:
        raise DataError(directory / "weather.csv", f"net long-wave radiation has a median of "
                        f"{w['pyrgeo'].median():g} W m-2: outdoors the sky takes more long-wave "
                        "than it gives (the net is negative); is the sign flipped?",
                        column="pyrgeo", value=float(w["pyrgeo"].median()))
    hourly = w.set_index("time")[["radiation", "t_out"]].resample("1h").mean()
    joined = ctx.indoor.set_index("time")[["t_air"]].join(hourly, how="inner")
    dark = joined[joined["radiation"] < 5].dropna()
    if len(dark) >= 6:
        excess = float((dark["t_out"] - dark["t_air"]).median())
        if excess > MAX_NIGHT_EXCESS:
            raise DataError(directory / "weather.csv", f"outdoors reads a median {excess:.1f} °C "
                            "warmer than the greenhouse over the dark hours: this looks like °F "
                            "(the contract wants °C: (°F − 32) / 1.8), or t_out and t_air swapped",
                            column="t_out", value=float(dark["t_out"].median()))


def check_co2_ppm(frame: pd.DataFrame, column: str, path: str | Path) -> None:
    """Refuse a CO2 column whose median lies below :data:`MIN_CO2_MEDIAN`: percent by volume
    or a fraction, not ppm."""
    v = frame[column]
    if v.notna().any() and v.median() < MIN_CO2_MEDIAN:
        i = int(v.notna().to_numpy().argmax())
        raise DataError(path, f"implausible units — the median is {v.median():g}, below any "
                        "air's CO2 in ppm: this looks like percent by volume (multiply by "
                        "10000) or a fraction (by 1e6)", column=column, row=line_of(frame, i),
                        value=float(v.iloc[i]))


def check_context(ctx, directory: str | Path) -> None:
    """Everything a replay and a split need, beyond what the readers check."""
    d = Path(directory)
    for kind, frame in (("weather", ctx.weather), ("actions", ctx.actions),
                        ("indoor", ctx.indoor)):
        check_frame(frame, kind, d / f"{kind}.csv")
        check_rows(frame, kind, d / f"{kind}.csv")
    if not isinstance(ctx.crop, str) or ctx.crop not in KNOWN_CROPS:
        raise DataError(d / "context.json", f"unknown crop; known: {', '.join(KNOWN_CROPS)}",
                        column="crop", value=ctx.crop)
    check_filled(ctx, d)
    valid = ctx.actions["valid"].to_numpy(bool) & ctx.indoor[["t_air", "rh_air", "co2_air"]] \
        .notna().all(axis=1).to_numpy()
    if valid.sum() < MIN_WINDOW_HOURS:
        raise DataError(d / "indoor.csv", f"window too short: {int(valid.sum())} valid hourly "
                        f"rows (at least {MIN_WINDOW_HOURS} are needed to split it into "
                        "scoring and validation halves)")
    check_signatures(ctx, d)
    raw = ctx.meta.get("split_time")
    split = parse_split_time(raw, d / "context.json")
    t = pd.DatetimeIndex(ctx.indoor["time"])
    if not t[0] < split <= t[-1]:
        raise DataError(d / "context.json", f"split_time lies outside the window "
                        f"{t[0]} .. {t[-1]}", column="split_time", value=raw)
    for half, rows in (("scoring", t < split), ("validation", t >= split)):
        if valid[rows].sum() < MIN_WINDOW_HOURS // 2:
            raise DataError(d / "context.json", f"the {half} half before/after split_time has "
                            f"{int(valid[rows].sum())} valid hourly rows (at least "
                            f"{MIN_WINDOW_HOURS // 2} needed)", column="split_time", value=raw)


def parse_split_time(raw, path: Path) -> pd.Timestamp:
    """``split_time`` as a timestamp: an ISO 8601 text (refused, naming the value, otherwise)."""
    from glaudit.data.contract import ISO_TIME  # local: a cycle

    if not isinstance(raw, str) or not re.match(ISO_TIME, raw.strip()):
        kind = "a text" if isinstance(raw, str) else f"a JSON {type(raw).__name__}"
        raise DataError(path, f"split_time is not a time: it must be an ISO 8601 text such as "
                        f"\"2019-12-17T12:00:00+01:00\" (got {kind})", column="split_time",
                        value=raw)
    return text_to_time(pd.Series([raw]), path, "split_time").iloc[0]
