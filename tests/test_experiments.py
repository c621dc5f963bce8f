"""glaudit.experiments: the runs each notebook trains or reads, built in one place."""
from __future__ import annotations

import pytest

from glaudit import experiments as X
from glaudit import paths
from glaudit.profiles import get_profile
from glaudit.train import run_state


def test_parameters_are_read_from_a_notebook_namespace():
    p = get_profile("smoke").parameters("02_learnability")
    ns = {**p, "total_steps": 999, "unrelated": object()}
    got = X.parameters("02_learnability", ns)
    assert got["total_steps"] == 999 and "unrelated" not in got and set(got) == set(p)


def test_run_functions_give_the_specs_the_notebooks_need():
    p = get_profile("smoke").parameters("04_ablation")
    groups = X.ablation_runs(p)
    assert {"scalar", "full", "temperature_comfort+temperature_direction"} <= set(groups)
    assert all(len(g) == len(p["seeds"]) for g in groups.values())
    p = get_profile("smoke").parameters("07_actuation_sweep")
    sweep = X.actuation_sweep_runs(p)
    assert list(sweep) == ["scalar", *p["proxy_weights"]]
    assert dict(sweep[0.0][0].weights) == {"actuation_proxy": 0.0}
    p = get_profile("smoke").parameters("10_calibrated_ppo")
    cand = ((46, 20.0), (108, 5000.0))
    runs = X.calibrated_runs(p, cand) + X.calibrated_runs(p, cand, p["total_steps_long"])
    assert {s.total_steps for s in runs} == {p["total_steps"], p["total_steps_long"]}
    assert all(s.params == cand for s in runs) and len(X.all_runs("10_calibrated_ppo", p, cand)) == 8
    assert X.all_runs("05_comparability", p) == []


def test_every_notebook_step_names_a_run_function_that_exists():
    for step in X.DAG.values():
        assert not step.runs or callable(getattr(X, step.runs)), step
        assert all(r in X.DAG or r.startswith("tables") for r in step.reads), step


@pytest.mark.slow
def test_every_paper_run_is_committed_under_the_key_the_notebooks_compute(store):
    """Recompute the key of every paper-profile run of every notebook and find its finished
    folder in the committed run cache: nothing is trained twice."""
    prof = get_profile("paper")
    missing = []
    for nb in X.DAG:
        p = prof.parameters(nb)
        cand = X.calibration_candidate(p, store)[0] if nb in ("09_rule_fidelity",
                                                              "10_calibrated_ppo") else None
        for spec in X.all_runs(nb, p, cand):
            if run_state(spec, paths.ROOT / "runs") != "done":
                missing.append((nb, spec.name, spec.key()))
    assert not missing
