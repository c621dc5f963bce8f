"""GreenLight parameters that glaudit changes, defined once: index in gl-gym 0.3.2's parameter
vector, name, role, unit, and, for the twelve of the calibration search
(``tab:calibration_params``), the search bounds and whether they are searched in log space.

``glaudit.replay`` (name maps), ``glaudit.calibrate`` (bounds, roles, units), the gap effects
(``glaudit.gap.effects``, by name) and ``glaudit.fidelity`` (PAR coefficients, by name) read this
table; nothing else states these facts.
"""
from __future__ import annotations

from dataclasses import dataclass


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
    # read by the rule-fidelity features (PAR at the canopy from sun and lamps)
    Parameter(6, "etaGlobPar", "ratio of PAR in global radiation", "-"),
    Parameter(140, "parJtoUmolSun", "sunlight PAR energy to photon flux", "umol J-1"),
    Parameter(174, "etaLampPar", "PAR efficiency of the lamps", "-"),
    Parameter(187, "zetaLampPar", "lamp PAR energy to photon flux", "umol J-1"),
]}
SEARCHED = {i: p for i, p in TABLE.items() if p.searched}
#: Parameter name → index in gl-gym's parameter vector.
BY_NAME = {p.name: i for i, p in TABLE.items()}


#: GreenLight's capacities per floor area: pBoil = BOILER_PER_FLOOR × aFlr (W m-2) and
#: phiExtCo2 = CO2_SUPPLY_PER_FLOOR × aFlr (mg m-2 s-1), the rule every replay applies when a
#: parameter set gives the floor area but not the capacities.
BOILER_PER_FLOOR = 130.0
CO2_SUPPLY_PER_FLOOR = 5.0


def co2_capacity_kg_m2_h(p) -> float:
    """The CO2 a fully open valve supplies, kg m-2 h-1 (phiExtCo2 / aFlr in mg m-2 s-1)."""
    return p[BY_NAME["phiExtCo2"]] / p[BY_NAME["aFlr"]] * 3600 * 1e-6
