"""Measurement-noise model shared by the twins (which add it) and the diagnosis (which must
not explain it away).

Per channel the noise is a stationary AR(1) series on the hourly log with coefficient
:data:`PHI` per hour.

* **Twins** (:func:`twin_noise_sd`) add noise whose standard deviation is scaled from how much
  the *real* log moves from hour to hour, bounded by plausible sensor accuracies:

      sd_c = clip(FRACTION × 1.4826 × MAD(hourly first differences of the logged channel),
                  BOUNDS_c).

* **The diagnosis** (:func:`estimate_noise_sd`) estimates the noise of the log it is given
  from the hour-to-hour changes of its *residual* (logged − default simulation), which takes
  out the weather- and control-driven movement that the simulation reproduces. The first
  difference of an AR(1) series of standard deviation sd has standard deviation
  sd × √(2 (1 − PHI)), so

      sd_c = clip(1.4826 × MAD(first differences of the residual) / √(2 (1 − PHI)), BOUNDS_c).

  On a twin this recovers the noise it was given (the twin's residual is its noise plus the
  smooth change of the withheld effect); on a real log it also counts hour-to-hour model
  error that no slow effect can explain, which is the conservative reading. (The twins' own
  formula, applied to the log, runs 0.70–1.26× the noise of smooth twins, depending on the
  window: hence the residual.)

The held-out J of pure noise is then about J_noise = Σ_c sd_c / scale_c (:func:`noise_j`).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from glaudit.gap.cells import J_CHANNELS, SCALES

FRACTION = 0.25
PHI = 0.6
BOUNDS = {"t_air": (0.1, 0.5), "rh_air": (0.5, 3.0), "co2_air": (5.0, 40.0)}  # °C, pp, ppm
MAD_TO_SD = 1.4826  # MAD of a normal sample × this = its standard deviation


def _robust_sd(x: np.ndarray) -> float:
    """1.4826 × the median absolute deviation from the median (inf when ``x`` is empty)."""
    x = x[np.isfinite(x)]
    return MAD_TO_SD * float(np.median(np.abs(x - np.median(x)))) if len(x) else np.inf


def twin_noise_sd(indoor: pd.DataFrame) -> dict:
    """Per J channel the standard deviation (channel units) of the noise a twin of this real
    log carries, scaled from the log's hour-to-hour changes."""
    return {c: float(np.clip(FRACTION * _robust_sd(np.diff(indoor[c].to_numpy(float))),
                             *BOUNDS[c]))
            for c in J_CHANNELS}


def estimate_noise_sd(obs: dict, valid: dict, sim: dict) -> dict:
    """Per J channel the noise standard deviation (channel units) of a log, estimated from
    the first differences of its residual against the default simulation ``sim`` over
    consecutive valid hours (``obs``, ``valid``: a :class:`glaudit.gap.cells.Frame`'s)."""
    out = {}
    for c in J_CHANNELS:
        r = np.where(valid[c] & np.isfinite(sim[c]), obs[c] - sim[c], np.nan)
        d = np.diff(r)  # NaN wherever either hour is missing
        out[c] = float(np.clip(_robust_sd(d) / np.sqrt(2.0 * (1.0 - PHI)), *BOUNDS[c]))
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
