"""Each component on hand-built states with every gate on and off (Table S1a)."""
import numpy as np
import pandas as pd
import pytest

from glaudit import components as C
from glaudit.errors import ConfigError

ZERO = dict(boil=0.0, co2=0.0, thscr=0.0, vent=0.0, lamp=0.0, blscr=0.0)


def score(t=21.5, rh=70.0, co2air=600.0, rad=300.0, tout=10.0, crop="tomato", **act):
    return C.score_timestep({"t_air": t, "rh_air": rh, "co2_air": co2air},
                            {"radiation": rad, "t_out": tout}, {**ZERO, **act}, crop)


def test_registry_has_the_seven_components_in_order():
    assert C.NAMES == ("temperature_comfort", "temperature_direction", "co2_direction",
                       "humidity_vpd", "light", "screen", "actuation_proxy")
    assert set(score()) == set(C.NAMES)


def test_temperature_comfort_day_night_and_crop():
    assert score(t=21.5)["temperature_comfort"] == pytest.approx(0.1)
    assert score(t=24.0)["temperature_comfort"] == pytest.approx(0.1 * (1 - 2.5 / 5))
    assert score(t=30.0)["temperature_comfort"] == 0.0
    assert score(t=18.5, rad=10)["temperature_comfort"] == pytest.approx(0.1)  # night setpoint
    assert score(t=18.5, rad=50)["temperature_comfort"] == pytest.approx(0.1)  # 50 is not day
    assert score(t=24.0, crop="cucumber")["temperature_comfort"] == pytest.approx(0.1)


def test_temperature_direction_band_and_signs():
    assert score(t=23.1, vent=1, boil=1)["temperature_direction"] == pytest.approx(0.02)
    assert score(t=23.1, vent=1)["temperature_direction"] == pytest.approx(0.05)
    assert score(t=19.9, boil=1)["temperature_direction"] == pytest.approx(0.05)
    assert score(t=19.9, vent=1)["temperature_direction"] == pytest.approx(-0.03)
    assert score(t=22.9, vent=1, boil=1)["temperature_direction"] == 0.0  # inside ±1.5


def test_co2_direction_gates():
    s = C.score_timestep({"t_air": 21.5, "rh_air": 70, "co2_air": 600},
                         {"radiation": 300, "t_out": 10}, {**ZERO, "co2": 1.0, "vent": 0.1},
                         "tomato")
    assert s["co2_direction"] == pytest.approx(C.CHOSEN["co2_reward"])
    def co2(**kw):
        base = {"rad": 300.0, "co2air": 600.0, "vent": 0.1}
        base.update(kw)
        return C.score_timestep({"t_air": 21.5, "rh_air": 70, "co2_air": base["co2air"]},
                                {"radiation": base["rad"], "t_out": 10},
                                {**ZERO, "co2": 1.0, "vent": base["vent"]}, "tomato")["co2_direction"]
    assert co2(rad=20) == pytest.approx(-C.CHOSEN["co2_penalty"])     # night
    assert co2(vent=0.5) == pytest.approx(-C.CHOSEN["co2_penalty"])   # high vent
    assert co2(rad=80) == 0.0                                         # day, too dark
    assert co2(co2air=900) == 0.0                                     # already above 800


def test_humidity_vpd_band():
    t = 20.0
    rh_band = 100 * (1 - 0.8 / (0.6108 * np.exp(17.27 * t / (t + 237.3))))
    assert score(t=t, rh=rh_band)["humidity_vpd"] == pytest.approx(0.04)
    assert score(t=t, rh=98, vent=1)["humidity_vpd"] == pytest.approx(0.02)    # low VPD, vent
    assert score(t=t, rh=98, vent=0)["humidity_vpd"] == pytest.approx(-0.02)   # low VPD, none
    assert score(t=30, rh=20, vent=1)["humidity_vpd"] == pytest.approx(-0.02)  # high VPD
    rh_gap = 100 * (1 - 1.35 / (0.6108 * np.exp(17.27 * t / (t + 237.3))))
    assert score(t=t, rh=rh_gap, vent=1)["humidity_vpd"] == 0.0              # 1.2 < VPD < 1.5


