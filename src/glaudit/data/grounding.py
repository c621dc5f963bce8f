"""The replay's inputs: as the preprint drives gl-gym (``gl-gym``), or grounded in what the
greenhouse logged (``grounded``).

*gl-gym* inputs (the preprint's replay, the baseline): one lamp at gl-gym's 116 W m-2 driven by
the logged lamp status, and one heating pipe, the hotter of the two circuits, prescribed as
GreenLight's rail pipe (:mod:`glaudit.replay`).

*Grounded* inputs (:func:`ground`) add what the logs measure instead of leaving it to be
estimated as an effect:

* **lamp power**: the power the lamps drew on each day of the window, the day's logged lamp
  electricity over its lamp-on hours (:func:`glaudit.data.facilities.daily_lamp_power`; in
  AGC2 the LEDs run beside the HPS lamps on some days only, and the status logs the HPS alone:
  70-140 W m-2 by day), as GreenLight's lamp capacity (thetaLampMax, the window's largest) and
  the lamp control scaled by the day's share of it; else the compartment's installed power
  from its logs (:func:`glaudit.data.facilities.lamp_power`), else its documented power
  (``data/facilities.csv``), else gl-gym's; ``inputs["lamp_power_basis"]`` says which. A
  diagnosis of grounded inputs leaves the ``lamp_power`` effect out of its library: the log
  measured it.
* **lamp type**: the facility's documented lamps (``data/facilities.csv``) replayed with
  GreenLight's parameters for that type (:data:`glaudit.greenlight.LAMP_TYPES`: HPS after
  Katzin et al. 2020, Table 1; LED as gl-gym ships it), both without lamp cooling (none is
  documented; gl-gym's LED has 63 % of its power removed by cooling). The ``lamp_air_heat``
  effect leaves the library.
* **both heating circuits**: the rail circuit (``t_pipe_low``) is prescribed as GreenLight's
  heating pipe, and the grow circuit (``t_pipe_grow``) as GreenLight's grow pipe (state 19).
  gl-gym ships the grow pipe with an emission coefficient of 0 and no boiler input; grounded,
  its emission coefficient is :data:`GROW_PIPE_EMISSIVITY` and its heat capacity is
  :data:`HOLD_CAPACITY` times gl-gym's, so that the state set to the logged temperature at the
  start of each 5-min step holds it over the step (its heat to air and canopy is then the
  logged temperature's, through GreenLight's own transfer laws). The grow pipe's length and
  diameter are gl-gym's (1.655 m m-2, 35 mm).
* **the heating energy**: where the daily heating energy is logged, the rail pipes' length
  per floor area is scaled so that the heat the pipes give off over the window is the logged
  heat (:func:`close_heating`): the pipe temperatures say when, the energy how much. The
  ``pipe_coupling`` effect then leaves the library too.
* **the logged daily energy** (lamp electricity, kWh m-2 d-1; heating energy, MJ m-2 d-1) of
  the window's days, kept with the context so that every diagnosis checks the energy the
  replay puts in against it (:func:`glaudit.gap.window.energy_closure`).

The mode and these facts live in ``ctx.meta["inputs"]``; a context without it is replayed with
gl-gym inputs. Users' own context directories ground their inputs the same way from optional
``context.json`` entries: ``"lamp_power"`` (W m-2), ``"lamp_type"`` (``"HPS"`` or ``"LED"``)
and ``"daily_energy"`` (a list of
``{"date": "YYYY-MM-DD", "lamp_kWh_m2": ..., "heat_MJ_m2": ...}``), and the optional circuit
columns ``t_pipe_low`` / ``t_pipe_grow`` of ``actions.csv``.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from glaudit import greenlight as GL
from glaudit.errors import ConfigError, DataError

MODES = ("gl-gym", "grounded")
DEFAULT_MODE = "gl-gym"
#: The grow pipes' FIR emission coefficient under grounded inputs: GreenLight's for its rail
#: pipes (epsPipe 0.88, gl-gym's parameter 104), the same painted steel.
GROW_PIPE_EMISSIVITY = 0.88
#: The grow pipes' heat capacity under grounded inputs, as a multiple of gl-gym's: large
#: enough that over one 5-min step the pipe holds the temperature it was set to (at gl-gym's
#: capacity a pipe 30 K above the air cools by about 1.4 K in 5 min).
HOLD_CAPACITY = 1000.0
#: Plausible lamp power of a greenhouse compartment (W m-2): contract check of ``lamp_power``.
LAMP_POWER_RANGE = (0.0, 400.0)


def check_mode(mode: str | None) -> str:
    """``mode`` if it is one of :data:`MODES` (None: :data:`DEFAULT_MODE`)."""
    mode = mode or DEFAULT_MODE
    if mode not in MODES:
        raise ConfigError(f"unknown replay inputs {mode!r}; known: {', '.join(MODES)}")
    return mode


def mode(ctx) -> str:
    """The context's replay inputs: ``grounded`` after :func:`ground`, else ``gl-gym``."""
    inputs = ctx.meta.get("inputs")
    return inputs.get("mode", DEFAULT_MODE) if isinstance(inputs, dict) else DEFAULT_MODE


