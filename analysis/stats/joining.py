"""Reading and joining the two tables of the model-error study (``analysis.stats.discrepancy``).

Two CSV files, one row per condition (``condition_id``, ``value``, condition columns;
the format is described in :mod:`analysis.stats.discrepancy`), or a measured file in the
measured-data format of ``doe_tables/measured.csv``, become one table of conditions
with ``measured`` and ``simulated`` columns: replicates averaged, columns that describe a
run rather than a condition dropped and named, text conditions encoded. Reads files,
writes none.
"""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.errors import InputError
from analysis.measured import condition_table, load_measured
from analysis.tables import read_utf8
from analysis.stats.discrepancy import ID, ONEHOT, RESERVED, VALUE

__all__ = ["parse_encoding", "read_table", "read_pair", "join_tables"]


def parse_encoding(spec: str) -> tuple[str, str | dict[str, float]]:
    """Parse ``COL=onehot`` or ``COL=a:0,b:1``.

    Parameters
    ----------
    spec
        One ``--encode`` argument.

    Returns
    -------
    tuple
        Column name and either ``"onehot"`` or a level -> number mapping.
    """
    column, sep, rule = spec.partition("=")
    column, rule = column.strip(), rule.strip()
    if not sep or not column or not rule:
        raise InputError(f"--encode {spec!r}: expected COL=onehot or COL=level:number,...")
    if rule == ONEHOT:
        return column, ONEHOT
    mapping: dict[str, float] = {}
    for item in rule.split(","):
        level, colon, number = item.rpartition(":")
        try:
            mapping[level.strip()] = float(number)
        except ValueError:
            colon = ""
        if not colon or not level.strip():
            raise InputError(f"--encode {spec!r}: {item!r} is not level:number")
    return column, mapping


def _read_raw(
    path: Path | str, role: str, ignore: tuple[str, ...] = (), quantity: str | None = None, pair: str | None = None
) -> pd.DataFrame:
    """One input file as checked text cells (``value`` as float), every row kept.

    With ``quantity`` the file is in the measured-data format (``analysis/measured.py``)
    and its rows of that quantity (and ``pair``, if given) are taken, ``measurement_id``
    as ``condition_id``.
    """
    path = Path(path)
    if quantity is not None:
        series = condition_table(load_measured(path), quantity, pair)
        raw = series.astype(object).where(series.notna(), "").astype(str)
    else:
        if not path.is_file():
            raise InputError(f"--{role} {path}: no such file")
        try:
            raw = pd.read_csv(io.StringIO(read_utf8(path)), dtype=str, keep_default_na=False)
        except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
            raise InputError(f"--{role} {path}: cannot read as CSV ({exc})") from exc
        raw.columns = [c.strip() for c in raw.columns]
        if ID not in raw.columns and {"measurement_id", "quantity"} <= set(raw.columns):
            quantities = ", ".join(dict.fromkeys(raw["quantity"].str.strip()))
            raise InputError(f"--{role} {path}: a measured-data file (measurement_id, quantity, ...); pass "
                             f"--quantity Q [--pair P] to take one series of it (quantities: {quantities})")
    raw = raw.drop(columns=[c for c in ignore if c in raw.columns])
    for col in (ID, VALUE):
        if col not in raw.columns:
            raise InputError(f"--{role} {path}: no '{col}' column (columns: {', '.join(raw.columns)})")
    raw = raw.apply(lambda s: s.str.strip())
    empty_id = raw[ID] == ""
    if empty_id.any():
        raise InputError(f"--{role} {path}: column '{ID}', line {int(np.flatnonzero(empty_id.to_numpy())[0]) + 2}: empty")
    values = pd.to_numeric(raw[VALUE], errors="coerce")
    bad = values.isna() | ~np.isfinite(values)
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise InputError(
            f"--{role} {path}: column '{VALUE}', line {row + 2} ({ID} {raw[ID].iloc[row]}): "
            f"{raw[VALUE].iloc[row]!r} is not a number"
        )
    for col in (c for c in raw.columns if c not in (ID, VALUE)):
        empty = raw[col] == ""
        if empty.any():
            row = int(np.flatnonzero(empty.to_numpy())[0])
            raise InputError(
                f"--{role} {path}: column '{col}', line {row + 2} ({ID} {raw[ID].iloc[row]}): "
                "empty condition; fill it in or pass --ignore " + col
            )
    raw[VALUE] = values.astype(float)
    return raw


