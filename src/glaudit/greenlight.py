"""GreenLight's parameters as glaudit uses them, defined once: the parameter set
(:func:`parameter_vector`: gl-gym 0.3.2's 208 values with overrides by name and the derived
parameters recomputed by GreenLight's own rules), and the table of every parameter glaudit
names (index, name, role, unit and, for the twelve of the calibration search,
``tab:calibration_params``, the search bounds and whether they are searched in log space).

``glaudit.replay``, ``glaudit.calibrate``, ``glaudit.sim``, the gap effects and
``glaudit.fidelity`` read these; nothing else states these facts.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from types import SimpleNamespace

import numpy as np

from glaudit.errors import ConfigError

N_PARAMETERS = 208  # gl-gym 0.3.2's parameter vector


@dataclass(frozen=True)
class Parameter:
    index: int
    name: str
    role: str
    unit: str
    low: float | None = None     # calibration search bounds (None: not searched)
    high: float | None = None
    log_scaled: bool = False     # bounds span orders of magnitude: perturbed in log space

    @property
    def searched(self) -> bool:
        return self.low is not None


TABLE: dict[int, Parameter] = {p.index: p for p in [
    Parameter(46, "aFlr", "floor area", "m2", 12.5, 30.0),
    Parameter(47, "aCov", "cover area", "m2", 25.0, 90.0),
    Parameter(48, "hAir", "main compartment height", "m", 3.0, 7.0),
    Parameter(49, "hGh", "mean greenhouse height", "m", 4.0, 9.0),
    Parameter(50, "cHecIn", "cover-air heat exchange", "W m-2 K-1", 1.5, 8.0),
    Parameter(56, "hVent", "ventilation opening height", "m", 0.2, 2.5),
    Parameter(59, "cDgh", "ventilation discharge coefficient", "-", 0.05, 0.80),
    Parameter(60, "cLeakage", "leakage coefficient", "m3 s-1 m-2 Pa-1", 1e-5, 1e-3, True),
    Parameter(61, "cWgh", "wind shelter factor", "-", 0.005, 0.120),
    Parameter(108, "pBoil", "boiler capacity", "W", 1000.0, 60000.0, True),
    Parameter(109, "phiExtCo2", "external CO2 capacity", "mg s-1", 20.0, 3000.0, True),
    Parameter(172, "thetaLampMax", "lamp capacity", "W m-2", 50.0, 300.0),
    # changed by named gap effects only
    Parameter(42, "rSMin", "minimum canopy stomatal resistance", "s m-1"),
    Parameter(84, "kThScr", "thermal-screen flux coefficient", "m3 m-2 K-0.66 s-1"),
    Parameter(107, "lPipe", "heating-pipe length per floor area", "m m-2"),
    Parameter(129, "j25LeafMax", "maximum electron transport rate at 25 °C", "umol m-2 s-1"),
    Parameter(186, "etaLampCool", "share of lamp power removed by lamp cooling", "-"),
    # the grow-pipe circuit (set by the grounded inputs, glaudit.grounding)
    Parameter(165, "epsGroPipe", "FIR emission coefficient of the grow pipes", "-"),
    Parameter(166, "lGroPipe", "grow-pipe length per floor area", "m m-2"),
    Parameter(167, "phiGroPipeE", "external diameter of the grow pipes", "m"),
    Parameter(171, "capGroPipe", "heat capacity of the grow pipes", "J m-2 K-1"),
    Parameter(104, "epsPipe", "FIR emission coefficient of the heating (rail) pipes", "-"),
    # read by the rule-fidelity features (PAR at the canopy from sun and lamps)
    Parameter(6, "etaGlobPar", "ratio of PAR in global radiation", "-"),
    Parameter(140, "parJtoUmolSun", "sunlight PAR energy to photon flux", "umol J-1"),
    Parameter(174, "etaLampPar", "PAR efficiency of the lamps", "-"),
    Parameter(187, "zetaLampPar", "lamp PAR energy to photon flux", "umol J-1"),
    # the lamp type (set by the grounded inputs: LAMP_TYPES)
    Parameter(175, "etaLampNir", "NIR efficiency of the lamps", "-"),
    Parameter(176, "tauLampPar", "PAR transmission of the lamp layer", "-"),
    Parameter(177, "tauLampNir", "NIR transmission of the lamp layer", "-"),
    Parameter(178, "tauLampFir", "FIR transmission of the lamp layer", "-"),
    Parameter(181, "aLamp", "lamp surface per floor area", "m2 m-2"),
    Parameter(182, "epsLampTop", "FIR emission coefficient of the lamps' top side", "-"),
    Parameter(183, "epsLampBottom", "FIR emission coefficient of the lamps' bottom side", "-"),
    Parameter(184, "capLamp", "heat capacity of the lamps", "J m-2 K-1"),
    Parameter(185, "cHecLampAir", "lamp-air heat exchange coefficient", "W m-2 K-1"),
    # constants and derived parameters of the rules in :func:`parameter_vector`
    Parameter(12, "rhoSteel", "density of steel", "kg m-3"),
    Parameter(13, "rhoWater", "density of water", "kg m-3"),
    Parameter(23, "cPAir", "specific heat capacity of air", "J kg-1 K-1"),
    Parameter(24, "cPSteel", "specific heat capacity of steel", "J kg-1 K-1"),
    Parameter(25, "cPWater", "specific heat capacity of water", "J kg-1 K-1"),
    Parameter(105, "phiPipeE", "external diameter of the heating pipes", "m"),
    Parameter(106, "phiPipeI", "internal diameter of the heating pipes", "m"),
    Parameter(110, "capPipe", "heat capacity of the heating pipes", "J m-2 K-1"),
    Parameter(111, "rhoAir", "density of air", "kg m-3"),
    Parameter(112, "capAir", "heat capacity of the main compartment's air", "J m-2 K-1"),
    Parameter(120, "capTop", "heat capacity of the top compartment's air", "J m-2 K-1"),
    Parameter(122, "capCo2Air", "CO2 capacity of the main compartment", "m"),
    Parameter(123, "capCo2Top", "CO2 capacity of the top compartment", "m"),
    Parameter(124, "aPipe", "heating-pipe surface per floor area", "m2 m-2"),
    Parameter(125, "fCanFlr", "view factor from canopy to floor", "-"),
]}
SEARCHED = {i: p for i, p in TABLE.items() if p.searched}
#: Parameter name → index in gl-gym's parameter vector.
BY_NAME = {p.name: i for i, p in TABLE.items()}
#: The same as attributes: ``ix.aFlr`` is 46.
ix = SimpleNamespace(**BY_NAME)


#: GreenLight's lamp types (parameter name -> value): what the grounded inputs set for a
#: facility's documented lamps (``data/facilities.csv``, fact ``lamps``), the lamp power apart
#: (it is logged). gl-gym 0.3.2 ships an LED whose cooling removes 63 % of its power
#: (etaLampCool 0.63).
LAMP_TYPES = {
    # Katzin et al. (2020) Biosyst. Eng. 194:61-81, Table 1 (GreenLight's HPS lamp; the
    # file lamp_hps_katzin_2020.json of github.com/davkat1/GreenLight): no lamp cooling
    "HPS": {"etaLampPar": 0.36, "etaLampNir": 0.22, "tauLampPar": 0.97, "tauLampNir": 0.97,
            "tauLampFir": 0.97, "aLamp": 0.03, "epsLampTop": 0.1, "epsLampBottom": 0.9,
            "capLamp": 100.0, "cHecLampAir": 0.09, "zetaLampPar": 5.0, "etaLampCool": 0.0},
    # GreenLight's LED setting (Katzin et al. 2020): gl-gym's LED without lamp cooling
    # (setDefaultLampParams 'led' sets etaLampCool 0; the AGC documents no lamp cooling)
    "LED": {"etaLampCool": 0.0},
}
#: The facility's documented lamps (data/facilities.csv) -> the lamp type replayed: where HPS
#: and LED share a compartment (AGC2) and one lamp is all GreenLight has, the HPS lamp (the
#: status logged is the HPS one; the LED's power enters through the daily lamp power).
LAMP_TYPE_OF = {"HPS": "HPS", "HPS and LED": "HPS", "LED": "LED"}

#: GreenLight's capacities per floor area: pBoil = BOILER_PER_FLOOR × aFlr (W m-2) and
#: phiExtCo2 = CO2_SUPPLY_PER_FLOOR × aFlr (mg m-2 s-1), the rule every replay applies when a
#: parameter set gives the floor area but not the capacities.
BOILER_PER_FLOOR = 130.0
CO2_SUPPLY_PER_FLOOR = 5.0


def co2_capacity_kg_m2_h(p) -> float:
    """The CO2 a fully open valve supplies, kg m-2 h-1 (phiExtCo2 / aFlr in mg m-2 s-1)."""
    return p[BY_NAME["phiExtCo2"]] / p[BY_NAME["aFlr"]] * 3600 * 1e-6


@lru_cache(maxsize=1)
def default_parameters() -> np.ndarray:
    """gl-gym 0.3.2's default parameter vector (float64; do not modify: copy it)."""
    from gl_gym.configs.default_params import init_default_params  # imports gl-gym on use

    return np.asarray(init_default_params(N_PARAMETERS), dtype=np.float64)


