"""Reading and validating the CSV tables every command shares, and JSON output.

Every check raises :class:`analysis.errors.InputError` with a message that names
the file, column or row and says what is allowed; nothing is dropped silently.
Rows are named by their ``run_id`` when the table has one, else by their
1-based data-row number.
"""
from __future__ import annotations

import csv
import io
import json
import math
import re
import sys
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import pandas as pd

from analysis.errors import InputError
from analysis.paths import FACTORS_CSV

CODED_LEVELS: tuple[float, ...] = (-1.0, 0.0, 1.0)
# A factor symbol: one capital letter, optionally followed by digits (A, E, X1).
SYMBOL_RE = re.compile(r"^[A-Z][0-9]*$")


def read_utf8(path: Path) -> str:
    """The text of ``path``; ``InputError`` naming the file and the first bad byte if it is not UTF-8."""
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"{path}: not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at offset {exc.start}); "
            "save the table as a UTF-8 CSV file"
        ) from None


def read_table(path: str | Path) -> pd.DataFrame:
    """Read a CSV table, rejecting a missing file, text that is not UTF-8, an empty table and
    repeated column names.

    Parameters
    ----------
    path
        The CSV file; the first line is the header.

    Returns
    -------
    pandas.DataFrame
        All columns as read by pandas (no type coercion beyond pandas' own).
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    text = read_utf8(path)
    header = next(csv.reader(io.StringIO(text, newline="")), None)
    if not header:
        raise InputError(f"{path}: empty file, expected a header line")
    seen: set[str] = set()
    for name in (h.strip() for h in header):
        if name == "":
            raise InputError(f"{path}: a column has an empty name in the header")
        if name in seen:
            raise InputError(f"{path}: column '{name}' appears more than once; each column must be unique")
        seen.add(name)
    try:
        df = pd.read_csv(path, skipinitialspace=True, encoding="utf-8")
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a readable CSV table ({str(exc).splitlines()[0]})") from None
    df.columns = [str(c).strip() for c in df.columns]
    if df.empty:
        raise InputError(f"{path}: the table has a header but no rows")
    df.attrs["source"] = str(path)
    return df


def _source(df: pd.DataFrame) -> str:
    return df.attrs.get("source", "table")


def row_label(df: pd.DataFrame, position: int) -> str:
    """Name the row at ``position`` (0-based) for messages: its run_id, else its 1-based number."""
    if "run_id" in df.columns:
        return f"row {position + 1} (run_id {df['run_id'].iloc[position]})"
    return f"row {position + 1}"


def require_columns(df: pd.DataFrame, columns: Iterable[str], what: str = "column") -> None:
    """Raise if any of ``columns`` is missing, listing the columns the table does have."""
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise InputError(
            f"{_source(df)}: missing {what} {', '.join(repr(m) for m in missing)}; "
            f"the table has {', '.join(df.columns)}"
        )


def numeric_column(df: pd.DataFrame, column: str) -> np.ndarray:
    """The column as float64; a blank, non-numeric or infinite cell raises, naming its row.

    Parameters
    ----------
    df
        The table.
    column
        Column name; must exist.

    Returns
    -------
    numpy.ndarray
        One float per row, in table order.
    """
    require_columns(df, [column])
    raw = df[column]
    values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        shown = raw.iloc[i]
        shown = "blank" if pd.isna(shown) else repr(str(shown))
        raise InputError(
            f"{_source(df)}: column '{column}', {row_label(df, i)}: value {shown} is not a finite number"
        )
    return values


def coded_column(df: pd.DataFrame, column: str) -> np.ndarray:
    """A coded factor column: numeric and every value −1, 0 or +1 (else raise naming the row)."""
    values = numeric_column(df, column)
    bad = ~np.isin(values, CODED_LEVELS)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(
            f"{_source(df)}: coded column '{column}', {row_label(df, i)}: value {values[i]:g} "
            "is not a coded level; allowed are -1, 0 and +1"
        )
    return values


def parse_list(text: str | None, option: str) -> list[str]:
    """Split a comma-separated option value; rejects empty items and repeats."""
    if text is None:
        return []
    items = [t.strip() for t in text.split(",")] if text.strip() else []
    if any(t == "" for t in items):
        raise InputError(f"{option}: empty item in {text!r}; give a comma-separated list such as E,F,G")
    dup = sorted({t for t in items if items.count(t) > 1})
    if dup:
        raise InputError(f"{option}: {', '.join(dup)} given more than once")
    return items


def parse_floats(text: str, option: str, n: int | None = None) -> list[float]:
    """Comma-separated numbers for an option; ``n`` (if given) is the required count."""
    items = parse_list(text, option)
    try:
        values = [float(t) for t in items]
    except ValueError:
        raise InputError(f"{option}: {text!r} is not a comma-separated list of numbers") from None
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{option}: {text!r} contains a non-finite number")
    if n is not None and len(values) != n:
        raise InputError(f"{option}: expected {n} numbers (one per factor), got {len(values)}")
    return values


def parse_assignments(text: str, option: str) -> dict[str, float]:
    """Parse ``E=0.26,F=0.38`` into ``{'E': 0.26, 'F': 0.38}``."""
    out: dict[str, float] = {}
    for item in parse_list(text, option):
        key, sep, value = item.partition("=")
        try:
            if not sep or not key.strip():
                raise ValueError
            out[key.strip()] = float(value)
        except ValueError:
            raise InputError(f"{option}: {item!r} is not SYMBOL=NUMBER (e.g. E=0.26)") from None
    return out


def parse_settings(items: Iterable[str], option: str) -> dict[str, Any]:
    """Parse ``KEY=VALUE`` items (e.g. ``max_time_s=20``): a JSON number as a number, any other value as its text.

    Which keys and values are allowed is for the caller to check (e.g.
    :class:`analysis.study.config.RunOptions`), so a value that is not a number stays text
    for its message.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"{option}: {item!r} is not KEY=VALUE (e.g. max_time_s=20)")
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = text
        out[key.strip()] = value if isinstance(value, (int, float)) and not isinstance(value, bool) else text
    return out