def test_light_gates():
    assert score(rad=80, lamp=1)["light"] == pytest.approx(0.02)
    assert score(rad=20, lamp=1)["light"] == pytest.approx(-0.02)
    assert score(rad=300, lamp=1)["light"] == 0.0


def test_screen_gates():
    c = C.CHOSEN["screen"]
    assert score(rad=500, t=24.0, thscr=1)["screen"] == pytest.approx(c)   # shade when hot
    assert score(rad=500, t=22.0, thscr=1)["screen"] == 0.0                # bright, not hot
    assert score(rad=100, thscr=1)["screen"] == pytest.approx(-c)          # dull day
    assert score(rad=10, thscr=1)["screen"] == pytest.approx(c)            # night insulation
    assert score(rad=10, thscr=0)["screen"] == 0.0


def test_actuation_proxy_weather_factors():
    # cold and dark: factors 1
    assert score(rad=0, tout=-20, boil=1, co2=1, lamp=1)["actuation_proxy"] == pytest.approx(
        -0.03 * (0.3 + 0.2 + 0.15))
    # warm and bright: factors clipped at 0.2
    assert score(rad=1000, tout=30, boil=1, lamp=1)["actuation_proxy"] == pytest.approx(
        -0.03 * (0.3 * 0.2 + 0.15 * 0.2))
    assert score()["actuation_proxy"] == 0.0


def test_vectorised_twin_equals_scalar():
    rng = np.random.default_rng(0)
    n = 2000
    df = pd.DataFrame({"t_air": rng.uniform(10, 32, n), "rh_air": rng.uniform(40, 100, n),
                       "co2_air": rng.uniform(350, 1200, n), "radiation": rng.uniform(0, 900, n),
                       "t_out": rng.uniform(-5, 30, n),
                       **{k: rng.uniform(0, 1, n) for k in C.ACTION_KEYS}})
    # exact gate edges too: radiation 50/100/150/400 and vent 0.3
    df.loc[:40, "radiation"] = np.repeat([50.0, 100.0, 150.0, 400.0, 0.0], 9)[:41]
    df.loc[:20, "vent"] = 0.3
    vec = C.score_frame(df, "cucumber")
    for i in range(n):
        r = df.iloc[i]
        one = C.score_timestep(r[list(C.STATE_KEYS)], r[list(C.WEATHER_KEYS)],
                               r[list(C.ACTION_KEYS)], "cucumber")
        assert one == vec.iloc[i].to_dict()  # one formula: equal to the last bit


def test_components_are_keyword_built_entries():
    c = C.component("light")
    with pytest.raises(TypeError):
        C.Component("x", "X", c.timestep, c.daily, *["-"] * 7)
    assert C._scalar_scores.__doc__ and set(C._scalar_scores(
        {**dict.fromkeys(C.STATE_KEYS, 20.0), "radiation": 10.0, "t_out": 5.0,
         **dict.fromkeys(C.ACTION_KEYS, 0.5)}, "tomato")) == set(C.NAMES)


def test_daily_proxies_on_a_crafted_day():
    day = pd.DataFrame([{"t_air_day": 24.0, "t_air_night": 19.0, "t_air_mean": 21.0,
                         "rh_mean": 80.0, "co2_day_mean": 600.0, "co2_dosing": 0.15,
                         "vent_mean": 10.0, "screen_day_mean": 0.0, "screen_night_mean": 100.0,
                         "lamp_hours": 0.0, "pipe_excess": 5.0, "heat_energy": np.nan,
                         "radiation_sum": 10.0, "t_out_mean": 4.0}])
    s = C.score_daily(day, "cucumber").iloc[0]
    assert s["temperature_comfort"] == pytest.approx(0.1)
    assert s["co2_direction"] == pytest.approx(C.CHOSEN["co2_reward"] * 0.5)  # light, low vent
    assert s["screen"] == pytest.approx(C.CHOSEN["screen"] / 2)              # night half only
    assert s["light"] == 0.0                                                 # bright day
    assert s["actuation_proxy"] == pytest.approx(-0.03 * (0.3 * 0.5 * 1.0 + 0.2 * 0.5))
    dark = day.assign(radiation_sum=2.0)
    assert C.score_daily(dark, "cucumber").iloc[0]["co2_direction"] == pytest.approx(
        -C.CHOSEN["co2_penalty"] * 0.5)