def measured_effects(ctx) -> tuple:
    """The library effects a grounded replay takes from the facility instead: ``lamp_power``
    where the lamp power is the compartment's own, ``lamp_air_heat`` where its lamp type is
    known (the lamps' cooling with it), ``pipe_coupling`` where the heating is closed on the
    logged heating energy."""
    if mode(ctx) != "grounded":
        return ()
    inputs = ctx.meta["inputs"]
    return tuple(name for name, key in (("lamp_power", "lamp_power"),
                                        ("lamp_air_heat", "lamp_type"),
                                        ("pipe_coupling", "pipe_length"))
                 if inputs.get(key) is not None)


def parameters(ctx) -> dict:
    """The GreenLight parameters (name → value) the context's inputs set: none for gl-gym."""
    if mode(ctx) != "grounded":
        return {}
    inputs = ctx.meta["inputs"]
    out = {}
    if inputs.get("lamp_power") is not None:
        out["thetaLampMax"] = float(inputs["lamp_power"])
    if inputs.get("pipe_length") is not None:
        out["lPipe"] = float(inputs["pipe_length"])
    if inputs.get("lamp_type") is not None:
        out.update(GL.LAMP_TYPES[inputs["lamp_type"]])
    if "t_pipe_grow" in ctx.actions and ctx.actions["t_pipe_grow"].notna().any():
        cap = float(GL.default_parameters()[GL.ix.capGroPipe])
        out.update({"epsGroPipe": GROW_PIPE_EMISSIVITY, "capGroPipe": HOLD_CAPACITY * cap})
    return out


def ground(ctx, store=None, inputs: str = "grounded"):
    """The context with its facility facts and ``inputs`` (a copy; see the module doc):
    grounded inputs by default; with ``inputs="gl-gym"`` the replay is the preprint's and the
    facts serve only the energy closure. AGC contexts take their facts from the store
    (``store`` needed); other contexts from their ``context.json``."""
    source = ctx.meta.get("source")
    if store is not None and source is not None and ctx.meta.get("team") is not None:
        facts = agc_facts(store, source, ctx.meta["team"], ctx.meta["start"], ctx.meta["end"])
    else:
        facts = contract_facts(ctx)
    return ctx.with_meta(inputs={"mode": check_mode(inputs), **facts})


def with_inputs(ctx, inputs: str | None, store=None):
    """The context replayed with ``inputs`` (one of :data:`MODES`), carrying its facility
    facts (:func:`ground`); grounded, its heating closed on the logged heating energy
    (:func:`close_heating`)."""
    mode_ = check_mode(inputs)
    out = ground(ctx, store, mode_)
    return close_heating(out) if mode_ == "grounded" else out


