"""The real-withheld benchmark's case rules (benchmarks/gap_real_withheld.py): the targeted
set's factor and eligibility, and the per-set summary."""
from types import SimpleNamespace

import pandas as pd
import pytest

from glaudit.gap import effects as E
from conftest import load_script


@pytest.fixture(scope="module")
def B():
    return load_script("benchmarks/gap_real_withheld.py")


def _intact(verdict="unexplained", selected=None, magnitude=0.2, at_bound=None,
            effect="vent_discharge"):
    cand = SimpleNamespace(effect=effect, magnitude=magnitude, at_bound=at_bound)

    def candidate(name):
        if name != effect:
            raise KeyError(name)
        return cand
    return SimpleNamespace(verdict=SimpleNamespace(effect=verdict),
                           selected_values=selected or {}, candidate=candidate)


def test_target_lies_inside_the_range_above_the_default(B):
    for effect in ("vent_discharge", "co2_injection"):
        e = E.get(effect)
        t = B.target_magnitude(effect)
        assert e.default < t < e.high and e.at_bound(t) is None
    assert B.target_magnitude("vent_discharge") == pytest.approx(0.805, abs=1e-3)
    assert B.target_magnitude("co2_injection") == pytest.approx(2.158, abs=1e-3)


def test_targeted_factor_puts_the_compensating_fit_at_the_target(B):
    factor, why = B.targeted_factor(_intact(magnitude=0.25), "vent")
    assert why == "" and factor == round(0.25 / B.target_magnitude("vent_discharge"), 2)
    assert 0.25 / factor == pytest.approx(B.target_magnitude("vent_discharge"), rel=0.02)


@pytest.mark.parametrize("intact, reason", [
    (_intact(verdict="input_problem"), "inputs do not close"),
    (_intact(selected={"a": 1, "b": 2, "c": 3}), "three effects selected"),
    (_intact(at_bound="low"), "at a bound"),
    (_intact(magnitude=0.7), "outside"),       # withholds less than 20 %
    (_intact(magnitude=0.03), "outside"),      # would leave less than 5 % of the input
    (_intact(effect="leakage"), "not a candidate"),
])
def test_targeted_factor_refuses_ineligible_windows(B, intact, reason):
    factor, why = B.targeted_factor(intact, "vent")
    assert factor is None and reason in why


def test_summary_pools_every_set_and_gives_each_its_own(B):
    row = dict(skipped="", source="agc2", machinery_unchanged=True, magnitude_measurable=True,
               compensable=True, evident_intact_selection=True, family_top1=True)
    df = pd.DataFrame([{**row, "set": "first", "evident": True, "top1": False,
                        "magnitude_within": True},
                       {**row, "set": "targeted", "evident": True, "top1": True,
                        "magnitude_within": False},
                       {**row, "set": "targeted", "evident": False, "top1": False,
                        "magnitude_within": True, "compensable": False}])
    s = B.summarise(df).set_index("metric")
    assert (s.loc["top-1, evident cases", "count"], s.loc["top-1, evident cases", "cases"]) \
        == (1, 2)
    assert s.loc["top-1, evident cases, first set", "count"] == 0
    assert s.loc["top-1, evident cases, targeted set", "count"] == 1
    assert s.loc["top-1, evident cases, targeted set", "cases"] == 1
    assert s.loc["magnitude within 20 %, targeted set", "cases"] == 2
    exact = s.loc["top-1, evident cases the library compensates exactly"]
    assert (exact["count"], exact["cases"]) == (1, 2)
    old = s.loc["top-1, cases moving the intact selection's J above noise"]
    assert (old["count"], old["cases"]) == (1, 3)
    family = s.loc[[m for m in s.index if m.startswith("top-1 of the compensating")][0]]
    assert (family["count"], family["cases"]) == (2, 2)


def test_the_family_of_a_withheld_vent_is_air_exchange(B):
    assert B.KINDS["vent"][1] in B.FAMILY["vent"] and "wind_ventilation" in B.FAMILY["vent"]
    assert B.FAMILY["co2_dose"] == (B.KINDS["co2_dose"][1],)
    assert not set(B.FAMILY["vent"]) & {"sensor_offset_rh", "crop_transpiration"}


def test_evidence_is_the_truth_against_the_default_not_the_intact_selection(B, monkeypatch):
    """A withheld part that takes the window back to the default model is no evidence: the
    truth (compensating effect at intact fit / f) is compared with the same selection without
    the compensating effect, whatever the intact selection held."""
    seen = []

    def fake_j(ctx, values):
        seen.append(dict(values))
        return 2.0 - values.get("vent_discharge", 0.35)

    monkeypatch.setattr(B, "heldout_j", fake_j)
    without, truth = B.compensation(None, {"vent_discharge": 0.09, "leakage": 1e-4},
                                    "vent_discharge", 0.30)
    assert seen == [{"leakage": 1e-4}, {"leakage": 1e-4, "vent_discharge": 0.30}]
    assert without - truth == pytest.approx(-(0.35 - 0.30))