def test_tables_render_from_registry():
    s1a = C.table_s1a()
    assert list(s1a["Component"]) == [c.title for c in C.COMPONENTS.values()]
    assert "0.1" in s1a.iloc[0, 1] and "24/19" in s1a.iloc[0, 3]
    assert len(C.table_component_reward_terms()) == 7


def test_clear_errors_for_unknown_names():
    with pytest.raises(ConfigError, match="unknown crop 'rose'"):
        score(crop="rose")
    with pytest.raises(ConfigError, match="unknown component"):
        C.component("comfort")
    with pytest.raises(ConfigError, match="action lacks key"):
        C.score_timestep({"t_air": 1, "rh_air": 1, "co2_air": 1}, {"radiation": 1, "t_out": 1},
                         {"boil": 0}, "tomato")


def _trace_csv(tmp_path):
    row = {"t_air": 21.0, "rh_air": 75.0, "co2_air": 600.0, "radiation": 300.0, "t_out": 12.0,
           "boil": 0.2, "co2": 0.5, "thscr": 0.0, "vent": 0.1, "lamp": 0.0, "blscr": 0.0,
           "note": "kept"}
    df = pd.DataFrame([row, {**row, "t_air": 17.0, "radiation": 0.0}])
    path = tmp_path / "trace.csv"
    df.to_csv(path, index=False)
    return path


def test_score_command_scores_a_users_trace(tmp_path):
    from glaudit import cli

    path = _trace_csv(tmp_path)
    assert cli.main(["score", str(path), "--crop", "tomato"]) == 0
    out = pd.read_csv(tmp_path / "trace_scored.csv")
    want = C.score_timestep({"t_air": 21.0, "rh_air": 75.0, "co2_air": 600.0},
                            {"radiation": 300.0, "t_out": 12.0},
                            {"boil": 0.2, "co2": 0.5, "thscr": 0.0, "vent": 0.1, "lamp": 0.0,
                             "blscr": 0.0}, "tomato")
    for k, v in want.items():
        assert out[f"r_{k}"].iloc[0] == pytest.approx(v)
    assert out["r_sum"].iloc[0] == pytest.approx(sum(want.values()))
    assert out["note"].iloc[0] == "kept"


@pytest.mark.parametrize("change, message", [
    ({("co2", 1): "lots"}, r"column 'co2': row 3: not a number \(value 'lots'\)"),
    ({("t_air", 0): np.nan}, r"column 't_air': row 2: 1 missing value"),
    ({("vent", 1): 35.0}, r"column 'vent': row 3: control outside \[0, 1\]"),
    ({("t_air", 1): np.inf}, r"column 't_air': row 3: value is not finite"),
    ({("rh_air", 0): 250.0}, r"column 'rh_air': row 2: 1 value\(s\) outside .*0\.\.100 %"),
    ({("co2_air", 1): -5.0}, r"column 'co2_air': row 3: .*outside"),
])
def test_read_trace_names_file_column_row_and_value(tmp_path, change, message):
    from glaudit.errors import DataError

    path = _trace_csv(tmp_path)
    df = pd.read_csv(path).astype(object)
    for (col, i), v in change.items():
        df.loc[i, col] = v
    df.to_csv(path, index=False)
    with pytest.raises(DataError, match=message) as e:
        C.read_trace(path)
    assert str(path) in str(e.value)


def test_read_trace_missing_columns_and_file(tmp_path):
    from glaudit import cli
    from glaudit.errors import DataError

    path = tmp_path / "t.csv"
    pd.DataFrame({"t_air": [20.0]}).to_csv(path, index=False)
    with pytest.raises(DataError, match=r"missing column\(s\) \['rh_air'"):
        C.read_trace(path)
    with pytest.raises(DataError, match="does not exist"):
        C.read_trace(tmp_path / "nope.csv")
    assert cli.main(["score", str(path), "--crop", "tomato"]) == 2  # clear error, no traceback
    assert not (tmp_path / "t_scored.csv").exists()
