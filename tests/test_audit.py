"""Audit summaries on hand-made numbers: PASS/FAIL, CO2 timing, ablation indices, sweep rows."""
import numpy as np
import pandas as pd
import pytest

from glaudit import audit, components as C


def test_learnability_table_pass_fail_and_margins():
    res = pd.DataFrame({"config": ["scalar_tomato"] * 2 + ["component_tomato"] * 2
                        + ["component_cucumber"] * 2, "seed": [42, 123] * 3,
                        "native_return": [10.0, 12.0, 11.0, 14.0, 9.0, 13.0]})
    t = audit.learnability_table(res, floor_return=9.5).set_index("config")
    assert t.loc["Component-reward tomato", "margin_vs_scalar"] == pytest.approx(1.5)
    assert t.loc["Component-reward tomato", "margin_sd"] == pytest.approx(np.std([1, 2], ddof=1))
    assert t.loc["Scalar-reward tomato baseline", "status"] == "PASS"
    assert t.loc["Component-reward cucumber", "status"] == "FAIL"  # seed 42 below the floor


def test_matched_seed_table_rows_and_mean():
    res = pd.DataFrame({"config": ["scalar_tomato"] * 3 + ["component_tomato"] * 2,
                        "seed": [42, 123, 456, 42, 123],
                        "native_return": [10.0, 12.0, 11.0, 11.0, 9.0]})
    t = audit.matched_seed_table(res, floor_return=9.5).set_index("seed")
    assert list(t.index) == ["42", "123", "mean"]  # seed 456 has no component run
    assert t.loc["42", "component_minus_scalar"] == pytest.approx(1.0)
    assert t.loc["mean", "component_minus_scalar"] == pytest.approx((1.0 - 3.0) / 2)
    assert t.loc["123", "component_vs_floor"] == pytest.approx(-0.5)
    assert not t.loc["123", "both_clear_floor"] and t.loc["42", "both_clear_floor"]
    assert not t.loc["mean", "both_clear_floor"]


def test_co2_timing_contrast_and_bins():
    tr = pd.DataFrame({"radiation": [0, 10, 60, 150, 300, 300], "co2": [0.1, 0.3, 0.5, 0.7, 0.9, 1.0]})
    r = audit.co2_timing(tr)
    assert r["night_mean"] == pytest.approx(0.2) and r["day_mean"] == pytest.approx(0.775)
    assert r["contrast"] == pytest.approx(0.575)
    assert r["bin_0-50"] == pytest.approx(0.2) and r["bin_200+"] == pytest.approx(0.95)
    assert r["n_day"] == 4 and r["n_night"] == 2


def test_ablation_indices_follow_their_definitions():
    seeds = [1, 2]
    s = lambda v: pd.Series([v, v], index=seeds)
    returns = {"scalar": s(100.0), "full": s(102.0), "temperature_comfort": s(101.0),
               "temperature_direction": s(100.5), "temperature_comfort+temperature_direction": s(98.0)}
    for k in C.NAMES:
        returns.setdefault(k, s(102.0))
    s1, s2, s3 = audit.ablation_tables(returns)
    one = s2.set_index("component")["one_out_index"]
    assert one["Temperature comfort"] == pytest.approx(0.01)
    assert one["Temperature direction"] == pytest.approx(0.015)
    assert s3.iloc[0]["interaction_index"] == pytest.approx((101 + 100.5 - 98 - 102) / 100)
    assert s1.set_index("configuration").loc["Scalar-reward tomato baseline", "delta_vs_full"] == -2.0
    assert s2.se.eq(0).all()  # identical seeds: no seed noise
    # seed noise: comfort's removal costs 1 on seed 1 and 3 on seed 2 -> per-seed index sd
    returns["temperature_comfort"] = pd.Series([101.0, 99.0], index=seeds)
    _, s2, _ = audit.ablation_tables(returns)
    row = s2.set_index("component").loc["Temperature comfort"]
    assert row.one_out_index == pytest.approx(0.02)
    assert row.se == pytest.approx(np.std([0.01, 0.03], ddof=1) / np.sqrt(2))


def test_weights_of_one_share_the_full_runs_cache_key():
    p = dict(total_steps=10, start_days=[120], growth_year=2010, season_days=1, n_steps=8,
             batch_size=8, n_epochs=1)
    full = audit.base_spec(p)
    assert audit.with_weight(full, "actuation_proxy", 1.0).key() == full.key()
    assert audit.with_weight(full, "actuation_proxy", 0.0).key() == \
        audit.base_spec(p, weights=audit.removed(["actuation_proxy"])).key()


def test_sweep_row_units():
    tr = pd.DataFrame({"start_day": [1, 1, 2, 2], "native_reward": [0.5, 0.7, 0.4, 0.6],
                       "actuation_proxy": [-0.1, -0.1, -0.2, -0.2]})
    row = audit.sweep_row("x", 0.5, [tr, tr], season_days=2)
    assert row["reward_mean"] == pytest.approx(0.55) and row["reward_sd"] == 0
    assert row["proxy_mean"] == pytest.approx(-0.15)  # per-season sum / days, mean of start days


def test_the_rule_floor_does_not_depend_on_the_seed():
    from glaudit.train import RunSpec

    a = RunSpec(config="component_tomato", seed=1, total_steps=1, start_days=(120, 240),
                season_days=1)
    b = RunSpec(config="component_tomato", seed=987, total_steps=1, start_days=(120, 240),
                season_days=1)
    fa, fb = audit.rule_floor(a), audit.rule_floor(b)
    assert fa["native_return"] == fb["native_return"]
    assert fa == fb
