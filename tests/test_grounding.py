"""Grounded replay inputs (glaudit.data.grounding): lamp power, both heating circuits and the
logged daily energy as inputs; the energy closure every diagnosis reports."""
import json

import numpy as np
import pandas as pd
import pytest

from glaudit import greenlight as GL
from glaudit import replay as R
from glaudit.data import contract, grounding as G
from glaudit.errors import ConfigError, DataError
from glaudit.gap import effects as E
from glaudit.gap.window import CLOSURE_LIMIT, energy_closure, input_problems
from tests.test_replay import _ctx


def _grounded(ctx, **inputs):
    meta = {**ctx.meta, "inputs": {"mode": "grounded", "lamp_power": None,
                                   "daily_energy": [], **inputs}}
    return contract.Context(ctx.id, ctx.crop, ctx.weather, ctx.actions, ctx.indoor, meta)


def _with_grow(hours=24, grow=55.0, low=45.0):
    ctx = _ctx(hours=hours)
    acts = ctx.actions.assign(t_pipe_low=low, t_pipe_grow=grow, t_pipe=max(low, grow))
    return contract.Context(ctx.id, ctx.crop, ctx.weather, acts, ctx.indoor, ctx.meta)


def test_gl_gym_inputs_are_the_preprint_replay_and_ignore_the_circuits():
    plain = _ctx(hours=12)
    circuits = _with_grow(hours=12, grow=60.0, low=30.0)
    a, b = R.replay(plain), R.replay(G.ground(plain, None, "gl-gym"))
    np.testing.assert_array_equal(a.states["t_air"], b.states["t_air"])
    assert G.mode(plain) == "gl-gym" and G.parameters(plain) == {}
    assert (a.states["q_grow"] == 0).all() and not a.meta["grow_pipe_prescribed"]
    # gl-gym inputs: one pipe, t_pipe (the hotter circuit); the circuits change nothing
    c = R.replay(contract.Context(circuits.id, circuits.crop, circuits.weather,
                                  circuits.actions.assign(t_pipe=45.0), circuits.indoor,
                                  circuits.meta))
    np.testing.assert_array_equal(a.states["t_air"], c.states["t_air"])


def test_grounded_inputs_prescribe_each_circuit_and_the_grow_pipe_heats():
    ctx = _with_grow(hours=12, grow=55.0, low=45.0)
    cold = _with_grow(hours=12, grow=19.0, low=45.0)   # grow circuit at air temperature
    warm, off = R.replay(_grounded(ctx)), R.replay(_grounded(cold))
    assert warm.ok and warm.meta["inputs"] == "grounded" and warm.meta["grow_pipe_prescribed"]
    # the rail pipe is the logged low circuit, not the hotter grow circuit
    assert warm.hourly["t_pipe"].iloc[2:].sub(45.0).abs().max() < 1.0
    assert warm.states["q_grow"].mean() > 10.0 > abs(off.states["q_grow"].mean())
    assert warm.states["t_air"].iloc[-1] > off.states["t_air"].iloc[-1] + 0.5
    p = G.parameters(_grounded(ctx))
    assert p["epsGroPipe"] == G.GROW_PIPE_EMISSIVITY
    assert p["capGroPipe"] == pytest.approx(G.HOLD_CAPACITY * GL.default_parameters()[171])


def test_grounded_lamp_power_follows_the_days_logged_power():
    ctx = _ctx(hours=48)
    day1, day2 = (str(d.date()) for d in pd.DatetimeIndex(ctx.weather["time"]).normalize()
                  .unique()[:2])
    g = _grounded(ctx, lamp_power=120.0, lamp_power_daily={day1: 60.0, day2: 120.0})
    u = R.control_inputs(g, GL.parameter_vector(G.parameters(g)))
    days = pd.DatetimeIndex(ctx.weather["time"]).strftime("%Y-%m-%d")
    assert np.allclose(u["lamp"][days == day1], 0.5) and np.allclose(u["lamp"][days == day2], 1.0)
    res = R.replay(g)
    assert res.meta["lamp_power_W_m2"] == 120.0
    assert G.measured_effects(g) == ("lamp_power",)
    assert G.measured_effects(ctx) == ()


def test_energy_closure_compares_replayed_and_logged_daily_energy():
    ctx = _ctx(hours=48)
    day = str(pd.Timestamp(ctx.weather["time"].iloc[0]).date())
    # the lamp is on all day at the replay's 116 W m-2: 2.784 kWh m-2 that day
    good = _grounded(ctx, daily_energy=[{"date": day, "lamp_kWh_m2": 2.784, "heat_MJ_m2": None}])
    rows = energy_closure(good, R.replay(good))
    lamp = next(r for r in rows if r["input"] == "lamp_electricity")
    assert lamp["relative_error"] == pytest.approx(0.0, abs=1e-9) and lamp["closure_ok"]
    bad = _grounded(ctx, daily_energy=[{"date": day, "lamp_kWh_m2": 2.0, "heat_MJ_m2": 1.0}])
    rows = energy_closure(bad, R.replay(bad))
    lamp = next(r for r in rows if r["input"] == "lamp_electricity")
    assert lamp["relative_error"] == pytest.approx(2.784 / 2.0 - 1) and not lamp["closure_ok"]
    assert "lamp_electricity" in input_problems(rows)
    assert energy_closure(ctx, R.replay(ctx)) == []  # nothing logged: no closure row
    assert CLOSURE_LIMIT == 0.15


