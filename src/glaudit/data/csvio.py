"""Strict CSV reading: every problem is a :class:`DataError` naming file, column, row, value.

Row numbers in messages are 1-based *line* numbers of the file (the header is line 1), so they
can be looked up in an editor. Repairs that are made on purpose (screening impossible values,
dropping exact duplicate rows, snapping minute-truncated clocks to the 5-min grid) are counted
in ``frame.attrs["repairs"]``; nothing else is changed silently.
"""
from __future__ import annotations

import csv
import difflib
import io
import re
from collections.abc import Iterable, Mapping
from datetime import timedelta, timezone
from pathlib import Path

import numpy as np
import pandas as pd

from glaudit.errors import DataError, MissingFileError

#: Origin of Excel serial days (Lotus 1-2-3 leap-year bug compensated).
EXCEL_EPOCH = pd.Timestamp("1899-12-30")
#: Clock assumed for AGC1/AGC2 Excel serials: a fixed UTC+01:00 (Dutch winter time all year).
#: The logged 5-min grids run continuously through the DST changes (no missing or repeated
#: hour), so the loggers did not follow summer time; the exact offset is an assumption.
AGC_FIXED_CLOCK = timezone(timedelta(hours=1), "UTC+01:00")
#: Time zone of the Koidra-processed AGC3 text timestamps and of AGC4 (local Dutch time).
DUTCH_TZ = "Europe/Amsterdam"
NA_STRINGS = ["NaN", "nan", "NAN", "", "NA", "null"]


def read_text(path: Path, *, max_bytes: int | None = None) -> str:
    """File text without BOM. Errors: a missing file, one that is not a regular file (a
    folder, device or pipe, also behind a link), one larger than ``max_bytes`` (refused before
    it is read), an empty one, and one that is not text (a NUL byte, or not UTF-8)."""
    path = Path(path)
    if not path.exists():
        if path.is_symlink():
            raise DataError(path, "is a link that leads nowhere (its target is missing, or it "
                                  "points to itself)")
        raise MissingFileError(path, "file not found")
    if not path.is_file():
        raise DataError(path, "is not a regular file (a folder, device or pipe); give the "
                              "path of a text file")
    size = path.stat().st_size
    if max_bytes is not None and size > max_bytes:
        raise DataError(path, f"is {size / 2**20:.1f} MiB, larger than the {max_bytes / 2**20:g}"
                              " MiB a file of this kind may be; is it the right file?")
    with open(path, "rb") as f:
        data = f.read() if max_bytes is None else f.read(max_bytes + 1)
    if max_bytes is not None and len(data) > max_bytes:
        raise DataError(path, f"holds more than the {max_bytes / 2**20:g} MiB a file of this "
                              "kind may be; is it the right file?")
    if not data.strip():
        raise DataError(path, "file is empty")
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise DataError(path, "is UTF-16 text; save it as UTF-8")
    nul = data.find(b"\x00")
    if nul >= 0:
        raise DataError(path, f"is not a text file (a NUL byte at byte {nul})")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataError(path, f"not UTF-8/ASCII text at byte {exc.start}") from exc
    if "\r" in text and "\n" not in text:  # old Mac line endings: bare CR
        text = text.replace("\r", "\n")
    return text


def raw_header(text: str, sep: str = ",") -> list[str]:
    """The column names of a CSV text's first line as written (stripped), before any reader
    renames a duplicate."""
    first = next(csv.reader(io.StringIO(text.split("\n", 1)[0]), delimiter=sep), [])
    return [c.strip() for c in first]


def check_separator(text: str, path: Path, sep: str = ",") -> None:
    """Refuse a comma file whose header is separated by semicolons (a European spreadsheet's
    CSV, with decimal commas)."""
    first = text.split("\n", 1)[0]
    if sep == "," and sep not in first and ";" in first:
        raise DataError(path, "fields are separated by semicolons; write commas between fields "
                              "and decimal points (not commas) in numbers")


