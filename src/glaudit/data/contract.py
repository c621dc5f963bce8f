"""The replay contract: weather, actions and indoor targets of one context, and window selection.

Per team (:func:`replay_tables`):

* ``weather``: 5-min rows over the team's log span — ``radiation`` W m-2, ``t_out`` °C,
  ``rh_out`` %, ``wind_speed`` m s-1, ``pyrgeo`` W m-2 (net long-wave), ``co2_out`` ppm (NaN
  where not logged; GreenLight assumes 400);
* ``hourly``: hourly means (hour-start labels) of the logged actuators (:data:`ACTIONS`) and of
  the indoor targets (:data:`TARGETS`).

Window selection follows the preprint: 3-day windows (daily stride, ``start_day`` 1 = the first
calendar day of the trace) that keep at least 75 % of the expected hourly rows and enough
boiler (pipe temperature) and CO2 (dosing, else setpoint) support; two preprocessing policies:

* ``impute``: gaps in action channels are filled by time interpolation (edges held); a row
  counts when its targets are complete;
* ``exclude``: nothing is filled; a row counts only when its targets and every logged action
  channel are complete; rows that do not count are kept, flagged ``valid = False``, and the
  last valid action is held over them so that a replay can integrate through.

Within a window the first half is for candidate scoring and the second for blocked validation.
A context id is ``<source>/<team>/d<start_day:03d>/<policy>``.
"""
from __future__ import annotations

import csv
import io
import json
import logging
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from glaudit.data import csvio
from glaudit.data.store import DataStore
from glaudit.data.teams import (SOURCES, circuit_temperature, co2_setpoint, heating_setpoint,
                                lamp_percent, missing_teams, on_weather_clock, pipe_temperature,
                                source_teams, team_data)
from glaudit.errors import ConfigError, DataError
from glaudit.safeio import atomic_write_text

WEATHER = {"radiation": "W m-2", "t_out": "°C", "rh_out": "%", "wind_speed": "m s-1",
           "pyrgeo": "W m-2 (net long-wave)", "co2_out": "ppm"}
ACTIONS = {"vent_lee": "% open", "vent_wind": "% open", "scr_energy": "% (closed, 100 = closed)",
           "scr_blackout": "% (closed, 100 = closed)", "lamp": "% on", "co2_dos": "kg m-2 h-1",
           "co2_sp": "ppm", "t_pipe": "°C", "t_heat_sp": "°C"}
#: Each heating circuit by itself (optional): what the grounded inputs prescribe
#: (:mod:`glaudit.data.grounding`); ``t_pipe`` stays the one pipe of the preprint's replay (the
#: hotter circuit). Not used to choose windows.
CIRCUITS = {"t_pipe_low": "°C (rail circuit)", "t_pipe_grow": "°C (grow circuit)"}
TARGETS = {"t_air": "°C", "rh_air": "%", "co2_air": "ppm"}
REQUIRED_WEATHER = ("radiation", "t_out", "rh_out")
POLICIES = ("impute", "exclude")
#: The two halves of a window: the first scores candidates, the second validates them.
HALVES = ("scoring", "validation")


@dataclass(frozen=True)
class WindowSpec:
    """How windows are chosen (preprint defaults)."""

    days: int = 3
    stride_days: int = 1
    min_row_fraction: float = 0.75
    min_support: float = 0.75
    max_windows: int = 1


@dataclass
class ReplayTables:
    """Replay tables of one team over its whole log."""

    source: str
    team: str
    crop: str
    weather: pd.DataFrame
    hourly: pd.DataFrame
    logged_actions: list[str]
    notes: list[str] = field(default_factory=list)

    def row_counts(self) -> dict:
        targets_ok = self.hourly[list(TARGETS)].notna().all(axis=1)
        return {"source": self.source, "team": self.team, "weather_rows": len(self.weather),
                "weather_rows_complete": int(self.weather[list(REQUIRED_WEATHER)].notna()
                                             .all(axis=1).sum()),
                "hourly_rows": len(self.hourly), "hourly_rows_targets_complete":
                    int(targets_ok.sum())}