def test_heating_closure_scales_the_rail_pipes_to_the_logged_heat():
    ctx = _ctx(hours=48)
    day = str(pd.Timestamp(ctx.weather["time"].iloc[0]).date())
    base = _grounded(ctx)
    from glaudit.gap.window import replayed_daily_energy

    rep = float(replayed_daily_energy(base, R.replay(base))["heat_MJ_m2"].iloc[0])
    target = 0.6 * rep
    closed = G.close_heating(_grounded(ctx, daily_energy=[{"date": day, "lamp_kWh_m2": None,
                                                           "heat_MJ_m2": target}]))
    inp = closed.meta["inputs"]
    assert inp["pipe_length_basis"] == "logged heating energy"
    assert inp["pipe_length"] < GL.default_parameters()[GL.ix.lPipe]
    row = next(r for r in energy_closure(closed, R.replay(closed))
               if r["input"] == "heating_energy")
    assert abs(row["relative_error"]) <= 0.05
    assert "pipe_coupling" in G.measured_effects(closed)


def test_contract_facts_are_checked_and_name_the_entry():
    ctx = _ctx()
    for bad, column in (({"lamp_power": -5}, "lamp_power"), ({"lamp_power": "a lot"}, "lamp_power"),
                        ({"daily_energy": {"x": 1}}, "daily_energy"),
                        ({"daily_energy": [{"date": "2020-01-10", "heat_MJ_m2": -1.0}]},
                         "daily_energy")):
        c = contract.Context(ctx.id, ctx.crop, ctx.weather, ctx.actions, ctx.indoor,
                             {**ctx.meta, **bad})
        with pytest.raises(DataError) as err:
            G.ground(c)
        assert err.value.column == column
    c = contract.Context(ctx.id, ctx.crop, ctx.weather, ctx.actions, ctx.indoor,
                         {**ctx.meta, "lamp_power": 90.0})
    g = G.ground(c)
    assert g.meta["inputs"]["lamp_power"] == 90.0 and G.parameters(g)["thetaLampMax"] == 90.0
    with pytest.raises(ConfigError, match="unknown replay inputs"):
        G.with_inputs(ctx, "measured")


def test_contract_directory_carries_the_circuits(tmp_path):
    ctx = _with_grow(hours=30)
    ctx.meta["unlogged_actions"] = ["co2_sp"]
    d = contract.write_context_dir(ctx, tmp_path / "c")
    back = contract.read_context_dir(d)
    assert {"t_pipe_low", "t_pipe_grow"} <= set(back.actions.columns)
    np.testing.assert_allclose(back.actions["t_pipe_grow"], 55.0)


def test_agc_grounding_reads_the_facility_and_its_days(store):
    ctx = contract.load_context(store, "agc2/Reference/d001/impute")
    g = G.with_inputs(ctx, "grounded", store)
    inp = g.meta["inputs"]
    assert inp["mode"] == "grounded" and inp["lamp_power_basis"].startswith("logs")
    assert inp["lamp_power"] == max(inp["lamp_power_daily"].values())
    assert [d["date"] for d in inp["daily_energy"]] == ["2019-12-16", "2019-12-17", "2019-12-18"]
    assert inp["pipe_length_basis"] == "logged heating energy"
    res = R.replay(g)
    rows = {r["input"]: r for r in energy_closure(g, res)}
    assert abs(rows["lamp_electricity"]["relative_error"]) <= 0.10
    assert abs(rows["heating_energy"]["relative_error"]) <= CLOSURE_LIMIT
    json.dumps(inp)  # recorded in diagnosis.json


def test_effects_state_a_source_and_mark_magnitudes_at_a_bound():
    for e in E.EFFECTS.values():
        assert e.source.strip(), e.name
        assert e.at_bound(e.default) is None
    t = E.get("sensor_offset_t")
    assert (t.low, t.high) == (-1.0, 1.0)
    assert t.at_bound(0.995) == "high" and t.at_bound(-0.999) == "low" and t.at_bound(0.5) is None
    assert E.get("sensor_lag_t").at_bound(0.0) is None  # no lag is the default, not a bound
    with pytest.raises(ValueError, match="source"):
        E.Effect("x", "x", "-", 0.0, 1.0, 0.5, lambda sc, v: None)


def test_diagnose_with_grounded_inputs_reports_them_and_the_closure(tmp_path, capsys):
    from glaudit.cli import main

    out = tmp_path / "d"
    assert main(["diagnose", "--context", "agc2/Reference/d001/impute", "--inputs", "grounded",
                 "--effects", "leakage,lamp_power,pipe_coupling,sensor_offset_t", "--n-jobs", "2",
                 "--out", str(out)]) == 0
    d = json.loads((out / "diagnosis.json").read_text())
    assert d["inputs"]["mode"] == "grounded" and d["inputs"]["lamp_type"] == "HPS"
    assert set(d["inputs"]["measured_effects"]) == {"lamp_power", "lamp_air_heat", "pipe_coupling"}
    # what the log measured is an input: those effects are not candidates
    assert {c["effect"] for c in d["candidates"]} == {"leakage", "sensor_offset_t"}
    assert d["inputs"]["baseline"]["mode"] == "gl-gym"
    assert d["inputs"]["baseline"]["heldout_J"] > d["heldout_J"]["before"]
    closure = {r["input"]: r for r in d["input_tracking"] if "relative_error" in r}
    assert set(closure) == {"lamp_electricity", "heating_energy"}
    assert all(r["closure_ok"] for r in closure.values())
    assert all("at_bound" in c for c in d["candidates"])
    printed = capsys.readouterr().out
    assert "replay inputs: grounded" in printed and "energy closure heating_energy" in printed
