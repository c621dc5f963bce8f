"""Open-loop replay of logged greenhouse actions through GreenLight, with parameter vectors.

Given a :class:`~glaudit.data.contract.Context` (logged weather, hourly actions, indoor
targets) and GreenLight parameter overrides, :func:`replay` integrates the whole window in one
CasADi call (``mapaccum`` over a 5-min step function) and returns air temperature, RH, CO2,
vapour pressure and pipe temperature at 5-min resolution and as hourly means.

Mapping of logged actuators to GreenLight controls (all clipped to [0, 1]; hourly logs are held
over their hour):

* ``uVent`` = mean(lee, wind vent opening %) / 100 (GreenLight has one roof vent);
* ``uThScr`` = energy screen % closed / 100; ``uBlScr`` = blackout screen % closed / 100;
* ``uLamp`` = lamp % on / 100;
* ``uCO2`` = logged dosing (kg m-2 h-1) / capacity (phiExtCo2 / aFlr, converted); where only a
  setpoint is logged (AGC1, AGC3): a setpoint-tracking proxy inside the step,
  clip((CO2_sp − CO2_air,sim) / 100 ppm, 0, 1) by day (radiation > 50 W m-2), 0 at night —
  a dosing controller that follows the logged setpoint (an open-loop proxy computed from the
  logged CO2 instead saturates and overdoses: 5,000 ppm in AGC3 windows);
* heating, where a pipe temperature is logged: the logged pipe temperature is *prescribed*.
  GreenLight's pipe temperature is a state driven only by the boiler valve, and a tracking rule
  on it leaves a steady shortfall (4.1 °C RMSE on AGC2 Reference windows, saturated valve in
  January). Instead, at the start of every 5-min step the pipe state is set to the logged
  pipe temperature (the hourly mean held over its hour, like every other logged action; a
  circuit-off reading is taken as the air temperature: :func:`glaudit.data.teams.pipe_temperature`)
  and uBoil is the value at which the modelled pipe temperature does not change at the step's
  start (:func:`pipe_boiler`; GreenLight's pipe balance is affine in uBoil, and uBoil is not
  clipped: it is the closure of a prescribed input, so boiler capacity plays no part). What
  heats the air is then the logged pipe temperature through GreenLight's pipe-to-air transfer.
  (Measured on the 20 replay contexts: interpolating the hourly means linearly between hour
  centres instead misses the logged hourly means by up to 1.9 °C RMSE, because it halves
  one-hour heating pulses; holding them gives the figures of ``05_comparability``.)
  Where only a heating setpoint is logged, the setpoint is tracked with the air temperature
  (uBoil = clip(0.5 °C⁻¹ (T_sp − T_air,sim), 0, 1), capacity-limited); where neither is
  logged the boiler stays off, and ``meta["boiler_mode"]`` says so. The replayed pipe
  temperature's own error against the log is reported (:func:`objective`, ``rmse_pipe``).

Derived parameters are recomputed from base ones (:func:`glaudit.greenlight.parameter_vector`);
gl-gym computes them once. Solver failures, NaN and blow-ups are caught and returned as a failed result.

Integration (``method``): by default CVODES at gl-gym's tolerances runs on the model compiled
to C (:mod:`glaudit.integrate`), about 3× faster per window than gl-gym's integrator on
CasADi's interpreted model, which stays available as the reference (``method="cvodes"``). Over
every replay context the two agree within 0.05 °C, 0.5 pp RH and 5 ppm CO2 (max over a window;
measured: ``benchmarks/replay_throughput.py``; tested: ``tests/test_replay.py``).
:func:`replay_many` integrates many parameter vectors of one context with the inputs they share
prepared once.
"""
from __future__ import annotations

import logging
import os
import sys
import tempfile
from collections.abc import Callable, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import pandas as pd

from glaudit import greenlight as GL
from glaudit import integrate, interrupt, physics
from glaudit.data import grounding
from glaudit.data.contract import HALVES, Context
from glaudit.errors import ConfigError, DataError

