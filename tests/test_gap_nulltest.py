"""The within-noise family-wise test (max-T under the noise model): its level on pure noise,
its power on a planted effect, determinism, the magnitude grid and failed replays."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from glaudit.gap import cells as C
from glaudit.gap import effects as E
from glaudit.gap import nulltest as N
from glaudit.gap.noise import ar1

SD = {"t_air": 0.3, "rh_air": 1.5, "co2_air": 20.0}
HOURS = 72


def _sim0() -> dict:
    h = np.arange(HOURS)
    return {"t_air": 20 + 4 * np.sin(2 * np.pi * h / 24),
            "rh_air": 75 - 10 * np.sin(2 * np.pi * h / 24),
            "co2_air": 600 + 200 * np.sin(2 * np.pi * (h - 6) / 24)}


def _frame(obs: dict) -> C.Frame:
    scoring = np.arange(HOURS) < HOURS // 2
    return C.Frame(time=pd.date_range("2022-02-01", periods=HOURS, freq="h"), obs=obs,
                   valid={c: np.ones(HOURS, bool) for c in C.J_CHANNELS}, scoring=scoring,
                   block=np.arange(HOURS) // 6, regimes={})


SHAPES = {  # candidate -> (channel, change per unit magnitude over the hours)
    "offset_t": ("t_air", lambda h: np.ones_like(h, float)),
    "day_t": ("t_air", lambda h: np.clip(np.sin(2 * np.pi * (h - 6) / 24), 0, None)),
    "night_rh": ("rh_air", lambda h: (h % 24 < 6).astype(float)),
    "evening_co2": ("co2_air", lambda h: ((h % 24 >= 16) & (h % 24 < 20)).astype(float)),
    "trend_co2": ("co2_air", lambda h: h / HOURS),
}
MAGNITUDES = np.r_[-np.geomspace(0.05, 3, 8), np.geomspace(0.05, 3, 8)]  # × the channel's SD


def _grids(sim0: dict) -> dict:
    h = np.arange(HOURS)
    out = {}
    for name, (c, shape) in SHAPES.items():
        sims = []
        for m in MAGNITUDES:
            s = {k: v.copy() for k, v in sim0.items()}
            s[c] = s[c] + m * SD[c] * shape(h)
            sims.append(s)
        out[name] = sims
    return out


def _noisy(sim0: dict, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    return {c: sim0[c] + ar1(HOURS, SD[c], rng) for c in C.J_CHANNELS}


def test_on_pure_noise_the_family_wise_level_holds():
    """Over 300 noise-only logs some candidate gets p <= 0.05 in about 5 % of them (binomial
    sd 1.3 points); a test that ignored the noise's autocorrelation or the number of
    candidates would pass far more."""
    sim0, hits = _sim0(), 0
    grids = _grids(sim0)
    for seed in range(300):
        res = N.max_t(_frame(_noisy(sim0, seed)), sim0, grids, SD, draws=400, seed=10_000 + seed,
                      alpha=0.05)
        hits += min(res.p.values()) <= 0.05
    assert 0.01 <= hits / 300 <= 0.10, hits


def _scoring_choice(fr: C.Frame, sim0: dict, grids: dict) -> str:
    """The candidate whose grid fit has the least scoring J (what the diagnosis selecting on
    the scoring half would take), computed directly."""
    def j(sim):
        return C.objective(fr, sim, "scoring")["J"]
    return min(grids, key=lambda k: min([j(sim0)] + [j(s) for s in grids[k]]))


def test_on_pure_noise_the_selection_aware_p_holds_its_level():
    """Selecting on the scoring half and testing only the chosen candidate on the held-out
    half: over 300 noise-only logs its p_selected is at most 0.05 in about 5 % of them."""
    sim0, hits = _sim0(), 0
    grids = _grids(sim0)
    for seed in range(300):
        fr = _frame(_noisy(sim0, seed))
        res = N.max_t(fr, sim0, grids, SD, draws=400, seed=20_000 + seed, alpha=0.05)
        hits += res.p_selected[_scoring_choice(fr, sim0, grids)] <= 0.05
    assert 0.01 <= hits / 300 <= 0.10, hits


def test_a_planted_effect_gets_a_small_p_and_the_others_do_not():
    sim0 = _sim0()
    obs = _noisy(sim0, 3)
    obs["rh_air"] = obs["rh_air"] + 2.0 * SD["rh_air"] * (np.arange(HOURS) % 24 < 6)
    res = N.max_t(_frame(obs), sim0, _grids(sim0), SD, draws=2000, seed=1, alpha=0.05)
    assert res.p["night_rh"] <= 0.01
    assert res.p_selected["night_rh"] <= 0.01   # fewer to beat: one chosen, not the best of all
    assert res.p_selected["night_rh"] <= res.p["night_rh"]
    assert _scoring_choice(_frame(obs), sim0, _grids(sim0)) == "night_rh"
    assert res.shrinkage["night_rh"] > res.critical
    assert max(res.shrinkage[k] for k in SHAPES if k != "night_rh") < res.shrinkage["night_rh"]


def test_the_test_is_deterministic_with_a_seed():
    sim0 = _sim0()
    fr, grids = _frame(_noisy(sim0, 5)), _grids(sim0)
    a = N.max_t(fr, sim0, grids, SD, draws=300, seed=4, alpha=0.05)
    b = N.max_t(fr, sim0, grids, SD, draws=300, seed=4, alpha=0.05)
    assert a == b


def test_failed_replays_are_never_chosen():
    """A grid magnitude whose replay failed (None) or is not finite is left out; a candidate
    with no usable magnitude stays at its default (shrinkage 0)."""
    sim0 = _sim0()
    obs = _noisy(sim0, 6)
    obs["t_air"] = obs["t_air"] + 1.0  # a large offset that offset_t would explain
    grids = _grids(sim0)
    broken = {k: v.copy() for k, v in sim0.items()}
    broken["t_air"][5] = np.nan
    grids["offset_t"] = [None if i % 2 else broken for i in range(len(MAGNITUDES))]
    res = N.max_t(_frame(obs), sim0, grids, SD, draws=200, seed=2, alpha=0.05)
    assert res.shrinkage["offset_t"] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("name", list(E.EFFECTS))
def test_the_magnitude_grid_lies_in_the_prior_range_on_both_sides_of_the_default(name):
    e = E.get(name)
    grid = N.magnitude_grid(e)
    assert 8 <= len(grid) <= 2 * len(N.STEPS)
    assert all(e.low <= v <= e.high and v != e.default for v in grid)
    assert grid == sorted(grid) and len(set(grid)) == len(grid)
    z0 = e.to_unit(e.default)
    if 0 < z0 < 1:  # the default inside the range: steps on both sides
        assert min(grid) < e.default < max(grid)


def _crossfit_choice(fr: C.Frame, sim0: dict, grids: dict, res: N.MaxT) -> str:
    """What the cross-fitted diagnosis weighs first, computed directly: each half's choice of
    least J there; the one of larger cross-fitted shrinkage when the two differ."""
    mirrored = C.Frame(fr.time, fr.obs, fr.valid, ~fr.scoring, fr.block, fr.regimes)
    picks = {_scoring_choice(fr, sim0, grids), _scoring_choice(mirrored, sim0, grids)}
    return max(sorted(picks), key=lambda k: res.crossfit_shrinkage[k])


def test_on_pure_noise_the_cross_fitted_p_holds_its_level():
    """Selecting on each half and weighing the choice over the whole window, each half
    predicted by the other's grid fit: over 300 noise-only logs its p_crossfit is at most 0.05
    in about 5 % of them."""
    sim0, hits = _sim0(), 0
    grids = _grids(sim0)
    for seed in range(300):
        fr = _frame(_noisy(sim0, seed))
        res = N.max_t(fr, sim0, grids, SD, draws=400, seed=30_000 + seed, alpha=0.05)
        hits += res.p_crossfit[_crossfit_choice(fr, sim0, grids, res)] <= 0.05
    assert 0.01 <= hits / 300 <= 0.10, hits


def test_a_planted_effect_is_found_by_the_cross_fitted_statistic_too():
    sim0 = _sim0()
    obs = _noisy(sim0, 3)
    obs["rh_air"] = obs["rh_air"] + 2.0 * SD["rh_air"] * (np.arange(HOURS) % 24 < 6)
    fr = _frame(obs)
    res = N.max_t(fr, sim0, _grids(sim0), SD, draws=2000, seed=1, alpha=0.05)
    assert _crossfit_choice(fr, sim0, _grids(sim0), res) == "night_rh"
    assert res.p_crossfit["night_rh"] <= 0.01
    assert max(res.crossfit_shrinkage[k] for k in SHAPES if k != "night_rh") \
        < res.crossfit_shrinkage["night_rh"]
