"""Measured data: load and validate ``doe_tables/measured.csv`` (or a user's file).

The file is tidy: one row per measurement (a mean over repeats). It holds every
measurement of the paper and takes a user's own lab series of the same quantity
at several conditions (e.g. the repose angle at several chassis diameters or
moistures): one row per condition, the condition in its column.

Columns (``-`` is the unit of a dimensionless number; empty cells mean unknown
or not applicable):

Required
    ``measurement_id`` (text)
        Unique name of the row; serves as the ``condition_id`` of a series.
    ``quantity`` (text)
        What was measured, snake_case. The paper's quantities and their
        required units: ``repose_angle`` [deg], ``static_friction`` [-],
        ``rolling_friction`` [-], ``restitution`` [-], ``grain_length``,
        ``grain_width``, ``grain_thickness`` [mm], ``sphericity`` [-],
        ``density`` [kg/m3], ``thousand_kernel_weight`` [g],
        ``moisture_content`` [%], ``youngs_modulus`` [MPa],
        ``outlet_diameter``, ``chassis_diameter``, ``outlet_height`` [mm].
        Other quantities are accepted with any non-empty unit.
    ``test`` (text)
        The bench test or instrument: ``repose_test``,
        ``inclined_plane_sliding`` (mu = tan beta), ``inclined_plane_rolling``,
        ``drop_test`` (e = sqrt(h/H)), ``micrometer``, ``weighing``,
        ``derived``, ``reported`` (value given without its method),
        ``apparatus`` (a dimension of the set-up), or any other name.
    ``pair`` (text, may be empty)
        Material (``quinoa``, ``PLA``) or contact pair (``quinoa-quinoa``,
        ``quinoa-PLA``); empty for apparatus dimensions.
    ``value`` (number)
        The measured value (mean over repeats), in ``unit``.
    ``unit`` (text)
        Unit of ``value``, ``spread``, ``value_min`` and ``value_max``.
    ``spread`` (number >= 0, may be empty)
        Standard deviation of the repeats, if known.
    ``n_repeats`` (integer >= 1, may be empty)
        Number of repeats averaged into ``value``, if known.
    ``source`` (text)
        Where the number comes from (paper section, table, lab notebook).

Optional
    ``value_min``, ``value_max`` (number, may be empty)
        Reported range, when the source gives a range instead of a spread
        (``value`` is then its midpoint).
    ``note`` (text)
        Anything a reader needs: formula, printing errors, what is unknown.

Conditions (optional, numbers unless stated; empty where not applicable)
    ``method`` (text)
        Variant of the test, e.g. ``injection`` (fixed-funnel) repose angle.
    ``chassis_diameter_mm`` [mm]
        Diameter of the chassis the heap forms on (R in Eq. 1).
    ``outlet_diameter_mm`` [mm]
        Inner diameter of the funnel's lower opening.
    ``outlet_height_mm`` [mm]
        Distance from the funnel's lower opening to the chassis.
    ``drop_height_mm`` [mm]
        Fall height H of the drop test.
    ``moisture_pct`` [%]
        Moisture (water content) of the grain batch tested.
    ``cond_<name>`` (number or text)
        Any further condition of a user's series, e.g. ``cond_fill_mass_g``;
        put the unit in the name.
"""
from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.errors import InputError
from analysis.paths import MEASURED_CSV
from analysis.tables import read_utf8

REQUIRED_COLUMNS: tuple[str, ...] = (
    "measurement_id", "quantity", "test", "pair", "value", "unit", "spread", "n_repeats", "source",
)
OPTIONAL_COLUMNS: tuple[str, ...] = ("value_min", "value_max", "note")
NUMERIC_CONDITIONS: tuple[str, ...] = (
    "chassis_diameter_mm", "outlet_diameter_mm", "outlet_height_mm", "drop_height_mm", "moisture_pct",
)
TEXT_CONDITIONS: tuple[str, ...] = ("method",)
USER_CONDITION_PREFIX = "cond_"