def check_header(text: str, path: Path, sep: str = ",") -> list[str]:
    """The raw header, refusing a column name written twice (naming it and both positions)."""
    names = raw_header(text, sep)
    seen: dict[str, int] = {}
    for k, name in enumerate(names, start=1):
        if name and name in seen:
            raise DataError(path, f"column name written twice in the header (fields {seen[name]}"
                                  f" and {k}); keep one", column=name)
        seen[name] = k
    return names


def unknown_columns(found: Iterable[str], known: Iterable[str], path: Path) -> None:
    """Refuse a column the contract does not know, naming the nearest known one."""
    known = list(known)
    for name in found:
        if name in known:
            continue
        near = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
        hint = f"; did you mean {near[0]!r}?" if near else f"; known columns: {', '.join(known)}"
        raise DataError(path, f"unknown column{hint}", column=name)


def _check_field_counts(text: str, path: Path, sep: str) -> None:
    lines = text.splitlines()
    n = lines[0].count(sep) + 1
    if '"' in text:  # quoted fields may hold separators: count properly
        counts = [len(r) for r in csv.reader(io.StringIO(text), delimiter=sep)]
    else:
        counts = [ln.count(sep) + 1 if ln.strip() else 0 for ln in lines]
    for i, k in enumerate(counts[1:], start=2):
        if k and k != n:
            kind = "truncated or malformed line" if k < n else "malformed line"
            raise DataError(path, f"line {i} has {k} fields but the header has {n} ({kind})")


def read_csv_checked(path: str | Path, *, required: Iterable[str] = (),
                     numeric: Iterable[str] | None = None, text_columns: Iterable[str] = (),
                     rename: Mapping[str, str] | None = None, sep: str = ",",
                     check_fields: bool = True, all_text: bool = False,
                     max_bytes: int | None = None, text: str | None = None) -> pd.DataFrame:
    """Read a CSV as strings, then convert numeric columns strictly.

    ``required`` names (after stripping header spaces, before ``rename``) must be present; a
    name written twice in the header is refused. ``numeric``: columns to convert (default:
    every column not in ``text_columns``); a cell that is neither a number nor a missing-value
    marker raises, naming the column, line and value. ``max_bytes``: see :func:`read_text`;
    ``text``: the file's text when the caller has read it already (it is not read again).
    """
    path = Path(path)
    if text is None:
        text = read_text(path, max_bytes=max_bytes)
    check_separator(text, path, sep)
    check_header(text, path, sep)
    if check_fields:
        _check_field_counts(text, path, sep)
    try:
        df = pd.read_csv(io.StringIO(text), sep=sep, skipinitialspace=True,
                         na_values=NA_STRINGS, keep_default_na=True,
                         dtype=str if all_text else None)
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise DataError(path, f"cannot be parsed as CSV: {exc}") from exc
    df.columns = [str(c).strip() for c in df.columns]
    df = df.loc[:, [c for c in df.columns if c and not c.startswith("Unnamed:")]]
    if df.columns.duplicated().any():
        dup = df.columns[df.columns.duplicated()][0]
        raise DataError(path, "duplicated column name", column=dup)
    missing = [c for c in required if c not in df.columns]
    if missing:
        raise DataError(path, f"missing required column(s) {missing}; found {list(df.columns)}",
                        column=missing[0])
    if len(df) == 0:
        raise DataError(path, "has a header but no data rows")
    text_columns = set(text_columns)
    for c in text_columns & set(df.columns):
        df[c] = df[c].astype("string")
    cols = list(numeric) if numeric is not None else [c for c in df.columns
                                                       if c not in text_columns]
    for c in cols:
        if c not in df.columns:
            continue
        if pd.api.types.is_numeric_dtype(df[c]):  # the C parser already read numbers only
            df[c] = df[c].astype("float64")
            continue
        raw = df[c].astype("string").str.strip()
        num = pd.to_numeric(raw, errors="coerce")
        bad = raw.notna() & num.isna()
        if bad.any():
            i = int(np.flatnonzero(bad.to_numpy())[0])
            raise DataError(path, f"non-numeric value in a numeric column "
                                  f"({int(bad.sum())} such cells)", column=c, row=i + 2,
                            value=df[c].iloc[i])
        df[c] = num.astype("float64")
    if rename:
        df = df.rename(columns=dict(rename))
    df.attrs["source"] = str(path)
    df.attrs["repairs"] = {}
    return df