STEP_S = 300.0
HEAT_SP_GAIN = 0.5   # uBoil per °C of air below the heating setpoint (no pipe logged)
CO2_BAND = 100.0     # ppm below the logged CO2 setpoint at which the proxy valve is fully open
#: The calibration search's parameters, index -> name (one table: ``glaudit.greenlight``).
PARAMETERS = {i: p.name for i, p in GL.SEARCHED.items()}
#: Every named GreenLight parameter (the searched ones, those the gap effects change, and those
#: read elsewhere), name → index.
BY_NAME = GL.BY_NAME


_sat_vp = physics.saturation_vapour_pressure
ppm_to_mg = physics.ppm_to_mg
mg_to_ppm = physics.mg_to_ppm


def weather_matrix(ctx: Context) -> np.ndarray:
    """The (N, 10) GreenLight disturbance matrix on the context's 5-min weather rows."""
    w = ctx.weather.set_index("time").sort_index()
    w = w.interpolate(method="time", limit_direction="both")
    missing = [c for c in ("radiation", "t_out", "rh_out") if w[c].isna().all()]
    if missing:
        raise DataError(ctx.id, f"weather lacks usable channel(s) {missing}")
    t_out = w["t_out"].to_numpy(float)
    sigma = 5.67e-8
    if "pyrgeo" in w and w["pyrgeo"].notna().any():  # net long-wave, sensor at outdoor temp
        t_sky = ((t_out + 273.15) ** 4 + w["pyrgeo"].fillna(-60.0).to_numpy() / sigma) ** 0.25 - 273.15
    else:
        t_sky = t_out - 20.0
    co2_out = w["co2_out"].fillna(400.0).to_numpy() if "co2_out" in w else np.full(len(w), 400.0)
    wind = w["wind_speed"].fillna(2.0).to_numpy() if "wind_speed" in w else np.full(len(w), 2.0)
    sec_of_year = ((w.index - pd.to_datetime(w.index.year.astype(str) + "-01-01")
                    .tz_localize(w.index.tz)).total_seconds()).to_numpy()
    t_soil = 10 + 5 * np.sin(2 * np.pi * (sec_of_year + 0.625 * 3600 * 24 * 365) / (3600 * 24 * 365))
    d = np.zeros((len(w), 10))
    d[:, 0] = np.clip(w["radiation"].to_numpy(float), 0, None)
    d[:, 1] = t_out
    d[:, 2] = np.clip(w["rh_out"].to_numpy(float), 0, 100) / 100 * _sat_vp(t_out)
    d[:, 3] = ppm_to_mg(t_out, co2_out)
    d[:, 4] = wind
    d[:, 5] = t_sky
    d[:, 6] = t_soil
    return d


def control_inputs(ctx: Context, p: np.ndarray) -> pd.DataFrame:
    """Logged actions mapped to GreenLight controls on the 5-min weather grid (see module doc).

    Returns columns ``co2, thscr, vent, lamp, blscr`` in [0, 1] and the boiler targets
    ``t_pipe_target`` / ``t_heat_target`` (°C, NaN where not logged)."""
    grid = pd.DatetimeIndex(ctx.weather["time"])
    a = ctx.actions.set_index("time").sort_index()
    a = a.reindex(grid, method="ffill").bfill()
    out = pd.DataFrame(index=grid)
    vents = [c for c in ("vent_lee", "vent_wind") if c in a and a[c].notna().any()]
    out["vent"] = (a[vents].mean(axis=1) / 100 if vents else 0.0)
    for src, dst in (("scr_energy", "thscr"), ("scr_blackout", "blscr"), ("lamp", "lamp")):
        out[dst] = a[src] / 100 if src in a and a[src].notna().any() else 0.0
    if grounding.mode(ctx) == "grounded":  # the day's lamp power (see glaudit.data.grounding)
        out["lamp"] = out["lamp"] * grounding.lamp_scale(ctx, grid)
    cap = GL.co2_capacity_kg_m2_h(p)  # kg m-2 h-1 at full valve
    out["co2_sp_target"] = np.nan
    if "co2_dos" in a and a["co2_dos"].notna().any():
        out["co2"] = a["co2_dos"] / cap
    elif "co2_sp" in a and a["co2_sp"].notna().any():
        out["co2"] = 0.0  # computed inside the step from the simulated CO2 (see module doc)
        out["co2_sp_target"] = a["co2_sp"].to_numpy()
    else:
        out["co2"] = 0.0
    cols = ["co2", "thscr", "vent", "lamp", "blscr"]
    out[cols] = out[cols].fillna(0.0).clip(0.0, 1.0)
    rail, grow = pipe_columns(ctx)
    out["t_pipe_target"] = a[rail] if rail in a else np.nan
    out["t_heat_target"] = a["t_heat_sp"] if "t_heat_sp" in a else np.nan
    out["t_pipe_grow_target"] = a[grow] if grow is not None else np.nan
    return out