# Units the paper's quantities must carry: a wrong unit is the commonest slip.
QUANTITY_UNITS: dict[str, str] = {
    "repose_angle": "deg",
    "static_friction": "-",
    "rolling_friction": "-",
    "restitution": "-",
    "grain_length": "mm",
    "grain_width": "mm",
    "grain_thickness": "mm",
    "sphericity": "-",
    "density": "kg/m3",
    "thousand_kernel_weight": "g",
    "moisture_content": "%",
    "youngs_modulus": "MPa",
    "outlet_diameter": "mm",
    "chassis_diameter": "mm",
    "outlet_height": "mm",
}

_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def condition_columns(columns: pd.Index | list[str]) -> list[str]:
    """Names among ``columns`` that are condition columns, in file order.

    Parameters
    ----------
    columns
        Column names of a measured table.

    Returns
    -------
    list of str
        The known condition columns and the ``cond_*`` columns.
    """
    known = set(NUMERIC_CONDITIONS) | set(TEXT_CONDITIONS)
    return [c for c in columns if c in known or c.startswith(USER_CONDITION_PREFIX)]


def _line(row: int) -> int:
    """CSV line number of data row ``row`` (0-based); the header is line 1."""
    return row + 2


def _to_number(raw: pd.Series, column: str, *, integer: bool = False) -> pd.Series:
    """Parse a text column as numbers (empty -> NaN); InputError names the first bad cell."""
    stripped = raw.str.strip()
    numbers = pd.to_numeric(stripped.where(stripped != ""), errors="coerce")
    bad = numbers.isna() & (stripped != "")
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise InputError(
            f"column '{column}', line {_line(row)}: {raw.iloc[row]!r} is not a number"
        )
    if integer:
        frac = numbers.notna() & ((numbers != np.round(numbers)) | (numbers < 1))
        if frac.any():
            row = int(np.flatnonzero(frac.to_numpy())[0])
            raise InputError(
                f"column '{column}', line {_line(row)}: {raw.iloc[row]!r} is not an integer >= 1"
            )
    return numbers.astype(float)


def read_text_csv(path: Path, label: str) -> pd.DataFrame:
    """A CSV file with every cell as text and the header names stripped.

    ``InputError`` starting with ``label`` (the file, or the option that named it) if the
    file is missing, not UTF-8 or not CSV.
    """
    if not path.is_file():
        raise InputError(f"{label}: no such file")
    try:
        raw = pd.read_csv(io.StringIO(read_utf8(path)), dtype=str, keep_default_na=False)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise InputError(f"{label}: cannot read as CSV ({exc})") from exc
    raw.columns = [c.strip() for c in raw.columns]
    return raw


