"""Season-wide windows, the diagnosis cache and the transfer folds (glaudit.gap.studies.season)."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from glaudit.gap.record import Diagnosis, Selected, Verdict
from glaudit.gap.studies import season as S


def listing(days_by_team: dict) -> pd.DataFrame:
    rows = []
    for (source, team), days in days_by_team.items():
        for d in days:
            for policy in ("impute", "exclude"):
                rows.append({"id": f"{source}/{team}/d{d:03d}/{policy}", "source": source,
                             "team": team, "policy": policy, "start_day": d})
    return pd.DataFrame(rows)


def test_windows_span_each_trace():
    df = listing({("agc2", "Reference"): range(1, 60), ("agc1", "A"): range(1, 41),
                  ("agc4", "T"): [5], ("agc3-exp1", "R"): [3, 9]})
    w = S.windows(df, S.SeasonSpec())
    assert (w["policy"] == "impute").all()
    agc2 = w[w["source"] == "agc2"]["start_day"].tolist()
    assert agc2 == [1, 15, 29, 43, 57]  # every 14 days over the trace
    assert w[w["team"] == "A"]["start_day"].tolist() == [1, 21, 40]  # early, middle, late
    assert w[w["team"] == "A"]["position"].tolist() == ["early", "middle", "late"]
    assert w[w["team"] == "T"]["position"].tolist() == ["middle"]
    assert w[w["team"] == "R"]["start_day"].tolist() == [3, 9]


def test_windows_skip_gaps_in_a_dense_trace():
    df = listing({("agc2", "Reference"): [1, 2, 3, 40, 41]})
    assert S.windows(df)["start_day"].tolist() == [1, 40]  # no window picked twice


def test_diagnosis_is_cached_by_data_settings_and_code(tmp_path, monkeypatch):
    from tests.test_replay import _ctx

    calls = []

    def fake(ctx, settings, progress=False):
        calls.append(ctx.id)
        return _diagnosis(ctx.id, j_before=np.float64(1.5))

    monkeypatch.setattr(S, "diagnose", fake)
    ctx = _ctx(hours=6)
    a = S.diagnose_window(ctx, cache=tmp_path)
    b = S.diagnose_window(ctx, cache=tmp_path)
    assert a == b == _diagnosis(ctx.id, j_before=1.5) and calls == [ctx.id]
    files = list((tmp_path / "diagnoses").glob("*.json"))
    assert len(files) == 1 and json.loads(files[0].read_text())["heldout_J"]["before"] == 1.5
    other = _ctx(hours=6, t_pipe=50.0)  # other data: another entry
    S.diagnose_window(other, cache=tmp_path)
    assert len(calls) == 2
    S.diagnose_window(ctx, S.Settings(seed=3), cache=tmp_path)  # other settings: another entry
    assert len(calls) == 3


def test_transfer_folds_fit_on_other_windows_only():
    ids = [f"agc2/Reference/d{d:03d}/impute" for d in (1, 15, 29, 43, 57)]
    rows = pd.DataFrame({"context": ids, "source": "agc2", "team": "Reference",
                         "start": [str(i) for i in range(5)], "inputs": "reproduced"})
    rows.loc[4, "inputs"] = "heating not logged (boiler off)"
    diags = {c: _diagnosis(c, {"leakage": 1e-4}) for c in ids}
    diags[ids[0]].selected.append(Selected("sensor_offset_t", 1.0, "°C", None))
    ctxs = {c: c for c in ids}  # stand-ins: the folds only pass them on
    tasks = S.transfer_tasks(ctxs, rows, diags, max_folds=3)
    assert len(tasks) == 3
    assert len(S.transfer_tasks(ctxs, rows, diags)) == 2  # two folds by default
    seen = []
    for train, test, effects, _, facility, _ in tasks:
        assert facility == "agc2/Reference" and effects == ["leakage", "sensor_offset_t"]
        assert not set(train) & set(test) and ids[4] not in train + test
        seen += test
    assert sorted(seen) == sorted(ids[:4])  # every reproduced window withheld exactly once


def test_empty_summaries_keep_their_columns(tmp_path):
    """A smoke run with one window has no transfer folds and no trend: the tables are empty but
    keep their columns, so their CSV files read back (the report reads every table)."""
    rows = pd.DataFrame({"context": ["a"], "source": "agc1", "team": "A", "start": "0",
                         "inputs": "reproduced", "shrinkage": 0.1, "t_out_mean": 5.0,
                         "lamp_hours_per_day": 0.0})
    diags = {"a": _diagnosis("a")}
    for df in (S.transfer({}, rows, diags, progress=False), S.seasonal_trend(rows, diags)):
        assert df.empty and len(df.columns) > 3
        df.to_csv(tmp_path / "t.csv", index=False)
        assert list(pd.read_csv(tmp_path / "t.csv").columns) == list(df.columns)


def test_facility_table_gives_medians_with_cis_under_each_input():
    ids = [f"agc2/Reference/d{d:03d}/impute" for d in range(1, 8)]
    rows = pd.DataFrame({"context": ids, "source": "agc2", "inputs": "reproduced"})
    rows.loc[6, "inputs"] = "heating not logged (boiler off)"
    diags = {}
    for k, cid in enumerate(ids):
        d = _diagnosis(cid, j_before=2.0 + 0.1 * k)
        d.heldout_J["after"] = 1.0
        d.inputs = {"mode": "grounded", "baseline": {"heldout_J": 4.0, "bias": {"t_air": -3.0}}}
        d.channels = [{"channel": "t_air", "bias": -1.0 - 0.1 * k}]
        d.shrinkage = {"channels": [{"channel": "t_air", "rmse_before": 2.0, "rmse_after": 1.0}]}
        diags[cid] = d
    t = S.facility_table(rows, diags).set_index(["quantity", "channel"])
    j = t.loc[("J", "all")]
    assert j.windows == 6 and j.gl_gym == 4.0 and j.after_effects == 1.0
    assert j.grounded == pytest.approx(2.25) and j.grounded_ci_low < 2.25 < j.grounded_ci_high
    assert t.loc[("J_reduction", "all")].after_effects == pytest.approx(0.75)
    assert t.loc[("bias", "t_air")].gl_gym == -3.0
    assert t.loc[("bias", "t_air")].grounded == pytest.approx(-1.25)
    assert np.isnan(t.loc[("bias", "rh_air")].grounded)  # not in these records: NaN, not 0
    m, lo, hi = S.median_ci([1.0, 2.0])
    assert m == 1.5 and np.isnan(lo) and np.isnan(hi)  # too few windows for a CI


def _diagnosis(cid: str, selected: dict | None = None, j_before: float = 1.0) -> Diagnosis:
    """A diagnosis record with only what these tests read filled in."""
    return Diagnosis(cid, {}, {"mode": "gl-gym", "baseline": None}, [], [], [], {}, [],
                     [Selected(k, v, "-", None) for k, v in (selected or {}).items()], "", None,
                     Verdict("none", {}, 0.0, 0.0, [], [], [], []), [],
                     {"before": j_before, "after": j_before}, {}, {}, 0, "commit", {})


def test_the_transfer_summary_gives_each_facility_and_the_season_a_median_with_its_ci():
    xfer = pd.DataFrame({"facility": ["a"] * 4 + ["b"] * 2, "effects": ["x"] * 4 + ["y"] * 2,
                         "context": list("123456"),
                         "shrinkage": [0.1, 0.2, 0.3, -0.1, 0.5, 0.4],
                         "own_shrinkage": [0.3] * 6})
    out = S.transfer_summary(xfer).set_index("facility")
    assert list(out.index) == ["a", "b", "season"]
    assert out.loc["a", "transfer_shrinkage_median"] == pytest.approx(0.15)
    assert out.loc["a", "ci_low"] <= 0.15 <= out.loc["a", "ci_high"]
    assert np.isnan(out.loc["b", "ci_low"])            # two windows: no CI
    assert out.loc["season", "windows"] == 6 and out.loc["season", "positive"] == 5
    assert out.loc["season", "transfer_shrinkage_median"] == pytest.approx(0.25)
    assert S.transfer_summary(xfer.iloc[:0]).empty
