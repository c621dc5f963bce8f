"""Registry of named unmodelled effects: physically meaningful changes to the replayed greenhouse.

Each effect is one :class:`Effect` entry: a name, a one-line description, the units of its
magnitude, a prior range ``[low, high]`` and the ``default`` magnitude at which it changes
nothing (GreenLight as gl-gym 0.3.2 ships it, or zero for sensor errors). ``apply`` adds the
effect at a magnitude to a :class:`glaudit.replay.Scenario`. Two kinds:

* ``model`` effects change the dynamics (GreenLight parameters, derived ones recomputed by
  :func:`glaudit.greenlight.parameter_vector`, or the weather that drives the model) and need a
  new integration;
* ``sensor`` effects change what the logger records of the simulated climate (offset, lag) and
  are applied to the 5-min states of an existing replay.

Adding an effect means adding one ``register(Effect(...))`` entry below (and its test in
``tests/test_gap_effects.py``); nothing else needs to change.
"""
from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Callable, Mapping

import numpy as np

from glaudit import greenlight as GL
from glaudit import replay as R
from glaudit.errors import ConfigError
from glaudit.ranges import from_unit, to_unit

KINDS = ("model", "sensor")


@dataclass(frozen=True)
class Effect:
    """One named effect; magnitudes are in :attr:`units`."""

    name: str
    description: str
    units: str
    low: float
    high: float
    default: float
    apply: Callable[[R.Scenario, float], None]
    kind: str = "model"
    log_scale: bool = False     # fitted in log space (the range spans orders of magnitude)
    channel: str | None = None  # the logged channel a sensor effect acts on
    source: str = ""            # where the prior range comes from (required)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"effect {self.name}: kind {self.kind!r} not in {KINDS}")
        if not self.source.strip():
            raise ValueError(f"effect {self.name}: its prior range needs a stated source")
        if not self.low <= self.default <= self.high:
            raise ValueError(f"effect {self.name}: default {self.default} outside "
                             f"[{self.low}, {self.high}]")

    def check(self, value) -> float:
        """``value`` as a float inside the prior range, else a :class:`ConfigError`."""
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ConfigError(f"effect {self.name}: magnitude {value!r} is not a number "
                              f"(units: {self.units})") from None
        if not np.isfinite(v) or not self.low <= v <= self.high:
            raise ConfigError(f"effect {self.name}: magnitude {value!r} is outside its prior "
                              f"range [{self.low:g}, {self.high:g}] {self.units}")
        return v

    # fitting coordinate: 0 .. 1 over the (log-)range
    def to_unit(self, value: float) -> float:
        return to_unit(value, self.low, self.high, self.log_scale)

    def from_unit(self, z: float) -> float:
        return from_unit(float(np.clip(z, 0.0, 1.0)), self.low, self.high, self.log_scale)

    def toward_bound(self, fraction: float) -> float:
        """The magnitude ``fraction`` of the way from the default to the farther bound (in the
        fitting coordinate): the benchmark's withheld magnitudes are 0.4 and 0.8."""
        z0 = self.to_unit(self.default)
        far = 1.0 if (1.0 - z0) >= z0 else 0.0
        return self.from_unit(z0 + fraction * (far - z0))

    def at_bound(self, value) -> str | None:
        """``"low"`` or ``"high"`` when ``value`` lies within :data:`AT_BOUND` of that end of
        the prior range (in the fitting coordinate) and that end is not the default (a lag
        fitted to 0 is no lag, not a bound); else None."""
        if value is None or not np.isfinite(value):
            return None
        z, z0 = self.to_unit(float(value)), self.to_unit(self.default)
        if z <= AT_BOUND and z0 > AT_BOUND:
            return "low"
        if z >= 1.0 - AT_BOUND and z0 < 1.0 - AT_BOUND:
            return "high"
        return None

    def record(self) -> dict:
        """The public description (``glaudit effects --json``)."""
        return {"name": self.name, "description": self.description, "units": self.units,
                "low": self.low, "high": self.high, "default": self.default,
                "kind": self.kind, "log_scale": self.log_scale, "channel": self.channel,
                "source": self.source}


#: A fitted magnitude this close to an end of its prior range (fitting coordinate, 0..1) is
#: at that bound: the window asks for more than the physical range allows.
AT_BOUND = 0.02


