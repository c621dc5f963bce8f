"""The gap engine: registry interface, cells, twins, the twin → diagnose round trip,
determinism, and clear refusals that write nothing."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from glaudit.cli import main
from glaudit.errors import ConfigError, DataError
from glaudit.gap import cells as C
from glaudit.gap import effects as E
from conftest import load_script

CID = "agc2/Reference/d001/impute"


@pytest.fixture(scope="module")
def ctx(store):
    from glaudit.data.contract import load_context

    return load_context(store, CID)


def test_effects_json_lists_the_fixed_fields(capsys):
    assert main(["effects", "--json"]) == 0
    records = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in records] == list(E.EFFECTS)
    for r in records:
        assert {"name", "description", "units", "low", "high", "default", "source"} <= set(r)
        assert r["low"] <= r["default"] <= r["high"] and r["source"].strip()


def test_unknown_effect_and_out_of_range_are_config_errors():
    with pytest.raises(ConfigError, match="unknown effect 'leekage'"):
        E.get("leekage")
    with pytest.raises(ConfigError, match=r"outside its prior range \[1e-05, 0.001\]"):
        E.parse_assignment("leakage=0.5")
    with pytest.raises(ConfigError, match="expected NAME=VALUE"):
        E.parse_assignment("leakage")
    with pytest.raises(ConfigError, match="not a number"):
        E.parse_assignment("leakage=abc")
    assert E.names("leakage, sensor_offset_t") == ["leakage", "sensor_offset_t"]


def test_cells_of_a_family_partition_the_channel_share(ctx):
    from glaudit import replay as R

    fr = C.frame(ctx)
    sim = C.simulated(R.replay(ctx).hourly)
    t = C.cell_table(fr, sim, fr.rows("all"), n_boot=50)
    j = t[t.in_J]
    assert j[j.regime == C.ALL].share.sum() == pytest.approx(1.0)
    for fam, g in j[j.family != "all"].groupby("family"):
        by_channel = g.groupby("channel").share.sum()
        whole = j[j.regime == C.ALL].set_index("channel").share
        # every hour with a known condition falls in exactly one cell of the family
        assert (by_channel <= whole.reindex(by_channel.index) + 1e-12).all(), fam
    day = j[j.regime.isin(["day", "night"])].groupby("channel").share.sum()
    np.testing.assert_allclose(day, j[j.regime == C.ALL].set_index("channel").share[day.index])
    assert (t.ci_low <= t.share + 1e-12).all() and (t.share <= t.ci_high + 1e-12).all()


def test_shrinkage_of_an_unchanged_simulation_is_zero(ctx):
    from glaudit import replay as R

    fr = C.frame(ctx)
    sim = C.simulated(R.replay(ctx).hourly)
    sse = C.block_sse(fr, sim, fr.heldout)
    hob = np.unique(fr.block[fr.heldout])
    w = C.bootstrap_weights(len(hob), 100, 0)
    assert C.shrinkage_ci(sse, sse, w, hob) == (0.0, 0.0, 0.0)


def test_twin_without_noise_is_the_replay(ctx):
    from glaudit import replay as R
    from glaudit.gap.twin import make_twin

    twin, truth = make_twin(ctx, {"sensor_offset_t": 1.0}, noise="none")
    base = R.replay(ctx)
    ok = ctx.indoor["t_air"].notna().to_numpy().copy()
    ok[0] = False  # the first hour keeps the real log: the replay's initial state comes from it
    np.testing.assert_allclose(twin.indoor["t_air"].to_numpy()[ok],
                               base.hourly["t_air"].to_numpy()[ok] + 1.0, atol=1e-9)
    assert twin.indoor.loc[0, "t_air"] == ctx.indoor.loc[0, "t_air"]
    np.testing.assert_array_equal(R.replay(twin).hourly["t_air"], base.hourly["t_air"])
    assert truth["effects"] == {"sensor_offset_t": 1.0} and truth["noise"] == "none"
    noisy, _ = make_twin(ctx, {}, noise="default", seed=3)
    again, _ = make_twin(ctx, {}, noise="default", seed=3)
    pd.testing.assert_frame_equal(noisy.indoor, again.indoor)
    r = (noisy.indoor["rh_air"] - base.hourly["rh_air"]).to_numpy()[ok]
    assert 0 < np.std(r) < 5


def test_twin_diagnose_round_trip_names_the_withheld_effect(tmp_path, capsys):
    twin_dir, out = tmp_path / "twin", tmp_path / "diag"
    assert main(["twin", "--context", CID, "--effect", "sensor_offset_t=0.8", "--seed", "4",
                 "--out", str(twin_dir)]) == 0
    assert {p.name for p in twin_dir.iterdir()} == {".glaudit-output", "weather.csv",
                                                    "actions.csv", "indoor.csv",
                                                    "context.json", "twin.json"}
    assert main(["diagnose", "--data", str(twin_dir), "--effects",
                 "leakage,cover_heat_transfer,sensor_offset_t,sensor_offset_rh,sensor_lag_t",
                 "--out", str(out), "--n-jobs", "2"]) == 0
    d = json.loads((out / "diagnosis.json").read_text())
    assert d["verdict"]["effect"] == "sensor_offset_t"
    assert d["verdict"]["ambiguous"] == [] and d["verdict"]["aliases"] == []
    assert all(not a["alias"] and a["relative_distance"] > d["settings"]["alias_ratio"]
               for a in d["identifiability"])
    assert d["selected"][0]["magnitude"] == pytest.approx(0.8, rel=0.2)
    assert d["selected"][0]["at_bound"] is None and d["verdict"]["beyond_bounds"] == []
    assert d["heldout_J"]["after"] < d["heldout_J"]["before"]
    assert d["candidates"][0]["supported"] and not any(c["supported"] for c in d["candidates"][1:]
                                                        if c["effect"] not in
                                                        {s["effect"] for s in d["selected"]})
    for key in ("gap_map", "candidates", "selected", "verdict", "heldout_J", "settings",
                "commit", "versions", "input_tracking", "channels", "identifiability"):
        assert key in d
    g = d["gap_map"][0]
    assert {"channel", "regime", "share", "bias", "rmse", "n", "ci_low", "ci_high"} <= set(g)
    assert [x["share"] for x in d["gap_map"]] == sorted((x["share"] for x in d["gap_map"]),
                                                        reverse=True)
    assert {r["input"] for r in d["input_tracking"]} == {"t_pipe", "co2_dos"}
    assert (out / "gap_map.png").stat().st_size > 0 and (out / "candidates.png").is_file()
    printed = capsys.readouterr().out
    assert "verdict sensor_offset_t" in printed
    assert "within measurement noise" not in printed  # above noise: no family-wise bound
    # explained: the discovery stage is not run, and says why, in the record and the summary
    assert d["discovered"]["ran"] is False and d["discovered"]["note"].startswith("not run")
    assert "discovery beyond the library: not run" in printed


def test_diagnosis_is_deterministic_with_a_seed(ctx):
    from glaudit.gap.diagnose import Settings, diagnose
    from glaudit.gap.twin import make_twin

    twin, _ = make_twin(ctx, {"sensor_offset_rh": -3.5}, seed=2)
    s = Settings(effects=("sensor_offset_rh", "sensor_offset_co2", "sensor_lag_rh"), n_jobs=1,
                 seed=7)
    a, b = diagnose(twin, s, progress=False), diagnose(twin, s, progress=False)
    assert json.dumps(a.to_json()) == json.dumps(b.to_json())
    assert a.verdict.effect == "sensor_offset_rh"
    # the record round-trips through diagnosis.json; a file of another layout is refused
    from glaudit.errors import ConfigError
    from glaudit.gap.record import Diagnosis

    record = json.loads(json.dumps(a.to_json()))
    assert Diagnosis.from_json(record).to_json() == record
    assert Diagnosis.from_json(record).candidate("sensor_offset_rh").rank == 1
    del record["verdict"]["aliases"]
    record["extra"] = 1
    with pytest.raises(ConfigError, match=r"missing fields: aliases.*|unknown fields: extra"):
        Diagnosis.from_json(record, "d.json")


def test_null_twin_supports_nothing_and_says_the_gap_is_within_noise(tmp_path, capsys):
    twin_dir, out = tmp_path / "twin", tmp_path / "diag"
    assert main(["twin", "--context", CID, "--seed", "11", "--out", str(twin_dir)]) == 0
    effects = "sensor_offset_t,sensor_offset_rh,sensor_offset_co2,sensor_lag_co2"
    # the default engine: cross-fitted, under the energy gate (a twin logs no daily energy)
    assert main(["diagnose", "--data", str(twin_dir), "--effects", effects,
                 "--out", str(tmp_path / "default"), "--n-jobs", "2"]) == 0
    printed = capsys.readouterr().out
    d = json.loads((tmp_path / "default" / "diagnosis.json").read_text())
    assert d["verdict"]["effect"] == "none" and "verdict none" in printed
    assert d["judge"]["selected_on"] == "crossfit" and d["settings"]["select_on"] == "crossfit"
    assert d["energy_gate"]["applied"] is False
    assert not any(c["supported"] for c in d["candidates"])
    assert main(["diagnose", "--data", str(twin_dir), "--effects", effects,
                 "--out", str(out), "--n-jobs", "2", "--select-on", "scoring",
                 "--no-energy-gate"]) == 0
    printed = capsys.readouterr().out
    d = json.loads((out / "diagnosis.json").read_text())
    assert d["verdict"]["effect"] == "none" and "verdict none" in printed
    assert d["energy_gate"] is None
    assert not any(c["supported"] for c in d["candidates"])
    assert not d["noise"]["gap_exceeds_noise"]
    # ranked and selected on the scoring half; what it proposed the held-out half rejects
    judge = d["judge"]
    assert judge["selected_on"] == "scoring" and judge["confirmed"] is not True
    assert "selected on the scoring half" in printed
    assert all(c["ranked_on"] == "scoring" for c in d["candidates"])
    ranks = [c["selection_shrinkage"] for c in d["candidates"]]
    assert ranks == sorted(ranks, reverse=True)
    # ranked, selected and judged on the held-out half (the engine before issue 34): the
    # family-wise max-T test over the library decides within noise
    legacy = tmp_path / "legacy"
    assert main(["diagnose", "--data", str(twin_dir), "--effects", effects,
                 "--out", str(legacy), "--n-jobs", "2", "--select-on", "heldout",
                 "--no-energy-gate"]) == 0
    printed = capsys.readouterr().out
    d = json.loads((legacy / "diagnosis.json").read_text())
    top = d["candidates"][0]
    assert d["verdict"]["effect"] == "none" and d["judge"]["selected_on"] == "heldout"
    ft = d["noise"]["family_test"]
    assert ft["alpha"] == 0.01 and ft["draws"] == 4000 and ft["critical_shrinkage"] > 0
    assert all(0 < c["family_p"] <= 1 for c in d["candidates"])
    assert top["family_p"] > 0.01 or not top["ci_low"] > 0
    assert ("pass the family-wise max-T test over 4 candidates under the noise model; the top "
            f"one, {top['effect']}, has p = {top['family_p']:.4f} (supported only "
            "at or below 0.01)") in printed


def _window(fr, sim0, weights=None, blocks=None, j_noise=0.1, gap_exceeds_noise=True):
    """A :class:`glaudit.gap.window.Window` around a frame and a stand-in default simulation,
    for stages tested without a replay."""
    from glaudit.gap.window import Window

    blocks = np.unique(fr.block[fr.heldout]) if blocks is None else blocks
    weights = C.bootstrap_weights(len(blocks), 200, 1) if weights is None else weights
    return Window(None, fr, "", None, sim0, {}, j_noise, blocks, weights,
                  C.block_sse(fr, sim0, fr.heldout), C.objective(fr, sim0, "heldout")["J"],
                  gap_exceeds_noise)


def test_selected_on_the_scoring_half_the_support_test_reads_that_half_only():
    """Selecting on the scoring half, the support test reads the scoring half's shrinkage
    and CI (the held-out figures and any family-wise p play no part: the held-out judge tests
    what was selected)."""
    from glaudit.gap.judging import Judged, passes
    from glaudit.gap.settings import Settings

    s = Settings(select_on="scoring", energy_gate=False)

    def cand(sel_lo, sel=0.2, held_lo=-0.5):
        return Judged("leakage", {"leakage": 1e-4}, None, 0.1, -0.3, held_lo, 0.3, 0.5, 10, 0,
                      family_p=0.9, sel_shrinkage=sel, sel_ci_low=sel_lo, sel_ci_high=0.4)

    assert passes(cand(0.05), True, s) and passes(cand(0.05), False, s)
    assert not passes(cand(-0.01), True, s)
    assert not passes(cand(0.05, sel=0.04), True, s)
    assert cand(0.05).rank_shrinkage == 0.2
    with pytest.raises(ConfigError, match="select_on"):
        Settings(select_on="both")


def test_within_noise_a_candidate_needs_the_family_wise_p():
    """Selecting on the held-out half: above noise the held-out CI decides; within noise the
    max-T p must be at most family_alpha too."""
    from glaudit.gap.judging import Judged, passes
    from glaudit.gap.settings import Settings

    s = Settings(select_on="heldout")

    def cand(lo, family_p=None, shrink=0.2):
        return Judged("leakage", {"leakage": 1e-4}, None, 0.1, shrink, lo, 0.3, 0.5, 10, 0,
                       family_p=family_p)

    assert passes(cand(0.05), True, s)
    assert not passes(cand(-0.01), True, s)
    assert not passes(cand(0.05, shrink=0.04), True, s)      # below min_shrinkage
    assert not passes(cand(0.05), False, s)                  # within noise, test missing
    assert not passes(cand(0.05, family_p=0.011), False, s)
    assert passes(cand(0.05, family_p=0.01), False, s)
    assert not passes(cand(-0.01, family_p=0.001), False, s)  # both tests are needed


def test_two_candidates_within_the_margin_are_complementary_only_if_the_pair_beats_the_top(
        ctx, monkeypatch):
    """The runner-up fitted on top of the top candidate must shrink the held-out gap further
    than the top candidate alone; a pair that merely matches it is ambiguous (no step)."""
    from glaudit.gap import judging
    from glaudit.gap.judging import Judged, complementary
    from glaudit.gap.settings import Settings

    s = Settings(n_jobs=1)
    fr = C.frame(ctx, s.block_hours)
    shifted = lambda k: {c: fr.obs[c] + k * {"t_air": 1.0, "rh_air": 4.0, "co2_air": 100.0}[c]
                         for c in C.J_CHANNELS}
    hob = np.unique(fr.block[fr.heldout])
    weights = C.bootstrap_weights(len(hob), 200, 1)
    w = _window(fr, shifted(2.0), weights, hob)
    top = Judged("outdoor_co2", {"outdoor_co2": 60.0}, shifted(1.0), 0.0, 0.5, 0.4, 0.6, 1.0,
                 10, 0)
    runner = Judged("sensor_offset_co2", {"sensor_offset_co2": 60.0}, shifted(1.0), 0.0, 0.49,
                     0.4, 0.6, 1.0, 10, 0)

    def pair_gives(sim):
        fit = {"effect": runner.effect, "values": {**top.values, **runner.values}, "ok": True,
               "sim": sim, "scoring_J": 0.0, "evaluations": 1, "failures": 0}
        monkeypatch.setattr(judging, "parallel_map", lambda *a, **k: [fit])
        return complementary(w, top, runner, s, False)

    assert pair_gives(shifted(1.0)) is None        # no better than the top candidate alone
    step = pair_gives(shifted(0.3))                # removes most of what the top one leaves
    assert step is not None and step[1] > 0.5 and step[2] > 0


def test_a_tie_is_broken_by_cross_fitted_evidence_over_the_whole_window(ctx, monkeypatch):
    """Each half predicted by the magnitude fitted on the other; the leader needs the margin,
    a CI above zero and its own held-out support."""
    from glaudit.gap import judging
    from glaudit.gap.judging import Judged, cross_fitted, resolve_tie
    from glaudit.gap.settings import Settings

    s = Settings(n_jobs=1, n_boot=200, select_on="heldout")
    fr = C.frame(ctx, s.block_hours)
    scale = {"t_air": 1.0, "rh_air": 4.0, "co2_air": 100.0}
    shifted = lambda k: {c: fr.obs[c] + k * scale[c] for c in C.J_CHANNELS}
    cand = lambda name, sim, shrink=0.5, lo=0.3: Judged(name, {name: 1.0}, sim, 0.0, shrink,
                                                        lo, 0.7, 1.0, 10, 0)
    reverse = {"a": shifted(0.0), "b": shifted(2.0)}  # refit on the held-out half

    def parallel_map(fn, tasks, **kw):
        return [{"effect": t[2], "values": {t[2]: 1.0}, "ok": True, "sim": reverse[t[2]],
                 "scoring_J": 0.0, "evaluations": 1, "failures": 0} for t in tasks]

    monkeypatch.setattr(judging, "parallel_map", parallel_map)
    a, b = cand("a", shifted(0.0)), cand("b", shifted(0.0))
    cf = cross_fitted(_window(fr, shifted(2.0)), [a, b], s)
    assert cf["shrinkage"][0] == pytest.approx(1.0) and cf["ci_low"][0] == pytest.approx(1.0)
    assert 0.2 < cf["shrinkage"][1] < 0.4  # b removes the gap of the held-out hours only
    d, d_lo, d_hi = cf["diff"]             # paired: a − b, one set of resamples
    assert d == pytest.approx(cf["shrinkage"][0] - cf["shrinkage"][1]) and 0 < d_lo <= d <= d_hi
    assert resolve_tie(a, b, cf, True, s) is a
    flipped = {"shrinkage": cf["shrinkage"][::-1], "ci_low": cf["ci_low"][::-1],
               "ci_high": cf["ci_high"][::-1], "diff": (-d, -d_hi, -d_lo)}
    assert resolve_tie(b, a, flipped, True, s) is a   # the runner-up can win
    tie = lambda sh, lo, diff: {"shrinkage": sh, "ci_low": lo, "ci_high": [0.9, 0.9],
                                "diff": diff}
    # within the margin: still a tie
    assert resolve_tie(a, b, tie([0.50, 0.49], [0.3, 0.3], (0.01, 0.005, 0.02)), True, s) is None
    # ahead by the margin, but the paired difference's CI includes zero
    assert resolve_tie(a, b, tie([0.50, 0.40], [0.3, 0.3], (0.10, -0.01, 0.2)), True, s) is None
    # the leader's own cross-fitted CI includes zero
    assert resolve_tie(a, b, tie([0.50, 0.10], [-0.01, 0.0], (0.4, 0.1, 0.6)), True, s) is None
    weak = cand("a", shifted(0.0), lo=-0.1)             # the leader's own held-out CI fails
    assert resolve_tie(weak, b, cf, True, s) is None


def _scoring_window(fr, sim0, j_noise=0.1, gap_exceeds_noise=True):
    """A window that selects on the scoring half (``select_on`` scoring)."""
    from glaudit.gap.window import HalfView

    w = _window(fr, sim0, j_noise=j_noise, gap_exceeds_noise=gap_exceeds_noise)
    sb = np.unique(fr.block[fr.scoring])
    w.sel = HalfView("scoring", sb, C.bootstrap_weights(len(sb), 200, 4),
                     C.block_sse(fr, sim0, fr.scoring), C.objective(fr, sim0, "scoring")["J"])
    return w


def test_selecting_on_the_scoring_half_a_tie_is_cross_fitted_without_the_held_out_half(
        ctx, monkeypatch):
    """The scoring half's earlier blocks predict its later ones and the reverse; the held-out
    log is never read (changing it changes nothing)."""
    from dataclasses import replace as dc_replace

    from glaudit.gap import judging
    from glaudit.gap.judging import Judged, cross_fitted
    from glaudit.gap.settings import Settings

    s = Settings(n_jobs=1, n_boot=200, select_on="scoring", energy_gate=False)
    fr = C.frame(ctx, s.block_hours)
    early, late = fr.rows("scoring_early"), fr.rows("scoring_late")
    assert early.any() and late.any() and not (early & late).any()
    assert ((early | late) == fr.scoring).all()
    assert fr.time[early].max() < fr.time[late].min()
    scale = {"t_air": 1.0, "rh_air": 4.0, "co2_air": 100.0}
    shifted = lambda k: {c: fr.obs[c] + k * scale[c] for c in C.J_CHANNELS}
    seen = []

    def parallel_map(fn, tasks, **kw):
        seen.extend(t[5] for t in tasks)
        # a fits every fold exactly; b's fit to either fold misses by one unit
        return [{"effect": t[2], "values": {t[2]: 1.0}, "ok": True,
                 "sim": shifted(0.0 if t[2] == "a" else 1.0), "scoring_J": 0.0,
                 "evaluations": 1, "failures": 0} for t in tasks]

    monkeypatch.setattr(judging, "parallel_map", parallel_map)
    cand = lambda name: Judged(name, {name: 1.0}, shifted(5.0), 0.0, 0.5, 0.3, 0.7, 1.0, 10, 0)
    out = cross_fitted(_scoring_window(fr, shifted(2.0)), [cand("a"), cand("b")], s)
    assert seen == ["scoring_early", "scoring_late"] * 2
    assert out["shrinkage"][0] == pytest.approx(1.0) and out["shrinkage"][1] == pytest.approx(0.5)
    other = dc_replace(fr, obs={c: np.where(fr.heldout, fr.obs[c] + 50.0, fr.obs[c])
                                for c in fr.obs})
    again = cross_fitted(_scoring_window(other, shifted(2.0)), [cand("a"), cand("b")], s)
    assert again == out


def test_the_held_out_judge_confirms_or_rejects_what_the_scoring_half_selected(ctx):
    """The first effect stands only if its scoring-half fit shrinks the held-out J (CI above
    zero); of an alias group the member that does names it; a rejected proposal leaves
    nothing selected, with the proposal on record."""
    from glaudit.gap.diagnose import Choice, heldout_judge
    from glaudit.gap.judging import Judged
    from glaudit.gap.settings import Settings

    s = Settings(n_jobs=1, n_boot=200)
    fr = C.frame(ctx, s.block_hours)
    scale = {"t_air": 1.0, "rh_air": 4.0, "co2_air": 100.0}
    # the default simulation misses the log by 2 units in the scoring half, 1 in the held-out
    miss = lambda ks, kh: {c: fr.obs[c] + np.where(fr.scoring, ks, kh) * scale[c]
                           for c in C.J_CHANNELS}
    w = _scoring_window(fr, miss(2.0, 1.0))
    good = Judged("good", {"good": 1.0}, miss(0.0, 0.1), 0.0, 0.9, 0.8, 0.95, 1.0, 10, 0)
    bad = Judged("bad", {"bad": 1.0}, miss(0.0, 3.0), 0.0, -2.0, -2.5, -1.5, 1.0, 10, 0)
    for lead, aliases, named in ((good, [], "good"), (bad, [], None), (bad, ["good"], "good")):
        choice = Choice(dict(lead.values), lead.sim, lead, "test")
        j = heldout_judge(w, choice, [lead, good] if lead is bad else [lead], (
            dict(lead.values), lead.sim, [(tuple(lead.values), lead.sim)]), aliases, s, False)
        assert j.record["proposed"] == [lead.effect] and j.record["named"] == named
        assert j.record["confirmed"] is (named is not None)
        assert j.selected == ({} if named is None else {named: 1.0})
        if named is None:
            assert j.sim is w.sim0 and j.lead is None
        else:
            assert j.record["steps"][0]["heldout_shrinkage"] > 0.5
    # a group of two is tested at the Bonferroni level
    assert j.record["members"][0]["level"] == pytest.approx(1 - 0.05 / 2)


def test_aliases_are_candidates_that_reproduce_the_leads_change(ctx):
    """A candidate whose fitted prediction reproduces all but ``alias_ratio`` of the lead's
    change is its alias (the two are named as one group); one that does not pass the support
    test itself, or is already selected, is never compared."""
    from glaudit.gap.judging import (Judged, alias_measures, identifiability,
                                     prediction_distance)
    from glaudit.gap.settings import Settings

    s = Settings(n_jobs=1)
    fr = C.frame(ctx, s.block_hours)
    scale = {"t_air": 1.0, "rh_air": 4.0, "co2_air": 100.0}
    shifted = lambda k: {c: fr.obs[c] + k * scale[c] for c in C.J_CHANNELS}
    # a shift of k in every channel is k (1/5 + 4/20 + 100/500) = 0.6 k in J
    assert prediction_distance(fr, shifted(0.0), shifted(1.0)) == pytest.approx(0.6)
    assert prediction_distance(fr, shifted(0.3), shifted(0.3)) == 0.0
    m = alias_measures(fr, shifted(1.0), shifted(0.9), shifted(0.0), 0.2)
    assert m["distance_J"] == pytest.approx(0.06)
    assert m["distance_over_noise"] == pytest.approx(0.3)
    assert m["relative_distance"] == pytest.approx(0.1)
    cand = lambda name, sim, lo=0.3: Judged(name, {name: 1.0}, sim, 0.0, 0.5, lo, 0.7, 1.0,
                                            10, 0)
    lead = cand("a", shifted(1.0))
    others = [lead, cand("near", shifted(0.9)), cand("far", shifted(0.5)),
              cand("weak", shifted(1.0), lo=-0.1), cand("chosen", shifted(1.0))]
    ident = identifiability(_window(fr, shifted(0.0), j_noise=0.2), lead, others,
                            {"a", "chosen"}, s)
    assert [(r["effect"], r["alias"]) for r in ident] == [("near", True), ("far", False)]
    assert ident[1]["relative_distance"] == pytest.approx(0.5)


def test_on_a_windy_window_the_two_ventilation_coefficients_are_named_as_aliases(tmp_path,
                                                                              capsys):
    """GreenLight's vent flow is cDgh · opening · sqrt(buoyancy + cWgh · wind²): where wind
    dominates (AGC3-exp2 Koala d022) a discharge-coefficient twin is reproduced almost exactly
    by the wind coefficient, and the verdict names the group; on a calm window (AGC2 d001) it
    is not, and the verdict names the effect alone."""
    found = {}
    for cid in ("agc3-exp2/Koala/d022/impute", CID):
        twin, out = tmp_path / cid.split("/")[1] / "twin", tmp_path / cid.split("/")[1] / "d"
        assert main(["twin", "--context", cid, "--effect", "vent_discharge=0.74", "--seed", "7",
                     "--out", str(twin)]) == 0
        assert main(["diagnose", "--data", str(twin), "--effects",
                     "vent_discharge,wind_ventilation,leakage", "--out", str(out),
                     "--n-jobs", "2"]) == 0
        d = json.loads((out / "diagnosis.json").read_text())
        wind = next(a for a in d["identifiability"] if a["effect"] == "wind_ventilation")
        found[cid] = (d["verdict"]["effect"], d["verdict"]["aliases"], wind["relative_distance"])
    effect, aliases, rel = found["agc3-exp2/Koala/d022/impute"]
    assert effect in ("vent_discharge", "wind_ventilation") and rel < 0.1
    assert {effect, *aliases} == {"vent_discharge", "wind_ventilation"}
    assert found[CID][:2] == ("vent_discharge", []) and found[CID][2] > 0.3
    assert "aliases of" in capsys.readouterr().out


def test_verdict_names_an_effect_that_leaves_noise_or_removes_most_of_the_gap():
    from glaudit.gap.diagnose import name_verdict
    from glaudit.gap.settings import Settings

    s = Settings()
    sel = {"leakage": 1e-4, "sensor_offset_t": 0.5}
    assert name_verdict(sel, True, 0.14, 0.1, 0.5, s) == "leakage"        # rest within 1.5x
    assert name_verdict(sel, True, 0.16, 0.1, 0.85, s) == "leakage"       # removes 85 %
    assert name_verdict(sel, True, 0.30, 0.1, 0.49, s) == "unexplained"   # half is left
    assert name_verdict({}, True, 0.3, 0.1, 0.0, s) == "unexplained"
    assert name_verdict({}, False, 0.11, 0.1, 0.0, s) == "none"
    # an effect fitted at a bound of its physical range is never the named verdict
    assert name_verdict(sel, True, 0.14, 0.1, 0.5, s, frozenset({"leakage"})) == "unexplained"
    # a failed energy closure is an input problem, whatever the selection removes
    assert name_verdict(sel, True, 0.14, 0.1, 0.5, s, frozenset(),
                        ("heating_energy",)) == "input_problem"


def test_beyond_bounds_says_which_way_the_missing_effect_pushes():
    from glaudit.gap.diagnose import beyond_bounds

    channels = [{"channel": "t_air", "bias": -2.5}, {"channel": "rh_air", "bias": 12.0}]
    out = beyond_bounds({"sensor_offset_t": 0.999, "leakage": 1e-4}, channels)
    assert [b["effect"] for b in out] == ["sensor_offset_t"]
    b = out[0]
    assert b["bound"] == "high" and b["limit"] == 1.0
    assert "above 1 °C" in b["pushes"] and "t_air -2.5 °C" in b["pushes"]
    assert "cannot reach" in b["pushes"]
    assert beyond_bounds({"sensor_lag_t": 0.0}, channels) == []  # the default is no bound


def test_a_bound_is_beyond_the_library_only_when_both_halves_ask_for_it():
    """Under the cross-fit a selected effect at a bound makes the verdict ``unexplained`` only
    when the other half's fit lies at the same bound; a fit at the bound on one half with the
    other half's inside the range is named."""
    from glaudit.gap.diagnose import Settings, beyond_bounds, name_verdict

    channels = [{"channel": "t_air", "bias": -2.5}]
    sel = {"sensor_offset_t": 0.999}
    inside, = beyond_bounds(sel, channels, {"sensor_offset_t": 0.8})
    assert inside["replicated"] is False and inside["other_half_magnitude"] == 0.8
    assert "one half only" in inside["pushes"] and "cannot reach" not in inside["pushes"]
    both, = beyond_bounds(sel, channels, {"sensor_offset_t": 0.995})
    assert both["replicated"] is True and "cannot reach" in both["pushes"]
    other_way, = beyond_bounds(sel, channels, {"sensor_offset_t": -0.999})
    assert other_way["replicated"] is False
    assert beyond_bounds(sel, channels, {})[0]["replicated"] is True  # no other fit: it counts
    s = Settings()
    for entry, named in ((inside, "sensor_offset_t"), (both, "unexplained")):
        at_bound = frozenset({entry["effect"]} if entry["replicated"] else ())
        assert name_verdict(sel, True, 0.14, 0.1, 0.9, s, at_bound) == named