def pipe_columns(ctx: Context) -> tuple[str, str | None]:
    """The logged pipe columns the replay prescribes: (rail pipe, grow pipe or None). gl-gym
    inputs: ``t_pipe`` (the hotter circuit) alone; grounded inputs: each circuit by itself,
    where logged (:mod:`glaudit.data.grounding`)."""
    if grounding.mode(ctx) != "grounded":
        return "t_pipe", None
    a = ctx.actions
    logged = [c for c in ("t_pipe_low", "t_pipe_grow") if c in a and a[c].notna().any()]
    return ("t_pipe_low" if "t_pipe_low" in logged else "t_pipe",
            "t_pipe_grow" if "t_pipe_grow" in logged else None)


#: Integration methods of :func:`replay`: ``"compiled"`` (default: CVODES at gl-gym's
#: tolerances on the model compiled to C, :mod:`glaudit.integrate`) and ``"cvodes"``
#: (gl-gym's own integrator on CasADi's interpreted model: the reference the fast path is checked
#: against, ``benchmarks/replay_throughput.py`` and ``tests/test_replay.py``).
METHODS = ("compiled", "cvodes")
DEFAULT_METHOD = "compiled"


def pipe_boiler(x, uo, tg, d, p):
    """(state with the pipe set to the logged temperature ``tg[0]`` (°C), uBoil) for one step
    under a prescribed pipe temperature: uBoil makes GreenLight's pipe derivative zero at the
    step's start (the derivative is affine in uBoil). CasADi SX or numbers."""
    import casadi as ca
    from gl_gym.models.GreenLight.ode import ODE

    xr = ca.vertcat(x[:9], tg[0], x[10:])
    f0 = ODE(xr, ca.vertcat(0, uo), d, p)[9]
    f1 = ODE(xr, ca.vertcat(1, uo), d, p)[9]
    return xr, -f0 / (f1 - f0)


@lru_cache(maxsize=1)
def pipe_boiler_function():
    """:func:`pipe_boiler` as a CasADi function (x, uo, pipe °C, d, p) -> (x0, uBoil), for step
    loops outside the replay (tests, benchmarks)."""
    import casadi as ca

    x, uo, d, p = ca.SX.sym("x", 28), ca.SX.sym("uo", 5), ca.SX.sym("d", 10), ca.SX.sym("p", 208)
    pipe = ca.SX.sym("pipe")
    xr, boil = pipe_boiler(x, uo, ca.vertcat(pipe, ca.SX.zeros(len(TARGET_ROWS) - 1)), d, p)
    return ca.Function("pipe_boiler", [x, uo, pipe, d, p], [xr, boil])


