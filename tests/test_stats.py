import itertools

import numpy as np
import pytest
from scipy import stats as ss

from glaudit import stats


def test_exact_permutation_p_for_six_teams_matches_enumeration():
    x = [1, 2, 3, 4, 5, 6]
    y = [2, 1, 4, 3, 6, 5]
    r = stats.spearman(x, y)
    rho = ss.spearmanr(x, y).statistic
    perms = [ss.spearmanr(x, p).statistic for p in itertools.permutations(y)]
    expected = np.mean(np.abs(perms) >= abs(rho) - 1e-12)
    assert r.permutation == "exact" and r.n == 6
    assert r.rho == pytest.approx(rho) and r.p_permutation == pytest.approx(expected)


def test_monte_carlo_for_larger_samples_is_seeded():
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=12), rng.normal(size=12)
    a, b = stats.spearman(x, y, n_resamples=999), stats.spearman(x, y, n_resamples=999)
    assert a == b and a.permutation.startswith("monte carlo")


def test_bootstrap_ci_is_deterministic_and_brackets_rho():
    x = [1, 2, 3, 4, 5, 6, 7, 8]
    y = [1, 3, 2, 5, 4, 7, 6, 8]
    lo, hi = stats.bootstrap_ci(x, y, n_resamples=999)
    assert (lo, hi) == stats.bootstrap_ci(x, y, n_resamples=999)
    assert lo <= ss.spearmanr(x, y).statistic <= hi <= 1.0


def test_bh_fdr_and_wasserstein():
    q = stats.bh_fdr([0.01, 0.04, 0.03, np.nan])
    assert q[:3] == pytest.approx([0.03, 0.04, 0.04]) and np.isnan(q[3])
    assert stats.wasserstein([0, 1, np.nan], [1, 2]) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="at least 3"):
        stats.spearman([1, 2], [2, 1])


def test_exact_p_for_six_teams_at_rho_0829_is_the_preprints_0058():
    # sum of squared rank differences 6 -> rho = 1 - 36/210 = 0.829; the preprint's AGC1 row
    x = [1, 2, 3, 4, 5, 6]
    y = [3, 1, 2, 4, 5, 6]
    r = stats.spearman(x, y)
    assert r.rho == pytest.approx(0.8286, abs=1e-4)
    assert r.p_permutation == pytest.approx(42 / 720) and round(r.p_permutation, 3) == 0.058


def test_exact_p_with_ties_matches_brute_force():
    x = [1, 2, 2, 3, 4, 5, 5]
    y = [3, 1, 2, 2, 5, 4, 6]
    rho = ss.spearmanr(x, y).statistic
    perms = [ss.spearmanr(x, p).statistic for p in itertools.permutations(y)]
    expected = np.mean(np.abs(perms) >= abs(rho) - 1e-12)
    assert stats.spearman(x, y).p_permutation == pytest.approx(expected)


def test_bh_fdr_matches_the_textbook_step_up():
    p = np.array([0.001, 0.2, 0.03, 0.04, 0.5, 0.012])
    m = len(p)
    order = np.argsort(p)
    q = np.empty(m)
    running = 1.0
    for rank in range(m, 0, -1):  # step-up: q_(i) = min_{j >= i} p_(j) m / j
        i = order[rank - 1]
        running = min(running, p[i] * m / rank)
        q[i] = running
    assert stats.bh_fdr(p) == pytest.approx(q)
    assert stats.bh_fdr(p) == pytest.approx(ss.false_discovery_control(p))


def test_bootstrap_ci_is_seeded_and_bounded():
    x = [1, 2, 3, 4, 5, 6]
    y = [2, 1, 3, 5, 4, 6]
    a = stats.bootstrap_ci(x, y, n_resamples=499, seed=3)
    assert a == stats.bootstrap_ci(x, y, n_resamples=499, seed=3)
    assert -1.0 <= a[0] <= a[1] <= 1.0
