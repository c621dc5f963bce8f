"""Small-sample statistics for team-level audits (6–10 teams per dataset).

Thin wrappers over scipy.stats with the choices stated: Spearman's rho with an *exact*
permutation p-value (all n! orderings for n <= 8, else a seeded Monte Carlo), percentile
bootstrap CIs with a fixed seed, Wilson intervals for proportions, Benjamini–Hochberg FDR, and
Wasserstein-1.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

EXACT_MAX_N = 8


@dataclass(frozen=True)
class RankCorrelation:
    rho: float
    p_asymptotic: float
    p_permutation: float
    permutation: str  # "exact" or "monte carlo (N)"
    n: int


def spearman(x, y, *, alternative: str = "two-sided", n_resamples: int = 9999,
             seed: int = 0) -> RankCorrelation:
    """Spearman's rho with asymptotic and permutation p-values.

    The permutation test pairs every ordering of ``x`` with ``y`` (all n! for n <= 8, else
    ``n_resamples`` seeded draws). Its statistic is Pearson's r of the (mid-)ranks, which is
    Spearman's rho, evaluated vectorised so that 100,000 draws take well under a second. The
    two-sided p is the share of orderings with |rho| at least the observed |rho| (with tied
    ranks the null distribution is not symmetric, and this differs from doubling one tail).
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    m = np.isfinite(x) & np.isfinite(y)
    x, y = x[m], y[m]
    n = len(x)
    if n < 3:
        raise ValueError(f"Spearman needs at least 3 complete pairs, got {n}")
    res = stats.spearmanr(x, y, alternative=alternative)
    ry = stats.rankdata(y)
    ry = ry - ry.mean()
    ry_norm = np.sqrt((ry ** 2).sum())

    def statistic(rx, axis=-1):
        rc = rx - rx.mean(axis=axis, keepdims=True)
        den = np.sqrt((rc ** 2).sum(axis=axis)) * ry_norm
        with np.errstate(invalid="ignore", divide="ignore"):
            return (rc * ry).sum(axis=axis) / den
    exact = n <= EXACT_MAX_N
    two_sided = alternative == "two-sided"
    stat = (lambda rx, axis=-1: np.abs(statistic(rx, axis))) if two_sided else statistic
    perm = stats.permutation_test((stats.rankdata(x),), stat,
                                  permutation_type="pairings",
                                  alternative="greater" if two_sided else alternative,
                                  n_resamples=np.inf if exact else n_resamples,
                                  vectorized=True, random_state=seed)
    return RankCorrelation(float(res.statistic), float(res.pvalue), float(perm.pvalue),
                           "exact" if exact else f"monte carlo ({n_resamples})", n)


def _rank_correlation(xs, ys, axis=-1):
    """Spearman's rho along ``axis`` (vectorised; 0 where either side is constant)."""
    rx = stats.rankdata(xs, axis=axis)
    ry = stats.rankdata(ys, axis=axis)
    rx = rx - rx.mean(axis=axis, keepdims=True)
    ry = ry - ry.mean(axis=axis, keepdims=True)
    den = np.sqrt((rx ** 2).sum(axis=axis) * (ry ** 2).sum(axis=axis))
    with np.errstate(invalid="ignore", divide="ignore"):
        r = (rx * ry).sum(axis=axis) / den
    return np.where(den > 0, r, 0.0)


def bootstrap_ci(x, y, *, confidence: float = 0.95, n_resamples: int = 9999,
                 seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap CI of Spearman's rho over paired resamples (teams); a resample in
    which one side is constant counts as rho = 0."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    res = stats.bootstrap((x, y), _rank_correlation, paired=True, vectorized=True,
                          method="percentile", confidence_level=confidence,
                          n_resamples=n_resamples, random_state=seed)
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def wilson_ci(successes: int, trials: int, *, confidence: float = 0.95
              ) -> tuple[float, float]:
    """Wilson score interval of a proportion ``successes / trials`` (scipy's binomtest)."""
    if trials <= 0:
        return float("nan"), float("nan")
    ci = stats.binomtest(int(successes), int(trials)).proportion_ci(confidence, method="wilson")
    return float(ci.low), float(ci.high)


def bh_fdr(pvalues) -> np.ndarray:
    """Benjamini–Hochberg adjusted p-values (q-values), NaN kept in place."""
    p = np.asarray(pvalues, float)
    out = np.full_like(p, np.nan)
    ok = np.isfinite(p)
    if ok.any():
        out[ok] = stats.false_discovery_control(p[ok], method="bh")
    return out


def wasserstein(a, b) -> float:
    """Wasserstein-1 distance between two samples (NaN dropped)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(stats.wasserstein_distance(a[np.isfinite(a)], b[np.isfinite(b)]))