def _logged_controls(x, uo, tg, d, p):
    """The step's start state and its six GreenLight controls (SX): the pipe prescription (or,
    without a logged pipe, the heating-setpoint rule), the grow pipe's prescription under
    grounded inputs (state 19 set to the logged grow-pipe temperature) and the CO2 setpoint
    proxy computed from the state at the step's start, the other logged actions held."""
    import casadi as ca

    grow = tg[6] > 0.5
    x = ca.if_else(grow, ca.vertcat(x[:19], tg[5], x[20:]), x)
    xr, boil_pipe = pipe_boiler(x, uo, tg, d, p)
    boil_air = ca.fmin(1, ca.fmax(0, HEAT_SP_GAIN * (tg[1] - x[2])))
    prescribed = tg[2] > 0.5
    boil = ca.if_else(prescribed, boil_pipe, boil_air)
    x0 = ca.if_else(prescribed, xr, x)
    co2_ppm = mg_to_ppm(x[2], x[0])
    co2_sp = ca.fmin(1, ca.fmax(0, (tg[3] - co2_ppm) / CO2_BAND)) * (d[0] > physics.DAY_RADIATION)
    co2 = ca.if_else(tg[4] > 0.5, co2_sp, uo[0])
    return x0, ca.vertcat(boil, co2, uo[1:])


def grow_pipe_heat(x0, u, d, p):
    """The heat the grow pipes give off at the step's start, W m-2 (to the air by convection
    and to the canopy by radiation: −capGroPipe · dT_grow/dt, GreenLight having no boiler
    input into the grow circuit). SX."""
    from gl_gym.models.GreenLight.ode import ODE

    return -ODE(x0, u, d, p)[19] * p[GL.ix.capGroPipe]


#: Rows of the per-step target matrix (see :func:`_prepare`).
TARGET_ROWS = ("pipe", "heat_sp", "pipe_prescribed", "co2_sp", "use_co2_sp", "pipe_grow",
               "grow_prescribed")


@lru_cache(maxsize=8)
def _step_function(method: str = DEFAULT_METHOD, dt: float = STEP_S, sources: bool = False):
    """CasADi step G(x, u5, targets, d, p) -> (x_next, [uBoil, uCO2]) with the pipe
    prescription, the heating-setpoint rule and the CO2 proxy inside, integrated by ``method``
    (see :data:`METHODS`); with ``sources``, G(x, u5, targets, d, p, s) adds the three source
    terms ``s`` (:data:`glaudit.integrate.SOURCES`) to the air's balances (on the reference
    path too, by CasADi's interpreted CVODES on the same model: gl-gym's has no sources)."""
    import casadi as ca

    _check_method(method)
    x = ca.SX.sym("x", 28)
    uo = ca.SX.sym("uo", 5)      # co2, thscr, vent, lamp, blscr
    tg = ca.SX.sym("tg", len(TARGET_ROWS))
    d = ca.SX.sym("d", 10)
    p = ca.SX.sym("p", 208)
    x0, u = _logged_controls(x, uo, tg, d, p)
    q_grow = ca.if_else(tg[6] > 0.5, grow_pipe_heat(x0, u, d, p), 0)
    if sources:
        s = ca.SX.sym("s", integrate.NS)
        F = integrate.cvodes(dt, compile_model=method != "cvodes", sources=True)
        xn = F(x0=x0, u=u, p=ca.vertcat(d, p, s))["xf"]
        return ca.Function("Gs", [x, uo, tg, d, p, s], [xn, ca.vertcat(u[:2], q_grow)])
    if method == "cvodes":
        from gl_gym.models.GreenLight.utils import define_model

        F = define_model(nx=28, nu=6, nd=10, n_params=208, dt=dt)
    else:
        F = integrate.cvodes(dt)
    xn = F(x0=x0, u=u, p=ca.vertcat(d, p))["xf"]
    return ca.Function("G", [x, uo, tg, d, p], [xn, ca.vertcat(u[:2], q_grow)])


@lru_cache(maxsize=16)
def _window_function(n: int, method: str = DEFAULT_METHOD, sources: bool = False):
    """The step function accumulated over ``n`` steps (built once per window length)."""
    return _step_function(method, sources=sources).mapaccum(n)


def warm_up(n: int = 864, method: str = DEFAULT_METHOD) -> bool:
    """Build (or load the compiled) CasADi functions in this process, e.g. in each worker."""
    _window_function(n, method)
    return True


