"""Daily summaries per team: the inputs of the AGC-log component scores.

The day flag is radiation-derived, as in the simulator: outside global radiation > 50 W m-2.
Days are calendar days on each source's clock. Every column's unit is in ``attrs['units']``.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from glaudit.physics import DAY_RADIATION, vpd_kpa  # one definition for both sides
from glaudit.data.store import DataStore
from glaudit.data.teams import (TeamData, lamp_percent, on_weather_clock, pipe_temperature,
                                team_data, vent_percent)


UNITS = {
    "date": "calendar day", "coverage": "fraction of timesteps with t_air",
    "t_air_day": "°C", "t_air_night": "°C", "t_air_mean": "°C", "rh_mean": "%",
    "vpd_mean": "kPa (from daily mean T and RH)", "co2_mean": "ppm", "co2_day_mean": "ppm",
    "co2_dosing": "kg m-2 d-1", "vent_mean": "% open", "vent_day_mean": "% open",
    "screen_mean": "% (energy screen, file convention)", "screen_night_mean": "%",
    "screen_day_mean": "%", "lamp_hours": "h d-1", "pipe_excess": "°C (pipe − air, mean)",
    "heat_energy": "MJ m-2 d-1", "lamp_kwh": "kWh m-2 d-1 (lamp electricity where logged)",
    "radiation_sum": "MJ m-2 d-1",
    "radiation_day_mean": "W m-2", "day_hours": "h d-1", "t_out_mean": "°C",
}


def daily_summary(td: TeamData, freq: str | None = None) -> pd.DataFrame:
    """Daily summary of one team's logs (see :data:`UNITS`)."""
    freq = freq or _native_freq(td.indoor)
    g = on_weather_clock(td, freq)
    step_h = pd.Timedelta(freq) / pd.Timedelta("1h")
    g["date"] = g["time"].dt.tz_localize(None).dt.normalize()
    g["is_day"] = g["radiation"] > DAY_RADIATION
    g["vent"] = vent_percent(g)
    g["lamp"] = lamp_percent(g)
    g["pipe"] = pipe_temperature(g)
    g["pipe_excess"] = (g["pipe"] - g["t_air"]).clip(lower=0)
    if "co2_dos" in g:
        g["co2_kg"] = g["co2_dos"] * step_h  # kg m-2 per step
    day = g.where(g["is_day"])
    night = g.where(~g["is_day"] & g["radiation"].notna())
    by = g.groupby("date")
    out = pd.DataFrame({
        "coverage": by["t_air"].count() / (24.0 / step_h),
        "t_air_day": day.groupby(g["date"])["t_air"].mean(),
        "t_air_night": night.groupby(g["date"])["t_air"].mean(),
        "t_air_mean": by["t_air"].mean(), "rh_mean": by["rh_air"].mean(),
        "co2_mean": by["co2_air"].mean(),
        "co2_day_mean": day.groupby(g["date"])["co2_air"].mean(),
        "vent_mean": by["vent"].mean(), "vent_day_mean": day.groupby(g["date"])["vent"].mean(),
        "screen_mean": by["scr_energy"].mean() if "scr_energy" in g else np.nan,
        "screen_day_mean": day.groupby(g["date"])["scr_energy"].mean() if "scr_energy" in g
        else np.nan,
        "screen_night_mean": night.groupby(g["date"])["scr_energy"].mean() if "scr_energy" in g
        else np.nan,
        "lamp_hours": by["lamp"].sum(min_count=1) / 100.0 * step_h,
        "pipe_excess": by["pipe_excess"].mean(),
    }).join(_weather_columns(g, step_h))
    out["vpd_mean"] = vpd_kpa(out["t_air_mean"], out["rh_mean"])
    out["co2_dosing"] = (by["co2_kg"].sum(min_count=1) if "co2_kg" in g else np.nan)
    if td.resources is not None:
        _resource_columns(out, td.resources.set_index("date"))
    return _finish(out, td.source, td.team)


def resources_summary(source: str, team: str, resources: pd.DataFrame,
                      weather: pd.DataFrame) -> pd.DataFrame:
    """Daily summary of a team that has a daily resource table but no climate log (AGC2's
    five non-Reference teams here): one row per resource day with the weather and resource
    columns of :data:`UNITS`, the climate columns NaN and ``coverage`` 0."""
    w = weather.dropna(subset=["radiation"]).copy()
    step_h = w["time"].diff().median() / pd.Timedelta("1h")
    w["date"] = w["time"].dt.tz_localize(None).dt.normalize()
    res = resources.set_index("date")
    out = pd.DataFrame(index=res.index).join(_weather_columns(w, step_h), how="left")
    out["coverage"] = 0.0
    _resource_columns(out, res)
    return _finish(out, source, team)


def _weather_columns(g: pd.DataFrame, step_h: float) -> pd.DataFrame:
    """The daily outside-weather columns of :data:`UNITS` from a frame with ``date``,
    ``radiation`` (W m-2) and ``t_out`` (°C) at a step of ``step_h`` hours."""
    is_day = g["radiation"] > DAY_RADIATION
    by = g.groupby("date")
    return pd.DataFrame({
        "radiation_sum": by["radiation"].sum(min_count=1) * step_h * 3600 / 1e6,
        "radiation_day_mean": g["radiation"].where(is_day).groupby(g["date"]).mean(),
        "day_hours": is_day.groupby(g["date"]).sum() * step_h,
        "t_out_mean": by["t_out"].mean()})


def _resource_columns(out: pd.DataFrame, res: pd.DataFrame) -> None:
    """Fill CO2 dosing (AGC1), heat energy and lamp electricity from a daily resource table
    indexed by date, where it has them (a column it lacks is left for :func:`_finish`, NaN)."""
    if "co2_dosage" in res:  # AGC1 daily resource calculations
        out["co2_dosing"] = res["co2_dosage"].reindex(out.index)
    if "heat_energy" in res:
        out["heat_energy"] = res["heat_energy"].reindex(out.index)
    if "heat_cons" in res:
        out["heat_energy"] = res["heat_cons"].reindex(out.index)
    if "elec_lamp" in res:  # AGC1
        out["lamp_kwh"] = res["elec_lamp"].reindex(out.index)
    if "elec_high" in res:  # AGC2: electricity is (almost all) lamp use
        out["lamp_kwh"] = (res["elec_high"] + res["elec_low"]).reindex(out.index)


def _finish(out: pd.DataFrame, source: str, team: str) -> pd.DataFrame:
    out = out.reset_index().rename(columns={"index": "date"})
    for k in UNITS:
        if k not in out.columns:
            out[k] = np.nan
    out.insert(0, "team", team)
    out.insert(0, "source", source)
    out = out[["source", "team", *UNITS.keys()]]
    out.attrs["units"] = UNITS
    return out


def _native_freq(indoor: pd.DataFrame) -> str:
    step = indoor["time"].diff().median()
    minutes = max(5, int(round(step / pd.Timedelta("1min") / 5.0)) * 5)
    return f"{minutes}min"


def team_daily(store: DataStore, source: str, team: str) -> pd.DataFrame:
    """Daily summary of one team read from the store."""
    return daily_summary(team_data(store, source, team))
