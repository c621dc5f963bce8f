"""Measurement-noise model shared by the twins (which add it) and the diagnosis (which must
not explain it away).

Per channel the noise is a stationary AR(1) series on the hourly log with coefficient
:data:`PHI` per hour and standard deviation

    sd_c = clip(FRACTION × 1.4826 × MAD(hourly first differences of the logged channel),
                BOUNDS_c),

i.e. scaled from how much the real log moves from hour to hour, and bounded by plausible
sensor accuracies. The diagnosis estimates the same quantity from the log it is given; the
held-out J of pure noise is then about J_noise = Σ_c sd_c / scale_c.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from glaudit.gap.cells import J_CHANNELS, SCALES

FRACTION = 0.25
PHI = 0.6
BOUNDS = {"t_air": (0.1, 0.5), "rh_air": (0.5, 3.0), "co2_air": (5.0, 40.0)}  # °C, pp, ppm


def noise_sd(indoor: pd.DataFrame) -> dict:
    """Per J channel the noise standard deviation (channel units) scaled from a log."""
    out = {}
    for c in J_CHANNELS:
        d = np.diff(indoor[c].to_numpy(float))
        d = d[np.isfinite(d)]
        mad = 1.4826 * float(np.median(np.abs(d - np.median(d)))) if len(d) else np.inf
        out[c] = float(np.clip(FRACTION * mad, *BOUNDS[c]))
    return out


def noise_j(sd: dict) -> float:
    """The objective J of a residual that is noise alone."""
    return float(sum(sd[c] / SCALES[c] for c in J_CHANNELS))


def ar1(n: int, sd: float, rng: np.random.Generator, phi: float = PHI) -> np.ndarray:
    """A stationary AR(1) series of length ``n`` with marginal standard deviation ``sd``."""
    e = rng.normal(0.0, sd * np.sqrt(1 - phi ** 2), n)
    x = np.empty(n)
    if n:
        x[0] = rng.normal(0.0, sd)
    for k in range(1, n):
        x[k] = phi * x[k - 1] + e[k]
    return x