@dataclass
class Scenario:
    """Changes to the replayed greenhouse beyond the parameter overrides of a candidate: what
    the named gap effects of :mod:`glaudit.gap.effects` are made of.

    * ``params``: GreenLight parameters (index or name → value) used for the integration only;
      logged actions are still mapped to controls with the candidate's own parameters, so that
      e.g. a larger CO2 capacity delivers more CO2 for the same logged dose;
    * ``weather``: functions ``d -> d`` on the (N, 10) disturbance matrix;
    * ``observe``: functions ``states -> states`` on the 5-min simulated climate before hourly
      means are taken (sensor offsets and lags: what the logger would have recorded);
    * ``sources``: functions ``d -> s`` from the (N, 10) disturbance matrix to (N, 3) extra
      sources into the main compartment's air, held over each 5-min step: heat (W m-2), water
      vapour (kg m-2 s-1), CO2 (mg m-2 s-1) (:data:`glaudit.integrate.SOURCES`), summed. Terms
      outside the effect library: :mod:`glaudit.gap.discover` fits them, the benchmark's
      driver twins withhold them.
    """

    params: dict = field(default_factory=dict)
    weather: list[Callable[[np.ndarray], np.ndarray]] = field(default_factory=list)
    observe: list[Callable[[pd.DataFrame], pd.DataFrame]] = field(default_factory=list)
    sources: list[Callable[[np.ndarray], np.ndarray]] = field(default_factory=list)


@dataclass
class ReplayResult:
    """Simulated indoor climate of one context under one parameter vector."""

    context: str
    ok: bool
    error: str = ""
    #: 5-min: t_air, rh_air, co2_air, vp_air, t_pipe (°C), u_boil, u_co2 (-), q_grow (W m-2)
    states: pd.DataFrame | None = None
    hourly: pd.DataFrame | None = None
    meta: dict = field(default_factory=dict)


def initial_state(ctx: Context, d0: np.ndarray) -> np.ndarray:
    """GreenLight's initial state with air T, RH, CO2 and pipe temperature from the logs."""
    from gl_gym.environments.utils import init_state

    x = np.asarray(init_state(d0), dtype=float)
    first = ctx.indoor.dropna(subset=["t_air", "rh_air", "co2_air"])
    if first.empty:
        raise DataError(ctx.id, "indoor log has no complete row to start from")
    r = first.iloc[0]
    t = float(r["t_air"])
    x[[2, 3, 5, 7, 8, 17, 18, 19, 20]] = t
    x[4] = x[21] = t + 1.0
    x[10] = t
    x[15] = x[16] = float(r["rh_air"]) / 100 * _sat_vp(t)
    x[0] = x[1] = ppm_to_mg(t, float(r["co2_air"]))
    pipe = ctx.actions["t_pipe"].dropna() if "t_pipe" in ctx.actions else pd.Series(dtype=float)
    x[9] = float(pipe.iloc[0]) if len(pipe) else t
    return x


#: Threads of one batched call (:func:`replay_many`). Measured on 2 cores: a two-thread CasADi
#: ``map`` gives 1.0–1.1× (each call checks its memory out under a mutex), two worker processes
#: 1.3–1.8×; so one thread by default and processes (:mod:`glaudit.executor`) across contexts.
THREADS = 1


@dataclass
class _Inputs:
    """A window's integration inputs under one parameter vector (see :func:`replay`)."""

    x0: np.ndarray
    controls: np.ndarray   # (5, n): co2, thscr, vent, lamp, blscr
    targets: np.ndarray    # (5, n): rows TARGET_ROWS
    d: np.ndarray          # (n, 10) weather
    p: np.ndarray          # (208,) integration parameters
    meta: dict
    sources: np.ndarray | None = None   # (n, 3) extra sources (Scenario.sources), or None


