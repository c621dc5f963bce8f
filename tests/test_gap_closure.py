"""Energy closure as evidence (glaudit.gap.studies.closure): which candidates, at their fitted
magnitudes, make the replay put in the logged daily energy."""
from __future__ import annotations


import pandas as pd
import pytest

from glaudit.gap.studies import closure as C
from glaudit.gap.window import CLOSURE_LIMIT
from conftest import load_script


def _table(rows):
    return pd.DataFrame([{"replay": r, "effect": e, "rank": k, "input": i, "relative_error": x,
                          "closure_ok": abs(x) <= CLOSURE_LIMIT} for r, e, k, i, x in rows])


def test_closing_effects_are_the_candidates_that_close_every_failing_input_in_rank_order():
    t = _table([("default", "", None, "heating_energy", -0.40),
                ("default", "", None, "lamp_electricity", 0.01),
                ("candidate 1", "leakage", 1, "heating_energy", 0.29),
                ("candidate 1", "leakage", 1, "lamp_electricity", 0.01),
                ("candidate 3", "wind_ventilation", 3, "heating_energy", -0.05),
                ("candidate 2", "vent_discharge", 2, "heating_energy", -0.04)])
    assert C.closing_effects(t) == ["vent_discharge", "wind_ventilation"]
    # a window whose default replay closes asks nothing of its candidates
    ok = t.copy()
    ok.loc[(ok.replay == "default"), "closure_ok"] = True
    assert C.closing_effects(ok) == []
    assert C.closing_effects(t.iloc[0:0]) == []


def test_a_candidate_must_close_each_failing_input_not_one_of_them():
    t = _table([("default", "", None, "heating_energy", -0.40),
                ("default", "", None, "lamp_electricity", 0.30),
                ("candidate 1", "vent_discharge", 1, "heating_energy", -0.02),
                ("candidate 1", "vent_discharge", 1, "lamp_electricity", 0.30)])
    assert C.closing_effects(t) == []


def test_a_candidate_that_leaves_the_closure_as_the_default_does_is_not_closer(monkeypatch):
    """Within the round-off slack of the default's error a candidate is not closer, so that the
    table does not depend on the last bit of a machine's arithmetic."""
    from types import SimpleNamespace

    from glaudit.gap.energy import TOLERANCE

    errors = {"default": -0.2, "candidate 1": -0.2 + TOLERANCE / 10,
              "candidate 2": -0.2 + 10 * TOLERANCE}
    monkeypatch.setattr(C, "replays", lambda diag: [(n, n.split()[-1], {}) for n in errors])
    monkeypatch.setattr(C, "closure_rows", lambda ctx, values, _it=iter(errors.values()):
                        {"heating_energy": next(_it)})
    t = C.window_closure(None, SimpleNamespace(candidates=[])).set_index("replay")
    assert not t.loc["default", "closer"] and not t.loc["candidate 1", "closer"]
    assert t.loc["candidate 2", "closer"]


def _withheld():
    return load_script("benchmarks/gap_real_withheld.py")


@pytest.mark.slow
def test_withheld_vents_open_the_heating_closure_and_ventilation_closes_it(store):
    """AGC1 Sonoma with 30 % of its logged vent openings: the default replay ventilates too
    little, loses too little heat and puts in ~40 % too little heating energy (input_problem
    under the engine without the energy gate, read here); vent_discharge at the magnitude the
    diagnosis fitted closes it, leakage (ventilation through the cover) overshoots, and an RH
    offset cannot move it. (Under the gate the selection closes it: tests/test_gap_energy.py.)"""
    from glaudit import paths
    from glaudit.gap.settings import Settings

    B = _withheld()
    rows = pd.DataFrame(B.closure_case("agc1/Sonoma/d058/impute", "vent", 0.3, store,
                                       Settings(n_jobs=1, select_on="scoring",
                                                energy_gate=False),
                                       paths.run_cache_dir() / "gap_real_withheld"))
    heat = rows[rows.input == "heating_energy"].set_index("effect")
    default = heat.loc[heat.replay == "default", "relative_error"].iloc[0]
    assert default < -CLOSURE_LIMIT
    assert abs(heat.loc["vent_discharge", "relative_error"]) <= CLOSURE_LIMIT
    assert heat.loc["leakage", "relative_error"] > CLOSURE_LIMIT
    assert heat.loc["sensor_offset_rh", "relative_error"] == pytest.approx(default)
    assert rows.compensating_closes.all()
    failed = B.summarise_closure(rows)
    assert failed.input.tolist() == ["heating_energy"]
    assert failed.withheld_verdict.iloc[0] == "input_problem"
