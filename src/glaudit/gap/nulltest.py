"""Family-wise test of a gap within measurement noise: max-T over the candidate effects under
the diagnosis's own noise model (a parametric Monte Carlo test).

When the held-out gap of a window is no larger than measurement noise, the question is
whether *any* candidate shrinks it by more than trying every effect on pure noise would. The
null hypothesis is that the log is the default simulation plus the noise of
:mod:`glaudit.gap.noise` (a stationary AR(1) series per channel, coefficient ``PHI`` per hour,
standard deviations estimated from the log by :func:`~glaudit.gap.noise.estimate_noise_sd`).

Each candidate is replayed once at a fixed grid of magnitudes (:func:`magnitude_grid`: the
default and geometric steps away from it in the fitting coordinate, :data:`STEPS`, up to 30
replays a candidate). For the log and for each
of ``draws`` noise series drawn under the null, every candidate is fitted on the scoring half
by picking the grid magnitude of least scoring J, and its held-out shrinkage
1 − J_after / J_before is computed; T = the largest shrinkage over the candidates. A
candidate's family-wise p is the share of draws whose T reaches the log's shrinkage for that
candidate (single-step max-T, with the +1 of a Monte Carlo p). When the diagnosis ranks and
selects on the scoring half (``Settings.select_on``), the held-out half tests only the one
candidate it chose, and the test follows that procedure instead (``p_selected``): in each draw
the candidate of least scoring J is the one chosen, and its held-out shrinkage is T. When it
cross-fits (``crossfit``) the statistic is the chosen candidate's shrinkage of the whole
window's J with each half predicted by its grid fit on the other (``p_crossfit``): each half
chooses the candidate of least J there, and T is the larger of the two choices' cross-fitted
shrinkages. Under the null each holds the
chance that any candidate gets p ≤ α to α, up to Monte Carlo error, with any number of
held-out blocks: the draws carry the noise's autocorrelation, which a bootstrap of six 6-hour
blocks cannot (the Bonferroni-bootstrap bound this replaced gave a null twin, development_4
seed 13093, a bound above zero for three candidates; this test gives it p = 0.07).

For an effect linear in its magnitude and J a sum of squares the null distribution of the
shrinkage does not depend on the noise's size, only on its shape, so an error in the estimated
standard deviations moves the test little; its coefficient ``PHI`` is an assumption (a log
whose noise is more persistent than that makes the test liberal), stated in ``diagnosis.json``.
The grid fit is coarser than the diagnosis's continuous fit; it is used for the log as for
the draws, so that the two are compared like with like.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glaudit.gap import cells
from glaudit.gap.effects import Effect
from glaudit.gap.noise import PHI

#: Steps away from the default in the fitting coordinate (0..1 over the prior range): from
#: 0.005 to 0.64 by factors of √2 (with factors of 2 a log's grid fit lies up to √2 from its
#: best magnitude, which costs a true effect more shrinkage than it costs the noise draws; the
#: measurement that chose √2 is in the benchmark's history, ``benchmarks/README.md``).
STEPS = 0.005 * 2.0 ** (np.arange(15) / 2)


def magnitude_grid(effect: Effect) -> list[float]:
    """The magnitudes (effect units) at which a candidate is replayed for the test: the
    default ± :data:`STEPS` in the fitting coordinate, inside the prior range, the default
    itself left out (it changes nothing)."""
    z0 = effect.to_unit(effect.default)
    zs = sorted({round(float(z), 9) for z in np.r_[z0 + STEPS, z0 - STEPS] if 0.0 <= z <= 1.0})
    out = []
    for z in zs:
        v = float(np.clip(effect.from_unit(z), effect.low, effect.high))
        if v != effect.default:
            out.append(v)
    return out


def ar1_paths(draws: int, n: int, sd: float, rng: np.random.Generator,
              phi: float = PHI) -> np.ndarray:
    """(draws, n) stationary AR(1) series of marginal standard deviation ``sd``."""
    x = np.empty((draws, n))
    if n == 0:
        return x
    x[:, 0] = rng.normal(0.0, sd, draws)
    shocks = rng.normal(0.0, sd * np.sqrt(1.0 - phi ** 2), (draws, n))
    for k in range(1, n):
        x[:, k] = phi * x[:, k - 1] + shocks[:, k]
    return x


@dataclass
class MaxT:
    """The test's result: per candidate the grid-fitted held-out shrinkage of the log and its
    family-wise p; ``critical`` is the (1 − alpha) quantile of the largest null shrinkage."""

    shrinkage: dict
    p: dict
    critical: float
    draws: int
    phi: float
    p_selected: dict | None = None  # per candidate: p when it is the one the scoring half chose
    p_crossfit: dict | None = None  # per candidate: p of its cross-fitted shrinkage
    crossfit_shrinkage: dict | None = None  # per candidate: the log's, grid-fitted


def _j(parts: list) -> np.ndarray:
    """J from per-channel (sse, count); a channel with no valid hour counts 0."""
    total = 0.0
    for c, (sse, n) in zip(cells.J_CHANNELS, parts):
        if n > 0:
            total = total + np.sqrt(np.maximum(sse, 0.0) / n) / cells.SCALES[c]
    return total


def max_t(fr: cells.Frame, sim0: dict, grids: dict, sd: dict, *, draws: int, seed: int,
          alpha: float, phi: float = PHI) -> MaxT:
    """Run the test. ``grids``: effect -> list of simulations (:func:`cells.simulated` dicts, None
    where the replay failed) at :func:`magnitude_grid`; ``sd``: noise standard deviation per J
    channel (channel units)."""
    rng = np.random.default_rng(seed)
    names = list(grids)
    # one row per (candidate, magnitude): its default first (no change), then its grid
    rows = [r for k, name in enumerate(names)
            for r in [(k, True, None), *((k, False, s) for s in grids[name])]]
    owner = np.array([k for k, _, _ in rows])
    n = len(fr.time)
    null = {"scoring": [], "heldout": []}   # per half and channel: (sse, count) of each row
    log = {"scoring": [], "heldout": []}
    null0, log0 = [], []                     # held out, before any effect
    null0s, log0s = [], []                   # scoring, before any effect
    for c in cells.J_CHANNELS:
        base = fr.valid[c] & np.isfinite(sim0[c])
        delta = np.zeros((len(rows), n))
        bad = np.zeros(len(rows), bool)
        for i, (_, is_default, s) in enumerate(rows):
            if is_default:
                continue
            if s is None or not np.isfinite(s[c][base]).all():  # the replay failed
                bad[i] = True
                continue
            delta[i] = np.where(base, s[c] - sim0[c], 0.0)
        noise = ar1_paths(draws, n, sd[c], rng, phi)
        resid = np.where(base, fr.obs[c] - sim0[c], 0.0)
        for half, in_half in (("scoring", fr.scoring), ("heldout", fr.heldout)):
            m = base & in_half
            cnt = int(m.sum())
            e, d, r = noise * m, delta * m, resid * m
            ee, dd, rr = (e ** 2).sum(1), (d ** 2).sum(1), float((r ** 2).sum())
            sse = ee[:, None] - 2.0 * (e @ d.T) + dd[None, :]   # (draws, rows)
            sse_log = rr - 2.0 * (d @ r) + dd                    # (rows,)
            sse[:, bad], sse_log[bad] = np.inf, np.inf
            null[half].append((sse, cnt))
            log[half].append((sse_log, cnt))
            (null0 if half == "heldout" else null0s).append((ee, cnt))
            (log0 if half == "heldout" else log0s).append((rr, cnt))
    js, jh, jh0 = _j(null["scoring"]), _j(null["heldout"]), _j(null0)
    js_log, jh_log, jh0_log = _j(log["scoring"]), _j(log["heldout"]), _j(log0)
    s_null = np.empty((draws, len(names)))
    s_log = np.empty(len(names))
    for k in range(len(names)):
        idx = np.flatnonzero(owner == k)
        pick = idx[np.argmin(js[:, idx], axis=1)]
        s_null[:, k] = 1.0 - jh[np.arange(draws), pick] / jh0
        s_log[k] = 1.0 - jh_log[idx[np.argmin(js_log[idx])]] / jh0_log
    top = s_null.max(axis=1)
    p = {name: float((1 + np.count_nonzero(top >= s_log[k])) / (draws + 1))
         for k, name in enumerate(names)}
    # the selection-aware statistic: the held-out shrinkage of the candidate whose grid fit
    # has the least scoring J in that draw (what selecting on the scoring half would pick)
    j_fit = np.column_stack([js[:, np.flatnonzero(owner == k)].min(axis=1)
                             for k in range(len(names))])
    chosen = s_null[np.arange(draws), np.argmin(j_fit, axis=1)]
    p_sel = {name: float((1 + np.count_nonzero(chosen >= s_log[k])) / (draws + 1))
             for k, name in enumerate(names)}
    cf_null, cf_log, p_cf = _crossfit(names, owner, null, log, (null0, null0s),
                                      (log0, log0s), js, jh, js_log, jh_log, draws)
    return MaxT(shrinkage={name: float(s_log[k]) for k, name in enumerate(names)}, p=p,
                critical=float(np.quantile(top, 1.0 - alpha)), draws=draws, phi=phi,
                p_selected=p_sel, p_crossfit=p_cf,
                crossfit_shrinkage={name: float(cf_log[k]) for k, name in enumerate(names)})


def _pooled_j(after_h: list, after_s: list, cols=None) -> np.ndarray:
    """J over the whole window from per-channel (sse, count) of the two halves; ``cols``
    picks, per half, one column of each sse (per draw when 2-d)."""
    total = 0.0
    for c, (sh, nh), (ss, ns) in zip(cells.J_CHANNELS, after_h, after_s):
        if cols is not None:
            sh, ss = _take(sh, cols[0]), _take(ss, cols[1])
        n = nh + ns
        if n > 0:
            total = total + np.sqrt(np.maximum(sh + ss, 0.0) / n) / cells.SCALES[c]
    return total


def _take(sse: np.ndarray, col) -> np.ndarray:
    return sse[np.arange(len(sse)), col] if sse.ndim == 2 else sse[col]


def _crossfit(names, owner, null, log, null0, log0, js, jh, js_log, jh_log, draws):
    """The cross-fitted statistic (``select_on`` ``crossfit``): each candidate's shrinkage of
    the whole window's J with the held-out half predicted by its grid fit on the scoring half
    and the scoring half by its grid fit on the held-out one, for the log and every draw; and
    the p of the cross-fitted selection: in each draw each half picks the candidate of least
    J there, and T is the cross-fitted shrinkage of that pick when the two halves agree, the
    larger of the two picks' otherwise."""
    k_n = len(names)
    cf_null, cf_log = np.empty((draws, k_n)), np.empty(k_n)
    j0_null = _pooled_j(null0[0], null0[1])
    j0_log = _pooled_j(log0[0], log0[1])
    best_s, best_h = np.empty((draws, k_n)), np.empty((draws, k_n))
    for k in range(k_n):
        idx = np.flatnonzero(owner == k)
        pick_s = idx[np.argmin(js[:, idx], axis=1)]     # fitted on the scoring half
        pick_h = idx[np.argmin(jh[:, idx], axis=1)]     # fitted on the held-out half
        cf_null[:, k] = 1.0 - _pooled_j(null["heldout"], null["scoring"],
                                        (pick_s, pick_h)) / j0_null
        cf_log[k] = 1.0 - _pooled_j(log["heldout"], log["scoring"],
                                    (idx[np.argmin(js_log[idx])],
                                     idx[np.argmin(jh_log[idx])])) / j0_log
        best_s[:, k] = js[np.arange(draws), pick_s]
        best_h[:, k] = jh[np.arange(draws), pick_h]
    rows = np.arange(draws)
    k_s, k_h = np.argmin(best_s, axis=1), np.argmin(best_h, axis=1)
    stat = np.maximum(cf_null[rows, k_s], cf_null[rows, k_h])  # equal where the two agree
    p = {name: float((1 + np.count_nonzero(stat >= cf_log[k])) / (draws + 1))
         for k, name in enumerate(names)}
    return cf_null, cf_log, p
