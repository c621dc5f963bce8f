"""The reward-audit tutorial: its exercises check the learner's answers."""
import pytest


def test_an_unanswered_exercise_stops_with_a_hint(mirror, tmp_path, monkeypatch):
    import papermill as pm
    from papermill.exceptions import PapermillExecutionError

    from glaudit import paths

    monkeypatch.setenv("GLAUDIT_AGC_MIRROR", str(mirror))
    nb = paths.NOTEBOOKS / "tutorial_reward_audit.ipynb"
    with pytest.raises(PapermillExecutionError) as exc:
        pm.execute_notebook(str(nb), str(tmp_path / "out.ipynb"), parameters={"solutions": False},
                            kernel_name="python3", cwd=str(nb.parent), progress_bar=False)
    assert exc.value.ename == "WrongAnswer"
    assert "is the setpoint chosen by the day flag" in exc.value.evalue


def test_the_tutorial_runs_in_the_smoke_profile_with_its_solutions(smoke_build):
    import nbformat

    root, done = smoke_build
    out = [p for p in done if p.stem == "tutorial_reward_audit"]
    assert out, "the smoke profile did not run the tutorial"
    text = "".join(o.get("text", "") for c in nbformat.read(out[0], as_version=4).cells
                   for o in c.get("outputs", []))
    assert text.count("correct") >= 6