def replay_tables(store: DataStore, source: str, team: str) -> ReplayTables:
    """Build the 5-min weather and hourly action/target tables of one team (cached per store;
    the caller gets its own copies of the frames)."""
    t = _replay_tables(store, source, team)
    return ReplayTables(t.source, t.team, t.crop, t.weather.copy(), t.hourly.copy(),
                        list(t.logged_actions), list(t.notes))


@lru_cache(maxsize=32)
def _replay_tables(store: DataStore, source: str, team: str) -> ReplayTables:
    td = team_data(store, source, team)
    g = on_weather_clock(td, "5min")
    weather = pd.DataFrame({"time": g["time"]})
    for c in WEATHER:
        weather[c] = g[c] if c in g else np.nan
    acts = pd.DataFrame({"time": g["time"]})
    for c in ("vent_lee", "vent_wind", "scr_energy", "scr_blackout", "co2_dos"):
        acts[c] = g[c] if c in g else np.nan
    acts["lamp"] = lamp_percent(g)
    acts["co2_sp"] = co2_setpoint(g)
    acts["t_pipe"] = pipe_temperature(g)
    acts["t_heat_sp"] = heating_setpoint(g)
    for c in CIRCUITS:
        acts[c] = circuit_temperature(g, c)
    for c in TARGETS:
        acts[c] = g[c]
    hourly = (acts.set_index("time").resample("1h", label="left", closed="left").mean()
              .reset_index())
    logged = [c for c in ACTIONS if hourly[c].notna().any()]
    return ReplayTables(source, team, td.crop, weather, hourly, logged, td.notes)


def _support(h: pd.DataFrame, logged: list[str]) -> tuple[float, float]:
    boiler = h["t_pipe"].notna().mean() if "t_pipe" in logged else np.nan
    co2_col = "co2_dos" if "co2_dos" in logged else ("co2_sp" if "co2_sp" in logged else None)
    co2 = h[co2_col].notna().mean() if co2_col else np.nan
    return float(boiler), float(co2)


def candidate_windows(tables: ReplayTables, spec: WindowSpec = WindowSpec()) -> pd.DataFrame:
    """Every candidate window with its row fraction per policy, support, and verdicts.

    Support is judged on the channels the team logs at all; a channel never logged is NaN here
    and listed in the context's ``unlogged`` actions.
    """
    h = tables.hourly
    day0 = h["time"].iloc[0].normalize()
    n_hours = spec.days * 24
    rows = []
    targets_ok = h[list(TARGETS)].notna().all(axis=1)
    actions_ok = h[tables.logged_actions].notna().all(axis=1) if tables.logged_actions else \
        pd.Series(True, index=h.index)
    last = h["time"].iloc[-1]
    d = 0
    while True:
        start = day0 + pd.Timedelta(days=d)
        end = start + pd.Timedelta(hours=n_hours)
        if end > last + pd.Timedelta(hours=1):
            break
        m = (h["time"] >= start) & (h["time"] < end)
        boiler, co2 = _support(h.loc[m], tables.logged_actions)
        frac_imp = targets_ok[m].sum() / n_hours
        frac_exc = (targets_ok & actions_ok)[m].sum() / n_hours
        sup_ok = all(np.isnan(s) or s >= spec.min_support for s in (boiler, co2))
        rows.append({"start_day": d + 1, "start": start, "end": end,
                     "rows_fraction_impute": frac_imp, "rows_fraction_exclude": frac_exc,
                     "boiler_support": boiler, "co2_support": co2,
                     "impute": bool(sup_ok and frac_imp >= spec.min_row_fraction),
                     "exclude": bool(sup_ok and frac_exc >= spec.min_row_fraction)})
        d += spec.stride_days
    return pd.DataFrame(rows)


def select_windows(tables: ReplayTables, policy: str,
                   spec: WindowSpec = WindowSpec()) -> pd.DataFrame:
    """The first ``spec.max_windows`` qualifying, non-overlapping windows for ``policy``."""
    _check_policy(policy)
    cand = candidate_windows(tables, spec)
    if cand.empty:
        return cand
    chosen, free_from = [], None
    for _, w in cand[cand[policy]].iterrows():
        if free_from is not None and w["start"] < free_from:
            continue
        chosen.append(w)
        free_from = w["end"]
        if len(chosen) >= spec.max_windows:
            break
    return pd.DataFrame(chosen).reset_index(drop=True)


