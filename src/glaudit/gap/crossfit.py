"""The cross-fitted judge's statistics (``Settings.select_on`` ``crossfit``).

The diagnosis runs twice: selecting on the scoring half and judging on the held-out one, and
with the halves swapped (:data:`glaudit.gap.cells.MIRRORED`). An effect is then weighed over
the whole window with each half predicted by the magnitude fitted on the *other* half: its
*cross-fitted shrinkage* 1 − J_after / J_before, J over every valid hour, with a block
bootstrap over the window's blocks. Every hour is judged by a fit that never saw it, and the
judge has the whole window's hours rather than half of them. :func:`glaudit.gap.diagnose.
crossfit_judge` says which effects are weighed and what is named.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glaudit.gap import cells
from glaudit.gap.settings import Settings


@dataclass
class WholeWindow:
    """The block bootstrap over the whole window: its blocks, weights (``n_boot`` × blocks)
    and the default simulation's per-block (sse, count) and J."""

    blocks: np.ndarray
    weights: np.ndarray
    base_sse: tuple
    j_before: float


def whole_window(fr: cells.Frame, sim0: dict, settings: Settings) -> WholeWindow:
    blocks = np.unique(fr.block)
    base = cells.block_sse(fr, sim0, fr.rows("all"))
    return WholeWindow(blocks, cells.bootstrap_weights(len(blocks), settings.n_boot,
                                                       settings.seed + 5),
                       base, float(cells.j_from_sse(base[0].sum(0), base[1].sum(0))))


def out_of_fold_sse(fr: cells.Frame, fitted_on_scoring: dict, fitted_on_heldout: dict) -> tuple:
    """Per-block (sse, count) over the whole window with the held-out hours predicted by the
    simulation fitted on the scoring half and the scoring hours by the one fitted on the
    held-out half."""
    a, na = cells.block_sse(fr, fitted_on_scoring, fr.heldout)
    b, nb = cells.block_sse(fr, fitted_on_heldout, fr.scoring)
    return a + b, na + nb


def weigh(fr: cells.Frame, ww: WholeWindow, fits: dict, level: float,
          min_shrinkage: float) -> tuple[list[dict], dict]:
    """The cross-fitted shrinkage of each effect of ``fits`` (effect -> (simulation fitted on
    the scoring half, simulation fitted on the held-out half)) with its CI at ``level``, and
    whether it passes (CI above zero, at least ``min_shrinkage``). Returns the rows, best
    first, and each effect's bootstrap samples (one resampling for all: paired)."""
    rows, boots = [], {}
    for effect, (on_s, on_h) in fits.items():
        point, boot = cells.shrinkage_boot(ww.base_sse, out_of_fold_sse(fr, on_s, on_h),
                                           ww.weights, ww.blocks)
        lo, hi = cells.quantile_ci(boot, level)
        boots[effect] = boot
        rows.append({"effect": effect, "crossfit_shrinkage": point, "ci_low": lo, "ci_high": hi,
                     "level": level, "passes": bool(np.isfinite(lo) and lo > 0
                                                    and point >= min_shrinkage)})
    rows.sort(key=lambda r: (-r["crossfit_shrinkage"] if np.isfinite(r["crossfit_shrinkage"])
                             else np.inf, r["effect"]))
    return rows, boots


def difference(boots: dict, first: str, second: str, point: float, level: float) -> dict:
    """The paired difference of two effects' cross-fitted shrinkages (``point`` = first −
    second) with its CI at ``level``."""
    lo, hi = cells.quantile_ci(boots[first] - boots[second], level)
    return {"effects": [first, second], "difference": point, "ci_low": lo, "ci_high": hi,
            "level": level}
