"""Facility facts of the AGC compartments, each with its source (``glaudit facilities``).

Two kinds of fact, one table:

* **documented** — areas, lamp types and their documented power and PAR, heating circuits, the
  datasets' own heating-energy coefficients: data, in ``data/facilities.csv`` (one row per
  source × team × fact; team ``*`` is every compartment of the source, a named team overrides
  it), each value with the document and page it comes from;
* **derived from the logs** — computed here from the raw files, never fitted to the climate
  the replay is judged on:

  - ``lamp_power`` (W m-2): the team's daily lamp electricity (kWh m-2 d-1) over the hours
    with a lamp on that day (5-min lamp status), median over the days with at least
    :data:`MIN_LAMP_HOURS` lamp hours, with the interquartile range and the day count. Where
    the logs allow it, the logs win over the documentation and the note says how far apart
    they are.
  - ``heating_energy_ratio`` (-): the team's daily logged heating energy over the datasets'
    own formula, HeatPipe = 2.1 (t_rail − t_air) + 0.62 (t_grow − t_air) W m-2 over the steps
    a circuit is on (a reading of 0 is a circuit off), median over days with at least
    :data:`MIN_HEAT_MJ` of formula heat: 1 where the resource table is that formula, and the
    check of which unit a heating column is in.
  - ``logged_inputs``: the contract's action columns with at least one value in the team's
    logs, and whether a grow-pipe temperature is logged.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from glaudit import paths
from glaudit.data.contract import replay_tables
from glaudit.data.store import DataStore
from glaudit.data.teams import SOURCES, lamp_percent, source_teams, team_data
from glaudit.errors import DataError

DOCUMENTED = paths.ROOT / "data" / "facilities.csv"
COLUMNS = ["source", "team", "fact", "value", "unit", "basis", "spread", "days",
           "source_of_value", "note"]
MIN_LAMP_HOURS = 1.0     # h: days with fewer lamp hours are left out of lamp_power
MIN_HEAT_MJ = 0.1        # MJ m-2 d-1 of formula heat: days with less are left out of the ratio
#: The pipe columns of the datasets' heating formula and the documented facts that give their
#: coefficients (W m-2 K-1; agc2/ReadMe.pdf, Resources Heat_cons, in data/facilities.csv).
HEAT_FORMULA = {"t_pipe_low": "heat_rail_coefficient", "t_pipe_grow": "heat_grow_coefficient"}
DISAGREE = 0.10          # logs and documentation this far apart (relative): the note says so


def documented(path: Path = DOCUMENTED) -> pd.DataFrame:
    """The documented facts, one row per source × team × fact (team ``*``: every team)."""
    try:
        df = pd.read_csv(path, dtype=str, keep_default_na=False)
    except (OSError, pd.errors.ParserError) as exc:
        raise DataError(path, f"cannot read the facility table: {exc}") from None
    missing = [c for c in ("source", "team", "fact", "value", "unit", "source_of_value")
               if c not in df.columns]
    if missing:
        raise DataError(path, f"missing columns {missing}")
    unsourced = df[df["source_of_value"].str.strip() == ""]
    if len(unsourced):
        raise DataError(path, f"a fact without its source: {unsourced.iloc[0].to_dict()}")
    return df


def for_team(doc: pd.DataFrame, source: str, team: str) -> pd.DataFrame:
    """The documented rows that apply to one team: its own, else its source's ``*`` rows."""
    rows = doc[doc["source"] == source]
    own = rows[rows["team"] == team]
    general = rows[(rows["team"] == "*") & ~rows["fact"].isin(own["fact"])]
    return pd.concat([general, own]).assign(team=team)


def _dates(time: pd.Series) -> pd.Series:
    return time.dt.tz_localize(None).dt.normalize()


def _per_day(res: pd.DataFrame, values) -> pd.Series:
    """A daily resource column as a series indexed by day (rows of one day summed)."""
    return pd.Series(np.asarray(values, float), index=pd.to_datetime(res["date"])).groupby(
        level=0).sum()


def heat_coefficients(doc: pd.DataFrame) -> dict:
    """Pipe column -> the datasets' documented heat-transfer coefficient (W m-2 K-1)."""
    rows = doc[(doc["source"] == "agc2") & (doc["team"] == "*")].set_index("fact")["value"]
    return {pipe: float(rows[fact]) for pipe, fact in HEAT_FORMULA.items()}


