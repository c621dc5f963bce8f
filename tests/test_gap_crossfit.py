"""The cross-fitted judge (``Settings.select_on`` ``crossfit``): the mirrored halves, the
out-of-fold shrinkage over the whole window and its paired difference, and a diagnosis that
cross-fits a twin."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from glaudit.cli import main
from glaudit.gap import cells as C
from glaudit.gap import crossfit as CF
from glaudit.gap.settings import Settings

HOURS = 72
CID = "agc2/Reference/d001/impute"


def _frame(obs: dict) -> C.Frame:
    return C.Frame(time=pd.date_range("2022-02-01", periods=HOURS, freq="h"), obs=obs,
                   valid={c: np.ones(HOURS, bool) for c in C.J_CHANNELS},
                   scoring=np.arange(HOURS) < HOURS // 2, block=np.arange(HOURS) // 6,
                   regimes={})


def _sims(seed=0):
    rng = np.random.default_rng(seed)
    h = np.arange(HOURS)
    sim0 = {"t_air": 20 + 3 * np.sin(2 * np.pi * h / 24), "rh_air": np.full(HOURS, 75.0),
            "co2_air": np.full(HOURS, 600.0)}
    truth = {**sim0, "t_air": sim0["t_air"] + 1.0}
    obs = {c: truth[c] + rng.normal(0, {"t_air": 0.2, "rh_air": 1.0, "co2_air": 10}[c], HOURS)
           for c in C.J_CHANNELS}
    return sim0, truth, obs


def test_a_mirrored_context_swaps_the_halves(store):
    from glaudit.data.contract import load_context

    ctx = load_context(store, CID)
    fr, fm = C.frame(ctx), C.frame(ctx.with_meta(halves=C.MIRRORED))
    assert fr.scoring.any() and fr.heldout.any()
    assert np.array_equal(fm.scoring, fr.heldout) and np.array_equal(fm.heldout, fr.scoring)
    assert np.array_equal(fm.block, fr.block)


def test_the_out_of_fold_sse_predicts_each_half_by_the_other_halfs_fit():
    sim0, truth, obs = _sims()
    fr = _frame(obs)
    half = {c: np.where(fr.scoring, sim0[c], truth[c]) for c in C.J_CHANNELS}
    # fitted on the scoring half: right on the held-out hours only; and the reverse
    sse, cnt = CF.out_of_fold_sse(fr, half, {c: np.where(fr.scoring, truth[c], sim0[c])
                                             for c in C.J_CHANNELS})
    want, n = C.block_sse(fr, truth, fr.rows("all"))
    assert np.allclose(sse, want) and np.array_equal(cnt, n)


def test_weigh_passes_the_true_change_and_not_the_default_and_pairs_the_two():
    sim0, truth, obs = _sims()
    fr = _frame(obs)
    s = Settings(n_boot=300)
    ww = CF.whole_window(fr, sim0, s)
    assert ww.j_before == pytest.approx(C.objective(fr, sim0, "all")["J"])
    rows, boots = CF.weigh(fr, ww, {"none": (sim0, sim0), "offset": (truth, truth)}, 0.975,
                           s.min_shrinkage)
    assert [r["effect"] for r in rows] == ["offset", "none"]
    assert rows[0]["passes"] and rows[0]["ci_low"] > 0.3
    assert not rows[1]["passes"] and rows[1]["crossfit_shrinkage"] == pytest.approx(0.0)
    d = CF.difference(boots, "offset", "none",
                      rows[0]["crossfit_shrinkage"] - rows[1]["crossfit_shrinkage"], 0.975)
    assert d["ci_low"] > 0 and d["difference"] == pytest.approx(rows[0]["crossfit_shrinkage"])


def test_a_cross_fitted_diagnosis_names_the_withheld_effect_and_records_both_ways(tmp_path,
                                                                               capsys):
    twin_dir, out = tmp_path / "twin", tmp_path / "diag"
    assert main(["twin", "--context", CID, "--effect", "sensor_offset_t=0.8", "--seed", "4",
                 "--out", str(twin_dir)]) == 0
    assert main(["diagnose", "--data", str(twin_dir), "--effects",
                 "leakage,sensor_offset_t,sensor_lag_t", "--select-on", "crossfit",
                 "--out", str(out), "--n-jobs", "2"]) == 0
    d = json.loads((out / "diagnosis.json").read_text())
    j = d["judge"]
    assert d["settings"]["select_on"] == "crossfit"
    assert d["verdict"]["effect"] == "sensor_offset_t" and j["named"] == "sensor_offset_t"
    assert j["proposed_by"] == {"scoring": ["sensor_offset_t"], "heldout": ["sensor_offset_t"]}
    assert set(j["directions"]) == {"scoring", "heldout"}
    assert j["directions"]["scoring"]["selected_on"] == "scoring"
    assert j["tested"][0]["effect"] == "sensor_offset_t" and j["tested"][0]["passes"]
    assert d["selected"][0]["magnitude"] == pytest.approx(0.8, rel=0.2)
    printed = capsys.readouterr().out
    assert "cross-fitted: selected on the scoring half, sensor_offset_t" in printed
    assert "sensor_offset_t named" in printed