def _prepare(ctx: Context, overrides: Mapping | None, scenario: Scenario,
             shared: dict | None = None) -> _Inputs | str:
    """The integration inputs, or the reason (a string) why the context cannot be replayed.
    ``shared`` (a dict kept across the candidates of one context) holds the weather matrix and
    the control table, which depend on a candidate only through its CO2 capacity."""
    shared = {} if shared is None else shared
    grounded = grounding.parameters(ctx)
    p_controls = GL.parameter_vector({**grounded, **dict(overrides or {})})
    p = GL.parameter_vector({**grounded, **dict(overrides or {}), **scenario.params}) \
        if scenario.params else p_controls
    try:
        if "weather" not in shared:
            shared["weather"] = weather_matrix(ctx)
        d = shared["weather"].copy()
        for change in scenario.weather:
            d = change(d)
        cap = ("controls", float(p_controls[GL.ix.phiExtCo2]), float(p_controls[GL.ix.aFlr]))
        if cap not in shared:
            shared[cap] = control_inputs(ctx, p_controls)
        u = shared[cap]
        x0 = initial_state(ctx, d[0])
    except DataError as exc:
        return f"input: {exc}"
    n = len(d)
    use_pipe = u["t_pipe_target"].notna().any()
    targets = np.zeros((len(TARGET_ROWS), n))
    if use_pipe:
        targets[0] = u["t_pipe_target"].ffill().bfill().to_numpy()
        targets[2] = 1.0
    elif u["t_heat_target"].notna().any():
        targets[1] = u["t_heat_target"].ffill().bfill().to_numpy()
    else:
        targets[1] = -100.0  # no heating information: boiler stays off
    if u["t_pipe_grow_target"].notna().any():
        targets[5] = u["t_pipe_grow_target"].ffill().bfill().to_numpy()
        targets[6] = 1.0
    use_sp = u["co2_sp_target"].notna().any()
    if use_sp:
        targets[3] = u["co2_sp_target"].ffill().bfill().to_numpy()
        targets[4] = 1.0
    heating_logged = use_pipe or u["t_heat_target"].notna().any()
    meta = {"boiler_mode": "pipe prescribed" if use_pipe else "heating setpoint" if heating_logged
            else "off (no pipe temperature or heating setpoint logged)",
            "co2_mode": "setpoint tracking" if use_sp else "logged dosing",
            "co2_capacity_kg_m2_h": float(GL.co2_capacity_kg_m2_h(p)),
            "inputs": grounding.mode(ctx), "grow_pipe_prescribed": bool(targets[6].any()),
            "lamp_power_W_m2": float(p[GL.ix.thetaLampMax]),
            "boiler_W_m2": float(p[GL.ix.pBoil] / p[GL.ix.aFlr])}
    sources = None
    if scenario.sources:
        sources = np.zeros((n, integrate.NS))
        for term in scenario.sources:
            sources = sources + np.asarray(term(d), float).reshape(n, integrate.NS)
        if not np.isfinite(sources).all():
            return "input: a source term is not finite"
    return _Inputs(x0, u[["co2", "thscr", "vent", "lamp", "blscr"]].to_numpy().T, targets, d,
                   p, meta, sources)


def _checked(X, B) -> tuple:
    X, B = np.asarray(X), np.asarray(B)
    if not np.isfinite(X).all() or np.abs(X[2]).max() > 80:
        return (None, None), "blow-up: non-finite or |T_air| > 80 °C"
    return (X, B), ""


@contextmanager
def quiet_solver():
    """CasADi's own warnings, which its C++ code writes to the process's standard error (NaN
    in a Jacobian, step-size failures: kilobytes per failed window), go to a temporary file
    and from there to the ``glaudit.replay`` log (shown with ``glaudit -v``), not to the user's
    terminal; the failure itself is reported as one line by the caller."""
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # no real stderr (e.g. captured): nothing to do
        try:
            yield
        finally:
            interrupt.check()
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile() as sink:
        os.dup2(sink.fileno(), fd)
        try:
            yield
        finally:
            os.dup2(saved, fd)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode(errors="replace").strip()
            if text:
                logging.getLogger("glaudit.replay").info(
                    "solver messages (%d lines):\n%s", len(text.splitlines()), text)
            interrupt.check()  # a Ctrl-C the solver consumed (or turned into its own error)


