"""The seven named reward components (preprint Table S1a), simulator and AGC-log side by side.

Every component has a *timestep score* computed from the simulator state, outside weather and
the normalised GreenLight controls, and a *daily proxy* computed from the daily summaries of
logged AGC data (:mod:`glaudit.data.daily`). Both live in one :class:`Component` entry, with its
gate described in words, so Table S1a and ``tab:component_reward_terms`` are rendered from here.

Inputs of the timestep score (arrays or scalars):

* state: ``t_air`` °C, ``rh_air`` %, ``co2_air`` ppm;
* weather: ``radiation`` (outside global radiation, W m-2), ``t_out`` °C;
* action: ``boil``, ``co2``, ``thscr``, ``vent``, ``lamp``, ``blscr`` in [0, 1], GreenLight's
  convention (``thscr`` = 1: thermal screen closed, i.e. deployed);
* crop: ``tomato``, ``cherry_tomato`` or ``cucumber``.

Where Table S1a is exact, the formulas are its formulas. Where it leaves a coefficient open we
chose one; all choices are in :data:`CHOSEN` and fixed. Daytime is outside radiation > 50 W m-2.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd

from glaudit import physics
from glaudit.errors import ConfigError

#: Day/night temperature setpoints (°C) per crop (Table S1a, Methods).
SETPOINTS = {"tomato": (21.5, 18.5), "cherry_tomato": (21.5, 18.5), "cucumber": (24.0, 19.0)}
#: Daily radiation-sum thresholds (MJ m-2 d-1) of the AGC-log CO2 and light gates.
LIGHT_THRESHOLD = {"tomato": 5.0, "cherry_tomato": 5.0, "cucumber": 3.0}
#: Crops of logged data that Table S1a gives no setpoints for, scored with another crop's:
#: AGC3 lettuce with tomato's (our choice, beyond the preprint; comparability and log scoring).
CROP_FOR_SCORING = {"lettuce": "tomato"}


def scoring_crop(crop: str) -> str:
    """The crop whose setpoints and thresholds score logs of ``crop``."""
    return _crop(CROP_FOR_SCORING.get(crop, crop))
DAY_RADIATION = physics.DAY_RADIATION  # W m-2 (one definition: glaudit.physics)

#: Coefficients Table S1a leaves open, chosen once and kept fixed (documented in S1a).
CHOSEN = {
    "co2_reward": 0.05,        # + per unit u_CO2 when day, rad > 100, vent < 0.3, CO2 < 800
    "co2_penalty": 0.03,       # − per unit u_CO2 at night or with vent >= 0.3
    "vpd_low_vent": 0.02,      # VPD < 0.5: +0.02 (2 u_vent − 1): vent rewarded, none penalised
    "vpd_high_vent": 0.02,     # VPD > 1.5: −0.02 u_vent (excessive ventilation)
    "screen": 0.02,            # magnitude of each screen gate
    "cold_ref": 15.0,          # c_cold = clip((T_sp − T_out) / 15, 0.2, 1)
    "dark_ref": 300.0,         # c_dark = clip(1 − radiation / 300, 0.2, 1)
    "weather_floor": 0.2,      # weather factors clipped at 0.2 (Table S1a)
    "daily_dark_ref": 20.0,    # daily c_dark = clip(1 − radiation_sum / 20 MJ m-2 d-1, 0.2, 1)
    "daily_vpd_span_low": 0.5,  # daily VPD deficit normalisation (kPa)
    "daily_vpd_span_high": 0.8,  # daily VPD excess normalisation above 1.2 kPa (kPa)
}


def _crop(crop: str) -> str:
    if crop not in SETPOINTS:
        raise ConfigError(f"unknown crop {crop!r}; components know {list(SETPOINTS)}")
    return crop


vpd_kpa = physics.vpd_kpa  # preprint eq. 3, defined once in glaudit.physics


def setpoint(radiation, crop: str):
    """Temperature setpoint (°C) under the radiation-derived day flag."""
    day, night = SETPOINTS[_crop(crop)]
    return np.where(np.asarray(radiation, float) > DAY_RADIATION, day, night)


# ------------------------------------------------------------------ timestep scores
def ts_temperature_comfort(x: Mapping, crop: str):
    sp = setpoint(x["radiation"], crop)
    return 0.1 * np.maximum(0.0, 1.0 - np.abs(np.asarray(x["t_air"], float) - sp) / 5.0)


def ts_temperature_direction(x: Mapping, crop: str):
    sp = setpoint(x["radiation"], crop)
    t = np.asarray(x["t_air"], float)
    boil, vent = np.asarray(x["boil"], float), np.asarray(x["vent"], float)
    hot = 0.05 * vent - 0.03 * boil
    cold = 0.05 * boil - 0.03 * vent
    return np.where(t > sp + 1.5, hot, np.where(t < sp - 1.5, cold, 0.0))


def ts_co2_direction(x: Mapping, crop: str):
    _crop(crop)
    rad = np.asarray(x["radiation"], float)
    u, vent = np.asarray(x["co2"], float), np.asarray(x["vent"], float)
    day = rad > DAY_RADIATION
    good = day & (rad > 100.0) & (vent < 0.3) & (np.asarray(x["co2_air"], float) < 800.0)
    bad = ~day | (vent >= 0.3)
    return np.where(good, CHOSEN["co2_reward"] * u, np.where(bad, -CHOSEN["co2_penalty"] * u, 0.0))


def ts_humidity_vpd(x: Mapping, crop: str):
    _crop(crop)
    v = vpd_kpa(x["t_air"], x["rh_air"])
    vent = np.asarray(x["vent"], float)
    low = CHOSEN["vpd_low_vent"] * (2.0 * vent - 1.0)
    high = -CHOSEN["vpd_high_vent"] * vent
    return np.where((v >= 0.5) & (v <= 1.2), 0.04,
                    np.where(v < 0.5, low, np.where(v > 1.5, high, 0.0)))


def ts_light(x: Mapping, crop: str):
    _crop(crop)
    rad = np.asarray(x["radiation"], float)
    lamp = np.asarray(x["lamp"], float)
    day = rad > DAY_RADIATION
    return np.where(day & (rad < 100.0), 0.02 * lamp, np.where(~day, -0.02 * lamp, 0.0))


def ts_screen(x: Mapping, crop: str):
    rad = np.asarray(x["radiation"], float)
    deployed = np.asarray(x["thscr"], float)  # GreenLight: 1 = closed
    t = np.asarray(x["t_air"], float)
    sp = setpoint(rad, crop)
    day = rad > DAY_RADIATION
    c = CHOSEN["screen"]
    shade = day & (rad > 400.0) & (t > sp + 2.0)
    dull = day & (rad < 150.0)
    return np.where(shade, c * deployed, np.where(dull, -c * deployed,
                                                  np.where(~day, c * deployed, 0.0)))


def cold_factor(t_out, sp):
    f = CHOSEN["weather_floor"]
    return np.clip((np.asarray(sp, float) - np.asarray(t_out, float)) / CHOSEN["cold_ref"], f, 1.0)


def dark_factor(radiation):
    f = CHOSEN["weather_floor"]
    return np.clip(1.0 - np.asarray(radiation, float) / CHOSEN["dark_ref"], f, 1.0)


def ts_actuation_proxy(x: Mapping, crop: str):
    sp = setpoint(x["radiation"], crop)
    return -0.03 * (0.3 * np.asarray(x["boil"], float) * cold_factor(x["t_out"], sp)
                    + 0.2 * np.asarray(x["co2"], float)
                    + 0.15 * np.asarray(x["lamp"], float) * dark_factor(x["radiation"]))


# ------------------------------------------------------------------ AGC daily proxies
def _unit(v, scale):
    return np.clip(np.asarray(v, float) / scale, 0.0, 1.0)


def _heating_proxy(d: pd.DataFrame):
    """Daily heating proxy: heat energy MJ m-2 d-1 where logged, else mean pipe excess (°C)."""
    h = d["heat_energy"] if "heat_energy" in d else pd.Series(np.nan, index=d.index)
    return h.fillna(d["pipe_excess"]) if "pipe_excess" in d else h


def _lamp_proxy(d: pd.DataFrame):
    """Daily lamp proxy: lamp electricity kWh m-2 d-1 where logged, else lamp hours / 8."""
    if "lamp_kwh" in d:
        return d["lamp_kwh"].fillna(d["lamp_hours"] / 8.0)
    return d["lamp_hours"] / 8.0


def dy_temperature_comfort(d: pd.DataFrame, crop: str):
    day_sp, night_sp = SETPOINTS[_crop(crop)]
    a = 0.1 * np.maximum(0.0, 1.0 - np.abs(d["t_air_day"] - day_sp) / 5.0)
    b = 0.1 * np.maximum(0.0, 1.0 - np.abs(d["t_air_night"] - night_sp) / 5.0)
    return (a.fillna(b) + b.fillna(a)) / 2.0


def _daily_deviation(d, crop):
    day_sp, night_sp = SETPOINTS[_crop(crop)]
    dev = pd.concat([d["t_air_day"] - day_sp, d["t_air_night"] - night_sp], axis=1)
    return dev.mean(axis=1)


def dy_temperature_direction(d: pd.DataFrame, crop: str):
    dev = _daily_deviation(d, crop)
    heat, vent = _unit(_heating_proxy(d), 10.0), _unit(d["vent_mean"], 100.0)
    return np.where(dev > 2.0, 0.05 * vent - 0.03 * heat,
                    np.where(dev < -2.0, 0.05 * heat - 0.03 * vent, 0.0))


def dy_co2_direction(d: pd.DataFrame, crop: str):
    thr = LIGHT_THRESHOLD[_crop(crop)]
    u = np.minimum(np.asarray(d["co2_dosing"], float) / 0.3, 1.0)
    vent = np.asarray(d["vent_mean"], float) / 100.0
    light = np.asarray(d["radiation_sum"], float) > thr
    good = light & (vent < 0.3) & (np.asarray(d["co2_day_mean"], float) < 800.0)
    bad = ~light | (vent >= 0.3)
    return np.where(good, CHOSEN["co2_reward"] * u, np.where(bad, -CHOSEN["co2_penalty"] * u, 0.0))


def dy_humidity_vpd(d: pd.DataFrame, crop: str):
    _crop(crop)
    v = vpd_kpa(d["t_air_mean"], d["rh_mean"])
    low = -0.04 * np.minimum(1.0, (0.5 - v) / CHOSEN["daily_vpd_span_low"])
    high = -0.04 * np.minimum(1.0, (v - 1.2) / CHOSEN["daily_vpd_span_high"])
    return np.where((v >= 0.5) & (v <= 1.2), 0.04, np.where(v < 0.5, low, high))


def dy_light(d: pd.DataFrame, crop: str):
    thr = LIGHT_THRESHOLD[_crop(crop)]
    lamp = np.minimum(np.asarray(_lamp_proxy(d), float) / 3.0, 1.0)
    return np.where(np.asarray(d["radiation_sum"], float) < thr, 0.02 * lamp, 0.0)


def dy_screen(d: pd.DataFrame, crop: str):
    thr = LIGHT_THRESHOLD[_crop(crop)]
    day_sp, _ = SETPOINTS[crop]
    rs = np.asarray(d["radiation_sum"], float)
    s_day = np.nan_to_num(np.asarray(d["screen_day_mean"], float)) / 100.0
    s_night = np.nan_to_num(np.asarray(d["screen_night_mean"], float)) / 100.0
    c = CHOSEN["screen"]
    hot = (rs > 3.0 * thr) & (np.asarray(d["t_air_day"], float) > day_sp + 2.0)
    day_part = np.where(hot, c * s_day, np.where(rs < thr, -c * s_day, 0.0))
    return (day_part + c * s_night) / 2.0


def dy_actuation_proxy(d: pd.DataFrame, crop: str):
    _, night_sp = SETPOINTS[_crop(crop)]
    f = CHOSEN["weather_floor"]
    c_cold = np.clip((night_sp - np.asarray(d["t_out_mean"], float)) / CHOSEN["cold_ref"], f, 1.0)
    c_dark = np.clip(1.0 - np.asarray(d["radiation_sum"], float) / CHOSEN["daily_dark_ref"], f, 1.0)
    heat = _unit(_heating_proxy(d), 10.0)
    co2 = _unit(np.nan_to_num(np.asarray(d["co2_dosing"], float)), 0.3)
    lamp = _unit(_lamp_proxy(d), 3.0)
    return -0.03 * (0.3 * heat * c_cold + 0.2 * co2 + 0.15 * lamp * c_dark)


@dataclass(frozen=True)
class Component:
    """One named reward component: both sides and how Table S1a describes them."""

    name: str
    title: str
    timestep: Callable
    daily: Callable
    sim_score: str
    gate: str
    weight: str
    agc_proxy: str
    sim_gate_short: str
    agc_short: str
    use: str


COMPONENTS: dict[str, Component] = {c.name: c for c in [
    Component("temperature_comfort", "Temperature comfort", ts_temperature_comfort,
              dy_temperature_comfort,
              r"$0.1\max(0,1-|T-T_{sp}|/5)$", "T_sp is the crop's day or night setpoint under the "
              "radiation day flag (> 50 W m-2)", "w=1; timestep reward units",
              "mean of day and night terms 0.1 max(0, 1 − |T − T_sp|/5) with crop setpoints "
              "(24/19 °C cucumber, 21.5/18.5 °C tomato)",
              "Crop-specific day/night setpoints and a radiation-derived day flag.",
              "Daily day/night temperature summaries compared with crop setpoints.",
              "Thermal comfort."),
    Component("temperature_direction", "Temperature direction", ts_temperature_direction,
              dy_temperature_direction,
              r"$T>T_{sp}+1.5$: $0.05u_{vent}-0.03u_{boil}$; $T<T_{sp}-1.5$: "
              r"$0.05u_{boil}-0.03u_{vent}$; else 0", "outside the ±1.5 °C comfort band only",
              "w=1; signed action score",
              "±2 °C thresholds on the mean day/night deviation; heating proxy/10 and vent/100",
              "Heating and ventilation receive opposite signs when temperature is outside a "
              "comfort band.", "Daily heating and ventilation proxies scored under warmer/colder "
              "deviations.", "Corrective heating/ventilation direction."),
    Component("co2_direction", "CO2 direction", ts_co2_direction, dy_co2_direction,
              r"$+0.05u_{CO2}$ if day, rad > 100, $u_{vent}<0.3$, CO2 < 800 ppm; "
              r"$-0.03u_{CO2}$ at night or $u_{vent}\geq0.3$; else 0",
              "day, radiation > 100 W m-2, low vent, CO2 below 800 ppm",
              "w=1; normalized action score (0.05/0.03 chosen)",
              "u_CO2 = min(dosage/0.3, 1), u_vent = vent/100; light day when the radiation sum "
              "exceeds 3 (cucumber) or 5 (tomato) MJ m-2 d-1",
              "CO2 dosing is rewarded under daylight, sufficient radiation, low ventilation, and "
              "below-target CO2.", "Daily dosing and ventilation proxies evaluated under crop "
              "light thresholds.", "Light-supported, low-vent enrichment."),
    Component("humidity_vpd", "Humidity/VPD", ts_humidity_vpd, dy_humidity_vpd,
              r"VPD in 0.5–1.2 kPa: +0.04; VPD < 0.5: $0.02(2u_{vent}-1)$; VPD > 1.5: "
              r"$-0.02u_{vent}$; else 0", "VPD from T and RH (eq. 3)",
              "w=1; signed VPD score (out-of-band magnitudes chosen)",
              "VPD of daily mean T/RH: +0.04 in band; −0.04 × normalised deficit below 0.5 or "
              "excess above 1.2 kPa",
              "VPD comfort band and outside-band ventilation responses.",
              "Daily mean temperature/RH converted to VPD and scored by deviation direction.",
              "Humidity-stress diagnostic."),
    Component("light", "Light", ts_light, dy_light,
              r"day and rad < 100: $+0.02u_{lamp}$; night: $-0.02u_{lamp}$; else 0",
              "day flag and 100 W m-2", "w=1; normalized lamp score",
              "lamp proxy (kWh m-2 d-1, else lamp hours/8) / 3, +0.02× on low-radiation days",
              "Lamp use is rewarded under low daylight radiation and discouraged at night.",
              "Daily lamp proxy scored on low-radiation days.", "Lighting-use signal."),
    Component("screen", "Screen", ts_screen, dy_screen,
              r"day, rad > 400 and $T>T_{sp}+2$: $+0.02u_{ThScr}$; day, rad < 150: "
              r"$-0.02u_{ThScr}$; night: $+0.02u_{ThScr}$",
              "u_ThScr = 1 is the screen deployed (GreenLight convention; the preprint writes "
              "1 − u_ThScr)", "w=1; magnitudes chosen",
              "energy-screen % closed /100: hot bright day reward, dull day penalty, night "
              "insulation reward (mean of day and night parts)",
              "Day shade and night-insulation gates depend on radiation and temperature.",
              "Thermal-screen percentage scored under high-radiation, low-radiation, and night "
              "gates.", "Screen-rule behavior."),
    Component("actuation_proxy", "Actuation proxy", ts_actuation_proxy, dy_actuation_proxy,
              r"$-0.03(0.3u_{boil}c_{cold}+0.2u_{CO2}+0.15u_{lamp}c_{dark})$",
              "c_cold = clip((T_sp − T_out)/15, 0.2, 1), c_dark = clip(1 − rad/300, 0.2, 1)",
              "w=1 except the proxy-weight sweep; action proxy only",
              "heating proxy/10, CO2 dosage/0.3, lamp proxy/3 with daily cold/dark factors",
              "Weather-normalized action burden from heating, CO2, and lamp channels.",
              "Daily heating, CO2, and lamp proxies combined with cold/dark factors.",
              "Normalized control burden."),
]}
NAMES = tuple(COMPONENTS)

STATE_KEYS = ("t_air", "rh_air", "co2_air")
WEATHER_KEYS = ("radiation", "t_out")
ACTION_KEYS = ("boil", "co2", "thscr", "vent", "lamp", "blscr")


def component(name: str) -> Component:
    try:
        return COMPONENTS[name]
    except KeyError:
        raise ConfigError(f"unknown component {name!r}; known: {list(NAMES)}") from None


def _inputs(state: Mapping, weather: Mapping, action: Mapping) -> dict:
    x = {}
    for group, keys in (("state", STATE_KEYS), ("weather", WEATHER_KEYS), ("action", ACTION_KEYS)):
        src = {"state": state, "weather": weather, "action": action}[group]
        missing = [k for k in keys if k not in src]
        if missing:
            raise ConfigError(f"{group} lacks key(s) {missing}; needs {list(keys)}")
        x.update({k: src[k] for k in keys})
    return x


def _scalar_scores(x: Mapping, crop: str) -> dict[str, float]:
    """All seven timestep scores of one step in plain floats (the hot path of the reward
    wrapper); the vectorised functions above are its twin, and the tests hold them equal."""
    t, rh, co2_air = float(x["t_air"]), float(x["rh_air"]), float(x["co2_air"])
    rad, t_out = float(x["radiation"]), float(x["t_out"])
    boil, co2, thscr, vent, lamp = (float(x[k]) for k in ("boil", "co2", "thscr", "vent", "lamp"))
    day_sp, night_sp = SETPOINTS[crop]
    day = rad > DAY_RADIATION
    sp = day_sp if day else night_sp
    v = physics.VPD_A_KPA * math.exp(physics.VPD_B * t / (t + physics.VPD_C)) * (1.0 - rh / 100.0)
    f = CHOSEN["weather_floor"]
    if t > sp + 1.5:
        direction = 0.05 * vent - 0.03 * boil
    elif t < sp - 1.5:
        direction = 0.05 * boil - 0.03 * vent
    else:
        direction = 0.0
    if day and rad > 100.0 and vent < 0.3 and co2_air < 800.0:
        co2_dir = CHOSEN["co2_reward"] * co2
    elif not day or vent >= 0.3:
        co2_dir = -CHOSEN["co2_penalty"] * co2
    else:
        co2_dir = 0.0
    if 0.5 <= v <= 1.2:
        hum = 0.04
    elif v < 0.5:
        hum = CHOSEN["vpd_low_vent"] * (2.0 * vent - 1.0)
    elif v > 1.5:
        hum = -CHOSEN["vpd_high_vent"] * vent
    else:
        hum = 0.0
    light = 0.02 * lamp if (day and rad < 100.0) else (-0.02 * lamp if not day else 0.0)
    c = CHOSEN["screen"]
    if day and rad > 400.0 and t > sp + 2.0:
        screen = c * thscr
    elif day and rad < 150.0:
        screen = -c * thscr
    else:
        screen = 0.0 if day else c * thscr
    c_cold = min(1.0, max(f, (sp - t_out) / CHOSEN["cold_ref"]))
    c_dark = min(1.0, max(f, 1.0 - rad / CHOSEN["dark_ref"]))
    return {"temperature_comfort": 0.1 * max(0.0, 1.0 - abs(t - sp) / 5.0),
            "temperature_direction": direction, "co2_direction": co2_dir, "humidity_vpd": hum,
            "light": light, "screen": screen,
            "actuation_proxy": -0.03 * (0.3 * boil * c_cold + 0.2 * co2 + 0.15 * lamp * c_dark)}


def score_timestep(state: Mapping, weather: Mapping, action: Mapping, crop: str) -> dict[str, float]:
    """Score one simulator timestep: one float per component name (see module docstring)."""
    x = _inputs(state, weather, action)
    return _scalar_scores(x, _crop(crop))


def score_frame(df: pd.DataFrame, crop: str, names=NAMES) -> pd.DataFrame:
    """Vectorised twin of :func:`score_timestep` over a frame holding the same keys as columns."""
    missing = [k for k in (*STATE_KEYS, *WEATHER_KEYS, *ACTION_KEYS) if k not in df.columns]
    if missing:
        raise ConfigError(f"frame lacks column(s) {missing}")
    _crop(crop)
    return pd.DataFrame({n: component(n).timestep(df, crop) for n in names}, index=df.index)


TRACE_KEYS = (*STATE_KEYS, *WEATHER_KEYS, *ACTION_KEYS)


def read_trace(path) -> pd.DataFrame:
    """A user's per-timestep trace (CSV) checked for :func:`score_frame`.

    Needs the columns of :data:`TRACE_KEYS` in the units of :func:`score_timestep` (°C, %, ppm,
    W m-2, normalised controls in [0, 1]); other columns are kept. Raises :class:`DataError`
    naming the file, column, row (the file's line number; the header is line 1) and value:
    no data rows, missing columns, values that are not numbers or not finite, gaps (NaN),
    implausible climate values or units (:data:`glaudit.data.validate.RANGES`) and controls
    outside [0, 1].
    """
    from pathlib import Path

    from glaudit.data.validate import check_frame
    from glaudit.errors import DataError

    path = Path(path)
    if not path.is_file():
        raise DataError(path, "trace file does not exist")
    try:
        df = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise DataError(path, f"not a readable CSV table ({exc})") from None
    missing = [k for k in TRACE_KEYS if k not in df.columns]
    if missing:
        raise DataError(path, f"missing column(s) {missing}; a trace needs {list(TRACE_KEYS)}")
    if df.empty:
        raise DataError(path, "no data rows (only a header)")
    for k in TRACE_KEYS:
        num = pd.to_numeric(df[k], errors="coerce")
        junk = num.isna() & df[k].notna()
        if junk.any():
            i = int(np.flatnonzero(junk)[0])
            raise DataError(path, "not a number", column=k, row=i + 2, value=df[k].iloc[i])
        if num.isna().any():
            i = int(np.flatnonzero(num.isna())[0])
            raise DataError(path, f"{int(num.isna().sum())} missing value(s), first", column=k,
                            row=i + 2)
        if np.isinf(num).any():
            i = int(np.flatnonzero(np.isinf(num))[0])
            raise DataError(path, "value is not finite", column=k, row=i + 2,
                            value=float(num.iloc[i]))
        if k in ACTION_KEYS and ((num < 0) | (num > 1)).any():
            i = int(np.flatnonzero((num < 0) | (num > 1))[0])
            raise DataError(path, "control outside [0, 1] (normalise it first)", column=k,
                            row=i + 2, value=float(num.iloc[i]))
        df[k] = num.astype(float)
    check_frame(df, "indoor", path)
    check_frame(df, "weather", path)
    return df


DAILY_KEYS = ("t_air_day", "t_air_night", "t_air_mean", "rh_mean", "co2_day_mean", "co2_dosing",
              "vent_mean", "screen_day_mean", "screen_night_mean", "lamp_hours", "pipe_excess",
              "heat_energy", "radiation_sum", "t_out_mean")


#: The daily-summary columns each daily proxy reads; ``a|b`` means either will do (the first
#: where logged, else the second, as the proxy functions fall back). A proxy is computable on a
#: day only when each of its groups has a finite value (see :func:`daily_available`).
DAILY_INPUTS = {
    "temperature_comfort": ("t_air_day|t_air_night",),
    "temperature_direction": ("t_air_day|t_air_night", "heat_energy|pipe_excess", "vent_mean"),
    "co2_direction": ("co2_dosing", "vent_mean", "radiation_sum", "co2_day_mean"),
    "humidity_vpd": ("t_air_mean", "rh_mean"),
    "light": ("lamp_kwh|lamp_hours", "radiation_sum"),
    "screen": ("screen_day_mean", "screen_night_mean", "radiation_sum", "t_air_day"),
    "actuation_proxy": ("heat_energy|pipe_excess", "co2_dosing", "lamp_kwh|lamp_hours",
                        "t_out_mean", "radiation_sum"),
}


def daily_available(daily: pd.DataFrame, name: str) -> pd.Series:
    """Boolean per day: every input group of component ``name``'s daily proxy is finite."""
    ok = pd.Series(True, index=daily.index)
    for group in DAILY_INPUTS[component(name).name]:
        cols = group.split("|")
        have = pd.Series(False, index=daily.index)
        for c in cols:
            if c in daily.columns:
                have |= pd.to_numeric(daily[c], errors="coerce").notna()
        ok &= have
    return ok


def score_daily(daily: pd.DataFrame, crop: str, names=NAMES) -> pd.DataFrame:
    """AGC-log daily proxy of each component from a daily summary frame (one row per day)."""
    missing = [k for k in DAILY_KEYS if k not in daily.columns]
    if missing:
        raise ConfigError(f"daily summary lacks column(s) {missing}")
    _crop(crop)
    return pd.DataFrame({n: np.asarray(component(n).daily(daily, crop), float) for n in names},
                        index=daily.index)


def table_s1a() -> pd.DataFrame:
    """Table S1a rendered from the registry."""
    return pd.DataFrame([{"Component": c.title, "Simulator timestep score, inputs, and gate":
                          f"{c.sim_score}; {c.gate}", "Weight / scale": c.weight,
                          "AGC-log daily proxy": c.agc_proxy} for c in COMPONENTS.values()])


def table_component_reward_terms() -> pd.DataFrame:
    """Main-text Table ``tab:component_reward_terms`` rendered from the registry."""
    return pd.DataFrame([{"Component": c.title, "Simulator-side gate": c.sim_gate_short,
                          "AGC-log analogue": c.agc_short, "Diagnostic use": c.use}
                         for c in COMPONENTS.values()])