def excel_serial_to_time(values: pd.Series, path: Path, column: str) -> pd.Series:
    """Excel serial days → tz-aware timestamps on :data:`AGC_FIXED_CLOCK`, rounded to minutes."""
    v = pd.to_numeric(values, errors="coerce")
    bad = v.isna() | (v < 20000) | (v > 80000)
    if bad.any():
        i = int(np.flatnonzero(bad.to_numpy())[0])
        raise DataError(path, "missing or impossible Excel serial day", column=column,
                        row=i + 2, value=values.iloc[i])
    t = EXCEL_EPOCH + pd.to_timedelta(v.to_numpy(), unit="D")
    return pd.Series(pd.DatetimeIndex(t).round("min").tz_localize(AGC_FIXED_CLOCK),
                     index=values.index)


#: A clock time followed by a UTC offset in any ISO 8601 form: ``Z``, ``±hh:mm``, ``±hhmm``,
#: ``±hh``.
_OFFSET = re.compile(r"^(?P<body>.*\d\d:\d\d(?::\d\d(?:[.,]\d+)?)?)\s*"
                     r"(?P<offset>[Zz]|[+-]\d\d(?::?\d\d)?)$")


def _offset_form(text: str | None) -> str | None:
    """``text`` with its UTC offset written ``±hh:mm`` (``None`` when it has none)."""
    if text is None or pd.isna(text):
        return None
    m = _OFFSET.match(text)
    if not m:
        return None
    off = m["offset"]
    if off in ("Z", "z"):
        off = "+00:00"
    elif len(off) == 3:
        off = off + ":00"
    elif ":" not in off:
        off = off[:3] + ":" + off[3:]
    return m["body"].replace(",", ".") + off


def text_to_time(values: pd.Series, path: Path, column: str, *, fmt: str | None = None,
                 tz: str = DUTCH_TZ) -> pd.Series:
    """Text timestamps → tz-aware. Strings with a UTC offset (``Z``, ``±hh:mm``, ``±hhmm`` or
    ``±hh``) are converted; naive ones are localized to ``tz`` (``"UTC"`` for naive UTC
    files)."""
    s = values.astype("string").str.strip()
    s = s.str.replace(r"^(\d{4}-\d{2}-\d{2})t", r"\1T", regex=True)  # ISO's lower-case t
    normalised = s.map(_offset_form, na_action="ignore")
    has_offset = normalised.notna() & s.notna()
    s = s.where(~has_offset, normalised.astype("string"))
    if has_offset.any() and not has_offset[s.notna()].all():
        i = int(np.flatnonzero((~has_offset & s.notna()).to_numpy())[0])
        j = int(np.flatnonzero(has_offset.to_numpy())[0])
        raise DataError(path, f"mixed timestamps: some carry a UTC offset (row {j + 2}: "
                              f"{s.iloc[j]!r}) and some do not; use one convention", column=column,
                        row=i + 2, value=values.iloc[i])
    if has_offset.any():
        t = pd.to_datetime(s, format=fmt, errors="coerce", utc=True)
        t = t.dt.tz_convert(tz if tz != "UTC" else DUTCH_TZ)
    else:
        try:
            t = pd.to_datetime(s, format=fmt, errors="coerce")
        except (ValueError, TypeError):  # e.g. a form pandas reads as tz-aware in some rows
            t = pd.Series(pd.NaT, index=s.index)
        if getattr(t.dt, "tz", None) is not None:
            t = t.dt.tz_convert(tz if tz != "UTC" else DUTCH_TZ)
        elif t.notna().all():
            try:
                t = t.dt.tz_localize(tz, ambiguous="raise", nonexistent="raise")
            except Exception as exc:  # ambiguous or non-existent local times
                raise DataError(path, f"local times cannot be localized to {tz}: {exc}",
                                column=column) from exc
    if t.isna().any():
        i = int(np.flatnonzero(t.isna().to_numpy())[0])
        raise DataError(path, "unparseable timestamp", column=column, row=i + 2,
                        value=values.iloc[i])
    return t


