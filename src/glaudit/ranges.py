"""The fitting coordinate, defined once: 0 .. 1 across a prior or search range, linear or
logarithmic (for ranges that span orders of magnitude). The calibration search, its
differential evolution and the gap effects all fit in it."""
from __future__ import annotations

import numpy as np


def to_unit(value: float, low: float, high: float, log: bool = False) -> float:
    """The position of ``value`` in [low, high]: 0 at ``low``, 1 at ``high``."""
    if log:
        return (np.log(value) - np.log(low)) / (np.log(high) - np.log(low))
    return (value - low) / (high - low)


def from_unit(z: float, low: float, high: float, log: bool = False) -> float:
    """The value at position ``z`` of [low, high] (the inverse of :func:`to_unit`)."""
    if log:
        return float(np.exp(np.log(low) + z * (np.log(high) - np.log(low))))
    return float(low + z * (high - low))
