import dataclasses

import numpy as np
import pandas as pd
import pytest

from conftest import link_mirror
from glaudit import preprint
from glaudit.data import contract, daily, registry, teams, yields
from glaudit.data.store import DataStore
from glaudit.errors import ChecksumError, ConfigError, DataError


@pytest.fixture(scope="module")
def ref_tables(store):
    return contract.replay_tables(store, "agc2", "Reference")


def test_agc2_reference_contract_row_counts(ref_tables):
    c = ref_tables.row_counts()
    assert c["weather_rows"] == preprint.CONTRACT_ROWS["weather_rows"] == 47809
    assert c["hourly_rows"] == preprint.CONTRACT_ROWS["hourly_rows_six_teams"] / 6 == 3985
    assert set(ref_tables.logged_actions) == set(contract.ACTIONS)


def test_windows_are_three_days_with_support(ref_tables):
    cand = contract.candidate_windows(ref_tables)
    assert (cand["end"] - cand["start"] == pd.Timedelta("3D")).all()
    assert cand["start_day"].iloc[0] == 1 and cand["start_day"].diff().dropna().eq(1).all()
    w = contract.select_windows(ref_tables, "impute",
                                contract.WindowSpec(max_windows=3))
    assert len(w) == 3 and (w["start"].diff().dropna() >= pd.Timedelta("3D")).all()
    strict = contract.select_windows(ref_tables, "exclude", contract.WindowSpec(min_row_fraction=1.01))
    assert strict.empty


def test_context_halves_and_policies(store, ref_tables):
    ctx = contract.load_context(store, "agc2/Reference/d001/impute")
    assert len(ctx.actions) == 72 and len(ctx.weather) == 72 * 12
    s, v = ctx.half("scoring"), ctx.half("validation")
    assert len(s.actions) == len(v.actions) == 36
    assert s.actions["time"].max() < ctx.split_time <= v.actions["time"].min()


def test_impute_fills_and_exclude_flags(ref_tables):
    tb = dataclasses.replace(ref_tables, hourly=ref_tables.hourly.copy())
    tb.hourly.loc[5:7, "t_pipe"] = np.nan
    w = contract.candidate_windows(tb).iloc[0]
    imp = contract.make_context(tb, w, "impute")
    exc = contract.make_context(tb, w, "exclude")
    assert imp.actions["t_pipe"].notna().all() and imp.meta["imputed_action_cells"] == 3
    assert not exc.actions.loc[5:7, "valid"].any() and exc.actions["valid"].sum() == 69
    assert exc.actions["t_pipe"].notna().all()  # held so that a replay can integrate through
    assert (exc.actions.loc[5:7, "t_pipe"] == exc.actions.loc[4, "t_pipe"]).all()


def test_context_ids_and_clear_errors(store):
    assert contract.parse_context_id("agc1/Reference(Growers)/d002/exclude") == (
        "agc1", "Reference(Growers)", 2, "exclude")
    for bad in ("agc2/Reference/5/impute", "agc2/Reference/d005", "agc9/x/d001/impute",
                "agc2/Reference/d001/median"):
        with pytest.raises(ConfigError):
            contract.parse_context_id(bad)
    with pytest.raises(ConfigError, match="no window starts on day 999"):
        contract.load_context(store, "agc2/Reference/d999/impute")


def test_contexts_cover_every_source_present(store):
    ctx = contract.list_contexts(store)
    assert set(ctx["source"]) == set(teams.SOURCES)
    assert ctx["id"].is_unique
    assert (ctx[ctx.source == "agc1"]["team"].nunique()) == 6
    assert (ctx[ctx.source == "agc3-exp1"]["team"].nunique()) == 6


def test_context_dir_round_trip(store, tmp_path):
    ctx = contract.load_context(store, "agc4/Trigger/d001/exclude")
    back = contract.read_context_dir(contract.write_context_dir(ctx, tmp_path / "c"))
    assert back.id == ctx.id and back.crop == ctx.crop
    pd.testing.assert_frame_equal(back.indoor, ctx.indoor, check_dtype=False, check_exact=False)
    assert back.split_time == ctx.split_time