def finish_time_index(df: pd.DataFrame, time: pd.Series, path: Path, *, column: str = "time",
                      snap: str | None = None, drop_exact_duplicates: bool = True,
                      drop_all_nan: bool = True) -> pd.DataFrame:
    """Attach ``time``, validate order and uniqueness, count repairs.

    * ``snap``: round to this grid (e.g. ``"5min"`` for minute-truncated AGC3 clocks); counted.
    * out-of-order timestamps are an error naming the line;
    * duplicated timestamps whose rows are identical are dropped (counted); differing ones are
      an error;
    * rows whose every value column is NaN are dropped (counted), since they carry no data.
    """
    repairs = dict(df.attrs.get("repairs", {}))
    source = df.attrs.get("source", str(path))
    df = df.drop(columns=[c for c in (column,) if c in df.columns])
    if snap:
        snapped = time.dt.round(snap)
        moved = int((snapped != time).sum())
        if moved:
            repairs[f"timestamps_snapped_to_{snap}"] = moved
        time = snapped
    df.insert(0, "time", time.to_numpy())
    df["time"] = time.to_numpy()
    lines = pd.Series(np.asarray(df.attrs.get("lines", np.arange(len(df)) + 2)), index=df.index)
    t = df["time"]
    back = t.diff() < pd.Timedelta(0)
    if back.any():
        i = int(np.flatnonzero(back.to_numpy())[0])
        raise DataError(path, f"timestamps out of order ({int(back.sum())} backward steps): "
                              f"{t.iloc[i]} follows {t.iloc[i - 1]}", column=column,
                        row=int(lines.iloc[i]))
    dup = t.duplicated(keep=False)
    if dup.any():
        exact = df.duplicated(keep="first")
        conflicting = t.duplicated(keep="first") & ~exact
        if conflicting.any() or not drop_exact_duplicates:
            i = int(np.flatnonzero((conflicting if conflicting.any() else dup).to_numpy())[0])
            raise DataError(path, f"duplicated timestamp {t.iloc[i]} with different values",
                            column=column, row=int(lines.iloc[i]))
        repairs["exact_duplicate_rows_dropped"] = int(exact.sum())
        df, lines = df.loc[~exact], lines.loc[~exact]
    values = df.drop(columns="time")
    if drop_all_nan and values.shape[1]:
        empty = values.isna().all(axis=1)
        if empty.any():
            repairs["all_nan_rows_dropped"] = int(empty.sum())
            df, lines = df.loc[~empty], lines.loc[~empty]
    df = df.reset_index(drop=True)
    df.attrs["source"] = source
    df.attrs["repairs"] = repairs
    df.attrs["lines"] = lines.to_numpy()
    return df


def line_of(df: pd.DataFrame, i: int) -> int:
    """The file line of row ``i`` of a frame read here (the header is line 1), counting rows a
    repair dropped."""
    lines = df.attrs.get("lines")
    return int(lines[i]) if lines is not None and i < len(lines) else i + 2


def screen_range(df: pd.DataFrame, limits: Mapping[str, tuple[float, float]]) -> pd.DataFrame:
    """Set physically impossible values to NaN (counted per column in ``attrs['repairs']``)."""
    repairs = dict(df.attrs.get("repairs", {}))
    for col, (lo, hi) in limits.items():
        if col in df.columns:
            bad = (df[col] < lo) | (df[col] > hi)
            if bad.any():
                repairs[f"{col}_outside_{lo:g}_{hi:g}_set_nan"] = int(bad.sum())
                df.loc[bad, col] = np.nan
    df.attrs["repairs"] = repairs
    return df


def nan_stretches(mask: pd.Series | np.ndarray) -> list[tuple[int, int]]:
    """(start, length) of each run of True in a boolean mask."""
    m = np.asarray(mask, dtype=bool)
    if not m.any():
        return []
    d = np.diff(np.concatenate([[0], m.astype(int), [0]]))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    return [(int(s), int(e - s)) for s, e in zip(starts, ends)]

