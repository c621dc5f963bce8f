"""Physical formulas and thresholds shared by the replay, the gap diagnosis, the components and
the daily summaries, with units.

Everything here is plain arithmetic, so it works on floats, NumPy arrays and CasADi symbols.
"""
from __future__ import annotations

import numpy as np

#: W m-2 of outside global radiation above which an hour or timestep counts as day.
DAY_RADIATION = 50.0
R_GAS = 8.3144598    # J mol-1 K-1 (as GreenLight)
P_ATM = 101325.0     # Pa
M_CO2 = 44.01e-3     # kg mol-1


def saturation_vapour_pressure(t_c):
    """Saturation vapour pressure (Pa) over water at ``t_c`` (°C): the Magnus form GreenLight
    uses, 610.78 exp(17.2694 t / (t + 238.3))."""
    return 610.78 * np.exp(17.2694 * t_c / (t_c + 238.3))


def vapour_pressure(t_c, rh_pct):
    """Vapour pressure (Pa) of air at ``t_c`` (°C) and relative humidity ``rh_pct`` (%)."""
    return rh_pct / 100.0 * saturation_vapour_pressure(t_c)


#: Magnus coefficients (Pa, -, °C) and gas constant (J mol-1 K-1) with which the AGC4 readers
#: turn the logged humidity deficit into RH (:func:`saturation_abs_humidity`): GreenLight's
#: prefactor with the exponent of the preprint's eq. 3, and R = 8.314. Kept as the data layer
#: has always converted: GreenLight's curve (:func:`saturation_vapour_pressure`, R_GAS)
#: instead changes AGC4 Trigger RH by 0.09 pp on average and 0.35 pp at most (measured), and
#: would re-key every search, diagnosis and benchmark case that reads AGC4.
AGC4_MAGNUS = (610.78, 17.27, 237.3)
AGC4_R = 8.314
M_WATER = 0.018015   # kg mol-1


def saturation_abs_humidity(t_c):
    """Saturated absolute humidity of air (g m-3) at ``t_c`` (°C), with the coefficients of
    :data:`AGC4_MAGNUS` (the AGC4 humidity-deficit conversion)."""
    a, b, c = AGC4_MAGNUS
    t_c = np.asarray(t_c, dtype=float)
    e_s = a * np.exp(b * t_c / (t_c + c))  # Pa
    return 1000.0 * e_s * M_WATER / (AGC4_R * (t_c + 273.15))


def ppm_to_mg(t_c, ppm):
    """CO2 mole fraction (ppm) to density (mg m-3) at air temperature ``t_c`` (°C)."""
    return 1e6 * P_ATM * M_CO2 * ppm * 1e-6 / (R_GAS * (t_c + 273.15))


def mg_to_ppm(t_c, mg):
    """CO2 density (mg m-3) to mole fraction (ppm) at air temperature ``t_c`` (°C)."""
    return mg * R_GAS * (t_c + 273.15) / (P_ATM * M_CO2)


#: Coefficients of the preprint's eq. 3 (VPD): 0.6108 kPa, 17.27, 237.3 °C. They differ from
#: GreenLight's saturation curve above (610.78 Pa, 17.2694, 238.3 °C); each side keeps its own.
VPD_A_KPA, VPD_B, VPD_C = 0.6108, 17.27, 237.3


def vpd_kpa(t_c, rh_pct):
    """Vapour-pressure deficit (kPa) of the preprint's eq. 3:
    0.6108 exp(17.27 T / (T + 237.3)) (1 − RH/100), T in °C, RH in %."""
    t_c = np.asarray(t_c, dtype=float)
    return VPD_A_KPA * np.exp(VPD_B * t_c / (t_c + VPD_C)) * (1.0 - np.asarray(rh_pct, float) / 100.0)


#: The scales of the climate-fit objective J (the preprint's calibration objective): each
#: channel's hourly RMSE in units of its scale (°C, % RH, ppm), summed.
J_SCALES = {"t_air": 5.0, "rh_air": 20.0, "co2_air": 500.0}
#: J written out, as results record it.
J_FORMULA = "J = " + " + ".join(f"RMSE({name})/{J_SCALES[c]:g}" for c, name in
                                (("t_air", "T"), ("rh_air", "RH"), ("co2_air", "CO2")))


def j_value(rmse_t, rmse_rh, rmse_co2):
    """J of three hourly RMSEs (°C, % RH, ppm): see :data:`J_FORMULA`."""
    return rmse_t / J_SCALES["t_air"] + rmse_rh / J_SCALES["rh_air"] + \
        rmse_co2 / J_SCALES["co2_air"]


#: Edges (W m-2, outside global radiation, left-closed) of the radiation regimes that the
#: audit's CO2-timing summaries and the gap map's cells use.
RADIATION_BINS = (0.0, 50.0, 100.0, 200.0, np.inf)
