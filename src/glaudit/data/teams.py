"""One team's logs on one clock: indoor climate + actuators, outside weather, daily resources.

A *source* is a dataset layout that yields contexts: ``agc1``, ``agc2``, ``agc3-exp1``,
``agc3-exp2`` and ``agc4``. :func:`team_data` hides the per-edition readers behind one shape.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from glaudit.data import readers
from glaudit.data.store import DataStore
from glaudit.errors import ConfigError

SOURCES = {
    "agc1": {"dataset": "agc1", "crop": "cucumber", "location": "Bleiswijk, NL (WUR)"},
    "agc2": {"dataset": "agc2", "crop": "cherry_tomato", "location": "Bleiswijk, NL (WUR)"},
    "agc3-exp1": {"dataset": "agc3", "crop": "lettuce", "location": "Bleiswijk, NL (WUR)"},
    "agc3-exp2": {"dataset": "agc3", "crop": "lettuce", "location": "Bleiswijk, NL (WUR)"},
    "agc4": {"dataset": "agc4", "crop": "tomato", "location": "Bleiswijk, NL (WUR)"},
}


@dataclass
class TeamData:
    """Logged frames of one team (all with a tz-aware ``time`` column, canonical names)."""

    source: str
    team: str
    crop: str
    indoor: pd.DataFrame
    weather: pd.DataFrame
    resources: pd.DataFrame | None = None
    notes: list[str] = field(default_factory=list)


def source_teams(store: DataStore, source: str) -> list[str]:
    """Teams of ``source`` whose indoor climate is present in the store."""
    if source not in SOURCES:
        raise ConfigError(f"unknown source {source!r}; known: {list(SOURCES)}")
    if source == "agc3-exp2":
        return [t for t in readers.AGC3_TEAMS
                if store.has(f"{readers.AGC3_EXP[2]}/{t}/climate_data.csv")]
    return readers.teams(store, SOURCES[source]["dataset"])


def _climate_paths(source: str) -> dict[str, str]:
    """Team -> registered path of its indoor-climate file (AGC4's layout is read elsewhere)."""
    table = {"agc1": ("agc1/{t}/Greenhouse_climate.csv", readers.AGC1_TEAMS),
             "agc2": ("agc2/{t}/GreenhouseClimate.csv", readers.AGC2_TEAMS),
             "agc3-exp1": (readers.AGC3_EXP[1] + "/{t}/GreenhouseClimate.csv", readers.AGC3_TEAMS),
             "agc3-exp2": (readers.AGC3_EXP[2] + "/{t}/climate_data.csv", readers.AGC3_TEAMS)}
    if source not in table:
        return {}
    pattern, names = table[source]
    return {t: pattern.format(t=t) for t in names}


def missing_teams(store: DataStore, source: str) -> list[tuple[str, str]]:
    """(team, file) of every team whose *required* (non-optional) registered climate file is
    absent from the store: such a team is left out of context lists, and callers must say so."""
    from glaudit.data.registry import raw_files  # local: registry imports teams

    files = raw_files()
    out = []
    for team, rel in _climate_paths(source).items():
        f = files.get(rel)
        if f is not None and not f.optional and not store.has(rel):
            out.append((team, rel))
    return out


def _merge(left: pd.DataFrame, right: pd.DataFrame, cols: list[str]) -> pd.DataFrame:
    cols = [c for c in cols if c in right.columns and c not in left.columns]
    out = left.merge(right[["time", *cols]], on="time", how="left")
    out.attrs = dict(left.attrs)
    out.attrs["units"] = {**left.attrs.get("units", {}),
                          **{c: right.attrs["units"].get(c, "") for c in cols}}
    return out


def team_data(store: DataStore, source: str, team: str) -> TeamData:
    """Indoor, weather and daily resources of one team, ready for summaries and replay."""
    if team not in source_teams(store, source):
        present = source_teams(store, source)
        hint = "" if present else (
            " (no AGC files there: run `glaudit fetch`, or point $GLAUDIT_AGC_MIRROR or "
            "--source at a local mirror)")
        raise ConfigError(f"team {team!r} has no indoor climate in {source} at {store.root}; "
                          f"present: {present}{hint}")
    crop = SOURCES[source]["crop"]
    notes: list[str] = []
    resources = None
    if source == "agc1":
        indoor = readers.agc1_climate(store, team)
        if store.has(f"agc1/{team}/vip.csv"):
            indoor = _merge(indoor, readers.agc1_vip(store, team), ["co2_vip", "t_heat_vip"])
        else:
            notes.append(f"agc1/{team}/vip.csv missing: no CO2 or heating setpoints")
        weather = readers.agc1_meteo(store)
        resources = readers.agc1_resources(store, team)
        notes.append("no 5-min CO2 dosing logged; daily ResourceCalculations.CO2_dosage only")
    elif source == "agc2":
        indoor = readers.agc2_climate(store, team)
        weather = readers.agc2_weather(store)
        resources = readers.agc2_resources(store, team)
    elif source == "agc3-exp1":
        indoor = _merge(readers.agc3_climate(store, team, 1), readers.agc3_controls(store, team),
                        ["co2_vip", "t_heat_vip"])
        weather = readers.agc3_weather(store, 1)
        notes.append("Koidra-processed; curtain columns documented as % opening")
    elif source == "agc3-exp2":
        indoor = readers.agc3_climate(store, team, 2)
        weather = readers.agc3_weather(store, 2)
        notes.append("15-min climate (Koala 5-min); weather irregular 5/10-min")
    else:
        indoor = readers.agc4_compartment(store, team)
        weather = readers.agc4_weather(store)
        notes.append("derived 10-min table; RH derived from humidity deficit")
    return TeamData(source, team, crop, indoor, weather, resources, notes)


def vent_percent(df: pd.DataFrame) -> pd.Series:
    """Mean opening of lee and wind vents in % (either alone when one is missing)."""
    cols = [c for c in ("vent_lee", "vent_wind") if c in df.columns]
    if not cols:
        return pd.Series(np.nan, index=df.index)
    return df[cols].mean(axis=1, skipna=True)


def lamp_percent(df: pd.DataFrame) -> pd.Series:
    """Lamp state in % on: HPS ``lamp_hps`` (0/100) or, for AGC4, lighting electricity > 0."""
    if "lamp_hps" in df.columns:
        return df["lamp_hps"].clip(0, 100)
    if "elec_lamp" in df.columns:
        return (df["elec_lamp"] > 1e-6).astype(float).where(df["elec_lamp"].notna()) * 100.0
    return pd.Series(np.nan, index=df.index)


def pipe_temperature(df: pd.DataFrame) -> pd.Series:
    """Heating pipe temperature in °C: the lower (rail) circuit, the grow pipe where that is
    hotter; a reading of 0 means the circuit is off (taken as no heating: air temperature)."""
    cols = [c for c in ("t_pipe_low", "t_pipe_grow") if c in df.columns]
    if not cols:
        return pd.Series(np.nan, index=df.index)
    p = df[cols].where(df[cols] > 0.5)
    t = p.max(axis=1, skipna=True)
    any_reading = df[cols].notna().any(axis=1)
    return t.fillna(df["t_air"]).where(any_reading)


def circuit_temperature(df: pd.DataFrame, column: str) -> pd.Series:
    """One heating circuit's temperature in °C (``t_pipe_low`` or ``t_pipe_grow``): a reading
    of 0 is the circuit off (air temperature), a missing reading stays missing."""
    if column not in df.columns:
        return pd.Series(np.nan, index=df.index)
    t = df[column]
    return t.where(t > 0.5, df["t_air"]).where(t.notna())


def co2_setpoint(df: pd.DataFrame) -> pd.Series:
    """Realised (else requested) CO2 setpoint in ppm, where logged."""
    for c in ("co2_vip", "co2_sp", "sp_co2"):
        if c in df.columns and df[c].notna().any() and df[c].median() > 100:
            return df[c]
    return pd.Series(np.nan, index=df.index)


def heating_setpoint(df: pd.DataFrame) -> pd.Series:
    """Realised (else requested) heating setpoint in °C, where logged."""
    for c in ("t_heat_vip", "t_heat_sp", "sp_heat"):
        if c in df.columns and df[c].notna().any():
            return df[c]
    return pd.Series(np.nan, index=df.index)


def on_weather_clock(td: TeamData, freq: str = "5min", limit: int = 3) -> pd.DataFrame:
    """Indoor and weather joined on a regular ``freq`` grid spanning the indoor log.

    Weather is interpolated in time over gaps of at most ``limit`` steps (the irregular AGC3
    exp. 2 weather); longer gaps stay NaN. Indoor values are not interpolated.
    """
    start, end = td.indoor["time"].min(), td.indoor["time"].max()
    grid = pd.date_range(start.floor(freq), end.ceil(freq), freq=freq)
    ind = td.indoor.set_index("time").sort_index()
    ind = ind[~ind.index.duplicated()]
    ind = ind.reindex(grid, method="nearest", tolerance=pd.Timedelta(freq) / 2)
    wx = td.weather.set_index("time").sort_index()
    wx = wx[~wx.index.duplicated()].drop(columns=[c for c in wx.columns if c in ind.columns],
                                          errors="ignore")
    wx_grid = wx.reindex(wx.index.union(grid)).interpolate(method="time", limit=limit,
                                                           limit_area="inside").reindex(grid)
    out = pd.concat([ind, wx_grid], axis=1)
    out.index.name = "time"
    return out.reset_index()