def _run_refused(args, capsys, *match):
    assert main(args) == 2
    err = capsys.readouterr().err
    for m in match:
        assert m in err
    assert "Traceback" not in err


def test_twin_refuses_unknown_effect_and_out_of_range_writing_nothing(tmp_path, capsys):
    out = tmp_path / "t"
    _run_refused(["twin", "--context", CID, "--effect", "nosuch=1", "--out", str(out)], capsys,
                 "unknown effect 'nosuch'")
    _run_refused(["twin", "--context", CID, "--effect", "lamp_power=5000", "--out", str(out)],
                 capsys, "lamp_power", "outside its prior range")
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_diagnose_refusals_name_the_problem_and_write_nothing(ctx, tmp_path, capsys):
    from glaudit.data.contract import write_context_dir
    from glaudit.gap.twin import make_twin

    twin, _ = make_twin(ctx, {}, seed=0)
    good = write_context_dir(twin, tmp_path / "good")
    out = tmp_path / "out"
    _run_refused(["diagnose", "--data", str(good), "--effects", "leakage,nosuch", "--out",
                  str(out)], capsys, "unknown effect 'nosuch'")
    # a contract directory missing a channel
    bad = write_context_dir(twin, tmp_path / "no_rh")
    ind = pd.read_csv(bad / "indoor.csv").drop(columns=["rh_air"])
    ind.to_csv(bad / "indoor.csv", index=False)
    _run_refused(["diagnose", "--data", str(bad), "--out", str(out)], capsys, "indoor.csv",
                 "rh_air")
    # a window too short to split into scoring and held-out halves
    short = write_context_dir(twin, tmp_path / "short")
    for name in ("actions", "indoor"):
        f = pd.read_csv(short / f"{name}.csv")
        f.iloc[:16].to_csv(short / f"{name}.csv", index=False)
    meta = json.loads((short / "context.json").read_text())
    meta.pop("split_time")
    (short / "context.json").write_text(json.dumps(meta))
    _run_refused(["diagnose", "--data", str(short), "--out", str(out)], capsys,
                 "short/indoor.csv", "window too short", "16 valid hourly rows")
    assert not out.exists()
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert leftovers == []