EFFECTS: dict[str, Effect] = {}


def register(effect: Effect) -> Effect:
    if effect.name in EFFECTS:
        raise ValueError(f"effect {effect.name!r} registered twice")
    EFFECTS[effect.name] = effect
    return effect


def get(name: str) -> Effect:
    try:
        return EFFECTS[name]
    except KeyError:
        raise ConfigError(f"unknown effect {name!r}; known: {sorted(EFFECTS)} "
                          f"(see `glaudit effects`)") from None


def names(selection: str | list[str] | None = "all") -> list[str]:
    """Effect names from ``"all"``, a comma-separated string or a list (each checked)."""
    if selection in (None, "all"):
        return list(EFFECTS)
    items = selection.split(",") if isinstance(selection, str) else list(selection)
    items = [s.strip() for s in items if s.strip()]
    if not items:
        raise ConfigError("no effect named; give 'all' or NAME,NAME,...")
    return [get(s).name for s in items]


def scenario(values: Mapping[str, float]) -> R.Scenario:
    """One :class:`~glaudit.replay.Scenario` with every named effect at its magnitude."""
    sc = R.Scenario()
    for name, value in values.items():
        e = get(name)
        e.apply(sc, e.check(value))
    return sc


def parse_assignment(text: str) -> tuple[str, float]:
    """``NAME=VALUE`` (as on the command line) to a checked (name, magnitude)."""
    if "=" not in text:
        raise ConfigError(f"--effect {text!r}: expected NAME=VALUE, e.g. leakage=1e-4")
    name, value = text.split("=", 1)
    e = get(name.strip())
    return e.name, e.check(value.strip())


# ------------------------------------------------------------------------- helpers
_FLOOR = float(GL.default_parameters()[GL.ix.aFlr])  # m²: GreenLight's floor area (gap replays use it)


def _param(name: str, scale: Callable[[float], float] = lambda v: v):
    def apply(sc: R.Scenario, v: float) -> None:
        sc.params[name] = scale(v)
    return apply


def _air_height(sc: R.Scenario, v: float) -> None:
    p = GL.default_parameters()
    top = float(p[GL.ix.hGh] - p[GL.ix.hAir])  # 0.5 m top layer
    sc.params["hAir"] = v
    sc.params["hGh"] = v + top


def _outdoor_co2(sc: R.Scenario, v: float) -> None:
    def change(d: np.ndarray) -> np.ndarray:
        d = d.copy()
        d[:, 3] = d[:, 3] + R.ppm_to_mg(d[:, 1], v)
        return d
    sc.weather.append(change)


def _offset(column: str, lo: float = -np.inf, hi: float = np.inf):
    def apply(sc: R.Scenario, v: float) -> None:
        def change(states):
            states[column] = np.clip(states[column].to_numpy() + v, lo, hi)
            return states
        sc.observe.append(change)
    return apply


def first_order_lag(x: np.ndarray, tau_s: float, dt_s: float = R.STEP_S) -> np.ndarray:
    """A sensor with time constant ``tau_s`` (s) reading ``x`` sampled every ``dt_s`` (s):
    exact discretisation y_k = a y_{k-1} + (1 − a) x_k, a = exp(−dt/τ), starting at x_0."""
    x = np.asarray(x, float)
    if tau_s <= 0 or len(x) == 0:
        return x.copy()
    from scipy.signal import lfilter

    a = np.exp(-dt_s / tau_s)
    y, _ = lfilter([1 - a], [1, -a], x, zi=[a * x[0]])
    return y


def _lag(column: str):
    def apply(sc: R.Scenario, v: float) -> None:
        def change(states):
            states[column] = first_order_lag(states[column].to_numpy(), 60.0 * v)
            return states
        sc.observe.append(change)
    return apply


# ------------------------------------------------------------------------- the library
register(Effect(
    "leakage", "infiltration through the cover (GreenLight cLeakage): air exchange with the "
    "outside that no vent opening explains", "m3 s-1 m-2 Pa-1 (cLeakage)", 1e-5, 1e-3, 3e-5,
    _param("cLeakage"), log_scale=True,
    source="gl-gym 3e-5, GreenLight's Vanthoor et al. (2011) default 1e-4; the range, a tight "
           "new glasshouse to a leaky old one, spans a factor 3 below and 30 above gl-gym's"))