def _integrate(inp: _Inputs, method: str):
    """((X, B), "") from one ``mapaccum`` call over the window, or ((None, None), reason) when the solver
    raises, or the states are non-finite or blow up (|T_air| > 80 °C)."""
    try:
        with quiet_solver():
            if inp.sources is None:
                out = _window_function(len(inp.d), method)(
                    inp.x0, inp.controls, inp.targets, inp.d.T, inp.p)
            else:
                out = _window_function(len(inp.d), method, True)(
                    inp.x0, inp.controls, inp.targets, inp.d.T, inp.p, inp.sources.T)
        return _checked(*out)
    except RuntimeError as exc:
        return (None, None), f"solver: {str(exc).splitlines()[0][:200]}"


@lru_cache(maxsize=16)
def _batch_function(n: int, m: int, method: str, threads: int):
    return _window_function(n, method).map(m, "thread", threads)


def _integrate_many(batch: list[_Inputs], method: str, threads: int) -> list:
    """:func:`_integrate` of windows of one length in one threaded CasADi ``map`` call; when
    that call raises, each window is integrated alone so that one failure stays one failure."""
    n, m = len(batch[0].d), len(batch)
    if threads <= 1 or m == 1 or any(b.sources is not None for b in batch):
        # a one-thread map is slower than one call per window
        return [_integrate(b, method) for b in batch]
    try:
        with quiet_solver():
            X, B = _batch_function(n, m, method, threads)(
                np.column_stack([b.x0 for b in batch]),
                np.hstack([b.controls for b in batch]), np.hstack([b.targets for b in batch]),
                np.hstack([b.d.T for b in batch]),
                np.hstack([np.repeat(b.p[:, None], n, axis=1) for b in batch]))
    except RuntimeError:
        return [_integrate(b, method) for b in batch]
    X, B = np.asarray(X), np.asarray(B)
    return [_checked(X[:, k * n:(k + 1) * n], B[:, k * n:(k + 1) * n]) for k in range(m)]


def _result(ctx: Context, inp: _Inputs, out, method: str, fallback: str,
            scenario: Scenario) -> ReplayResult:
    (X, B), failure = out
    if failure:
        return ReplayResult(ctx.id, False, failure, meta={"method": method,
                                                          "fast_path_failure": fallback})
    t_air = X[2]
    states = pd.DataFrame({"time": (ctx.weather["time"] + pd.Timedelta(seconds=STEP_S)).array,
                           "t_air": t_air,
                           "rh_air": np.clip(100 * X[15] / _sat_vp(t_air), 0, 100),
                           "co2_air": mg_to_ppm(t_air, X[0]),
                           "vp_air": X[15], "t_pipe": X[9], "u_boil": B[0], "u_co2": B[1],
                           "q_grow": B[2]})
    meta = {**inp.meta, "method": "cvodes" if fallback else method, "fast_path_failure": fallback}
    return observe(ReplayResult(ctx.id, True, states=states, meta=meta), ctx, scenario.observe)


def _check_method(method: str | None) -> str:
    method = method or DEFAULT_METHOD
    if method not in METHODS:
        raise ConfigError(f"unknown replay method {method!r}; known: {', '.join(METHODS)}")
    return method


def _with_fallback(inp: _Inputs, out, method: str) -> tuple:
    """A failed fast-path window integrated again with the reference CVODES path."""
    if out[1] and method != "cvodes":
        return _integrate(inp, "cvodes"), out[1]
    return out, ""


def replay(ctx: Context, overrides: Mapping | None = None,
           scenario: Scenario | None = None, method: str | None = None) -> ReplayResult:
    """Integrate the context's window open loop in one CasADi call; never raises for solver
    trouble (returns ``ok=False`` with the reason). ``scenario`` adds model changes on top of
    the parameter ``overrides`` (see :class:`Scenario`). ``method`` is one of :data:`METHODS`
    (default :data:`DEFAULT_METHOD`); when the fast path fails the window is integrated again
    with CVODES and ``meta["fast_path_failure"]`` says why."""
    return replay_many(ctx, [overrides], [scenario], method)[0]