def index_of(key) -> int:
    """The index of a parameter given by name or index; an unknown one is refused."""
    i = BY_NAME.get(key, key) if isinstance(key, str) else int(key)
    if not isinstance(i, int) or not 0 <= i < N_PARAMETERS:
        raise ConfigError(f"unknown GreenLight parameter {key!r}; named ones: {sorted(BY_NAME)}")
    return i


def capacities(floor_area: float) -> dict:
    """GreenLight's capacity rule for a floor area (m²): pBoil (W) and phiExtCo2 (mg s-1)."""
    return {ix.pBoil: BOILER_PER_FLOOR * floor_area,
            ix.phiExtCo2: CO2_SUPPLY_PER_FLOOR * floor_area}


def parameter_vector(overrides: Mapping | None = None) -> np.ndarray:
    """GreenLight's 208 parameters with ``overrides`` (index or name → value) and the derived
    parameters that depend on them recomputed, as GreenLight derives them:

    * pBoil = 130 aFlr and phiExtCo2 = 5 aFlr (:func:`capacities`), unless given themselves;
    * capAir = hAir ρair cpAir, capTop = (hGh − hAir) ρair cpAir, capCo2Air = hAir,
      capCo2Top = hGh − hAir;
    * when lPipe is given: capPipe, aPipe and fCanFlr from it.
    """
    p = default_parameters().copy()
    given = set()
    for k, v in (overrides or {}).items():
        i = index_of(k)
        p[i] = float(v)
        given.add(i)
    for i, value in capacities(p[ix.aFlr]).items():
        if i not in given:
            p[i] = value
    p[ix.capAir] = p[ix.hAir] * p[ix.rhoAir] * p[ix.cPAir]
    p[ix.capTop] = (p[ix.hGh] - p[ix.hAir]) * p[ix.rhoAir] * p[ix.cPAir]
    p[ix.capCo2Air] = p[ix.hAir]
    p[ix.capCo2Top] = p[ix.hGh] - p[ix.hAir]
    if ix.lPipe in given:  # pipe length per m² floor: its capacity, surface and view factor
        outer, inner = p[ix.phiPipeE], p[ix.phiPipeI]
        p[ix.capPipe] = 0.25 * np.pi * p[ix.lPipe] * (
            (outer ** 2 - inner ** 2) * p[ix.rhoSteel] * p[ix.cPSteel]
            + inner ** 2 * p[ix.rhoWater] * p[ix.cPWater])
        p[ix.aPipe] = np.pi * p[ix.lPipe] * outer
        p[ix.fCanFlr] = 1 - 0.49 * np.pi * p[ix.lPipe] * outer
    return p
