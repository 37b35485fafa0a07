"""The reference table ``doe_tables/reference.csv``: the paper's reported results, each beside its source.

What the paper *measured* (the lab's repose angle, friction, restitution, grain size,
Table 1's materials, the apparatus) is in ``doe_tables/measured.csv``
(:mod:`analysis.measured`), the file a user replaces with a lab's own series. What the
paper *reports of its simulations* (Table 4's effects, Table 5's best step, Table 6's
levels, Table 8's fit, Eq. (5), the calibrated combination, the verification runs) is
here. No number is in both files. Both Pythons read both files: this module on the
analysis side, ``yade_scripts/reference.py`` (standard-library ``csv``) on YADE's.

Columns (UTF-8 CSV, one row per number):

``name`` (text)
    Unique name (letters, digits, ``_``), e.g. ``paper_effect_E``.
``value`` (number)
    The number as printed, in ``unit``.
``unit`` (text)
    ``deg``, ``%``, or ``-`` for a dimensionless number or a count.
``source`` (text)
    Where the number comes from: ``paper, Table 4 (...)`` or a section of the paper;
    a number measured by this project says ``measured by this project`` and the file
    that holds the measurement.
``note`` (text, may be empty)
    What the number is, printing errors, what is unknown.
"""
from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from analysis.errors import InputError
from analysis.paths import REFERENCE_CSV
from analysis.tables import read_utf8

__all__ = ["COLUMNS", "Entry", "load_reference", "value"]

COLUMNS: tuple[str, ...] = ("name", "value", "unit", "source", "note")
_NAME = re.compile(r"^[a-z][a-z0-9_]*$", re.IGNORECASE)


@dataclass(frozen=True)
class Entry:
    """One row of the reference table."""

    name: str
    value: float
    unit: str
    source: str
    note: str


@lru_cache(maxsize=4)
def _load(path: str) -> dict[str, Entry]:
    where = Path(path)
    if not where.is_file():
        raise InputError(f"{where}: no such file")
    reader = csv.DictReader(io.StringIO(read_utf8(where)))
    if tuple(reader.fieldnames or ()) != COLUMNS:
        raise InputError(f"{where}: columns {reader.fieldnames}; expected {', '.join(COLUMNS)}")
    out: dict[str, Entry] = {}
    for line, row in enumerate(reader, start=2):
        name = row["name"].strip()
        if not _NAME.match(name):
            raise InputError(f"{where}, line {line}: name {name!r}; use letters, digits and _, starting with a letter")
        if name in out:
            raise InputError(f"{where}, line {line}: name {name!r} is not unique")
        try:
            number = float(row["value"])
        except ValueError:
            raise InputError(f"{where}, line {line}: value {row['value']!r} of {name} is not a number") from None
        if not math.isfinite(number):
            raise InputError(f"{where}, line {line}: value of {name} is not finite")
        for col in ("unit", "source"):
            if not row[col].strip():
                raise InputError(f"{where}, line {line}: {col} of {name} is empty; every number names its {col}")
        out[name] = Entry(name, number, row["unit"].strip(), row["source"].strip(), row["note"].strip())
    if not out:
        raise InputError(f"{where}: no rows")
    return out


def load_reference(path: Path | str = REFERENCE_CSV) -> dict[str, Entry]:
    """Read and check the reference table.

    Parameters
    ----------
    path
        The CSV (default ``doe_tables/reference.csv``); columns as in the module docstring.

    Returns
    -------
    dict of str to Entry
        The rows by name, in file order (a copy: callers may change it).

    Raises
    ------
    InputError
        Missing file, other columns, a name not unique or not of letters, digits and ``_``, a value that
        is not a finite number, an empty unit or source.
    """
    return dict(_load(str(path)))


def value(name: str, path: Path | str = REFERENCE_CSV) -> float:
    """The value of row ``name`` of the reference table, in its unit.

    Raises
    ------
    InputError
        If the table has no row ``name``.
    """
    table = _load(str(path))
    if name not in table:
        raise InputError(f"{path}: no row named {name!r}")
    return table[name].value