def _check_policy(policy: str) -> None:
    if policy not in POLICIES:
        raise ConfigError(f"unknown preprocessing policy {policy!r}; known: {list(POLICIES)}")


@dataclass
class Context:
    """Everything a replay needs for one window: the unit of calibration and scoring."""

    id: str
    crop: str
    weather: pd.DataFrame
    actions: pd.DataFrame
    indoor: pd.DataFrame
    meta: dict = field(default_factory=dict)

    @property
    def split_time(self) -> pd.Timestamp:
        """Start of the blocked-validation half."""
        return pd.Timestamp(self.meta["split_time"])

    def with_meta(self, **items) -> "Context":
        """The same window with ``items`` set in (a copy of) its meta; the frames are shared."""
        return Context(self.id, self.crop, self.weather, self.actions, self.indoor,
                       {**self.meta, **items})

    def half(self, which: str) -> "Context":
        """``"scoring"`` (first half) or ``"validation"`` (second half) of the window."""
        if which not in HALVES:
            raise ConfigError(f"half must be one of {HALVES}, not {which!r}")
        pick = (lambda t: t < self.split_time) if which == "scoring" else \
            (lambda t: t >= self.split_time)
        return Context(f"{self.id}#{which}", self.crop,
                       self.weather[pick(self.weather["time"])].reset_index(drop=True),
                       self.actions[pick(self.actions["time"])].reset_index(drop=True),
                       self.indoor[pick(self.indoor["time"])].reset_index(drop=True),
                       dict(self.meta))


def _apply_policy(h: pd.DataFrame, logged: list[str], policy: str) -> tuple[pd.DataFrame, int]:
    circuits = [c for c in CIRCUITS if c in h and h[c].notna().any()]
    acts = h[["time", *ACTIONS, *circuits]].copy()
    targets_ok = h[list(TARGETS)].notna().all(axis=1)
    if policy == "impute":
        before = int(acts[logged].isna().sum().sum())
        filled = acts.set_index("time")[logged + circuits].interpolate(
            method="time", limit_direction="both")
        acts[logged + circuits] = filled.to_numpy()
        acts["valid"] = targets_ok.to_numpy()
        return acts, before
    complete = targets_ok & acts[logged].notna().all(axis=1)
    held = logged + circuits
    acts[held] = acts[held].ffill().bfill()  # zero-order hold over excluded rows
    acts["valid"] = complete.to_numpy()
    return acts, 0


def make_context(tables: ReplayTables, window: pd.Series, policy: str) -> Context:
    """Cut one window out of a team's replay tables under a preprocessing policy."""
    _check_policy(policy)
    start, end = window["start"], window["end"]
    h = tables.hourly[(tables.hourly["time"] >= start) & (tables.hourly["time"] < end)]
    h = h.reset_index(drop=True)
    w = tables.weather[(tables.weather["time"] >= start) & (tables.weather["time"] < end)]
    actions, imputed = _apply_policy(h, tables.logged_actions, policy)
    indoor = h[["time", *TARGETS]].copy()
    cid = f"{tables.source}/{tables.team}/d{int(window['start_day']):03d}/{policy}"
    meta = {"id": cid, "source": tables.source, "team": tables.team, "policy": policy,
            "window": f"d{int(window['start_day']):03d}", "start": str(start), "end": str(end),
            "split_time": str(start + (end - start) / 2), "crop": tables.crop,
            "location": SOURCES[tables.source]["location"],
            "logged_actions": tables.logged_actions,
            "unlogged_actions": [c for c in ACTIONS if c not in tables.logged_actions],
            "imputed_action_cells": imputed, "valid_rows": int(actions["valid"].sum()),
            "boiler_support": window["boiler_support"], "co2_support": window["co2_support"],
            "notes": tables.notes,
            "units": {"weather": WEATHER, "actions": {**ACTIONS, **CIRCUITS},
                      "indoor": TARGETS}}
    return Context(cid, tables.crop, w.reset_index(drop=True), actions, indoor, meta)


