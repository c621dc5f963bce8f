"""The energy gate (glaudit.gap.energy): a candidate must put in the daily energy the log
measured before it may lead the diagnosis."""
from __future__ import annotations

import pytest

from glaudit.gap import energy as G
from glaudit.gap.settings import Settings
from glaudit.gap.window import CLOSURE_LIMIT
from conftest import load_script

HEAT, LAMP = "heating_energy", "lamp_electricity"


def test_closes_needs_every_input_within_the_limit():
    assert G.closes({HEAT: -0.05, LAMP: 0.01}, [HEAT, LAMP])
    assert not G.closes({HEAT: -0.05, LAMP: CLOSURE_LIMIT + 0.01}, [HEAT, LAMP])
    assert not G.closes({HEAT: -0.05}, [HEAT, LAMP])      # a missing input does not close
    assert not G.closes({HEAT: None}, [HEAT])             # nor a failed replay
    assert G.closes({HEAT: -CLOSURE_LIMIT}, [HEAT])


def test_no_worse_allows_the_default_replays_own_error_and_no_more():
    default = {HEAT: -0.40, LAMP: 0.02}
    assert G.no_worse({HEAT: -0.40, LAMP: 0.02}, default)     # a sensor offset: unchanged
    assert G.no_worse({HEAT: 0.30, LAMP: 0.10}, default)      # within 0.40 and the limit
    assert not G.no_worse({HEAT: -0.45, LAMP: 0.02}, default)
    assert not G.no_worse({HEAT: -0.10, LAMP: 0.20}, default)  # breaks a closed input
    assert not G.no_worse({}, default)                         # a failed replay


def test_the_lead_is_the_candidates_that_close_in_rank_order_and_the_rest_may_join():
    default = {HEAT: -0.40, LAMP: 0.01}
    errors = {"leakage": {HEAT: 0.29, LAMP: 0.01},
              "vent_discharge": {HEAT: -0.04, LAMP: 0.01},
              "sensor_offset_rh": {HEAT: -0.40, LAMP: 0.01},
              "wind_ventilation": {HEAT: -0.05, LAMP: 0.01},
              "cover_u": {HEAT: -0.55, LAMP: 0.01},
              "failed": {}}
    order = ["leakage", "sensor_offset_rh", "wind_ventilation", "vent_discharge", "cover_u",
             "failed"]
    g = G.decide(default, errors, order)
    assert g.failing == [HEAT]
    assert g.closing == ["wind_ventilation", "vent_discharge"]
    assert g.lead == g.closing
    assert g.join == ["leakage", "sensor_offset_rh", "wind_ventilation", "vent_discharge"]
    rec = g.record()
    assert rec["failing"] == [HEAT] and rec["limit"] == CLOSURE_LIMIT
    assert rec["candidates"]["failed"] == {}


def test_when_no_candidate_closes_the_lead_is_those_no_worse_than_the_default():
    default = {HEAT: -0.40}
    g = G.decide(default, {"a": {HEAT: -0.30}, "b": {HEAT: -0.50}, "c": {HEAT: -0.40}},
                 ["b", "a", "c"])
    assert g.closing == [] and g.lead == ["a", "c"] and g.join == ["a", "c"]


def test_a_window_whose_default_replay_closes_keeps_the_candidates_that_keep_it_closed():
    default = {HEAT: 0.03}
    g = G.decide(default, {"a": {HEAT: 0.30}, "b": {HEAT: -0.10}}, ["a", "b"])
    assert g.failing == [] and g.lead == ["b"] and g.join == ["b"]


def test_without_a_gate_the_selection_keeps_the_default_replays_problems():
    assert G.selection_problems(None, "", {"leakage": 1.0}, None, [HEAT]) == [HEAT]
    g = G.decide({HEAT: -0.4}, {}, [])
    assert G.selection_problems(None, "", {}, g, [HEAT]) == [HEAT]


def test_the_default_engine_cross_fits_under_the_gate_and_the_gate_is_in_its_identity():
    assert Settings().energy_gate is True and Settings().select_on == "crossfit"
    assert Settings().identity() != Settings(energy_gate=False).identity()


@pytest.mark.slow
def test_withheld_vents_the_gate_selects_ventilation_and_the_selection_closes(store):
    """AGC1 Sonoma with 30 % of its logged vent openings: the default replay puts in ~40 % too
    little heating energy; under the gate only air-exchange effects may lead, one of them is
    selected, and the selection puts in the logged energy: no input problem."""

    from glaudit.gap.diagnose import diagnose
    from glaudit.gap.studies import season as S

    B = load_script("benchmarks/gap_real_withheld.py")
    ctx = B.withheld(S.season_context(store, "agc1/Sonoma/d058/impute"), "vent", 0.3)
    d = diagnose(ctx, Settings(n_jobs=2, energy_gate=True), progress=False)
    g = d.energy_gate
    assert g["applied"] and g["failing"] == [HEAT]
    assert "vent_discharge" in g["closing"]
    assert "sensor_offset_rh" not in g["closing"]
    assert set(g["lead"]) <= {"vent_discharge", "wind_ventilation", "leakage"}
    assert d.selected and next(iter(d.selected_values)) in g["lead"]
    assert g["selection_fails"] == [] and d.verdict.effect != "input_problem"
