"""The project's reference numbers for the YADE side, read with the standard library's ``csv``.

Two committed tables, each number beside its source (their columns: ``analysis/measured.py``
and ``analysis/reference.py``, the analysis side's readers of the same files):

* ``doe_tables/measured.csv``: what the paper measured (friction, restitution, repose angle,
  grain size, Table 1's materials, the apparatus), one row per ``measurement_id``;
* ``doe_tables/reference.csv``: what the paper reports of its simulations, one row per ``name``.

Pure Python (no yade, no numpy): Debian's python3 runs it inside YADE, and the analysis
package's tests load it through ``analysis.contract.yade_module``.
"""
from __future__ import annotations

import csv
from pathlib import Path

DOE_TABLES = Path(__file__).resolve().parents[1] / "doe_tables"
MEASURED_CSV = DOE_TABLES / "measured.csv"
REFERENCE_CSV = DOE_TABLES / "reference.csv"


class ReferenceError(LookupError):
    """A table lacks a row, or a row's value is not a number."""


def read_rows(path: Path, key: str) -> dict[str, dict[str, str]]:
    """Every row of a CSV table (its cells as text), by the row's ``key`` cell.

    Parameters
    ----------
    path : Path
        ``MEASURED_CSV`` (``key`` ``measurement_id``) or ``REFERENCE_CSV`` (``key`` ``name``).
    key : str
        The column that names a row.

    Raises
    ------
    ReferenceError
        A name given twice.
    """
    out: dict[str, dict[str, str]] = {}
    with open(path, newline="", encoding="utf-8") as f:
        for line, row in enumerate(csv.DictReader(f), start=2):
            name = row[key].strip()
            if name in out:
                raise ReferenceError(f"{path}, line {line}: {key} {name!r} is not unique")
            out[name] = row
    return out


def read_values(path: Path, key: str) -> dict[str, float]:
    """Every row's ``value`` as a number, by the row's ``key`` cell (see :func:`read_rows`).

    Raises
    ------
    ReferenceError
        A value that is not a number, or a name given twice.
    """
    out: dict[str, float] = {}
    for name, row in read_rows(path, key).items():
        try:
            out[name] = float(row["value"])
        except ValueError:
            raise ReferenceError(f"{path}: value {row['value']!r} of {name} is not a number") from None
    return out


def measured_row(measurement_id: str, path: Path = MEASURED_CSV) -> dict[str, str]:
    """Row ``measurement_id`` of ``doe_tables/measured.csv``, its cells as text (e.g. ``n_repeats``)."""
    rows = read_rows(path, "measurement_id")
    if measurement_id not in rows:
        raise ReferenceError(f"{path}: no measurement_id {measurement_id!r}")
    return rows[measurement_id]


def measured(measurement_id: str, path: Path = MEASURED_CSV) -> float:
    """The value of row ``measurement_id`` of ``doe_tables/measured.csv``, in the unit of its row."""
    values = read_values(path, "measurement_id")
    if measurement_id not in values:
        raise ReferenceError(f"{path}: no measurement_id {measurement_id!r}")
    return values[measurement_id]


def reference(name: str, path: Path = REFERENCE_CSV) -> float:
    """The value of row ``name`` of ``doe_tables/reference.csv``, in the unit of its row."""
    values = read_values(path, "name")
    if name not in values:
        raise ReferenceError(f"{path}: no row named {name!r}")
    return values[name]