def parse_context_id(cid: str) -> tuple[str, str, int, str]:
    """Split ``<source>/<team>/d<day>/<policy>`` into its parts (clear error when malformed)."""
    parts = cid.split("/")
    if len(parts) != 4 or not parts[2].startswith("d") or not parts[2][1:].isdigit():
        raise ConfigError(f"malformed context id {cid!r}; expected "
                          f"<source>/<team>/d<start_day>/<policy>, e.g. agc2/Reference/d005/impute")
    source, team, window, policy = parts
    if source not in SOURCES:
        raise ConfigError(f"context {cid!r}: unknown source {source!r}; known: {list(SOURCES)}")
    _check_policy(policy)
    return source, team, int(window[1:]), policy


def list_contexts(store: DataStore, sources: list[str] | None = None,
                  spec: WindowSpec = WindowSpec()) -> pd.DataFrame:
    """One row per selectable context across all sources present in the store. Teams left out
    because a required raw file is missing are listed in ``df.attrs["omitted"]``
    (``[{source, team, file}]``) and logged as a warning."""
    rows = []
    omitted = _omitted(store, sources)
    for source in sources or list(SOURCES):
        for team in source_teams(store, source):
            tables = replay_tables(store, source, team)
            for policy in POLICIES:
                for _, w in select_windows(tables, policy, spec).iterrows():
                    rows.append(_window_record(tables, policy, w))
    df = pd.DataFrame(rows)
    df.attrs["omitted"] = omitted
    return df


def _window_record(tables: ReplayTables, policy: str, w: pd.Series) -> dict:
    """One row of a context listing: a team's window under a policy."""
    return {"id": f"{tables.source}/{tables.team}/d{int(w['start_day']):03d}/{policy}",
            "source": tables.source, "team": tables.team, "crop": tables.crop,
            "policy": policy, "start_day": int(w["start_day"]), "start": w["start"],
            "end": w["end"], "rows_fraction": w[f"rows_fraction_{policy}"],
            "boiler_support": w["boiler_support"], "co2_support": w["co2_support"]}


def _omitted(store: DataStore, sources: list[str] | None) -> list[dict]:
    out = [{"source": s, "team": t, "file": f} for s in (sources or list(SOURCES))
           for t, f in missing_teams(store, s)]
    for o in out:
        logging.getLogger("glaudit").warning("team %s/%s left out: required raw file %s is "
                                             "missing from %s", o["source"], o["team"],
                                             o["file"], store.root)
    return out


def all_windows(store: DataStore, sources: list[str] | None = None,
                spec: WindowSpec = WindowSpec()) -> pd.DataFrame:
    """Every qualifying candidate window of every team and policy (daily stride, overlapping),
    not only the selected ones; ``selected`` marks the windows :func:`list_contexts` picks."""
    rows = []
    omitted = _omitted(store, sources)
    for source in sources or list(SOURCES):
        for team in source_teams(store, source):
            tables = replay_tables(store, source, team)
            cand = candidate_windows(tables, spec)
            for policy in POLICIES:
                picked = set(select_windows(tables, policy, spec).get("start_day", []))
                for _, w in cand[cand[policy]].iterrows() if len(cand) else []:
                    rows.append({**_window_record(tables, policy, w),
                                 "selected": int(w["start_day"]) in picked})
    df = pd.DataFrame(rows)
    df.attrs["omitted"] = omitted
    return df


def load_context(store: DataStore, cid: str, spec: WindowSpec = WindowSpec()) -> Context:
    """Build the context named by ``cid`` from the store."""
    source, team, day, policy = parse_context_id(cid)
    tables = replay_tables(store, source, team)
    cand = candidate_windows(tables, spec)
    hit = cand[cand["start_day"] == day]
    if hit.empty:
        raise ConfigError(f"context {cid!r}: no window starts on day {day} "
                          f"({len(cand)} candidate windows)")
    if not bool(hit.iloc[0][policy]):
        raise ConfigError(f"context {cid!r}: window does not qualify under {policy!r} "
                          f"(rows {hit.iloc[0][f'rows_fraction_{policy}']:.2f}, boiler "
                          f"{hit.iloc[0]['boiler_support']:.2f}, CO2 {hit.iloc[0]['co2_support']:.2f})")
    return make_context(tables, hit.iloc[0], policy)