def test_diagnose_refuses_a_non_empty_output_and_the_input_itself(ctx, tmp_path, capsys):
    from glaudit.data.contract import write_context_dir
    from glaudit.gap.twin import make_twin

    twin, _ = make_twin(ctx, {}, seed=0)
    data = write_context_dir(twin, tmp_path / "data")
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "keep.txt").write_text("mine")
    _run_refused(["diagnose", "--data", str(data), "--effects", "sensor_offset_t", "--out",
                  str(busy)], capsys, "not empty", "--force")
    assert (busy / "keep.txt").read_text() == "mine"
    before = sorted(p.name for p in data.iterdir())
    _run_refused(["diagnose", "--data", str(data), "--effects", "sensor_offset_t", "--out",
                  str(data)], capsys, "is the input")
    assert sorted(p.name for p in data.iterdir()) == before


def test_window_too_short_is_a_data_error(ctx):
    from glaudit.data.contract import Context
    from glaudit.gap.diagnose import Settings, diagnose

    n = 20
    short = Context("short", ctx.crop, ctx.weather.iloc[:n * 12], ctx.actions.iloc[:n],
                    ctx.indoor.iloc[:n], {**ctx.meta, "split_time": str(ctx.indoor.time[n // 2])})
    with pytest.raises(DataError, match="window too short to split"):
        diagnose(short, Settings(effects=("sensor_offset_t",), n_jobs=1), progress=False)


def test_contexts_all_lists_every_qualifying_window(store, capsys):
    from glaudit.data.contract import all_windows, list_contexts

    every = all_windows(store, ["agc2"])
    picked = list_contexts(store, ["agc2"])
    assert set(picked["id"]) <= set(every["id"])
    assert len(every) > 10 * len(picked)
    assert every.loc[every.selected, "id"].tolist() == picked["id"].tolist()
    assert main(["contexts", "--all", "--sources", "agc2"]) == 0
    assert len(capsys.readouterr().out.split()) == len(every)
    _run_refused(["contexts", "--max-windows", "0"], capsys, "--max-windows: 0")


def _benchmark():
    return load_script("benchmarks/gap_benchmark.py")


def test_the_select_on_comparison_pairs_the_same_twins_under_both_engines(monkeypatch):
    """Top-1 of each engine on the same observable twins, the discordant counts and their
    exact McNemar p, and each engine's shrinkage optimism (reported minus oracle)."""
    import subprocess

    from glaudit.gap.settings import Settings

    B = _benchmark()

    def row(seed, hit, pred, kind="single", oracle=0.3, verdict="leakage"):
        return {"context": "c", "seed": seed, "label": "leakage", "kind": kind,
                "top1_group": hit, "predicted_shrinkage": pred, "oracle_shrinkage": oracle,
                "verdict": verdict}

    old = pd.DataFrame([row(1, True, 0.5), row(2, True, 0.4), row(3, True, 0.3),
                        row(4, False, 0.0, verdict="none"),
                        row(5, None, 0.0, kind="null", oracle=None, verdict="none")])
    new = [row(1, True, 0.3), row(2, False, 0.0, verdict="none"), row(3, True, 0.3),
           row(4, True, 0.3), row(5, None, 0.1, kind="null", oracle=None, verdict="leakage")]
    monkeypatch.setattr(subprocess, "run", lambda *a, **k: type(
        "R", (), {"stdout": old.to_csv(index=False)})())
    out = B.select_on_comparison(new, Settings())
    out.index = ["heldout", "scoring"]
    assert out.loc["heldout", "top1_hits"] == 3 and out.loc["scoring", "top1_hits"] == 3
    assert out.loc["heldout", "only_this_engine"] == 1
    assert out.loc["scoring", "only_this_engine"] == 1
    assert out.loc["scoring", "mcnemar_p"] == pytest.approx(1.0)
    assert out.loc["heldout", "shrinkage_optimism_mean"] == pytest.approx(0.1)
    assert out.loc["scoring", "shrinkage_optimism_mean"] == pytest.approx(0.0)
    assert out.loc["scoring", "null_or_ool_named"] == 1
    assert out.loc["heldout", "null_or_ool_named"] == 0


def test_the_engine_comparison_pairs_the_committed_twins_case_by_case():
    """The committed development_9 rows (current engine) against a copy with one observable
    hit turned into a miss: the hits, the discordant counts and McNemar p follow, and the
    first engine's hits are the pooled table's for that split."""
    import copy

    from glaudit import paths
    from glaudit.gap.settings import Settings

    B = _benchmark()
    rows = B.current_rows(paths.ROOT / "runs" / "gap_benchmark", Settings())["development_9"]
    worse = copy.deepcopy(rows)
    flip = next(r for r in worse if r["kind"] in ("single", "pair") and r["top1_group"]
                and r["oracle_shrinkage"] >= Settings().min_shrinkage)
    flip.update(top1_group=False, top1=False, verdict="none")
    out = B.engine_comparison({"scoring": rows, "crossfit": worse}, Settings()).set_index(
        "engine")
    pooled = pd.read_csv(paths.TABLES / "gap_benchmark_pooled.csv").set_index("split")
    assert out.loc["scoring", "top1_hits"] == pooled.loc["development_9", "top1_hits"]
    assert out.loc["crossfit", "top1_hits"] == out.loc["scoring", "top1_hits"] - 1
    assert out.loc["scoring", "only_this_engine"] == 1
    assert out.loc["crossfit", "only_this_engine"] == 0
    assert out.loc["scoring", "mcnemar_p"] == pytest.approx(1.0)
    assert (out.observable_cases == pooled.loc["development_9", "observable_cases"]).all()


def test_the_headline_pool_is_the_default_engines_pool_of_the_committed_rows():
    """gap_benchmark_pooled is what --pool makes from the committed rows under the default
    engine (and gap_benchmark_pooled_scoring from the engine before's), split by split."""
    from glaudit import paths
    from glaudit.gap.settings import Settings
    from glaudit.gap.studies import engines

    B = _benchmark()
    cache = paths.ROOT / "runs" / "gap_benchmark"
    for engine, stem in ((engines.engine_of(Settings()), "gap_benchmark_pooled"),
                         (engines.SCORING_ENGINE, "gap_benchmark_pooled_scoring")):
        settings = engines.with_engine(Settings(), engine)
        made = B.pooled(B.current_rows(cache, settings), settings).set_index("split")
        committed = pd.read_csv(paths.TABLES / f"{stem}.csv").set_index("split")
        assert list(made.index) == list(committed.index), stem
        for col in ("observable_cases", "top1_hits", "above_noise_hits", "null_false_positives",
                    "ool_attributed"):
            assert (made[col] == committed[col]).all(), (stem, col)


def test_the_reported_split_is_unseen_only_by_the_engine_it_was_declared_with():
    """Pooled under any other engine than glaudit.gap.studies.engines.REPORTED_ENGINE (the
    default): selecting on the scoring half, or cross-fitting without the gate, the reported
    split is not called unseen; the counts do not depend on the engine named."""
    from dataclasses import replace

    from glaudit import paths
    from glaudit.gap.settings import Settings
    from glaudit.gap.studies import engines

    B = _benchmark()
    rows = B.current_rows(paths.ROOT / "runs" / "gap_benchmark", Settings())
    assert {"development_9", "development_10"} <= set(rows)
    rows = {**rows, "reported": rows["development_10"]}
    declared = engines.with_engine(Settings(), engines.REPORTED_ENGINE)
    assert engines.engine_of(declared) == engines.engine_of(Settings())
    mine = B.pooled(rows, declared).set_index("split")
    assert mine.loc["reported", "role"].startswith("reported (declared unseen")
    assert B.REPORTED_READ_AT in mine.loc["reported", "role"]  # ... and read since
    assert mine.loc["development_10", "role"] == "development"
    for other in (engines.with_engine(Settings(), engines.SCORING_ENGINE),
                  replace(Settings(), energy_gate=False)):
        theirs = B.pooled(rows, other).set_index("split")
        assert "declared for another engine" in theirs.loc["reported", "role"]
        assert (theirs.drop(columns="role") == mine.drop(columns="role")).all().all()


def test_engine_names_never_let_another_engine_replace_a_splits_own_tables():
    """The default engine writes the unsuffixed tables; every other engine, and every engine
    but a split's declared one, writes tables under its own name."""
    from glaudit.gap.settings import SELECT_ON, Settings
    from glaudit.gap.studies import engines

    default = Settings()
    assert engines.suffix(default) == "" and engines.label(default) == ""
    assert engines.name(default) == "_crossfit_energy"
    variants = [Settings(select_on=so, energy_gate=g) for so in SELECT_ON for g in (False, True)]
    assert len({engines.name(v) for v in variants}) == len(variants)
    for v in variants:
        assert (engines.suffix(v) == "") == (engines.engine_of(v) == engines.engine_of(default))
    assert engines.declared("reported") == engines.REPORTED_ENGINE == engines.engine_of(default)
    assert engines.declared("development_9") == engines.SCORING_ENGINE
    scoring = engines.with_engine(default, engines.SCORING_ENGINE)
    assert engines.suffix(scoring) == engines.name(scoring) == "_scoring"
    assert engines.split_suffix("development_9", scoring) == ""
    assert engines.split_suffix("development_9", default) == "_crossfit_energy"
    assert engines.split_suffix("reported", default) == ""
    assert engines.split_suffix("reported", scoring) == "_scoring"
    assert engines.label(scoring) == " (select_on scoring)"


def test_prune_removes_only_the_rows_no_current_case_can_hit(tmp_path):
    from dataclasses import replace

    from glaudit.gap.settings import Settings

    B = _benchmark()
    settings = Settings()
    current = B.cases("tuning")[0].key(settings)
    other_engine = B.cases("tuning")[1].key(replace(settings, select_on="scoring",
                                                    energy_gate=False))
    folder = tmp_path / "tuning"
    folder.mkdir()
    for stem in (current, other_engine, "0123456789abcdef"):
        (folder / f"{stem}.json").write_text("{}")
    removed = B.prune_stale(tmp_path, settings)
    assert [p.stem for p in removed] == ["0123456789abcdef"]
    assert sorted(p.stem for p in folder.iterdir()) == sorted([current, other_engine])
    assert B.prune_stale(tmp_path, settings) == []


def test_benchmark_design_keeps_tuning_apart_and_covers_the_library():
    B = _benchmark()
    rep = B.cases("reported")
    others = {name: B.cases(name) for name in B.SPLITS if name != "reported"}
    assert set(B.ARTIFACTS) == set(B.SPLITS)
    assert len(rep) >= 30
    # the reported windows are used by no other split, and no two splits share a window
    windows = [{c.context for c in cs} for cs in [rep, *others.values()]]
    assert sum(map(len, windows)) == len(set().union(*windows))
    assert len({c.context.split("/")[0] for c in rep}) >= 2  # two editions
    for name in E.EFFECTS:
        hits = [(c.context, m) for c in rep if c.kind == "single" for n, m in c.effects
                if n == name]
        assert len({m for _, m in hits}) == 2 and len({cx for cx, _ in hits}) >= 2, name
    kinds = {c.kind for c in rep}
    assert kinds == {"single", "pair", "null", "ool"}
    every = rep + [c for cs in others.values() for c in cs]
    assert len({c.seed for c in every}) == len(every)  # no noise realisation reused
    assert len({c.key(B.Settings()) for c in rep}) == len(rep)


def test_benchmark_summary_counts_what_it_says():
    B = _benchmark()
    w = {"channel": "t_air", "regime": "night"}
    base = {"where": w, "oracle_where": w, "magnitude_rel_error": {}, "seconds": 2.0,
            "heldout_J_before": 0.3, "J_noise": 0.05, "where_strict": True, "aliases": []}
    rows = [{**base, "kind": "single", "top1": True, "top1_group": True, "where_ok": True, "verdict": "leakage",
             "predicted_shrinkage": 0.5, "oracle_shrinkage": 0.55, "any_supported": True,
             "label": "leakage", "magnitude_rel_error": {"leakage": 0.1},
             "oracle_ci_low": 0.4, "truth": {"leakage": 1e-4}, "ambiguous": [],
             "tie_resolved": "leakage"},
            {**base, "kind": "single", "top1": False, "top1_group": False, "where_ok": False,
             "verdict": "none",
             "predicted_shrinkage": 0.0, "oracle_shrinkage": 0.3, "any_supported": False,
             "label": "lamp_power", "oracle_ci_low": -0.1, "truth": {"lamp_power": 150.0},
             "ambiguous": ["sensor_offset_t", "lamp_power"]},
            {**base, "kind": "single", "top1": False, "top1_group": False, "where_ok": True,
             "verdict": "leakage",
             "predicted_shrinkage": 0.3, "oracle_shrinkage": 0.3, "any_supported": True,
             "label": "vent_discharge", "oracle_ci_low": 0.2,
             "truth": {"vent_discharge": 0.5}, "ambiguous": []},
            # named the withheld effect's alias, as a group that holds it
            {**base, "kind": "single", "top1": False, "top1_group": True, "where_ok": True,
             "verdict": "wind_ventilation", "aliases": ["vent_discharge"],
             "predicted_shrinkage": 0.35, "oracle_shrinkage": 0.4, "any_supported": True,
             "label": "vent_discharge", "oracle_ci_low": 0.2,
             "truth": {"vent_discharge": 0.6}, "ambiguous": []},
            {**base, "kind": "null", "top1": None, "where_ok": None, "verdict": "none",
             "predicted_shrinkage": 0.0, "oracle_shrinkage": 0.0, "any_supported": True,
             "label": "null"},
            {**base, "kind": "ool", "top1": None, "where_ok": None, "verdict": "leakage",
             "predicted_shrinkage": 0.2, "oracle_shrinkage": None, "any_supported": True,
             "label": "out-of-library:drift_t"}]
    s = B.summarise(rows, B.Settings())
    assert (s["top1_accuracy"], s["top1_accuracy_strict"]) == (0.5, 0.25)
    assert s["where_accuracy"] == pytest.approx(3 / 4)
    assert (s["top1_accuracy_detectable"], s["top1_accuracy_detectable_strict"]) == (0.5, 0.25)
    assert (s["alias_groups"], s["alias_groups_with_truth"], s["alias_group_size_mean"]) == \
        (1, 1, 2.0)
    assert s["unobservable_cases"] == 0
    # the lamp_power twin's oracle CI includes zero: the held-out half holds no evidence of it
    assert (s["evident_cases"], s["top1_accuracy_evident"]) == (3, pytest.approx(2 / 3))
    # one vent_discharge twin named leakage (a confusion; the other named its alias group);
    # the lamp_power one was a tie
    assert s["misattributed_cases"] == 1
    assert (s["ambiguous_cases"], s["ambiguous_with_truth"]) == (1, 1)
    assert s["ties_resolved"] == 1
    assert (s["null_false_positives"], s["null_cases"]) == (1, 1)
    assert (s["ool_attributed"], s["ool_cases"]) == (1, 1)
    assert s["magnitude_rel_error_median"] == pytest.approx(0.1)
    assert s["shrinkage_within_10pp"] == pytest.approx(3 / 4)
    t = B.targets(s).set_index("metric")
    assert not t.loc["top1_accuracy", "met"] and not t.loc["null_false_positives", "met"]
    assert t.loc["seconds_per_diagnosis", "met"]
    cm = B.confusion(rows)
    assert cm.loc["vent_discharge", "wind_ventilation"] == 1
    assert cm.loc["leakage", "leakage"] == 1 and cm.loc["out-of-library", "leakage"] == 1
    # the headline pools the splits' observable cases, with a Wilson CI of the pooled count
    from glaudit.stats import wilson_ci

    p = B.pooled({"development": rows, "reported": rows}, B.Settings()).set_index("split")
    assert tuple(p.loc["pooled", ["observable_cases", "top1_hits", "top1_strict_hits"]]) == \
        (8, 4, 2)
    assert (p.loc["pooled", "wilson_low"], p.loc["pooled", "wilson_high"]) == \
        pytest.approx(wilson_ci(4, 8))
    assert tuple(p.loc["pooled", ["null_false_positives", "null_cases"]]) == (2, 2)
    assert p.loc["reported", "role"].startswith("reported")
    # and beside it top-1 where the held-out gap exceeds noise, pooled the same way
    n_above = s["above_noise_cases"]
    assert p.loc["pooled", "above_noise_cases"] == 2 * n_above
    assert p.loc["pooled", "above_noise_hits"] == \
        2 * round(s["top1_accuracy_above_noise"] * n_above)
    assert (p.loc["pooled", "above_noise_wilson_low"], p.loc["pooled",
            "above_noise_wilson_high"]) == pytest.approx(
        wilson_ci(p.loc["pooled", "above_noise_hits"], 2 * n_above))


def test_wilson_interval_of_a_proportion():
    from glaudit.stats import wilson_ci

    lo, hi = wilson_ci(532, 606)
    assert (round(lo, 3), round(hi, 3)) == (0.849, 0.902)
    lo, hi = wilson_ci(10, 10)
    assert hi == pytest.approx(1.0) and 0.69 < lo < 0.73
    assert all(np.isnan(wilson_ci(0, 0)))


def test_benchmark_history_reads_each_first_report_from_git():
    B = _benchmark()
    from glaudit import paths

    if not (paths.ROOT / ".git").exists():
        pytest.skip("the history is read from the repository's git history")
    h = B.history()
    first = h[h.run.str.startswith("first report")]
    # every split but tuning has a first report, a reported split once it has run
    assert set(B.SPLITS) - {"tuning", "reported", "reported_2"} <= set(first.split) \
        <= set(B.SPLITS) - {"tuning"}
    assert h.iloc[-1].top1_hits == first.top1_hits.sum()
    assert h.iloc[-1].observable_cases == first.observable_cases.sum()


def test_a_mistyped_half_is_refused(ctx):
    from glaudit.errors import ConfigError

    fr = C.frame(ctx, 6)
    assert fr.rows("heldout").sum() + fr.rows("scoring").sum() == len(fr.time)
    with pytest.raises(ConfigError, match="half must be one of"):
        C.objective(fr, {}, "validation")


def test_the_summary_tells_a_bound_both_halves_ask_for_from_one_half_s(capsys):
    """``glaudit diagnose``'s summary: a replicated bound is "beyond the library", a bound on
    one half only is said to be so (read on the committed season diagnoses)."""
    from glaudit import paths
    from glaudit.cli import print_diagnosis
    from glaudit.gap.record import Diagnosis

    seen = set()
    for f in sorted((paths.ROOT / "runs" / "diagnoses").glob("*.json")):
        d = json.loads(f.read_text())
        kinds = {b.get("replicated", True) for b in d["verdict"]["beyond_bounds"]}
        if not kinds - seen:
            continue
        d.pop("cache", None)
        print_diagnosis(f.stem, Diagnosis.from_json(d, str(f)))
        printed = capsys.readouterr().out
        if True in kinds:
            assert "beyond the library: the window asks for" in printed
        if False in kinds:
            assert "at a bound on one half:" in printed and "on one half only" in printed
        seen |= kinds
        if seen == {True, False}:
            break
    assert seen == {True, False}
