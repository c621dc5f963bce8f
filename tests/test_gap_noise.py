"""The measurement-noise model: the diagnosis's estimate of a log's noise, and the shared
bootstrap helpers it relies on."""
from __future__ import annotations

import numpy as np
import pandas as pd

from glaudit.gap import cells as C
from glaudit.gap.noise import BOUNDS, PHI, ar1, estimate_noise_sd, noise_j

SD = {"t_air": 0.3, "rh_air": 1.5, "co2_air": 20.0}


def _smooth_sim(n: int) -> dict:
    """A simulation that moves a lot from hour to hour (a strong diurnal cycle)."""
    h = np.arange(n)
    return {"t_air": 20 + 6 * np.sin(2 * np.pi * h / 24),
            "rh_air": 75 - 15 * np.sin(2 * np.pi * h / 24),
            "co2_air": 600 + 300 * np.sin(2 * np.pi * (h - 6) / 24)}


def _log(sim: dict, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    return {c: sim[c] + ar1(len(sim[c]), SD[c], rng) for c in C.J_CHANNELS}


def test_the_estimate_recovers_the_noise_of_a_log_whatever_the_simulation_reproduces():
    n = 4000
    sim = _smooth_sim(n)
    obs = _log(sim, 1)
    valid = {c: np.ones(n, bool) for c in C.J_CHANNELS}
    est = estimate_noise_sd(obs, valid, sim)
    for c in C.J_CHANNELS:
        assert abs(est[c] / SD[c] - 1) < 0.08, (c, est[c])
    assert abs(noise_j(est) / noise_j(SD) - 1) < 0.08


def test_the_estimate_skips_missing_hours_and_is_bounded():
    n = 3000
    sim = _smooth_sim(n)
    obs = _log(sim, 2)
    valid = {c: np.ones(n, bool) for c in C.J_CHANNELS}
    gaps = np.zeros(n, bool)
    gaps[100:400] = True
    obs["rh_air"][gaps] = np.nan
    valid["rh_air"] &= ~gaps
    obs["t_air"] = obs["t_air"] + np.where(np.arange(n) > n // 2, 50.0, 0.0)  # one step
    est = estimate_noise_sd(obs, valid, sim)
    assert np.isfinite(est["rh_air"]) and abs(est["rh_air"] / SD["rh_air"] - 1) < 0.1
    assert abs(est["t_air"] / SD["t_air"] - 1) < 0.1  # one jump does not move a MAD
    loud = {c: sim[c] + 100 * (obs[c] - sim[c]) for c in C.J_CHANNELS}
    quiet = {c: sim[c].copy() for c in C.J_CHANNELS}
    for c in C.J_CHANNELS:
        assert estimate_noise_sd(loud, valid, sim)[c] == BOUNDS[c][1]
        assert estimate_noise_sd(quiet, valid, sim)[c] == BOUNDS[c][0]


def test_ar1_has_the_stated_spread_and_autocorrelation():
    x = ar1(200_000, 2.0, np.random.default_rng(3))
    assert abs(x.std() / 2.0 - 1) < 0.02
    assert abs(np.corrcoef(x[:-1], x[1:])[0, 1] - PHI) < 0.01


def test_shrinkage_boot_agrees_with_its_ci_and_the_reference_of_block_sse():
    n = 96
    time = pd.date_range("2020-01-01", periods=n, freq="1h")
    sim = _smooth_sim(n)
    obs = _log(sim, 4)
    fr = C.Frame(time, obs, {c: np.ones(n, bool) for c in C.J_CHANNELS},
                 np.arange(n) < n // 2, np.arange(n) // 6, {})
    # against the log by default; against another simulation when given
    sse_log, cnt = C.block_sse(fr, sim, fr.heldout)
    sse_ref, _ = C.block_sse(fr, sim, fr.heldout, reference=obs)
    assert np.array_equal(sse_log, sse_ref) and cnt.sum() == 3 * (n - n // 2)
    assert C.block_sse(fr, sim, fr.heldout, reference=sim)[0].sum() == 0.0
    better = {c: sim[c] + 0.5 * (obs[c] - sim[c]) for c in C.J_CHANNELS}
    blocks = np.unique(fr.block[fr.heldout])
    w = C.bootstrap_weights(len(blocks), 500, 0)
    before, after = (sse_log, cnt), C.block_sse(fr, better, fr.heldout)
    point, boot = C.shrinkage_boot(before, after, w, blocks)
    assert boot.shape == (500,) and 0.3 < point < 0.7
    assert C.shrinkage_ci(before, after, w, blocks) == (point, *C.quantile_ci(boot))
    lo, hi = C.quantile_ci(boot)
    assert lo < point < hi
    assert np.isnan(C.quantile_ci(np.array([np.nan]))[0])