def test_other_agc2_teams_are_picked_up_when_present(mirror, tmp_path, monkeypatch):
    root = link_mirror(mirror, tmp_path / "m")
    src = root / "agc2/Reference/GreenhouseClimate.csv"
    dst = root / "agc2/Digilog/GreenhouseClimate.csv"
    dst.write_bytes(src.read_bytes())
    entry = registry.raw_file("agc2/Digilog/GreenhouseClimate.csv")
    files = dict(registry.raw_files())
    files[entry.path] = dataclasses.replace(entry, git_blob=registry.git_blob_of(dst))
    monkeypatch.setattr(registry, "raw_files", lambda: files)
    s = DataStore(root)
    assert teams.source_teams(s, "agc2") == ["Digilog", "Reference"]
    ids = contract.list_contexts(s, ["agc2"])["id"]
    assert any(i.startswith("agc2/Digilog/") for i in ids)
    # a copy that is not the official file is refused
    dst.write_bytes(src.read_bytes()[:-3])
    with pytest.raises(ChecksumError, match="Digilog"):
        DataStore(root).path("agc2/Digilog/GreenhouseClimate.csv")


def test_vpd_formula():
    assert daily.vpd_kpa(20.0, 50.0) == pytest.approx(0.6108 * np.exp(17.27 * 20 / 257.3) * 0.5)
    assert daily.vpd_kpa(25.0, 100.0) == 0.0


def test_daily_co2_dosing_equals_agc2_resources(store):
    d = daily.team_daily(store, "agc2", "Reference")
    from glaudit.data import readers as R
    res = R.agc2_resources(store, "Reference").set_index("date")["co2_cons"]
    joined = d.set_index("date")["co2_dosing"].to_frame().join(res, how="inner").dropna()
    ratio = (joined["co2_dosing"] / joined["co2_cons"]).replace([np.inf, -np.inf], np.nan).dropna()
    assert len(joined) > 150
    assert ratio.median() == pytest.approx(1.0, abs=0.01)  # co2_dos is kg m-2 h-1


def test_daily_day_flag_is_radiation_derived(store):
    d = daily.team_daily(store, "agc2", "Reference")
    assert daily.DAY_RADIATION == 50.0
    summer = d[d["date"].dt.month == 5]
    winter = d[d["date"].dt.month == 12]
    assert summer["day_hours"].mean() > winter["day_hours"].mean() + 4
    assert set(daily.UNITS) <= set(d.columns) | {"date"}


def test_yields_match_sources_md(store):
    y = yields.team_yields(store).set_index(["dataset", "team"])
    assert y.loc[("agc1", "Sonoma"), "yield_a"] == pytest.approx(51.12, abs=0.005)
    assert y.loc[("agc1", "AiCU"), "yield_ab"] == pytest.approx(37.313, abs=0.005)
    assert y.loc[("agc2", "Reference"), "yield_a"] == pytest.approx(13.98, abs=1e-6)  # 2019 row out
    assert y.loc[("agc2", "Automatoes"), "yield_ab"] == pytest.approx(14.919, abs=1e-3)
    assert y.loc[("agc2", "Automatoes"), "rank_a"] == 1
    assert y.loc[("agc3", "CVA"), "yield_a"] > 0
    assert "agc4" not in y.index.get_level_values(0)


def test_tables_are_deterministic(store):
    from glaudit.data import readers

    a = contract.list_contexts(store, ["agc2", "agc4"])
    contract._replay_tables.cache_clear()  # the second reading really re-reads the files
    readers._agc1_climate.cache_clear()
    b = contract.list_contexts(store, ["agc2", "agc4"])
    pd.testing.assert_frame_equal(a, b)
    pd.testing.assert_frame_equal(yields.team_yields(store), yields.team_yields(store))


def test_a_corrupt_agc3_harvest_file_is_refused_not_dropped(mirror, tmp_path):
    from glaudit.data import readers

    crop = next(f.path for f in registry.files_of("agc3")
                if f.path.startswith(f"{readers.AGC3_EXP[1]}/CVA/GreenhouseCrop_"))
    root = link_mirror(mirror, tmp_path / "m", skip=(crop,))
    absent = yields.team_yields(DataStore(root))
    assert "CVA" not in set(absent.loc[absent.dataset == "agc3", "team"])  # absent: no row
    (root / crop).parent.mkdir(parents=True, exist_ok=True)
    (root / crop).write_text("Plant Number,Fresh Weight\n1,2\n")  # not the official bytes
    with pytest.raises(DataError, match="CVA"):
        yields.team_yields(DataStore(root))
