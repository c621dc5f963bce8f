"""The validator is a contract: what ``glaudit data validate`` passes, the replay runs on; what
would break or mislead it is refused first (exit 2) with the file and column named.

Every case a new user tried (issue: nothing lost, nothing silent) is a test here, on a real
context exported from the mirror; the property-based test at the end mutates such a folder at
random and checks that each mutation ends in a named refusal (exit 2) or in a complete
diagnosis: never exit 1, never a partial output."""
from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from glaudit.cli import main
from glaudit.data import contract
from glaudit.errors import DataError

CID = "agc2/Reference/d001/impute"
FILES = ("weather.csv", "actions.csv", "indoor.csv", "context.json")


@pytest.fixture(scope="module")
def exported(mirror, tmp_path_factory):
    """One real context as a contract folder (AGC2 logs every action)."""
    d = tmp_path_factory.mktemp("base") / "ctx"
    assert main(["export-context", "--source", str(mirror), CID, str(d)]) == 0
    return d


@pytest.fixture
def folder(exported, tmp_path):
    d = tmp_path / "ctx"
    shutil.copytree(exported, d)
    return d


def _frame(d: Path, name: str) -> pd.DataFrame:
    return pd.read_csv(d / f"{name}.csv")


def _save(d: Path, name: str, f: pd.DataFrame) -> None:
    f.to_csv(d / f"{name}.csv", index=False)


def _meta(d: Path, **kw) -> None:
    m = json.loads((d / "context.json").read_text())
    m.update(kw)
    (d / "context.json").write_text(json.dumps(m))