def replay_many(ctx: Context, overrides: list[Mapping | None],
                scenarios: list[Scenario | None] | None = None, method: str | None = None,
                threads: int = THREADS) -> list[ReplayResult]:
    """:func:`replay` of one context under many parameter vectors (and scenarios), with the
    inputs they share (weather matrix, control table) prepared once and, for ``threads`` > 1,
    all windows integrated in one threaded CasADi ``map`` call. The results are those of
    :func:`replay`, in order (``tests/test_replay.py`` checks they are identical)."""
    method = _check_method(method)
    scenarios = [s or Scenario() for s in (scenarios or [None] * len(overrides))]
    if len(scenarios) != len(overrides):
        raise ConfigError(f"{len(overrides)} parameter vectors but {len(scenarios)} scenarios")
    shared: dict = {}
    prepared = [_prepare(ctx, o, s, shared) for o, s in zip(overrides, scenarios)]
    ready = [k for k, inp in enumerate(prepared) if not isinstance(inp, str)]
    outs = dict(zip(ready, _integrate_many([prepared[k] for k in ready], method, threads)
                    if ready else []))
    results = []
    for k, (inp, scenario) in enumerate(zip(prepared, scenarios)):
        if k not in outs:  # the inputs could not be prepared: the reason is the string
            results.append(ReplayResult(ctx.id, False, inp))
            continue
        out, fallback = _with_fallback(inp, outs[k], method)
        results.append(_result(ctx, inp, out, method, fallback, scenario))
    return results


def observe(res: ReplayResult, ctx: Context,
            changes: list[Callable[[pd.DataFrame], pd.DataFrame]] = ()) -> ReplayResult:
    """Apply sensor-side changes to a replay's 5-min states and (re)take the hourly means on
    the context's indoor rows; the input result is left as it is."""
    if not res.ok:
        return res
    states = res.states
    for change in changes:
        states = change(states.copy())
    hourly = (states.set_index("time").resample("1h", label="left", closed="left").mean()
              .reindex(pd.DatetimeIndex(ctx.indoor["time"])).reset_index()
              .rename(columns={"index": "time"}))
    return ReplayResult(res.context, True, states=states, hourly=hourly, meta=dict(res.meta))


def rmse(sim, obs) -> float:
    sim, obs = np.asarray(sim, float), np.asarray(obs, float)
    m = np.isfinite(sim) & np.isfinite(obs)
    return float(np.sqrt(np.mean((sim[m] - obs[m]) ** 2))) if m.any() else float("nan")


def objective(res: ReplayResult, ctx: Context, half: str = "validation") -> dict:
    """J (:data:`glaudit.physics.J_FORMULA`) over the valid hourly rows of ``half``, and
    the pipe-temperature RMSE of the replay itself."""
    if not res.ok:
        return {"J": float("nan"), "rmse_t": float("nan"), "rmse_rh": float("nan"),
                "rmse_co2": float("nan"), "rmse_pipe": float("nan"), "error": res.error}
    h = res.hourly.assign(valid=ctx.actions["valid"].to_numpy())
    obs = ctx.indoor
    if half not in HALVES:
        raise ConfigError(f"half must be one of {HALVES}, not {half!r}")
    pick = (h["time"] >= ctx.split_time) if half == "validation" else (h["time"] < ctx.split_time)
    pick &= h["valid"].astype(bool)
    out = {"rmse_t": rmse(h.loc[pick, "t_air"], obs.loc[pick, "t_air"]),
           "rmse_rh": rmse(h.loc[pick, "rh_air"], obs.loc[pick, "rh_air"]),
           "rmse_co2": rmse(h.loc[pick, "co2_air"], obs.loc[pick, "co2_air"]),
           "rmse_pipe": rmse(h.loc[pick, "t_pipe"], ctx.actions.loc[pick, "t_pipe"])
           if "t_pipe" in ctx.actions else float("nan"), "error": ""}
    out["J"] = physics.j_value(out["rmse_t"], out["rmse_rh"], out["rmse_co2"])
    return out