register(Effect(
    "vent_discharge", "ventilation discharge coefficient of the roof vents (cDgh): how much "
    "air a given opening exchanges", "- (cDgh)", 0.05, 1.0, 0.35, _param("cDgh"),
    source="a discharge coefficient is at most 1 by definition; gl-gym 0.35, Vanthoor et al. "
           "(2011) 0.75; below 0.05 an opening exchanges almost nothing"))
register(Effect(
    "wind_ventilation", "wind-driven ventilation (wind pressure coefficient cWgh): exchange "
    "through open vents that grows with wind speed", "- (cWgh)", 0.002, 0.2, 0.02,
    _param("cWgh"), log_scale=True,
    source="gl-gym 0.02, Vanthoor et al. (2011) 0.09; a factor 10 either way of gl-gym's"))
register(Effect(
    "cover_heat_transfer", "convective heat exchange between indoor air and the cover "
    "(cHecIn): a leakier or better-insulated envelope", "W m-2 K-1 (cHecIn)", 1.0, 12.0, 3.5,
    _param("cHecIn"),
    source="gl-gym 3.5, Vanthoor et al. (2011) 1.86 W m-2 K-1; the range spans still to "
           "strongly stirred indoor air at a glass cover"))
register(Effect(
    "air_height", "effective height of the main air compartment (hAir; the 0.5 m top layer "
    "kept): air heat, vapour and CO2 capacity, derived capacities recomputed", "m (hAir)",
    2.5, 10.0, 5.7, _air_height,
    source="Venlo glasshouses: gutter heights 4-7 m (gl-gym's mean height 6.2 m); 2.5-10 m "
           "spans a low older house to a high modern one with its air above the screen"))
register(Effect(
    "pipe_coupling", "heating-pipe length per floor area (lPipe): pipe-to-air heat transfer "
    "for the same pipe temperature (pipe capacity and surface recomputed)",
    "m m-2 (lPipe)", 0.4, 4.0, 1.3375, _param("lPipe"), log_scale=True,
    source="gl-gym 1.3375 m m-2 (51 mm rail pipes, Vanthoor et al. 2011); a Venlo "
           "pipe-rail system has 1-2 m m-2, below 0.4 or above 4 is not a heating system"))
register(Effect(
    "heating_capacity", "boiler capacity per floor area (pBoil / aFlr): limits heating when "
    "the valve saturates (only where heating follows a logged setpoint: a logged pipe "
    "temperature is prescribed, so capacity plays no part there)", "W m-2 (pBoil / aFlr)", 20.0, 400.0, 130.0,
    _param("pBoil", lambda v: v * _FLOOR), log_scale=True,
    source="gl-gym 130 W m-2 (pBoil / aFlr); Dutch glasshouse heating systems are sized "
           "for 100-250 W m-2; 20-400 spans an undersized to an oversized one"))
register(Effect(
    "co2_injection", "CO2 actually delivered per logged dose (or, under setpoint tracking, "
    "the injection capacity), as a multiple of the replayed one", "x logged dose (-)",
    0.2, 3.0, 1.0, _param("phiExtCo2", lambda v: v * 5.0 * _FLOOR), log_scale=True,
    source="a dosing meter or a supply capacity off by a factor 5 down or 3 up: gl-gym's "
           "capacity 5 mg m-2 s-1 (180 kg ha-1 h-1) against 100-250 kg ha-1 h-1 of pure CO2 "
           "supply in Dutch practice"))
register(Effect(
    "outdoor_co2", "outdoor CO2 above the replayed level (gl-gym fixes 400 ppm where it is "
    "not logged)", "ppm", -30.0, 150.0, 0.0, _outdoor_co2,
    source="outdoor CO2 2019-2022: 410-420 ppm annual means (NOAA Mauna Loa), with night-time "
           "enrichment near the ground over land and near combustion of the order of 100 ppm; "
           "-30 ppm allows for daytime drawdown over a crop canopy"))
register(Effect(
    "lamp_power", "electrical power of the lamps at full output (thetaLampMax): lamp heat and "
    "PAR", "W m-2 (thetaLampMax)", 20.0, 300.0, 116.0, _param("thetaLampMax"),
    log_scale=True,
    source="gl-gym 116 W m-2; installed HPS or LED power of Dutch glasshouses 50-250 W m-2 "
           "(the AGC compartments: 117-143, data/facilities.csv); left out of the library "
           "where the log measures it (grounded inputs)"))