# ----------------------------------------------------------- plain-directory contexts (BYO)
CONTEXT_FILES = ("weather.csv", "actions.csv", "indoor.csv", "context.json")


def _atomic_write_text(path: Path, text: str) -> None:
    atomic_write_text(path, text)


def write_context_dir(ctx: Context, directory: str | Path) -> Path:
    """Write a context in the contract format (ISO 8601 times; see ``data/README.md``)."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    for name, frame in (("weather", ctx.weather), ("actions", ctx.actions),
                        ("indoor", ctx.indoor)):
        f = frame.copy()
        f["time"] = f["time"].map(lambda t: t.isoformat())
        _atomic_write_text(d / f"{name}.csv", f.to_csv(index=False))
    meta = {**ctx.meta, "id": ctx.id, "crop": ctx.crop}
    _atomic_write_text(d / "context.json", json.dumps(meta, indent=1, default=str) + "\n")
    return d


VALID_TEXT = {"true": True, "false": False, "1": True, "0": False, "1.0": True, "0.0": False,
              "yes": True, "no": False}


def _read_valid(raw: pd.Series, path: Path) -> pd.Series:
    """The optional ``valid`` column: true/false (or 1/0, yes/no); a blank cell is refused."""
    s = raw.astype("string").str.strip().str.lower()
    bad = s.isna() | ~s.isin(list(VALID_TEXT))
    if bad.any():
        i = int(np.flatnonzero(bad.to_numpy())[0])
        what = "blank cell" if pd.isna(s.iloc[i]) else "not true/false"
        raise DataError(path, f"{what} in the valid column (write true or false on every row)",
                        column="valid", row=i + 2, value=None if pd.isna(raw.iloc[i]) else
                        raw.iloc[i])
    return s.map(VALID_TEXT).astype(bool)


#: The columns each contract file may hold, besides ``time``.
COLUMNS = {"weather.csv": tuple(WEATHER), "actions.csv": (*ACTIONS, *CIRCUITS, "valid"),
           "indoor.csv": tuple(TARGETS)}
#: The largest contract file read (a season of 5-minute weather is about 10 MiB).
MAX_FILE_BYTES = 64 * 2**20
#: ISO 8601 date and clock time, optionally with seconds, fraction and a UTC offset.
ISO_TIME = r"^\d{4}-\d{2}-\d{2}[Tt ]\d{2}:\d{2}(:\d{2}([.,]\d+)?)?\s*([Zz]|[+-]\d{2}(:?\d{2})?)?$"


def _check_iso(raw: pd.Series, path: Path, column: str = "time") -> None:
    """Refuse a time that is not ISO 8601 (``YYYY-MM-DDThh:mm[:ss][±hh:mm]``): day-first and
    month-first dates are ambiguous, and a date without a clock time is not an hour."""
    s = raw.astype("string").str.strip()
    ok = s.str.match(ISO_TIME).fillna(False)
    if not ok.all():
        i = int(np.flatnonzero(~ok.to_numpy())[0])
        what = "blank time" if pd.isna(s.iloc[i]) or not s.iloc[i] else \
            "not an ISO 8601 time (write YYYY-MM-DDThh:mm:ss with an offset such as +01:00; " \
            "day-first or month-first dates are ambiguous)"
        raise DataError(path, what, column=column, row=i + 2,
                        value=None if pd.isna(raw.iloc[i]) else raw.iloc[i])


def _check_columns(path: Path, text: str) -> None:
    """The raw header names only columns the contract knows (no blank or unnamed one)."""
    csvio.check_separator(text, path)
    names = csvio.raw_header(text)
    for k, name in enumerate(names, start=1):
        if not name and not (k == len(names) and _last_field_empty(text)):
            raise DataError(path, f"field {k} of the header has no column name; name it or "
                                  "drop the column")
    names = [n for n in names if n]
    csvio.unknown_columns([c for c in names if c != "time"], COLUMNS[path.name], path)


def _last_field_empty(text: str) -> bool:
    """Whether every line's last field is empty: a trailing separator on every line, as some
    spreadsheets write (harmless: that column holds nothing)."""
    return all(not row or not row[-1].strip() for row in csv.reader(io.StringIO(text)))


def _read_contract_csv(path: Path, required: tuple[str, ...]) -> pd.DataFrame:
    text = csvio.read_text(path, max_bytes=MAX_FILE_BYTES)
    _check_columns(path, text)
    df = csvio.read_csv_checked(path, required=("time", *required), text_columns=["time", "valid"],
                                numeric=None, text=text)
    bool_cols = [c for c in df.columns if c == "valid"]
    _check_iso(df["time"], path)
    t = csvio.text_to_time(df["time"], path, "time")
    df = csvio.finish_time_index(df, t, path, drop_all_nan=False)
    for c in bool_cols:
        df[c] = _read_valid(df[c], path)
    values = df.drop(columns=["time", *bool_cols])
    stretches = csvio.nan_stretches(values.isna().all(axis=1))
    df.attrs["repairs"]["all_nan_stretches"] = len(stretches)
    df.attrs["repairs"]["all_nan_rows"] = int(sum(n for _, n in stretches))
    return df


MAX_JSON_BYTES = 1 * 2**20
MAX_JSON_DEPTH = 20


def _depth(obj, limit: int) -> int:
    """Nesting depth of a JSON value, counted up to ``limit + 1``."""
    if limit < 0 or not isinstance(obj, (dict, list)):
        return 0
    items = obj.values() if isinstance(obj, dict) else obj
    return 1 + max((_depth(v, limit - 1) for v in items), default=0)


def read_context_json(path: Path) -> dict:
    """``context.json`` as a dict: a text file of at most 1 MiB holding one JSON object nested
    at most :data:`MAX_JSON_DEPTH` deep; anything else is a :class:`DataError` naming it."""
    text = csvio.read_text(path, max_bytes=MAX_JSON_BYTES)
    try:
        meta = json.loads(text)
    except json.JSONDecodeError as exc:
        raise DataError(path, f"invalid JSON: {exc}") from None
    except RecursionError:
        raise DataError(path, f"JSON nested deeper than {MAX_JSON_DEPTH} levels") from None
    if not isinstance(meta, dict):
        raise DataError(path, "must hold a JSON object ({...})")
    if _depth(meta, MAX_JSON_DEPTH) > MAX_JSON_DEPTH:
        raise DataError(path, f"JSON nested deeper than {MAX_JSON_DEPTH} levels")
    return meta


#: How far the weather may start after the first indoor hour, and how far into the last
#: indoor hour it must reach (the AGC logs: weather starts up to 15 min late and reaches at
#: least 45 min into the last hour).
WEATHER_LATE_START = pd.Timedelta("15min")
WEATHER_MIN_LAST_HOUR = pd.Timedelta("45min")


def _check_meta(meta: dict, path: Path) -> None:
    """``id`` a text and ``unlogged_actions`` a list of action names, where given."""
    if meta.get("id") is None:
        meta.pop("id", None)  # null: the default id
    elif not isinstance(meta["id"], str):
        raise DataError(path, "id must be a text", column="id", value=meta["id"])
    unlogged = meta.get("unlogged_actions")
    if unlogged is None:
        return
    if not isinstance(unlogged, list) or not all(isinstance(x, str) for x in unlogged):
        raise DataError(path, "unlogged_actions must be a list of action names, e.g. "
                        '["co2_dos", "t_heat_sp"]', column="unlogged_actions", value=unlogged)
    try:
        csvio.unknown_columns(unlogged, ACTIONS, path)
    except DataError as exc:
        raise DataError(path, f"unlogged_actions names {exc.column!r}, which is not an action "
                        f"column{exc.problem.removeprefix('unknown column')}",
                        column="unlogged_actions") from None


def read_context_dir(directory: str | Path) -> Context:
    """Read a user's context directory (the contract format) with full validation.

    Missing files, missing columns, junk values, duplicated or out-of-order times, actions
    or indoor times that are shifted against each other, and implausible values, units, crops,
    split times or window lengths (:mod:`glaudit.data.validate`) raise a :class:`DataError`
    naming the file. All-NaN stretches are counted in ``meta['repairs']``.
    """
    d = Path(directory)
    if not d.is_dir():
        raise DataError(d, "is a file, not a context directory" if d.exists() else
                        "context directory does not exist")
    for name in CONTEXT_FILES:
        if not (d / name).exists() and not (d / name).is_symlink():
            raise DataError(d / name, f"missing: a context directory needs {list(CONTEXT_FILES)}")
    meta = read_context_json(d / "context.json")
    crop = meta.get("crop")
    if not crop:
        raise DataError(d / "context.json", "needs a 'crop' entry", column="crop")
    if not isinstance(crop, str):
        raise DataError(d / "context.json", "crop must be a name (a string)", column="crop",
                        value=crop)
    _check_meta(meta, d / "context.json")
    from glaudit.data.validate import check_rows  # local: validate imports contract

    weather = _read_contract_csv(d / "weather.csv", REQUIRED_WEATHER)
    actions = _read_contract_csv(d / "actions.csv", ())
    indoor = _read_contract_csv(d / "indoor.csv", tuple(TARGETS))
    if len(actions.columns) < 2:
        raise DataError(d / "actions.csv", "has no action columns besides time")
    for kind, frame in (("weather", weather), ("indoor", indoor), ("actions", actions)):
        check_rows(frame, kind, d / f"{kind}.csv")  # a missing row is named as such first
    a, i = actions["time"], indoor["time"]
    if len(a) != len(i) or not (a.to_numpy() == i.to_numpy()).all():
        n = min(len(a), len(i))
        diff = np.flatnonzero(a.to_numpy()[:n] != i.to_numpy()[:n])
        k = int(diff[0]) if len(diff) else n
        shift = (a.iloc[k] - i.iloc[k]) if k < n else "row counts differ"
        raise DataError(d / "actions.csv", f"timestamps do not match indoor.csv from row "
                                           f"{k + 2} on (shift {shift}); the two must share rows",
                        column="time")
    w0, w1 = weather["time"].iloc[0], weather["time"].iloc[-1]
    if w0 > i.iloc[0] + WEATHER_LATE_START or w1 < i.iloc[-1] + WEATHER_MIN_LAST_HOUR:
        raise DataError(d / "weather.csv", f"covers {w0} .. {w1} but indoor.csv spans "
                                           f"{i.iloc[0]} .. {i.iloc[-1]}: weather must start by "
                                           f"{i.iloc[0] + WEATHER_LATE_START} and reach "
                                           f"{i.iloc[-1] + WEATHER_MIN_LAST_HOUR} (shifted or "
                                           "too short)", column="time")
    meta.setdefault("id", f"dir/{d.name}")
    meta.setdefault("split_time", str(i.iloc[0] + (i.iloc[-1] - i.iloc[0]) / 2))
    meta["repairs"] = {n: f.attrs.get("repairs", {}) for n, f in
                       (("weather", weather), ("actions", actions), ("indoor", indoor))}
    if "valid" not in actions:
        actions["valid"] = indoor[list(TARGETS)].notna().all(axis=1).to_numpy()
    ctx = Context(meta["id"], crop, weather, actions, indoor, meta)
    from glaudit.data.validate import check_context, parse_split_time  # local: a cycle

    check_context(ctx, d)
    meta["split_time"] = parse_split_time(meta["split_time"], d / "context.json").isoformat()
    return ctx


def context_summary(ctx: Context) -> dict:
    """Small JSON-able description of a context."""
    return {"id": ctx.id, "crop": ctx.crop, "weather_rows": len(ctx.weather),
            "hourly_rows": len(ctx.actions), "valid_rows": int(ctx.actions["valid"].sum()),
            "split_time": str(ctx.split_time)}


__all__ = ["WindowSpec", "ReplayTables", "Context", "replay_tables", "candidate_windows",
           "select_windows", "make_context", "list_contexts", "all_windows", "load_context",
           "read_context_dir", "write_context_dir", "parse_context_id", "asdict"]
