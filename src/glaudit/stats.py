"""Small-sample statistics for team-level audits (6–10 teams per dataset).

Thin wrappers over scipy.stats with the choices stated: Spearman's rho with an *exact*
permutation p-value (all n! orderings for n <= 8, else a seeded Monte Carlo), percentile
bootstrap CIs with a fixed seed, Benjamini–Hochberg FDR, and Wasserstein-1.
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
    """Spearman's rho with asymptotic and permutation p-values."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    m = np.isfinite(x) & np.isfinite(y)
    x, y = x[m], y[m]
    n = len(x)
    if n < 3:
        raise ValueError(f"Spearman needs at least 3 complete pairs, got {n}")
    res = stats.spearmanr(x, y, alternative=alternative)

    def statistic(xp):
        return stats.spearmanr(xp, y).statistic
    exact = n <= EXACT_MAX_N
    perm = stats.permutation_test((x,), statistic, permutation_type="pairings",
                                  alternative=alternative,
                                  n_resamples=np.inf if exact else n_resamples,
                                  random_state=seed)
    return RankCorrelation(float(res.statistic), float(res.pvalue), float(perm.pvalue),
                           "exact" if exact else f"monte carlo ({n_resamples})", n)


def bootstrap_ci(x, y, *, confidence: float = 0.95, n_resamples: int = 9999,
                 seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap CI of Spearman's rho over paired resamples (teams)."""
    x, y = np.asarray(x, float), np.asarray(y, float)

    def rho(xs, ys):
        r = stats.spearmanr(xs, ys).statistic
        return 0.0 if np.isnan(r) else r
    res = stats.bootstrap((x, y), rho, paired=True, vectorized=False, method="percentile",
                          confidence_level=confidence, n_resamples=n_resamples,
                          random_state=seed)
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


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