register(Effect(
    "lamp_air_heat", "share of the lamps' electrical power released in the greenhouse (as PAR, "
    "NIR and heat) rather than removed by lamp cooling (1 - etaLampCool)",
    "- (1 - etaLampCool)", 0.34, 1.0, 0.37, _param("etaLampCool", lambda v: 1.0 - v),
    source="gl-gym 0.37 (etaLampCool 0.63: lamps whose heat is mostly removed by cooling); "
           "1 for HPS or passively cooled LED, whose whole electrical power ends up in the "
           "greenhouse; 0.34 is the most an active lamp cooling removes"))
register(Effect(
    "screen_insulation", "air flux through the closed thermal screen (kThScr): a leakier or "
    "tighter screen", "m3 m-2 K-0.66 s-1 (kThScr)", 5e-5, 5e-3, 5e-4, _param("kThScr"),
    log_scale=True,
    source="gl-gym 5e-4 (an energy screen, Katzin et al. 2020); a factor 10 either way spans a "
           "tight blackout-grade screen to a gapped, open-weave one"))
register(Effect(
    "crop_transpiration", "crop transpiration scale: minimum stomatal conductance as a multiple "
    "of GreenLight's (rSMin = 82 s m-1 / factor)", "x (1 / rSMin)", 0.25, 4.0, 1.0,
    _param("rSMin", lambda v: 82.0 / v), log_scale=True,
    source="GreenLight's rSMin 82 s m-1 (Stanghellini 1987, tomato); minimum stomatal "
           "resistances of greenhouse crops 20-330 s m-1 (a factor 4 either way)"))
register(Effect(
    "crop_co2_uptake", "crop CO2 uptake scale: maximum electron transport rate as a multiple "
    "of GreenLight's (J25max = 210 umol m-2 s-1 x factor)", "x (J25max)", 0.25, 3.0, 1.0,
    _param("j25LeafMax", lambda v: 210.0 * v), log_scale=True,
    source="GreenLight's J25max 210 umol m-2 s-1 (tomato, Vanthoor et al. 2011); young, "
           "shaded or old leaves 50-630"))

#: Sensor errors of a calibrated, aspirated greenhouse climate box (the measuring box of Dutch
#: climate computers: a ventilated psychrometer or capacitive RH probe and an NDIR CO2
#: analyser, recalibrated each season): offsets within the stated accuracy plus a season's
#: drift, lags of minutes (an aspirated probe responds within 1-3 min; a CO2 analyser sampling
#: several compartments in turn through tubes reports each every few minutes).
SENSOR_ACCURACY = {"t_air": (1.0, 20.0), "rh_air": (5.0, 20.0), "co2_air": (50.0, 30.0)}
SENSOR_SOURCE = ("an aspirated climate box: temperature within ±0.2-0.5 °C, RH ±2-3 pp, CO2 "
                 "±(30 ppm + 3 %) when calibrated (the order of the Vaisala HMP110 and GMP252 "
                 "data sheets), doubled for a season's drift; lags of minutes (aspirated probes "
                 "respond in 1-3 min, a CO2 analyser sampling compartments in turn reports each "
                 "every few minutes)")
for _ch, _label, _unit, _clip in (("t_air", "air temperature", "°C", (-np.inf, np.inf)),
                                  ("rh_air", "relative humidity", "pp", (0.0, 100.0)),
                                  ("co2_air", "CO2", "ppm", (0.0, np.inf))):
    _short = _ch.split("_")[0]
    _off, _lag_max = SENSOR_ACCURACY[_ch]
    register(Effect(
        f"sensor_offset_{_short}", f"{_label} sensor offset: logged = true + offset",
        _unit, -_off, _off, 0.0, _offset(_ch, *_clip), kind="sensor", channel=_ch,
        source=SENSOR_SOURCE))
    register(Effect(
        f"sensor_lag_{_short}", f"{_label} sensor lag: first-order response with this time "
        "constant", "min", 0.0, _lag_max, 0.0, _lag(_ch), kind="sensor", channel=_ch,
        source=SENSOR_SOURCE))
