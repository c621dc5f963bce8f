"""The calibration comparison of the gap on the real logs (glaudit.gap.studies.calibration, gates)."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from glaudit import calibrate as K
from glaudit import gates
from glaudit.gap.studies import calibration as GC


def test_unit_cube_round_trip_inside_the_bounds():
    rng = np.random.default_rng(0)
    for _ in range(20):
        v = GC.from_unit(rng.uniform(size=len(GC.ORDER)))
        for i, (lo, hi) in K.BOUNDS.items():
            assert lo <= v[i] <= hi
        assert v[49] >= v[48] + K.MIN_TOP_HEIGHT - 1e-12
    warm = K.warm_start_default()
    back = GC.from_unit(GC.to_unit(warm))
    assert back == pytest.approx(K.feasible(dict(warm)))


def frame(j, t, ok=True):
    return pd.DataFrame({"context": ["a", "b", "c"], "ok": ok, "scoring_J": j,
                         "validation_J": j, "validation_rmse_t": t})


def test_gate_from_needs_most_contexts_and_the_guard():
    d = frame([1.0, 1.0, 1.0], [2.0, 2.0, 2.0])
    assert gates.gate_from(d, frame([0.9, 0.9, 1.1], [2.0, 2.0, 2.5])).passed
    assert not gates.gate_from(d, frame([0.9, 1.1, 1.1], [2.0, 2.0, 2.0])).passed  # 1 of 3
    g = gates.gate_from(d, frame([0.5, 0.5, 0.5], [2.0, 2.0, 3.2]))  # guard: +1.2 °C on c
    assert not g.passed and not g.guard_passed and g.improved == 3


def test_penalised_j_adds_the_guard_penalty():
    d = frame([1.0, 1.0, 1.0], [2.0, 2.0, 2.0])
    assert GC.penalised_j(frame([0.5, 0.5, 0.5], [2.0, 2.0, 2.0]), d) == pytest.approx(0.5)
    assert GC.penalised_j(frame([0.5, 0.5, 0.5], [2.0, 2.0, 3.5]), d) == pytest.approx(
        0.5 + GC.GUARD_PENALTY)


def test_de_search_is_cached_and_deterministic(tmp_path):
    from tests.test_replay import _ctx

    ctx = _ctx(hours=6)
    spec = GC.DESpec(popsize=1, maxiter=1)
    a = GC.de_search([ctx], spec, n_jobs=1, cache=tmp_path, progress=False)
    b = GC.de_search([ctx], spec, n_jobs=1, cache=tmp_path, progress=False)  # from the cache
    assert a["values"] == b["values"] and len(list((tmp_path / "calibration_de").iterdir())) == 1
    c = GC.de_search([ctx], spec, n_jobs=1, cache=tmp_path / "other", progress=False)
    assert c["values"] == pytest.approx(a["values"])
    assert a["nfev"] >= 12 and np.isfinite(a["penalised_scoring_J"])


def test_guard_breakdown_names_the_effect_and_context_that_break_the_guard():
    from tests.test_replay import _ctx

    ctx = _ctx(hours=6)
    default = GC.evaluate([ctx])
    t = GC.guard_breakdown([ctx], default, {"pipe_coupling": 0.4, "outdoor_co2": 10.0})
    assert list(t.effects) == ["pipe_coupling", "outdoor_co2", "all together"]
    by = t.set_index("effects")
    # this synthetic context is simulated too cold already: shorter heating pipes cool it past 1 °C
    assert by.loc["pipe_coupling", "worst_T_rmse_increase"] > 1.0
    assert by.loc["pipe_coupling", "guard_breaking_contexts"] == ctx.id
    assert by.loc["outdoor_co2", "guard_breaking_contexts"] == "-"
    assert by.loc["all together", "guard_breaking_contexts"] == ctx.id


def test_the_gate_counts_windows_not_their_missing_data_policies():
    ids = ["agc1/A/d001/impute", "agc1/A/d001/exclude", "agc1/B/d001/impute",
           "agc1/B/d001/exclude", "agc2/C/d005/impute"]
    d = pd.DataFrame({"context": ids, "validation_J": 1.0, "validation_rmse_t": 2.0})
    c = d.assign(validation_J=[0.9, 0.9, 1.1, 1.1, 0.8])
    g = gates.gate_from(d, c)
    assert (g.improved, g.windows) == (2, 3) and g.passed
    assert gates.window_of("agc1/A/d001/exclude") == "agc1/A/d001"
    assert gates.window_of("my_logs") == "my_logs"
    # one policy's replay failing fails its window
    c2 = c.assign(validation_J=[0.9, np.nan, 1.1, 1.1, 0.8])
    assert gates.gate_from(d, c2).improved == 1
    assert "2/3 windows" in g.reason
