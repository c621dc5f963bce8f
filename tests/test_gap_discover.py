"""The discovery stage: replay sources, the driver dictionary, the sparse fit, and discovery on a
twin with a withheld out-of-library term and on a null twin."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from glaudit import integrate
from glaudit import replay as R
from glaudit.gap import cells
from glaudit.gap import discover as D
from glaudit.gap.record import Diagnosis
from conftest import load_script

CID = "agc2/Reference/d120/impute"   # a tuning window of benchmarks/gap_discovery.py


@pytest.fixture(scope="module")
def ctx(store):
    from glaudit.data.contract import load_context

    return load_context(store, CID)


@pytest.fixture(scope="module")
def base(ctx):
    res = R.replay(ctx)
    assert res.ok
    return res


def constant_source(n_steps, values):
    return np.tile(np.asarray(values, float), (n_steps, 1))


def test_a_zero_source_replays_exactly_as_none(ctx, base):
    res = R.replay(ctx, scenario=R.Scenario(sources=[lambda d: np.zeros((len(d), integrate.NS))]))
    for c in ("t_air", "rh_air", "co2_air"):
        np.testing.assert_array_equal(res.hourly[c].to_numpy(), base.hourly[c].to_numpy())


@pytest.mark.parametrize("balance, values, channel", [
    ("heat", [10.0, 0, 0], "t_air"), ("vapour", [0, 1e-5, 0], "rh_air"),
    ("co2", [0, 0, 0.1], "co2_air")])
def test_each_source_raises_its_own_balance(ctx, base, balance, values, channel):
    res = R.replay(ctx, scenario=R.Scenario(sources=[lambda d: constant_source(len(d), values)]))
    assert res.ok
    gain = np.nanmean(res.hourly[channel] - base.hourly[channel])
    assert gain > {"t_air": 0.1, "rh_air": 0.5, "co2_air": 5.0}[channel], balance


def test_a_source_that_is_not_finite_is_refused(ctx):
    bad = R.replay(ctx, scenario=R.Scenario(
        sources=[lambda d: constant_source(len(d), [np.nan, 0, 0])]))
    assert not bad.ok and "source" in bad.error


def test_the_dictionary(ctx, base):
    X = D.drivers(ctx, base.states)
    assert set(X.columns) <= set(D.DRIVER_UNITS)
    assert {"constant", "radiation", "night", "lamp_power", "dT_out", "sky_dT"} <= set(X.columns)
    assert (X["constant"] == 1).all() and len(X) == len(ctx.weather)
    assert set(np.unique(X["night"])) <= {0.0, 1.0}
    assert np.isfinite(X.to_numpy()).all()
    # the indoor air comes from the replay, not the log
    np.testing.assert_allclose(X["dT_out"] + R.weather_matrix(ctx)[:, 1],
                               base.states["t_air"].to_numpy())


def test_the_sparse_fit_keeps_the_true_column_and_nothing_from_noise():
    rng = np.random.default_rng(3)
    n, k = 240, 12
    X = rng.normal(size=(n, k))
    groups = np.arange(n) // 24
    y = 2.0 * X[:, 4] + rng.normal(scale=0.5, size=n)
    kept = D.sparse_terms(X, y, groups, D.DiscoverySettings())
    assert kept and kept[0] == 4
    noise = rng.normal(size=n)
    assert 4 not in D.sparse_terms(X, noise, groups, D.DiscoverySettings(alpha_rule="1se"))


def test_residualise_removes_the_nuisance_columns():
    rng = np.random.default_rng(0)
    N, A = rng.normal(size=(50, 2)), rng.normal(size=(50, 3))
    r = D._residualise(A, N)
    np.testing.assert_allclose(N.T @ r, 0.0, atol=1e-10)
    assert D._residualise(A, np.zeros((50, 0))) is A


def test_discovery_names_a_withheld_night_humidifier_and_nothing_on_a_null_twin(ctx):
    from glaudit.gap.twin import make_twin

    truth = {("vapour", "night"): 2e-5}
    twin, _ = make_twin(ctx, {}, seed=40013, source=D.driver_source(ctx, truth))
    found = D.discover(twin, {})
    assert found["ran"] and found["found"], found["note"]
    first = found["terms"][0]
    assert (first["balance"], first["driver"]) == ("vapour", "night")
    assert first["ci_low"] <= 2e-5 * 1.3 and first["ci_high"] >= 2e-5 * 0.7
    assert first["units"] == "kg m-2 s-1 per -"
    assert found["heldout_shrinkage"] > 0.3 and found["ci_low"] > 0
    # cross-fitted: each half put its terms forward, and the named set was weighed out of fold
    assert found["settings"]["judge"] == "crossfit" and len(found["folds"]) == 2
    assert first["kept_on"] and set(first["kept_on"]) <= {"scoring", "heldout"}
    assert found["weighed"] and max(x["shrinkage"] for x in found["weighed"]) == \
        pytest.approx(found["heldout_shrinkage"])
    assert all(x["proposed"].endswith(("scoring half", "heldout half")) for x in found["weighed"])
    # the terms are named largest out-of-fold contribution first; a lone term's is its set's
    shares = [t["contribution"] for t in found["terms"]]
    assert shares == sorted(shares, reverse=True) and shares[0] > 0
    if len(shares) == 1:
        assert shares[0] == pytest.approx(found["heldout_shrinkage"])
    # the stage before: fitted on the scoring half, judged on the held-out half
    before = D.discover(twin, {}, settings=D.DiscoverySettings(judge="heldout"))
    assert before["found"] and len(before["folds"]) == 1 and not before["weighed"]
    assert (before["terms"][0]["balance"], before["terms"][0]["driver"]) == ("vapour", "night")

    # the oracle: the true term set weighed as the stage weighs the sets it proposes
    best = max(found["weighed"], key=lambda x: x["shrinkage"])
    pairs = [tuple(t.split("~")) for t in best["terms"]]
    assert D.judge_terms(twin, {}, pairs)["shrinkage"] == pytest.approx(best["shrinkage"])
    oracle = D.judge_terms(twin, {}, [("vapour", "night")])
    assert oracle["passes"] and oracle["ci_low"] > 0 and oracle["terms"] == ["vapour~night"]

    null, _ = make_twin(ctx, {}, seed=40019)
    nothing = D.discover(null, {})
    assert not nothing["found"] and nothing["note"].startswith("nothing found")
    # on the null twin the same term is no better than the library alone
    assert not D.judge_terms(null, {}, [("vapour", "night")])["passes"]
    assert D.judge_terms(null, {}, [("vapour", "no_such_driver")])["note"].startswith("a term")


def test_an_unknown_judge_is_refused():
    from glaudit.errors import ConfigError

    with pytest.raises(ConfigError, match="judge must be one of"):
        D.DiscoverySettings(judge="both")


def test_each_term_set_a_half_puts_forward_is_weighed_once():
    fits = [D._Fit([3, 1], None, None, None, first=3), D._Fit([3, 1], None, None, None, first=2)]
    assert D._candidates(fits, ("scoring", "heldout")) == [
        ([3, 1], "lasso on the scoring half"), ([3], "strongest single term on the scoring half"),
        ([2], "strongest single term on the heldout half")]
    # a half whose lasso kept nothing still puts its strongest term forward, once
    fits = [D._Fit([], None, None, None, first=5), D._Fit([5], None, None, None, first=5)]
    assert D._candidates(fits, ("scoring", "heldout")) == [([5], "lasso on the heldout half")]
    assert D._candidates([D._Fit([], None, None, None)], ("scoring",)) == []


def test_the_strongest_single_term_is_the_most_correlated_column_whatever_its_scale():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(200, 4)) * [1.0, 100.0, 0.01, 1.0]
    y = X[:, 2] * 50 + rng.normal(scale=0.1, size=200)
    assert D.first_entrant(X, y) == 2
    assert D.first_entrant(np.zeros((10, 3)), np.ones(10)) is None


def test_pruning_drops_one_weak_term_at_a_time():
    """Two nearly collinear columns: both intervals hold zero together, yet either alone is
    clear. Dropping every weak term at once would keep nothing; dropping the weakest keeps the
    other."""
    rng = np.random.default_rng(2)
    n = 288
    x = rng.normal(size=n)
    X = np.column_stack([x, x + rng.normal(scale=0.01, size=n), rng.normal(size=n)])
    y = x + rng.normal(scale=1.0, size=n)
    groups = np.arange(n) // 6
    st = D.DiscoverySettings(n_boot=200)
    _, draws, _ = D.refit(X, np.zeros((n, 0)), y, groups, [0, 1], st)
    lo, hi = np.quantile(draws, [0.025, 0.975], axis=0)
    assert ((lo <= 0) & (hi >= 0)).all()          # together, neither is clear
    kept, beta, _, _ = D.prune(X, np.zeros((n, 0)), y, groups, [0, 1], st)
    assert len(kept) == 1 and kept[0] in (0, 1) and beta[0] == pytest.approx(1.0, abs=0.3)
    # a column of pure noise is kept about as often as the interval's level allows
    kept_noise = sum(D.prune(Z, np.zeros((n, 0)), r.normal(size=n), groups, [0], st)[0] != []
                     for r in map(np.random.default_rng, range(40))
                     for Z in [r.normal(size=(n, 1))])
    assert kept_noise <= 5


def test_terms_are_named_in_the_order_of_their_out_of_fold_contribution():
    fit = D._Fit([4, 7, 9], np.array([1.0, 2.0, 3.0]), np.arange(6.0).reshape(2, 3),
                 np.zeros(1), first=4)
    out = D._ordered(fit, {4: 0.02, 7: 0.30, 9: 0.05})
    assert out.keep == [7, 9, 4]
    np.testing.assert_array_equal(out.beta, [2.0, 3.0, 1.0])
    np.testing.assert_array_equal(out.draws, [[1.0, 2.0, 0.0], [4.0, 5.0, 3.0]])
    assert D._ordered(fit, {9: 0.1}).keep == [9, 4, 7]   # terms without one keep their order


def _bench():
    return load_script("benchmarks/gap_discovery.py")


def test_discovery_splits_share_no_window_and_no_seed():
    B = _bench()
    windows = [w for ws in B.WINDOWS.values() for w in ws]
    assert len(windows) == len(set(windows))
    seeds = [c.seed for split in B.WINDOWS for c in B.cases(split)]
    assert len(seeds) == len(set(seeds))
    assert set(B.POOLED) <= set(B.DECLARED) and "tuning" not in B.POOLED


def test_discovery_history_reads_each_first_report_from_git():
    from glaudit import paths

    if not (paths.ROOT / ".git").exists():
        pytest.skip("the history is read from the repository's git history")
    B = _bench()
    h = B.history()
    first = h[h.run.str.startswith("first report")]
    assert list(first.split) == [s for s, *_ in B.REPORTED_AT]
    assert h.iloc[-1].right == first.right.sum()
    assert h.iloc[-1].driver_twins == first.driver_twins.sum()


def test_should_run_follows_what_the_selection_leaves():
    class Diag:
        verdict = type("V", (), {"effect": "unexplained"})()
        heldout_J = {"after": 0.5}
        noise = {"J_noise": 0.1}
        settings = {"residual_factor": 1.5}

    assert D.should_run(Diag())[0]
    Diag.heldout_J = {"after": 0.12}
    run, why = D.should_run(Diag())
    assert not run and "within" in why
    Diag.verdict.effect = "input_problem"
    assert not D.should_run(Diag())[0]


def test_a_cached_diagnosis_without_the_stage_still_reads():
    import json

    from glaudit import paths

    entry = sorted((paths.RUNS / "diagnoses").glob("*.json"))[0]
    body = json.loads(entry.read_text())
    body.pop("cache")
    assert body.get("discovered") is None  # the engine's cache never holds the stage
    # a record written before the stage (and before the held-out judge) has neither field
    body.pop("discovered", None)
    body.pop("judge", None)
    diag = Diagnosis.from_json(body)
    assert diag.discovered is None and diag.to_json()["discovered"] is None
    assert diag.judge is None


def test_the_cli_prints_what_was_found(capsys):
    from glaudit.cli import print_discovery

    print_discovery({"ran": True, "found": True, "heldout_shrinkage": 0.4, "ci_low": 0.2,
                     "ci_high": 0.6, "terms": [{"balance": "heat", "driver": "radiation",
                                                "description": "outside global radiation",
                                                "coefficient": 0.1, "units": "W m-2 per W m-2",
                                                "ci_low": 0.08, "ci_high": 0.12}]})
    out = capsys.readouterr().out
    assert "heat source ~ radiation" in out and "0.1 W m-2 per W m-2" in out
    assert "held-out shrinkage" in out  # a record without the judge is the stage before's
    print_discovery({"ran": True, "found": True, "heldout_shrinkage": 0.4, "ci_low": 0.2,
                     "ci_high": 0.6, "settings": {"judge": "crossfit"},
                     "terms": [{"balance": "vapour", "driver": "night", "description": "night",
                                "coefficient": 2e-5, "units": "kg m-2 s-1 per -",
                                "ci_low": 1e-5, "ci_high": 3e-5,
                                "kept_on": ["scoring", "heldout"], "contribution": 0.31}]})
    out = capsys.readouterr().out
    assert "cross-fitted shrinkage" in out
    assert "kept by the fit on the scoring and the heldout halves" in out
    assert "out-of-fold contribution 31.0%" in out
    print_discovery({"ran": False, "note": "not run: because"})
    assert "not run: because" in capsys.readouterr().out
    print_discovery(None)
    assert capsys.readouterr().out == ""


def test_stacking_weighs_channels_by_their_noise():
    fr = cells.Frame(time=None, obs={}, valid={c: np.ones(3, bool) for c in cells.J_CHANNELS},
                     scoring=np.ones(3, bool), block=np.zeros(3, int), regimes={})
    values = {c: np.full(3, 2.0) for c in cells.J_CHANNELS}
    out = D._stack(fr, values, np.ones(3, bool), {"t_air": 1.0, "rh_air": 2.0, "co2_air": 4.0})
    np.testing.assert_allclose(out, [2, 2, 2, 1, 1, 1, 0.5, 0.5, 0.5])


def test_a_magnitude_from_the_fitting_coordinate_stays_in_range():
    from glaudit.gap import effects as E

    for name in E.EFFECTS:
        e = E.get(name)
        for z in (-0.5, 0.0, 1e-17, 0.5, 1.0, 1.5):
            assert e.low <= D._magnitude(name, z) <= e.high
            e.check(D._magnitude(name, z))


def test_the_discovery_headline_is_the_pool_of_the_committed_rows():
    """gap_discovery_pooled is what --pool makes from the committed rows of every pooled split
    under the current stage and the default engine, split by split."""
    from glaudit import paths
    from glaudit.gap.settings import Settings

    B = _bench()
    rows = B.current_rows(paths.ROOT / "runs" / "gap_discovery", Settings())
    assert set(rows) == set(B.POOLED), "a pooled split has not run with the current code"
    made = B.pooled(rows).set_index("split")
    committed = pd.read_csv(paths.TABLES / "gap_discovery_pooled.csv").set_index("split")
    assert list(made.index) == list(committed.index)
    for col in ("driver_twins", "right", "asked", "asked_right", "null_twins",
                "null_with_a_term", *(f"{k}_{w}" for k in B.KINDS for w in ("right", "cases"))):
        assert (made[col] == committed[col]).all(), col


def test_the_oracle_table_counts_right_among_observable_twins(monkeypatch, tmp_path):
    B = _bench()
    verdicts = {41001: True, 41002: True, 41003: False, 41004: False}

    def fake_oracle(case, store, settings, cache):
        return {"skipped": "", "selected": "x=1", "oracle_shrinkage": 0.3,
                "observable": verdicts[case.seed]}
    monkeypatch.setattr(B, "oracle_case", fake_oracle)
    row = dict(split="development", context="c", kind="solar_heat", asked=True,
               terms="", selected="x=1", skipped="")
    rows = {"development": [{**row, "seed": 41001, "right": True, "found": True},
                            {**row, "seed": 41002, "right": False, "found": True},
                            {**row, "seed": 41003, "right": False, "found": False},
                            {**row, "seed": 41004, "right": True, "found": True},
                            {**row, "seed": 41005, "kind": "null", "right": False,
                             "found": False}]}
    cases, table = B.oracle_table(rows, None, None, tmp_path)
    assert len(cases) == 4 and cases.same_selection.all()   # null twins have no oracle
    pool = table.iloc[-1]
    assert (pool.observable, pool.observable_right, pool.unobservable) == (2, 1, 2)
    assert (pool.unobservable_right, pool.unobservable_nothing_found) == (1, 1)
    assert pool.solar_heat_observable == 2 and pool.share == 0.5