def _quartiles(values: pd.Series) -> tuple[float, str, int]:
    q1, med, q3 = values.quantile([0.25, 0.5, 0.75])
    return float(med), f"IQR {q1:.4g}–{q3:.4g}, range {values.min():.4g}–{values.max():.4g}", \
        int(len(values))


def lamp_power(td) -> dict | None:
    """The installed lamp power derived from one team's logs (see the module doc), or None
    when the team logs no daily lamp electricity or no lamp status."""
    watts, column = _daily_watts(td)
    if watts.empty:
        return None
    value, spread, days = _quartiles(watts)
    return {"fact": "lamp_power", "value": value, "unit": "W m-2", "basis": "logs",
            "spread": spread, "days": days,
            "source_of_value": f"daily {column} (kWh m-2 d-1) / hours with a lamp on (5-min "
                               "lamp status), median over days"}


def _daily_watts(td) -> tuple[pd.Series, str]:
    """Per day with at least :data:`MIN_LAMP_HOURS` lamp hours, the power the lamps drew (W
    m-2: the day's lamp electricity over its hours with a lamp on, 5-min status), and the
    electricity column's name; empty without daily lamp electricity or lamp status."""
    res = td.resources
    kwh, column = _lamp_kwh(res) if res is not None and "date" in res else (None, "")
    lamp = lamp_percent(td.indoor)
    if kwh is None or lamp.isna().all():
        return pd.Series(dtype=float), column
    step_h = td.indoor["time"].diff().median() / pd.Timedelta("1h")
    hours = (lamp > 0).groupby(_dates(td.indoor["time"])).sum() * step_h
    both = pd.DataFrame({"kwh": _per_day(res, kwh), "hours": hours}).dropna()
    both = both[both["hours"] >= MIN_LAMP_HOURS]
    return 1000.0 * both["kwh"] / both["hours"], column


def _lamp_kwh(res: pd.DataFrame):
    """The daily lamp electricity column(s) (kWh m-2 d-1) and their name, or (None, "")."""
    if "elec_lamp" in res:
        return res["elec_lamp"], "Electricity_Lamp"
    if "elec_high" in res and "elec_low" in res:
        return res["elec_high"] + res["elec_low"], "ElecHigh + ElecLow"
    return None, ""


def _heat_column(res: pd.DataFrame | None) -> str | None:
    return next((c for c in ("heat_cons", "heat_energy") if res is not None and c in res), None)


def daily_energy(td, start: pd.Timestamp, end: pd.Timestamp) -> list[dict]:
    """The logged daily lamp electricity (kWh m-2 d-1) and heating energy (read as MJ m-2 d-1,
    :func:`heating_energy_ratio`) of the whole days in [start, end) (local dates); a day or a
    quantity the team does not log is left out (None)."""
    res = td.resources
    if res is None or "date" not in res:
        return []
    kwh, _ = _lamp_kwh(res)
    heat = _heat_column(res)
    days = pd.DataFrame(index=pd.date_range(start.tz_localize(None).normalize(),
                                            end.tz_localize(None).normalize(), freq="D",
                                            inclusive="left"))
    if kwh is not None:
        days["lamp_kWh_m2"] = _per_day(res, kwh)
    if heat is not None:
        days["heat_MJ_m2"] = _per_day(res, res[heat])
    out = []
    for day, row in days.iterrows():
        rec = {"date": day.strftime("%Y-%m-%d"),
               "lamp_kWh_m2": _finite(row.get("lamp_kWh_m2")),
               "heat_MJ_m2": _finite(row.get("heat_MJ_m2"))}
        if rec["lamp_kWh_m2"] is not None or rec["heat_MJ_m2"] is not None:
            out.append(rec)
    return out


def daily_lamp_power(td, start: pd.Timestamp, end: pd.Timestamp) -> dict:
    """date -> the power the lamps drew that day (W m-2: its logged lamp electricity over its
    hours with a lamp on, 5-min status) for the days in [start, end) with at least
    :data:`MIN_LAMP_HOURS` lamp hours and a logged electricity."""
    watts, _ = _daily_watts(td)
    first, last = (t.tz_localize(None).normalize() for t in (start, end))
    window = watts[(watts.index >= first) & (watts.index < last)]
    return {d.strftime("%Y-%m-%d"): float(w) for d, w in window.items()}