def lamp_scale(ctx, times: pd.DatetimeIndex) -> np.ndarray:
    """Per time, the day's lamp power over the replay's lamp capacity (0..1): the grounded
    lamp control is the logged lamp fraction times this (1 on days without a logged power)."""
    daily = (ctx.meta.get("inputs") or {}).get("lamp_power_daily") or {}
    ref = (ctx.meta.get("inputs") or {}).get("lamp_power")
    if not daily or not ref:
        return np.ones(len(times))
    days = times.tz_localize(None).normalize().strftime("%Y-%m-%d")
    return np.array([min(1.0, daily.get(d, ref) / ref) for d in days])


#: The heating closure of :func:`close_heating`: fixed-point steps and the relative error at
#: which it stops.
CLOSE_STEPS = 3
CLOSE_TOLERANCE = 0.02
PIPE_LENGTH_RANGE = (0.2, 8.0)   # m m-2: a rail-pipe length outside is not a heating system


def close_heating(ctx):
    """Ground the heat the pipes give off in the logged heating energy: the pipe temperatures
    say *when* the greenhouse was heated, the logged daily heating energy *how much*. The rail
    pipes' length per floor area (lPipe, with its surface and capacity) is scaled until the
    replayed heating energy over the window's logged days matches the logged one (every pipe
    flux is proportional to it at given temperatures; a few fixed-point steps, since the air
    temperature moves with it). Without logged heating energy the context is unchanged."""
    from glaudit import replay  # local: replay reads this module's parameters
    from glaudit.gap.window import replayed_daily_energy  # local: the closure is defined there

    inputs = ctx.meta.get("inputs") or {}
    logged = {d["date"]: d["heat_MJ_m2"] for d in inputs.get("daily_energy", [])
              if d.get("heat_MJ_m2") is not None}
    if not logged or sum(logged.values()) <= 0 or "t_pipe" not in ctx.actions:
        return ctx
    length = float(GL.default_parameters()[GL.ix.lPipe])
    history = []
    for _ in range(CLOSE_STEPS):
        trial = ctx.with_meta(inputs={**inputs, "pipe_length": length})
        res = replay.replay(trial)
        if not res.ok:
            break
        rep = replayed_daily_energy(trial, res)["heat_MJ_m2"]
        rep_total = sum(float(rep.get(pd.Timestamp(d), np.nan)) for d in logged)
        if not np.isfinite(rep_total) or rep_total <= 0:
            break
        ratio = sum(logged.values()) / rep_total
        history.append({"pipe_length": length, "replayed_over_logged": 1.0 / ratio})
        if abs(ratio - 1.0) <= CLOSE_TOLERANCE:
            break
        length = float(np.clip(length * ratio, *PIPE_LENGTH_RANGE))
    closed = {**inputs, "pipe_length": length if history else None,
              "pipe_length_basis": "logged heating energy" if history else "gl-gym",
              "heating_closure_steps": history}
    return ctx.with_meta(inputs=closed)


def agc_facts(store, source: str, team: str, start, end) -> dict:
    """Lamp power and the logged daily energy of one AGC compartment's window."""
    from glaudit.data import facilities  # local: facilities reads the contract's tables
    from glaudit.data.teams import team_data

    td = team_data(store, source, team)
    start, end = pd.Timestamp(start), pd.Timestamp(end)
    derived = facilities.lamp_power(td)
    if derived is not None:
        power, basis, said = derived["value"], "logs", derived["source_of_value"]
    else:
        doc = facilities.documented()
        row = facilities.for_team(doc, source, team)
        row = row[row["fact"] == "lamp_power_documented"]
        value = row["value"].iloc[0] if len(row) else ""
        power = float(value) if value != "" else None
        basis = "documented" if power is not None else "gl-gym (not logged or documented)"
        said = row["source_of_value"].iloc[0] if len(row) else "no facility fact"
    doc = facilities.for_team(facilities.documented(), source, team).set_index("fact")
    lamps = doc["value"].get("lamps", "")
    lamp_type = GL.LAMP_TYPE_OF.get(lamps)
    daily = facilities.daily_lamp_power(td, start, end) if derived is not None else {}
    if daily:  # the window's own days: which lamps ran, by what they drew
        power = max(daily.values())
        basis = "logs (the window's days)"
    return {"lamp_power": power, "lamp_power_basis": basis, "lamp_power_source": said,
            "lamp_power_daily": daily, "lamp_type": lamp_type,
            "lamp_type_source": (f"data/facilities.csv lamps = {lamps!r} "
                                 f"({doc['source_of_value'].get('lamps', '')})"
                                 if lamp_type else "no lamp type documented: gl-gym's lamp"),
            "heat_basis": heat_basis(td),
            "daily_energy": facilities.daily_energy(td, start, end)}


