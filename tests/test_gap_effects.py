"""Each named effect changes the replayed greenhouse as its physics says (one test per effect),
on the AGC2 Reference December window (heating, lamps, logged CO2 dosing, screens)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from glaudit import greenlight as GL
from glaudit import replay as R
from glaudit.gap import effects as E

CID = "agc2/Reference/d001/impute"


@pytest.fixture(scope="module")
def ctx(store):
    from glaudit.data.contract import load_context

    return load_context(store, CID)


@pytest.fixture(scope="module")
def base(ctx):
    res = R.replay(ctx)
    assert res.ok
    return res


def run(ctx, **values):
    res = R.replay(ctx, scenario=E.scenario(values))
    assert res.ok, res.error
    return res


def hourly_masks(ctx):
    from glaudit.gap.cells import hourly_weather

    a = ctx.actions
    day = hourly_weather(ctx, "radiation") > 50
    return {"day": day, "night": ~day, "dosing": a["co2_dos"].to_numpy() > 1e-4,
            "lamps": a["lamp"].to_numpy() >= 50, "screen": a["scr_energy"].to_numpy() >= 50}


def mean(res, col, mask):
    return float(res.hourly[col].to_numpy()[mask].mean())


def test_registry_covers_the_issue_list():
    required = {"leakage", "vent_discharge", "wind_ventilation", "cover_heat_transfer",
                "air_height", "pipe_coupling", "heating_capacity", "co2_injection",
                "outdoor_co2", "lamp_power", "lamp_air_heat", "screen_insulation",
                "crop_transpiration", "crop_co2_uptake"}
    sensors = {f"sensor_{k}_{c}" for k in ("offset", "lag") for c in ("t", "rh", "co2")}
    assert required | sensors <= set(E.EFFECTS)
    for e in E.EFFECTS.values():
        assert e.low <= e.default <= e.high and e.units and e.description
        assert e.check(e.default) == e.default
        for f in (0.4, 0.8):
            assert e.low <= e.toward_bound(f) <= e.high and e.toward_bound(f) != e.default
        assert e.from_unit(e.to_unit(e.toward_bound(0.4))) == pytest.approx(e.toward_bound(0.4))


def test_default_magnitudes_change_nothing(ctx, base):
    """(up to gl-gym's float32 parameter array: its 3e-5 is not the float64 3e-5)"""
    res = run(ctx, **{n: e.default for n, e in E.EFFECTS.items()})
    for c, tol in (("t_air", 1e-5), ("rh_air", 1e-5), ("co2_air", 1e-4)):
        np.testing.assert_allclose(res.hourly[c], base.hourly[c], rtol=0, atol=tol)


def test_leakage_pulls_co2_toward_outdoor_and_cools_nights(ctx, base):
    """Leakage pulls indoor CO2 toward the outdoor 400 ppm: down where dosing holds it above,
    up where the crop has drawn it below."""
    m = hourly_masks(ctx)
    res = run(ctx, leakage=3e-4)
    co2 = base.hourly["co2_air"].to_numpy()
    above = m["dosing"] & (co2 > 450)  # in this December window mostly dosing under lamps
    below = co2 < 350
    assert above.sum() >= 3 and below.sum() >= 3
    assert mean(res, "co2_air", above) < mean(base, "co2_air", above) - 20
    assert mean(res, "co2_air", below) > mean(base, "co2_air", below) + 20
    assert mean(res, "t_air", m["night"]) < mean(base, "t_air", m["night"]) - 0.2


def test_vent_discharge_exchanges_more_air(ctx, base):
    res = run(ctx, vent_discharge=0.9)
    assert res.hourly["co2_air"].mean() < base.hourly["co2_air"].mean() - 5
    assert res.hourly["t_air"].mean() < base.hourly["t_air"].mean()


def test_wind_ventilation_exchanges_more_air(ctx, base):
    res = run(ctx, wind_ventilation=0.15)
    assert res.hourly["co2_air"].mean() < base.hourly["co2_air"].mean() - 5


def test_cover_heat_transfer_cools_the_air(ctx, base):
    m = hourly_masks(ctx)
    res = run(ctx, cover_heat_transfer=10.0)
    assert mean(res, "t_air", m["night"]) < mean(base, "t_air", m["night"]) - 0.2


def test_air_height_adds_capacity(ctx, base):
    m = hourly_masks(ctx)
    res = run(ctx, air_height=9.0)
    p = GL.parameter_vector({"hAir": 9.0, "hGh": 9.5})
    assert p[112] == pytest.approx(9.0 * p[111] * p[23]) and p[122] == 9.0
    # the same dosing raises a larger air volume's CO2 less
    rise = lambda r: mean(r, "co2_air", m["dosing"]) - mean(r, "co2_air", ~m["dosing"])
    assert rise(res) < rise(base)


def test_pipe_coupling_warms_the_air_for_the_same_pipe(ctx, base):
    res = run(ctx, pipe_coupling=3.0)
    assert res.hourly["t_air"].mean() > base.hourly["t_air"].mean() + 0.3
    p = GL.parameter_vector({"lPipe": 3.0})
    assert p[124] == pytest.approx(np.pi * 3.0 * p[105])


def test_heating_capacity_limits_setpoint_heating_and_is_inert_under_a_logged_pipe(ctx, base):
    """Boiler capacity matters only where heating follows a logged setpoint; where the pipe
    temperature is logged it is prescribed, so capacity cannot change the replay."""
    res = run(ctx, heating_capacity=25.0)
    np.testing.assert_allclose(res.hourly["t_air"], base.hourly["t_air"], atol=1e-3)
    sp = dataclasses.replace(ctx, actions=ctx.actions.assign(t_pipe=np.nan, t_heat_sp=22.0))
    full, small = R.replay(sp), run(sp, heating_capacity=25.0)
    assert full.meta["boiler_mode"] == "heating setpoint"
    assert small.hourly["t_pipe"].mean() < full.hourly["t_pipe"].mean() - 1
    assert small.hourly["t_air"].mean() < full.hourly["t_air"].mean() - 0.3


def test_co2_injection_scales_the_delivered_dose(ctx, base):
    m = hourly_masks(ctx)
    res = run(ctx, co2_injection=2.0)
    assert mean(res, "co2_air", m["dosing"]) > mean(base, "co2_air", m["dosing"]) + 20
    first = int(np.argmax(ctx.actions["co2_dos"].to_numpy() > 0))
    if first > 0:  # nothing changes before the first dose
        np.testing.assert_allclose(res.hourly["co2_air"][:first], base.hourly["co2_air"][:first],
                                   atol=1e-6)


def test_outdoor_co2_raises_indoor_co2(ctx, base):
    res = run(ctx, outdoor_co2=120.0)
    diff = res.hourly["co2_air"] - base.hourly["co2_air"]
    assert (diff > -1e-6).all() and diff.mean() > 5


def test_lamp_power_warms_lamp_hours(ctx, base):
    m = hourly_masks(ctx)
    res = run(ctx, lamp_power=250.0)
    assert mean(res, "t_air", m["lamps"]) > mean(base, "t_air", m["lamps"]) + 0.3


def test_lamp_air_heat_warms_lamp_on_hours_only(ctx, base):
    m = hourly_masks(ctx)
    res = run(ctx, lamp_air_heat=0.9)
    d = (res.hourly["t_air"] - base.hourly["t_air"]).to_numpy()
    first_on = int(np.argmax(m["lamps"]))
    assert first_on > 0
    np.testing.assert_allclose(d[:first_on], 0.0, atol=1e-6)   # before any lamp is on
    assert d[m["lamps"]].mean() > 0.3
    assert d[m["lamps"]].mean() > 3 * abs(d[~m["lamps"]].mean())


def test_screen_insulation_leaks_heat_through_a_closed_screen(ctx, base):
    m = hourly_masks(ctx)
    res = run(ctx, screen_insulation=4e-3)
    closed = m["screen"]
    assert mean(res, "t_air", closed) < mean(base, "t_air", closed) - 0.1


def test_crop_transpiration_humidifies_by_day(ctx, base):
    m = hourly_masks(ctx)
    res = run(ctx, crop_transpiration=3.0)
    assert mean(res, "vp_air", m["day"]) > mean(base, "vp_air", m["day"]) + 5  # Pa
    assert mean(res, "rh_air", m["day"]) > mean(base, "rh_air", m["day"])


def test_crop_co2_uptake_draws_co2_down_in_light(ctx, base):
    m = hourly_masks(ctx)
    light = m["day"] | m["lamps"]
    res = run(ctx, crop_co2_uptake=2.5)
    assert mean(res, "co2_air", light) < mean(base, "co2_air", light) - 3


@pytest.mark.parametrize("name,col,value", [("sensor_offset_t", "t_air", 0.8),
                                            ("sensor_offset_rh", "rh_air", -4.0),
                                            ("sensor_offset_co2", "co2_air", 40.0)])
def test_sensor_offset_shifts_only_its_channel(ctx, base, name, col, value):
    res = R.observe(base, ctx, E.scenario({name: value}).observe)
    for c in ("t_air", "rh_air", "co2_air"):
        shift = value if c == col else 0.0
        d = (res.hourly[c] - base.hourly[c]).to_numpy()
        if c == "rh_air" and c == col:  # clipped to 0..100 %
            d = d[(base.hourly[c] + value).between(0, 100).to_numpy()]
        np.testing.assert_allclose(d, shift, atol=1e-9)
    np.testing.assert_array_equal(base.states["t_air"], R.replay(ctx).states["t_air"])


@pytest.mark.parametrize("name,col", [("sensor_lag_t", "t_air"), ("sensor_lag_rh", "rh_air"),
                                      ("sensor_lag_co2", "co2_air")])
def test_sensor_lag_delays_a_step(name, col):
    n = 60
    states = pd.DataFrame({"time": pd.date_range("2020-01-01", periods=n, freq="5min"),
                           "t_air": 20.0, "rh_air": 70.0, "co2_air": 500.0})
    states.loc[10:, col] += 10.0
    sc = E.scenario({name: 15.0})  # τ = 15 min = 3 steps
    out = sc.observe[0](states.copy())
    y = out[col].to_numpy() - states[col].iloc[0]
    assert y[9] == pytest.approx(0.0) and 0 < y[10] < 10
    assert y[16] == pytest.approx(10 * (1 - np.exp(-7 / 3)), rel=1e-9)  # 7 steps after the step
    others = [c for c in ("t_air", "rh_air", "co2_air") if c != col]
    np.testing.assert_array_equal(out[others].to_numpy(), states[others].to_numpy())