def _finite(v):
    return float(v) if v is not None and np.isfinite(v) else None


def heating_energy_ratio(td, coefficients: dict) -> dict | None:
    """The team's logged daily heating energy over the datasets' heating formula (see the
    module doc; ``coefficients``: :func:`heat_coefficients`), or None without a heating-energy
    column or pipe temperatures."""
    res = td.resources
    column = _heat_column(res)
    pipes = [c for c in coefficients if c in td.indoor and td.indoor[c].notna().any()]
    if column is None or not pipes:
        return None
    g = td.indoor
    step_s = g["time"].diff().median() / pd.Timedelta("1s")
    watts = sum(coefficients[c] * (g[c] - g["t_air"]).clip(lower=0).where(g[c] > 0.5, 0.0)
                for c in pipes)
    formula = (watts * step_s / 1e6).groupby(_dates(g["time"])).sum(min_count=1)
    both = pd.DataFrame({"logged": _per_day(res, res[column]), "formula": formula}).dropna()
    both = both[both["formula"] >= MIN_HEAT_MJ]
    if both.empty:
        return None
    value, spread, days = _quartiles(both["logged"] / both["formula"])
    terms = " + ".join(f"{coefficients[c]:g} ({c} − t_air)" for c in pipes)
    return {"fact": "heating_energy_ratio", "value": value, "unit": "-", "basis": "logs",
            "spread": spread, "days": days,
            "source_of_value": f"daily {column} (read as MJ m-2 d-1) / ({terms}) W m-2 "
                               "summed over the day, circuits on"}


def logged_inputs(store: DataStore, source: str, team: str, td) -> dict:
    """The contract's action columns the team logs, and whether a grow pipe is logged."""
    logged = list(replay_tables(store, source, team).logged_actions)
    if "t_pipe_grow" in td.indoor and td.indoor["t_pipe_grow"].notna().any():
        logged.append("t_pipe_grow")
    return {"fact": "logged_inputs", "value": ", ".join(logged), "unit": "-", "basis": "logs",
            "spread": "", "days": None,
            "source_of_value": "columns with at least one value in the team's climate log"}


def _note_disagreement(rows: list[dict], doc: pd.DataFrame) -> None:
    """Where the logs give lamp power and the documentation does too, say how far apart."""
    derived = next((r for r in rows if r["fact"] == "lamp_power"), None)
    said = doc[doc["fact"] == "lamp_power_documented"]["value"]
    if derived is None or said.empty or said.iloc[0] == "":
        return
    ratio = derived["value"] / float(said.iloc[0])
    derived["note"] = (f"{ratio:.3f} × the documented {float(said.iloc[0]):g} W m-2"
                       + ("; the logs disagree with the documentation and win"
                          if abs(ratio - 1) > DISAGREE else "") + "; the logs' value is used")


def team_facts(store: DataStore, source: str, team: str, doc: pd.DataFrame) -> list[dict]:
    """Every fact of one compartment: documented, then derived from its logs."""
    own = for_team(doc, source, team)
    rows = [{**r, "basis": "documented" if r["value"] != "" else "not documented",
             "spread": "", "days": None, "note": ""} for r in own.to_dict("records")]
    td = team_data(store, source, team)
    derived = [f for f in (lamp_power(td), heating_energy_ratio(td, heat_coefficients(doc)))
               if f is not None]
    derived.append(logged_inputs(store, source, team, td))
    for d in derived:
        d.setdefault("note", "")
    _note_disagreement(derived, own)
    rows += [{"source": source, "team": team, **d} for d in derived]
    return rows


def facilities(store: DataStore, sources: list[str] | None = None,
               path: Path = DOCUMENTED) -> pd.DataFrame:
    """The facility table (:data:`COLUMNS`), one row per source × team × fact."""
    doc = documented(path)
    rows = []
    for source in sources or list(SOURCES):
        for team in source_teams(store, source):
            rows += team_facts(store, source, team, doc)
    out = pd.DataFrame(rows, columns=COLUMNS)
    out["value"] = [_number(v) for v in out["value"]]
    return out


def _number(v):
    try:
        return float(v) if v not in ("", None) else np.nan
    except (TypeError, ValueError):
        return v