def heat_basis(td) -> str:
    """What the team's daily heating energy is: the datasets' own formula from pipe and air
    temperatures (agc2/ReadMe.pdf; the logged value over the formula is 1 to within 1 %), a
    logged value, or not logged."""
    from glaudit.data import facilities  # local: facilities reads the contract's tables

    ratio = facilities.heating_energy_ratio(td, facilities.heat_coefficients(
        facilities.documented()))
    if ratio is None:
        return "not logged"
    if abs(ratio["value"] - 1.0) <= 0.01:
        return ("the dataset's formula 2.1 (t_rail − t_air) + 0.62 (t_grow − t_air) W m-2 "
                "(documented, not metered)")
    return f"logged (read as MJ m-2 d-1; {ratio['value']:.3g} × the dataset's formula)"


def contract_facts(ctx) -> dict:
    """Lamp power and daily energy from a context directory's ``context.json`` (optional)."""
    meta, where = ctx.meta, f"{ctx.id}: context.json"
    power = meta.get("lamp_power")
    if power is not None:
        if not isinstance(power, (int, float)) or not \
                LAMP_POWER_RANGE[0] <= float(power) <= LAMP_POWER_RANGE[1]:
            raise DataError(where, f"lamp_power must be the installed lamp power in W m-2, "
                            f"{LAMP_POWER_RANGE[0]:g}–{LAMP_POWER_RANGE[1]:g}",
                            column="lamp_power", value=power)
    days = meta.get("daily_energy") or []
    if not isinstance(days, list) or not all(isinstance(d, dict) and "date" in d for d in days):
        raise DataError(where, 'daily_energy must be a list of {"date": "YYYY-MM-DD", '
                        '"lamp_kWh_m2": ..., "heat_MJ_m2": ...}', column="daily_energy")
    for d in days:
        for k in ("lamp_kWh_m2", "heat_MJ_m2"):
            v = d.get(k)
            if v is not None and (not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0):
                raise DataError(where, f"daily_energy {k} must be a number ≥ 0",
                                column="daily_energy", value=v)
    lamp_type = meta.get("lamp_type")
    if lamp_type is not None and lamp_type not in GL.LAMP_TYPES:
        raise DataError(where, f"lamp_type must be one of {sorted(GL.LAMP_TYPES)}",
                        column="lamp_type", value=lamp_type)
    return {"lamp_type": lamp_type,
            "lamp_type_source": "context.json lamp_type" if lamp_type else
            "not given in context.json: gl-gym's lamp",
            "heat_basis": "context.json daily_energy" if days else "not given",
            "lamp_power": None if power is None else float(power),
            "lamp_power_basis": "context.json" if power is not None else
            "gl-gym (not given in context.json)",
            "lamp_power_source": "context.json lamp_power" if power is not None else "",
            "daily_energy": [{"date": str(d["date"])[:10], "lamp_kWh_m2": d.get("lamp_kWh_m2"),
                              "heat_MJ_m2": d.get("heat_MJ_m2")} for d in days]}
