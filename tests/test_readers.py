"""Readers on the real mirror files: canonical names, units, and each SOURCES.md quirk."""
import pandas as pd
import pytest

from glaudit.data import readers as R
from glaudit.data.csvio import AGC_FIXED_CLOCK
from glaudit.errors import ConfigError, MissingFileError


def test_agc1_climate_drops_the_141_shared_nan_rows(store):
    df = R.agc1_climate(store, "Sonoma")
    assert len(df) == 33133 - 141 and df.attrs["repairs"]["all_nan_rows_dropped"] == 141
    assert {"t_air", "rh_air", "co2_air", "vent_lee", "vent_wind", "scr_energy",
            "t_pipe_low"} <= set(df.columns)
    assert df.attrs["units"]["t_air"] == "°C"
    assert df["time"].iloc[0].tzinfo is not None


def test_agc1_deep_greens_blackout_screen_is_all_nan(store):
    assert R.agc1_climate(store, "deep_greens")["scr_blackout"].isna().all()


def test_agc1_meteo_takes_time_of_day_from_ghtime(store):
    m = R.agc1_meteo(store)
    g = R.agc1_climate(store, "AiCU")
    assert len(m) == len(g)
    assert (m["time"].dt.hour > 0).any()  # the file itself only has dates
    assert m.attrs["repairs"]["time_of_day_from_GHtime_of"] == "AiCU"
    assert m["time"].diff().dropna().min() == pd.Timedelta("5min")


def test_agc1_vip_time_column_first_or_last(store):
    a, b = R.agc1_vip(store, "iGrow"), R.agc1_vip(store, "Sonoma")  # first vs last column
    assert list(a.columns) == list(b.columns)
    assert a["time"].iloc[0] == b["time"].iloc[0]


def test_agc1_aicu_has_no_vip(store):
    assert not store.has("agc1/AiCU/vip.csv")


def test_agc2_reference_climate_and_screening(store):
    df = R.agc2_climate(store, "Reference")
    assert len(df) == 47809 and df.shape[1] == 50
    assert df["time"].iloc[0] == pd.Timestamp("2019-12-16 00:00", tz=AGC_FIXED_CLOCK)
    assert df["time"].iloc[-1] == pd.Timestamp("2020-05-30 00:00", tz=AGC_FIXED_CLOCK)
    assert (df["time"].diff().dropna() == pd.Timedelta("5min")).all()  # serials rounded to minutes
    rep = df.attrs["repairs"]
    assert rep["co2_air_outside_150_5000_set_nan"] == 2 and rep["rh_air_outside_0_100_set_nan"] == 3
    assert df["co2_air"].min() > 0 and df["rh_air"].min() >= 0
    assert {"co2_dos", "t_heat_vip", "co2_vip", "scr_enrg_sp"} <= set(df.columns)


def test_agc2_weather_keeps_all_rows_and_71_empty_ones(store):
    w = R.agc2_weather(store)
    assert len(w) == 47809
    assert int(w.drop(columns="time").isna().all(axis=1).sum()) == 71


def test_agc2_small_tables_quirks(store):
    res = R.agc2_resources(store, "IUACAAS")
    assert list(res.columns) == ["date", "heat_cons", "elec_high", "elec_low", "co2_cons",
                                 "irrigation", "drain"]  # 5 trailing empty columns dropped
    prod = R.agc2_production(store, "Reference")
    assert prod["date"].iloc[0] == pd.Timestamp("2019-02-14")  # stray row kept, handled in yields
    assert "truss_dev_time" in prod.columns  # header 'Truss development time ' stripped
    assert "stem_dens" in R.agc2_crop_parameters(store, "Reference").columns


def test_agc2_other_teams_are_reported_absent_not_broken(store):
    assert R.teams(store, "agc2") == ["Reference"]
    with pytest.raises(MissingFileError, match="missing from the mirror"):
        R.agc2_climate(store, "AICU")
    with pytest.raises(ConfigError, match="unknown agc2 team"):
        R.agc2_climate(store, "Nobody")


def test_agc3_exp1_snaps_truncated_clock(store):
    df = R.agc3_climate(store, "Reference", 1)
    steps = df["time"].diff().dropna()
    assert (steps % pd.Timedelta("5min") == pd.Timedelta(0)).all()
    assert df.attrs["repairs"]["timestamps_snapped_to_5min"] > 1000
    assert str(df["time"].dt.tz) == "Europe/Amsterdam"
    assert R.agc3_weather(store, 1).columns.tolist()[:3] == ["time", "t_out", "rh_out"]  # 'Tout '


def test_agc3_exp2_duplicate_timestamp_dropped_and_koala_setpoints(store):
    ref = R.agc3_climate(store, "Reference", 2)
    assert ref.attrs["repairs"]["exact_duplicate_rows_dropped"] == 1
    assert ref["time"].is_unique
    koala = R.agc3_climate(store, "Koala", 2)
    assert {"sp_co2", "u_co2", "sp_heat"} <= set(koala.columns)
    w = R.agc3_weather(store, 2)  # no final newline, irregular steps
    assert len(w) == 11920 and set(w["time"].diff().dropna().unique()) >= {pd.Timedelta("5min"),
                                                                          pd.Timedelta("10min")}


def test_agc3_crop_flags_and_density(store):
    crop = R.agc3_crop(store, "Reference")
    assert len(crop) == 72 and crop["class_a"].dtype == bool
    assert crop["harvest_date"].iloc[0] == pd.Timestamp("2022-03-15")
    dens = R.agc3_plant_density(store, "DigitalCucumbers")  # trailing empty line
    assert dens["plant_density"].notna().all()


def test_agc4_offsets_dst_and_bom(store):
    w = R.agc4_weather(store)
    assert len(w) == 23039
    assert w["time"].diff().max() == pd.Timedelta("65min")  # DST: repeated local hour absent
    t = R.agc4_compartment(store, "Trigger")
    assert t.columns[0] == "time"  # BOM stripped
    assert t["time"].iloc[0] == pd.Timestamp("2024-09-03 00:00", tz="Europe/Amsterdam")
    assert t.attrs["units"]["rh_air"].startswith("% (derived")
    assert 30 < t["rh_air"].median() < 100
    assert R.teams(store, "agc4") == ["Trigger"]