def _collapse(raw: pd.DataFrame, role: str, path: Path | str, per_run: frozenset[str]) -> tuple[pd.DataFrame, list[str]]:
    """Average the replicate rows of each condition; (table, the ``per_run`` columns dropped).

    A column whose value differs between the replicate rows of one condition is not a
    condition of it. If it is in ``per_run`` (a column the other file lacks, such as the
    seed of each simulation) it is dropped; otherwise the file is refused.
    """
    columns = [c for c in raw.columns if c not in (ID, VALUE)]
    groups = list(raw.groupby(ID, sort=False))
    dropped = []
    for col in columns:
        differs = next((cid for cid, g in groups if not _same_values(g[col].tolist())), None)
        if differs is None:
            continue
        if col in per_run:
            dropped.append(col)
            continue
        cells = raw.loc[raw[ID] == differs, col]
        raise InputError(
            f"--{role} {path}: {ID} {differs}: replicate rows disagree in column '{col}' "
            f"({', '.join(sorted(set(cells)))}); if it is not a condition, pass --ignore {col}"
        )
    conditions = [c for c in columns if c not in dropped]
    rows = [{ID: cid, **{c: g[c].iloc[0] for c in conditions}, VALUE: float(g[VALUE].mean()), "n_rows": len(g)}
            for cid, g in groups]
    return pd.DataFrame(rows, columns=[ID, *conditions, VALUE, "n_rows"]), dropped


def read_table(path: Path | str, role: str, ignore: tuple[str, ...] = ()) -> pd.DataFrame:
    """Read one input file, check it and average replicate rows.

    Parameters
    ----------
    path
        CSV with ``condition_id``, ``value`` and condition columns.
    role
        ``"measured"`` or ``"simulated"`` (for messages).
    ignore
        Columns to drop.

    Returns
    -------
    pandas.DataFrame
        One row per ``condition_id``: the conditions as text (stripped),
        ``value`` as float, ``n_rows`` the number of rows averaged.
    """
    return _collapse(_read_raw(path, role, ignore), role, path, frozenset())[0]


def read_pair(
    measured: Path | str, simulated: Path | str, ignore: tuple[str, ...] = (),
    quantity: str | None = None, pair: str | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, list[str]]]:
    """Both input files as :func:`read_table` reads them, with per-run columns dropped.

    A column in one file only whose value differs between the replicate rows of a
    condition (a seed, a run number, a date) describes the run, not the condition: it is
    dropped and named in the third item, ``{"measured": [...], "simulated": [...]}``.
    With ``quantity`` (and ``pair``) the measured file is in the measured-data format
    and one series of it is taken (see :func:`_read_raw`).
    """
    m_raw = _read_raw(measured, "measured", ignore, quantity, pair)
    s_raw = _read_raw(simulated, "simulated", ignore)
    m, m_dropped = _collapse(m_raw, "measured", measured, frozenset(m_raw.columns) - frozenset(s_raw.columns))
    s, s_dropped = _collapse(s_raw, "simulated", simulated, frozenset(s_raw.columns) - frozenset(m_raw.columns))
    return m, s, {"measured": m_dropped, "simulated": s_dropped}


def _same_values(cells: list[str]) -> bool:
    """Whether text cells hold the same condition (numerically, when all are numbers)."""
    numbers = pd.to_numeric(pd.Series(cells), errors="coerce")
    if numbers.notna().all():
        return bool(np.allclose(numbers, numbers.iloc[0], rtol=1e-9, atol=1e-12))
    return len(set(cells)) == 1