def refused(d: Path, capsys, *named: str) -> str:
    """``glaudit data validate d`` exits 2 with one line naming each of ``named``."""
    code = main(["data", "validate", str(d)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err and "internal error" not in err
    for n in named:
        assert n in err, (n, err)
    return err


def accepted(d: Path, capsys) -> None:
    code = main(["data", "validate", str(d)])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "valid contract directory" in out


def test_the_exported_context_is_valid(folder, capsys):
    accepted(folder, capsys)


# ------------------------------------------------------------------ units by their signature
def test_co2_in_percent_is_refused(folder, capsys):
    f = _frame(folder, "indoor")
    f["co2_air"] = f["co2_air"] / 1e4
    _save(folder, "indoor", f)
    refused(folder, capsys, "indoor.csv", "co2_air", "percent")


def test_co2_setpoint_as_a_fraction_is_refused(folder, capsys):
    f = _frame(folder, "actions")
    f["co2_sp"] = f["co2_sp"] / 1e6
    _save(folder, "actions", f)
    refused(folder, capsys, "actions.csv", "co2_sp", "fraction")


def test_outdoor_fahrenheit_on_a_cold_window_is_refused(folder, capsys):
    f = _frame(folder, "weather")
    assert f["t_out"].max() < 15  # a winter window: °F values stay inside the °C range
    f["t_out"] = f["t_out"] * 1.8 + 32
    _save(folder, "weather", f)
    refused(folder, capsys, "weather.csv", "t_out", "°F")


@pytest.mark.parametrize("name,column,transform,hint", [
    ("indoor", "t_air", lambda v: v + 273.15, "kelvin"),
    ("indoor", "t_air", lambda v: v * 1.8 + 32, "°F"),
    ("weather", "radiation", lambda v: v * 300 / 1e4, "J cm-2"),
    ("actions", "co2_dos", lambda v: v * 1e4, "kg ha-1"),
])
def test_other_units_are_named(folder, capsys, name, column, transform, hint):
    f = _frame(folder, name)
    f[column] = transform(f[column])
    _save(folder, name, f)
    refused(folder, capsys, f"{name}.csv", column, hint)


@pytest.mark.parametrize("columns", [("vent_lee", "vent_wind"), ("scr_energy", "scr_blackout"),
                                     ("lamp",), ("rh_air",)])
def test_percent_written_as_fractions_is_refused(folder, capsys, columns):
    name = "indoor" if columns == ("rh_air",) else "actions"
    f = _frame(folder, name)
    for c in columns:
        f[c] = f[c] / 100
    _save(folder, name, f)
    refused(folder, capsys, f"{name}.csv", "fraction", "multiply")


# ------------------------------------------------------------------------ times and rows
def test_day_first_dates_are_refused(folder, capsys):
    for name in ("actions", "indoor"):
        f = _frame(folder, name)
        f["time"] = pd.to_datetime(f["time"]).dt.strftime("%d/%m/%Y %H:%M")
        _save(folder, name, f)
    refused(folder, capsys, "csv", "'time'", "ISO 8601")


def test_thirty_minute_rows_are_refused(folder, capsys):
    for name in ("actions", "indoor"):
        f = _frame(folder, name)
        t = pd.to_datetime(f["time"])
        half = f.copy()
        half["time"] = (t + pd.Timedelta("30min")).map(lambda x: x.isoformat())
        f = pd.concat([f, half]).sort_values("time", key=pd.to_datetime)
        _save(folder, name, f)
    refused(folder, capsys, "'time'", "30 min", "1 h apart")


def test_a_missing_hour_is_a_hole_in_time_not_a_row(folder, capsys):
    for name in ("actions", "indoor"):
        f = _frame(folder, name)
        _save(folder, name, f.drop(index=10))
    refused(folder, capsys, "'time'", "2 h between", "line 12")


def test_hourly_weather_is_refused(folder, capsys):
    f = _frame(folder, "weather")
    _save(folder, "weather", f.iloc[::12])
    refused(folder, capsys, "weather.csv", "5-minute grid")


def test_a_two_hour_window_is_not_called_hourly_rows(folder, capsys):
    for name in ("actions", "indoor"):
        _save(folder, name, _frame(folder, name).iloc[:2])
    _meta(folder, split_time=None)
    m = json.loads((folder / "context.json").read_text())
    m.pop("split_time")
    (folder / "context.json").write_text(json.dumps(m))
    refused(folder, capsys, "too short")


@pytest.mark.parametrize("offset", ["Z", "+0000", "+00", "+00:00"])
def test_every_iso_8601_offset_form_is_read(folder, capsys, offset):
    for name in ("weather", "actions", "indoor"):
        f = _frame(folder, name)
        utc = pd.to_datetime(f["time"], utc=True)
        f["time"] = utc.dt.strftime("%Y-%m-%dT%H:%M:%S") + offset
        _save(folder, name, f)
    _meta(folder, split_time=pd.Timestamp(json.loads((folder / "context.json").read_text())
                                          ["split_time"]).tz_convert("UTC")
          .strftime("%Y-%m-%dT%H:%M:%S") + offset)
    accepted(folder, capsys)
    ctx = contract.read_context_dir(folder)
    assert ctx.indoor["time"].iloc[0] == pd.Timestamp("2019-12-16T00:00:00+01:00") or \
        ctx.indoor["time"].dt.tz is not None


def test_split_time_of_the_wrong_type_is_named_as_such(folder, capsys):
    for value in (5, [1], {"a": 1}, True):
        _meta(folder, split_time=value)
        err = refused(folder, capsys, "context.json", "split_time", "ISO 8601 text")
        assert "UTC offset" not in err


# ------------------------------------------------------------------------- columns
@pytest.mark.parametrize("name,old,new,near", [("actions", "vent_lee", "vent_le", "vent_lee"),
                                               ("weather", "wind_speed", "windspeed",
                                                "wind_speed")])
def test_misspelt_headers_are_named_with_the_nearest_known_one(folder, capsys, name, old, new,
                                                                near):
    _save(folder, name, _frame(folder, name).rename(columns={old: new}))
    refused(folder, capsys, f"{name}.csv", repr(new), f"did you mean {near!r}")


def test_a_duplicate_header_is_read_from_the_raw_header(folder, capsys):
    text = (folder / "indoor.csv").read_text().splitlines()
    text[0] = text[0].replace("rh_air", "t_air")
    (folder / "indoor.csv").write_text("\n".join(text) + "\n")
    refused(folder, capsys, "indoor.csv", "'t_air'", "twice")


def test_all_empty_required_and_action_columns_are_refused(folder, capsys, tmp_path):
    f = _frame(folder, "indoor")
    f["rh_air"] = np.nan
    _save(folder, "indoor", f)
    refused(folder, capsys, "indoor.csv", "'rh_air'", "no value")
    other = tmp_path / "other"
    shutil.copytree(folder, other)
    shutil.copy(folder.parent / "ctx" / "indoor.csv", other / "indoor.csv")
    _save(other, "indoor", _frame(folder, "indoor").assign(rh_air=_frame(
        folder, "indoor")["rh_air"].fillna(70.0)))
    a = _frame(other, "actions")
    a["vent_lee"] = np.nan
    _save(other, "actions", a)
    refused(other, capsys, "actions.csv", "'vent_lee'", "unlogged_actions")
    _meta(other, unlogged_actions=["vent_lee"])
    accepted(other, capsys)
    logged = [c for c in contract.ACTIONS if c in a]
    a[logged] = np.nan
    _save(other, "actions", a)
    _meta(other, unlogged_actions=logged)
    refused(other, capsys, "actions.csv", "no action column holds a value")


def test_a_twelve_hour_hole_in_required_weather_is_refused(folder, capsys):
    f = _frame(folder, "weather")
    f.loc[100:100 + 12 * 12 - 1, "radiation"] = np.nan
    _save(folder, "weather", f)
    refused(folder, capsys, "weather.csv", "'radiation'", "12 h missing")


# ------------------------------------------------------------------- files that are not files
def test_special_and_binary_files_are_refused_before_reading(folder, capsys):
    (folder / "weather.csv").unlink()
    (folder / "weather.csv").symlink_to("/dev/zero")
    refused(folder, capsys, "weather.csv", "not a regular file")
    (folder / "weather.csv").unlink()
    (folder / "weather.csv").write_bytes(b"\x00" * 4096)
    refused(folder, capsys, "weather.csv", "NUL byte")
    with open(folder / "weather.csv", "wb") as f:
        f.truncate(contract.MAX_FILE_BYTES + 1)  # sparse: costs no disk
    refused(folder, capsys, "weather.csv", "MiB")


def test_binary_and_deeply_nested_context_json_are_refused(folder, capsys):
    (folder / "context.json").write_bytes(bytes(range(256)))
    refused(folder, capsys, "context.json")
    (folder / "context.json").write_text('{"crop": "tomato", "x": ' + "[" * 5000 + "]" * 5000
                                         + "}")
    refused(folder, capsys, "context.json", "nested")
    (folder / "context.json").write_text('["tomato"]')
    refused(folder, capsys, "context.json", "JSON object")


# ------------------------------------------------------------------ property-based battery
MUTATIONS = st.one_of(
    st.tuples(st.just("scale"), st.sampled_from(["weather", "actions", "indoor"]),
              st.sampled_from([1e-6, 1e-4, 1e-2, 0.36, 1.8, 10.0, 100.0, 1e4])),
    st.tuples(st.just("shift"), st.sampled_from(["weather", "actions", "indoor"]),
              st.sampled_from([32.0, 273.15, -50.0, 1000.0])),
    st.tuples(st.just("drop_rows"), st.sampled_from(["weather", "actions", "indoor"]),
              st.integers(0, 80), st.integers(1, 150)),
    st.tuples(st.just("nan_rows"), st.sampled_from(["weather", "actions", "indoor"]),
              st.integers(0, 80), st.integers(1, 200)),
    st.tuples(st.just("rename"), st.sampled_from(["weather", "actions", "indoor"]),
              st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=10)),
    st.tuples(st.just("drop_column"), st.sampled_from(["weather", "actions", "indoor"])),
    st.tuples(st.just("cell"), st.sampled_from(["weather", "actions", "indoor"]),
              st.integers(0, 70), st.sampled_from(["abc", "1e999", "-inf", "", "1,5", "NaN",
                                                   "２０", "0x10"])),
    st.tuples(st.just("truncate"), st.sampled_from(FILES), st.floats(0.0, 1.0)),
    st.tuples(st.just("time_format"), st.sampled_from(["%d/%m/%Y %H:%M", "%m/%d/%Y %H:%M",
                                                       "%Y-%m-%d", "%Y%m%dT%H%M%S",
                                                       "%Y-%m-%d %H:%M:%S"])),
    st.tuples(st.just("meta"), st.sampled_from(["crop", "split_time", "unlogged_actions"]),
              st.sampled_from([None, 0, -1.5, "", "banana", [], {}, "2019-12-17T12:00:00Z",
                               "2019-12-16T01:00:00+01:00", "2030-01-01T00:00:00+01:00"])),
)


def _mutate(d: Path, m: tuple, rng: np.random.Generator) -> None:
    """Apply one mutation; one that cannot apply to what earlier ones left (an emptied file,
    a time column already rewritten) leaves the folder as it is."""
    try:
        _apply(d, m, rng)
    except (ValueError, KeyError, TypeError, pd.errors.ParserError, UnicodeDecodeError,
            json.JSONDecodeError):
        pass


def _apply(d: Path, m: tuple, rng: np.random.Generator) -> None:
    kind = m[0]
    if kind in ("truncate",):
        p = d / m[1]
        data = p.read_bytes()
        p.write_bytes(data[:int(len(data) * m[2])])
        return
    if kind == "meta":
        _meta(d, **{m[1]: m[2]})
        return
    if kind == "time_format":
        for name in ("weather", "actions", "indoor"):
            f = _frame(d, name)
            f["time"] = pd.to_datetime(f["time"], format="ISO8601").dt.strftime(m[1])
            _save(d, name, f)
        return
    f = _frame(d, m[1])
    cols = [c for c in f.columns if c not in ("time", "valid")]
    col = cols[int(rng.integers(len(cols)))]
    if kind == "scale":
        f[col] = f[col] * m[2]
    elif kind == "shift":
        f[col] = f[col] + m[2]
    elif kind == "drop_rows":
        f = f.drop(index=f.index[m[2]:m[2] + m[3]])
    elif kind == "nan_rows":
        f.loc[f.index[m[2]:m[2] + m[3]], col] = np.nan
    elif kind == "rename":
        f = f.rename(columns={col: m[2]})
    elif kind == "drop_column":
        f = f.drop(columns=col)
    elif kind == "cell":
        f[col] = f[col].astype(object)
        f.loc[f.index[min(m[2], len(f) - 1)], col] = m[3]
    _save(d, m[1], f)


@settings(max_examples=int(os.environ.get("BATTERY_EXAMPLES", "40")), deadline=None,
          derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(mutations=st.lists(MUTATIONS, min_size=1, max_size=3), seed=st.integers(0, 2**16))
def test_every_mutation_ends_in_a_named_refusal_or_a_valid_diagnosis(exported, capsys,
                                                                      mutations, seed):
    rng = np.random.default_rng(seed)
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp) / "ctx"
        shutil.copytree(exported, d)
        for m in mutations:
            _mutate(d, m, rng)
        before = {p.name: p.read_bytes() for p in d.iterdir()}
        code = main(["data", "validate", str(d)])
        out, err = capsys.readouterr()
        assert code in (0, 2), (mutations, err)
        assert "Traceback" not in err and "internal error" not in err
        if code == 2:
            assert any(n in err for n in (*FILES, str(d))), (mutations, err)
        else:  # what validate passes, diagnose runs on (one effect: seconds)
            out = Path(tmp) / "diagnosis"
            code = main(["diagnose", "--data", str(d), "--effects", "leakage", "--n-jobs", "1",
                         "--out", str(out)])
            err = capsys.readouterr().err
            assert code in (0, 2), (mutations, err)
            if code == 0:
                assert {"diagnosis.json", "gap_map.csv", "candidates.csv"} <= \
                    {p.name for p in out.iterdir()}
            else:
                assert not out.exists() and "Traceback" not in err, (mutations, err)
        assert {p.name: p.read_bytes() for p in d.iterdir()} == before  # inputs untouched
        assert sorted(p.name for p in Path(tmp).iterdir()) in (["ctx"], ["ctx", "diagnosis"])


def test_a_valid_folder_is_diagnosed_and_a_refused_one_leaves_no_output(exported, tmp_path,
                                                                       capsys):
    bad = tmp_path / "bad"
    shutil.copytree(exported, bad)
    f = _frame(bad, "indoor")
    f["co2_air"] = f["co2_air"] / 1e4
    _save(bad, "indoor", f)
    out = tmp_path / "diag"
    assert main(["diagnose", "--data", str(bad), "--effects", "leakage", "--n-jobs", "1",
                 "--out", str(out)]) == 2
    assert "co2_air" in capsys.readouterr().err
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["bad"]


def test_data_error_names_the_location_in_its_fields(folder):
    f = _frame(folder, "indoor")
    f.loc[5, "t_air"] = 999.0
    _save(folder, "indoor", f)
    with pytest.raises(DataError) as info:
        contract.read_context_dir(folder)
    e = info.value
    assert e.file.endswith("indoor.csv") and e.column == "t_air" and e.row == 7
    assert os.path.basename(e.file) in str(e)


# ------------------------------------------------------------ found by a second user round
def test_every_exported_context_of_every_edition_validates(mirror, tmp_path, capsys):
    for cid in ("agc1/AiCU/d001/impute", "agc3-exp1/CVA/d001/impute",
                "agc4/Trigger/d001/impute"):
        d = tmp_path / cid.replace("/", "_")
        assert main(["export-context", "--source", str(mirror), cid, str(d)]) == 0
        capsys.readouterr()
        accepted(d, capsys)


def test_old_mac_line_endings_are_read(folder, capsys):
    for name in ("indoor", "actions", "weather"):
        p = folder / f"{name}.csv"
        p.write_bytes(p.read_bytes().replace(b"\r\n", b"\n").replace(b"\n", b"\r"))
    accepted(folder, capsys)


def test_files_that_are_not_utf8_csv_are_named_for_what_they_are(folder, capsys, tmp_path):
    p = folder / "indoor.csv"
    text = p.read_text()
    p.write_bytes(text.encode("utf-16"))
    refused(folder, capsys, "indoor.csv", "UTF-16")
    p.write_text(text.replace(",", ";").replace(".", ","))
    refused(folder, capsys, "indoor.csv", "semicolons")
    p.unlink()
    p.symlink_to(p)
    refused(folder, capsys, "indoor.csv", "leads nowhere")
    f = tmp_path / "afile"
    f.write_text("x")
    refused(f, capsys, "is a file, not a context directory")


@pytest.mark.parametrize("value,named", [(5, "list of action names"),
                                         ("co2_dos", "list of action names"),
                                         (["co2_dosing"], "did you mean 'co2_dos'")])
def test_unlogged_actions_must_be_a_list_of_known_names(folder, capsys, value, named):
    _meta(folder, unlogged_actions=value)
    refused(folder, capsys, "context.json", "unlogged_actions", named)


def test_an_id_that_is_not_a_text_is_refused(folder, capsys):
    _meta(folder, id={"a": 1})
    refused(folder, capsys, "context.json", "'id'")


def test_blank_and_text_columns_are_named_not_dropped(folder, exported, capsys):
    text = (folder / "actions.csv").read_text().splitlines()
    text[0] = text[0].replace("vent_wind", "")
    (folder / "actions.csv").write_text("\n".join(text) + "\n")
    refused(folder, capsys, "actions.csv", "no column name")
    shutil.copy(exported / "actions.csv", folder / "actions.csv")
    f = _frame(folder, "indoor").assign(comment="ok")
    _save(folder, "indoor", f)
    refused(folder, capsys, "indoor.csv", "unknown column", "'comment'")


def test_weather_must_reach_into_the_last_indoor_hour(folder, capsys):
    _save(folder, "weather", _frame(folder, "weather").iloc[:-12])
    refused(folder, capsys, "weather.csv", "must start by", "too short")


def test_a_missing_indoor_hour_is_named_in_indoor_csv(folder, capsys):
    _save(folder, "indoor", _frame(folder, "indoor").drop(index=20))
    err = refused(folder, capsys, "indoor.csv", "2 h between")
    assert "shift" not in err


def test_line_numbers_count_the_rows_a_repair_dropped(folder, capsys):
    f = _frame(folder, "indoor")
    f = pd.concat([f.iloc[:1], f]).reset_index(drop=True)  # an exact duplicate of line 2
    f.loc[40, "t_air"] = 99.0  # file line 42
    _save(folder, "indoor", f)
    err = refused(folder, capsys, "indoor.csv", "row 42:")
    assert "°F" not in err  # one glitch is not a unit


def test_rh_as_a_fraction_with_one_row_left_in_percent(folder, capsys):
    f = _frame(folder, "indoor")
    f.loc[1:, "rh_air"] = f.loc[1:, "rh_air"] / 100
    _save(folder, "indoor", f)
    refused(folder, capsys, "indoor.csv", "rh_air", "median", "fraction")


def test_long_wave_radiation_out_of_range_or_flipped(folder, capsys):
    f = _frame(folder, "weather")
    _save(folder, "weather", f.assign(pyrgeo=-500.0))
    refused(folder, capsys, "weather.csv", "pyrgeo", "-250..100")
    _save(folder, "weather", f.assign(pyrgeo=(-f["pyrgeo"]).clip(upper=90.0)))
    refused(folder, capsys, "weather.csv", "pyrgeo", "sign")


def test_a_radiation_offset_on_one_day_only_is_refused(folder, capsys):
    f = _frame(folder, "weather")
    day2 = pd.to_datetime(f["time"], utc=True).dt.tz_convert("Europe/Amsterdam").dt.day == 17
    f.loc[day2, "radiation"] = f.loc[day2, "radiation"] + 40
    _save(folder, "weather", f)
    refused(folder, capsys, "weather.csv", "radiation", "without night")


def test_ctrl_c_inside_the_solver_interrupts_the_diagnosis(exported, tmp_path):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "diag"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    p = subprocess.Popen([sys.executable, "-m", "glaudit", "diagnose", "--data", str(exported),
                          "--effects", "leakage,vent_discharge", "--n-jobs", "1", "--out",
                          str(out)], stderr=subprocess.PIPE, text=True, env=env)
    time.sleep(6)  # well into the replays
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err[-2000:]
    assert "glaudit: interrupted" in err
    assert not out.exists() and sorted(x.name for x in tmp_path.iterdir()) == []


def test_harmless_forms_are_read(folder, capsys):
    """ISO 8601's lower-case t, a trailing comma on every line, a null id."""
    for name in ("weather", "actions", "indoor"):
        p = folder / f"{name}.csv"
        lines = p.read_text().replace("T", "t").splitlines()
        p.write_text("\n".join(x + "," for x in lines) + "\n")
    _meta(folder, id=None)
    accepted(folder, capsys)
    assert contract.read_context_dir(folder).id.startswith("dir/")


def test_an_error_raised_while_an_interrupt_is_pending_is_the_interrupt(capsys):
    """CasADi can turn Ctrl-C into another exception (``SystemError: ... returned a result with
    an exception set``); with the interrupt requested, the command ends as interrupted (130),
    not as an internal error."""
    from types import SimpleNamespace

    from glaudit import cli, interrupt

    def solver_swallowed_it(_):
        interrupt.requested.set()
        raise SystemError("<function DM.__array__> returned a result with an exception set")

    try:
        assert cli._main(SimpleNamespace(verbose=False, func=solver_swallowed_it)) == 130
        assert "glaudit: interrupted" in capsys.readouterr().err
    finally:
        interrupt.requested.clear()

    def ours(_):
        raise SystemError("a failure of ours")

    assert cli._main(SimpleNamespace(verbose=False, func=ours)) == 1
    assert "internal error" in capsys.readouterr().err
