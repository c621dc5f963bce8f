"""Bad input: small crafted files, each must fail with the file and the problem named."""
import json
import shutil

import pandas as pd
import pytest

from glaudit.data import contract, csvio
from glaudit.errors import DataError, MissingFileError

HEADER = "time,t_air,rh_air,co2_air\n"


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def _read(p, **kw):
    df = csvio.read_csv_checked(p, required=["time", "t_air"], text_columns=["time"], **kw)
    t = csvio.text_to_time(df["time"], p, "time")
    return csvio.finish_time_index(df, t, p)


def test_empty_file(tmp_path):
    p = _write(tmp_path, "indoor.csv", "")
    with pytest.raises(DataError, match=r"indoor\.csv: file is empty"):
        _read(p)


def test_header_only(tmp_path):
    with pytest.raises(DataError, match="no data rows"):
        _read(_write(tmp_path, "indoor.csv", HEADER))


def test_truncated_file(tmp_path):
    p = _write(tmp_path, "indoor.csv", HEADER + "2020-01-01T00:00,20,70,400\n2020-01-01T00:05,2")
    with pytest.raises(DataError, match=r"indoor\.csv: line 3 has 2 fields but the header has 4 "
                                        r"\(truncated"):
        _read(p)


def test_missing_column(tmp_path):
    p = _write(tmp_path, "indoor.csv", "time,rh_air\n2020-01-01T00:00,70\n")
    with pytest.raises(DataError, match=r"column 't_air'.*missing required column"):
        _read(p)


def test_non_numeric_junk_names_column_line_and_value(tmp_path):
    p = _write(tmp_path, "indoor.csv", HEADER + "2020-01-01T00:00,20,70,400\n"
                                                "2020-01-01T00:05,21,n/a?,400\n")
    with pytest.raises(DataError, match=r"column 'rh_air': row 3: non-numeric.*'n/a\?'"):
        _read(p)


def test_unparseable_timestamp(tmp_path):
    p = _write(tmp_path, "indoor.csv", HEADER + "yesterday,20,70,400\n")
    with pytest.raises(DataError, match=r"column 'time': row 2: unparseable timestamp"):
        _read(p)


def test_duplicated_timestamps(tmp_path):
    conflicting = HEADER + "2020-01-01T00:00,20,70,400\n2020-01-01T00:00,21,70,400\n"
    with pytest.raises(DataError, match="duplicated timestamp .* different values"):
        _read(_write(tmp_path, "a.csv", conflicting))
    exact = HEADER + "2020-01-01T00:00,20,70,400\n2020-01-01T00:00,20,70,400\n" \
                     "2020-01-01T00:05,20,70,400\n"
    df = _read(_write(tmp_path, "b.csv", exact))
    assert len(df) == 2 and df.attrs["repairs"]["exact_duplicate_rows_dropped"] == 1


def test_out_of_order_timestamps(tmp_path):
    p = _write(tmp_path, "indoor.csv", HEADER + "2020-01-01T00:10,20,70,400\n"
                                                "2020-01-01T00:05,20,70,400\n")
    with pytest.raises(DataError, match=r"row 3: timestamps out of order"):
        _read(p)


def test_excel_serial_junk(tmp_path):
    p = _write(tmp_path, "GreenhouseClimate.csv", "%time,Tair\n43815.0,20\n12,20\n")
    df = csvio.read_csv_checked(p, required=["%time"])
    with pytest.raises(DataError, match=r"'%time': row 3: missing or impossible Excel serial"):
        csvio.excel_serial_to_time(df["%time"], p, "%time")


def test_all_nan_stretches_are_counted():
    mask = pd.Series([False, True, True, False, True])
    assert csvio.nan_stretches(mask) == [(1, 2), (4, 1)]


def test_missing_file(tmp_path):
    with pytest.raises(MissingFileError, match="file not found"):
        _read(tmp_path / "nope.csv")


# ------------------------------------------------------------------ contract directories
def _context_dir(tmp_path):
    d = tmp_path / "ctx"
    d.mkdir()
    times = pd.date_range("2020-01-01", periods=6, freq="1h", tz="UTC+01:00")
    wx = pd.date_range("2020-01-01", periods=6 * 12, freq="5min", tz="UTC+01:00")
    pd.DataFrame({"time": [t.isoformat() for t in wx], "radiation": 0.0, "t_out": 5.0,
                  "rh_out": 80.0}).to_csv(d / "weather.csv", index=False)
    pd.DataFrame({"time": [t.isoformat() for t in times], "vent_lee": 10.0,
                  "t_pipe": 40.0}).to_csv(d / "actions.csv", index=False)
    pd.DataFrame({"time": [t.isoformat() for t in times], "t_air": 20.0, "rh_air": 70.0,
                  "co2_air": [400, None, None, 420, 430, 440]}).to_csv(d / "indoor.csv", index=False)
    (d / "context.json").write_text(json.dumps({"crop": "tomato", "location": "test"}))
    return d


def test_context_dir_reads_and_counts_gaps(tmp_path):
    ctx = contract.read_context_dir(_context_dir(tmp_path))
    assert ctx.crop == "tomato" and len(ctx.actions) == 6
    assert ctx.actions["valid"].sum() == 4  # two rows lack CO2
    assert ctx.meta["repairs"]["indoor"]["all_nan_rows"] == 0


def test_context_dir_with_a_missing_file(tmp_path):
    d = _context_dir(tmp_path)
    (d / "actions.csv").unlink()
    with pytest.raises(DataError, match=r"actions\.csv: missing"):
        contract.read_context_dir(d)


def test_context_dir_with_shifted_timestamps(tmp_path):
    d = _context_dir(tmp_path)
    a = pd.read_csv(d / "actions.csv")
    a["time"] = [(pd.Timestamp(t) + pd.Timedelta("30min")).isoformat() for t in a["time"]]
    a.to_csv(d / "actions.csv", index=False)
    with pytest.raises(DataError, match=r"actions\.csv: column 'time': timestamps do not match "
                                        r"indoor\.csv from row 2 on \(shift 0 days 00:30:00\)"):
        contract.read_context_dir(d)


def test_context_dir_weather_too_short(tmp_path):
    d = _context_dir(tmp_path)
    w = pd.read_csv(d / "weather.csv").iloc[:20]
    w.to_csv(d / "weather.csv", index=False)
    with pytest.raises(DataError, match=r"weather\.csv.*shifted or too short"):
        contract.read_context_dir(d)


def test_context_dir_bad_json_and_missing_crop(tmp_path):
    d = _context_dir(tmp_path)
    (d / "context.json").write_text("{crop: tomato")
    with pytest.raises(DataError, match=r"context\.json: invalid JSON"):
        contract.read_context_dir(d)
    (d / "context.json").write_text("{}")
    with pytest.raises(DataError, match="needs a 'crop'"):
        contract.read_context_dir(d)


def test_reading_changes_no_input_file(tmp_path):
    d = _context_dir(tmp_path)
    before = {p.name: p.read_bytes() for p in d.iterdir()}
    contract.read_context_dir(d)
    assert {p.name: p.read_bytes() for p in d.iterdir()} == before