def join_tables(
    measured: pd.DataFrame, simulated: pd.DataFrame, encodings: dict[str, str | dict[str, float]]
) -> tuple[pd.DataFrame, list[str], dict[str, str], dict[str, list[str]]]:
    """Join measured and simulated conditions and make every condition numeric.

    Parameters
    ----------
    measured, simulated
        Tables from :func:`read_table`.
    encodings
        Column -> ``"onehot"`` or level -> number mapping.

    Returns
    -------
    table : pandas.DataFrame
        ``condition_id``, numeric conditions, ``measured``, ``simulated``,
        ``n_measured``, ``n_simulated``; measured file's order.
    conditions : list of str
        Condition column names in ``table`` (one-hot indicators as ``COL=level``).
    sources : dict
        Indicator column -> original column.
    unmatched : dict
        ``measured_only`` and ``simulated_only`` ids.
    """
    m_cond = [c for c in measured.columns if c not in (ID, VALUE, "n_rows")]
    s_cond = [c for c in simulated.columns if c not in (ID, VALUE, "n_rows")]
    shared_ids = [i for i in measured[ID] if i in set(simulated[ID])]
    if not shared_ids:
        raise InputError(
            f"no shared conditions: no {ID} is in both files "
            f"(measured: {', '.join(measured[ID][:5])}{'...' if len(measured) > 5 else ''}; "
            f"simulated: {', '.join(simulated[ID][:5])}{'...' if len(simulated) > 5 else ''})"
        )
    m = measured.set_index(ID).loc[shared_ids]
    s = simulated.set_index(ID).loc[shared_ids]
    for col in (c for c in m_cond if c in s_cond):
        for cid in shared_ids:
            if not _same_values([m.at[cid, col], s.at[cid, col]]):
                raise InputError(
                    f"{ID} {cid}: column '{col}' is {m.at[cid, col]!r} in the measured file "
                    f"but {s.at[cid, col]!r} in the simulated file"
                )
    conditions_raw = m_cond + [c for c in s_cond if c not in m_cond]
    reserved = [c for c in conditions_raw if c in RESERVED]
    if reserved:
        raise InputError(f"column '{reserved[0]}': reserved name; rename it (reserved: {', '.join(RESERVED)})")
    unknown = [c for c in encodings if c not in conditions_raw]
    if unknown:
        raise InputError(f"--encode {unknown[0]}: not a condition column (conditions: {', '.join(conditions_raw)})")

    table = pd.DataFrame({ID: shared_ids})
    sources: dict[str, str] = {}
    conditions: list[str] = []
    for col in conditions_raw:
        text = (m[col] if col in m_cond else s[col]).to_numpy()
        rule = encodings.get(col)
        if rule == ONEHOT:
            levels = sorted(set(text))
            for level in levels[1:]:
                name = f"{col}={level}"
                table[name] = (text == level).astype(float)
                sources[name] = col
                conditions.append(name)
            continue
        if isinstance(rule, dict):
            missing = [lv for lv in dict.fromkeys(text) if lv not in rule]
            if missing:
                cid = shared_ids[list(text).index(missing[0])]
                raise InputError(
                    f"column '{col}', {ID} {cid}: level {missing[0]!r} has no number in --encode "
                    f"(mapped: {', '.join(rule)})"
                )
            table[col] = [rule[lv] for lv in text]
        else:
            numbers = pd.to_numeric(pd.Series(text), errors="coerce")
            if not numbers.isna().any():
                table[col] = numbers.to_numpy(dtype=float)
            elif len(set(text)) == 1:
                table[col] = text  # a text condition with one level is a constant: nothing to encode
            else:
                i = int(np.flatnonzero(numbers.isna().to_numpy())[0])
                raise InputError(
                    f"column '{col}', {ID} {shared_ids[i]}: {text[i]!r} is not a number; "
                    f"pass --encode {col}=onehot or --encode {col}=level:number,... (or --ignore {col})"
                )
        conditions.append(col)
    table["measured"] = m[VALUE].to_numpy()
    table["simulated"] = s[VALUE].to_numpy()
    table["n_measured"] = m["n_rows"].to_numpy()
    table["n_simulated"] = s["n_rows"].to_numpy()
    unmatched = {
        "measured_only": [i for i in measured[ID] if i not in set(shared_ids)],
        "simulated_only": [i for i in simulated[ID] if i not in set(shared_ids)],
    }
    return table, conditions, sources, unmatched