def read_factors(path: str | Path = FACTORS_CSV) -> pd.DataFrame:
    """The factors table (``doe_tables/factors.csv``), validated.

    Parameters
    ----------
    path
        CSV with columns ``symbol`` (A…H), ``name`` (parameter name as in
        ``params.json``, e.g. ``mu_s_qq``), ``unit`` (``-`` if dimensionless),
        ``low`` and ``high`` (actual units, low < high) and ``pair`` (the
        material or contact pair it belongs to).

    Returns
    -------
    pandas.DataFrame
        Indexed by ``symbol``, with float ``low``, ``high``, ``centre`` and
        ``half_range`` (actual units) added.
    """
    df = read_table(path)
    require_columns(df, ["symbol", "name", "unit", "low", "high", "pair"])
    for col in ("symbol", "name"):
        dup = df[col][df[col].duplicated()]
        if len(dup):
            raise InputError(f"{path}: column '{col}': {dup.iloc[0]!r} appears more than once")
    for i, sym in enumerate(df["symbol"].astype(str)):
        if not SYMBOL_RE.match(sym):
            raise InputError(f"{path}: column 'symbol', row {i + 1}: {sym!r} is not a symbol like A or X1")
    low, high = numeric_column(df, "low"), numeric_column(df, "high")
    if np.any(low >= high):
        i = int(np.flatnonzero(low >= high)[0])
        raise InputError(f"{path}: row {i + 1} ({df['symbol'].iloc[i]}): low must be below high")
    out = df.assign(symbol=df["symbol"].astype(str), low=low, high=high).set_index("symbol")
    out["centre"] = (out["low"] + out["high"]) / 2
    out["half_range"] = (out["high"] - out["low"]) / 2
    return out


def jsonable(obj: Any) -> Any:
    """Turn numpy scalars/arrays and NaN/inf into plain JSON values (NaN, inf -> null)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [jsonable(v) for v in obj.tolist()]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def print_json(obj: Any) -> None:
    """Write ``obj`` as indented JSON on stdout."""
    json.dump(jsonable(obj), sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")