def load_measured(path: Path | str = MEASURED_CSV) -> pd.DataFrame:
    """Read and validate a measured-data CSV.

    Parameters
    ----------
    path
        The CSV (default ``doe_tables/measured.csv``); columns as in the module
        docstring.

    Returns
    -------
    pandas.DataFrame
        One row per measurement; numeric columns as float (``n_repeats`` as a
        nullable integer), empty text as ``""``, empty numbers as NaN, the
        optional columns always present.

    Raises
    ------
    InputError
        Missing or unknown column, empty required cell, duplicated
        ``measurement_id``, non-numeric number, wrong unit of a known quantity.
    """
    path = Path(path)
    raw = read_text_csv(path, str(path))

    missing = [c for c in REQUIRED_COLUMNS if c not in raw.columns]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)}; required: {', '.join(REQUIRED_COLUMNS)}")
    conditions = condition_columns(raw.columns)
    allowed = set(REQUIRED_COLUMNS) | set(OPTIONAL_COLUMNS) | set(conditions)
    unknown = [c for c in raw.columns if c not in allowed]
    if unknown:
        raise InputError(
            f"{path}: unknown column(s) {', '.join(unknown)}; allowed: "
            f"{', '.join(REQUIRED_COLUMNS + OPTIONAL_COLUMNS + NUMERIC_CONDITIONS + TEXT_CONDITIONS)}, "
            f"or a user condition named {USER_CONDITION_PREFIX}<name>"
        )
    if raw.empty:
        raise InputError(f"{path}: no measurements")

    df = raw.copy()
    for col in OPTIONAL_COLUMNS:
        if col not in df.columns:
            df[col] = ""
    for col in df.columns:
        df[col] = df[col].str.strip()

    for col in ("measurement_id", "quantity", "test", "value", "unit", "source"):
        empty = df[col] == ""
        if empty.any():
            raise InputError(f"column '{col}', line {_line(int(np.flatnonzero(empty.to_numpy())[0]))}: empty; a value is required")
    for col in ("measurement_id", "quantity"):
        bad = ~df[col].map(lambda s: bool(_NAME.match(s)))
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise InputError(
                f"column '{col}', line {_line(row)}: {df[col].iloc[row]!r}; use snake_case (a-z, 0-9, _)"
            )
    dup = df["measurement_id"].duplicated()
    if dup.any():
        row = int(np.flatnonzero(dup.to_numpy())[0])
        raise InputError(f"column 'measurement_id', line {_line(row)}: {df['measurement_id'].iloc[row]!r} is not unique")

    for col in ("value", "spread", "value_min", "value_max"):
        df[col] = _to_number(df[col], col)
    negative = df["spread"] < 0
    if negative.any():
        raise InputError(f"column 'spread', line {_line(int(np.flatnonzero(negative.to_numpy())[0]))}: must be >= 0")
    df["n_repeats"] = _to_number(df["n_repeats"], "n_repeats", integer=True).astype("Int64")
    for col in conditions:
        if col in NUMERIC_CONDITIONS:
            df[col] = _to_number(df[col], col)
        elif col.startswith(USER_CONDITION_PREFIX):
            # A user condition is numeric when every filled cell parses as a number.
            filled = df[col] != ""
            if filled.any() and pd.to_numeric(df.loc[filled, col], errors="coerce").notna().all():
                df[col] = _to_number(df[col], col)

    for row, (quantity, unit) in enumerate(zip(df["quantity"], df["unit"])):
        expected = QUANTITY_UNITS.get(quantity)
        if expected is not None and unit != expected:
            raise InputError(
                f"column 'unit', line {_line(row)}: {unit!r} for {quantity}; allowed: {expected!r}"
            )
    return df


def lookup(measured: pd.DataFrame, quantity: str, pair: str | None = None) -> float:
    """The one measured value of ``quantity`` (for ``pair``, if given).

    Parameters
    ----------
    measured
        Table from :func:`load_measured`.
    quantity
        E.g. ``"static_friction"``.
    pair
        E.g. ``"quinoa-PLA"``; None matches any pair.

    Returns
    -------
    float
        The value, in the unit of its row.

    Raises
    ------
    InputError
        If no row or more than one row matches.
    """
    rows = measured[measured["quantity"] == quantity]
    if pair is not None:
        rows = rows[rows["pair"] == pair]
    if len(rows) != 1:
        what = quantity if pair is None else f"{quantity} ({pair})"
        raise InputError(f"measured data: {len(rows)} rows of {what}; expected exactly one")
    return float(rows["value"].iloc[0])


def condition_table(measured: pd.DataFrame, quantity: str, pair: str | None = None) -> pd.DataFrame:
    """A series of one quantity in the input format of ``python -m analysis discrepancy``.

    Parameters
    ----------
    measured
        Table from :func:`load_measured`.
    quantity
        The quantity of the series, e.g. ``"repose_angle"``.
    pair
        Restrict to one material or pair; None keeps all.

    Returns
    -------
    pandas.DataFrame
        ``condition_id`` (the ``measurement_id``), every condition column that
        is filled in at least one selected row, and ``value``.

    Raises
    ------
    InputError
        If no row matches.
    """
    rows = measured[measured["quantity"] == quantity]
    if pair is not None:
        rows = rows[rows["pair"] == pair]
    if rows.empty:
        raise InputError(f"measured data: no rows of {quantity}" + ("" if pair is None else f" ({pair})"))
    used = [
        c for c in condition_columns(rows.columns)
        if rows[c].map(lambda v: not (v == "" or (isinstance(v, float) and np.isnan(v)))).any()
    ]
    out = rows[["measurement_id", *used, "value"]].rename(columns={"measurement_id": "condition_id"})
    return out.reset_index(drop=True)
