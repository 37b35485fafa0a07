"""Checking and joining the two tables of the model-error study (``analysis.stats.discrepancy``).

Two tables of text cells, one row per condition (``condition_id``, ``value``, condition
columns; the format is described in :mod:`analysis.stats.discrepancy`), become one table
of conditions with ``measured`` and ``simulated`` columns: replicates averaged, columns
that describe a run rather than a condition dropped and named, text conditions encoded.
The files are read by :mod:`analysis.study.discrepancy_io`; this module reads none.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from analysis.errors import InputError
from analysis.stats.discrepancy import ID, ONEHOT, RESERVED, VALUE

__all__ = ["check_cells", "collapse", "collapse_pair", "join_tables"]


def check_cells(raw: pd.DataFrame, role: str, source: str, ignore: tuple[str, ...] = ()) -> pd.DataFrame:
    """One input table as checked text cells (``value`` as float), every row kept.

    Parameters
    ----------
    raw
        The table as text cells (every column ``str``), as read from its file.
    role
        ``"measured"`` or ``"simulated"`` (for messages).
    source
        Where the table came from (its file, for messages).
    ignore
        Columns to drop.

    Returns
    -------
    pandas.DataFrame
        ``condition_id`` and the condition columns as stripped text, ``value`` as float.
    """
    raw = raw.drop(columns=[c for c in ignore if c in raw.columns])
    for col in (ID, VALUE):
        if col not in raw.columns:
            raise InputError(f"`{role}` {source}: no '{col}' column (columns: {', '.join(raw.columns)})")
    raw = raw.apply(lambda s: s.str.strip())
    empty_id = raw[ID] == ""
    if empty_id.any():
        raise InputError(f"`{role}` {source}: column '{ID}', line {int(np.flatnonzero(empty_id.to_numpy())[0]) + 2}: empty")
    values = pd.to_numeric(raw[VALUE], errors="coerce")
    bad = values.isna() | ~np.isfinite(values)
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise InputError(
            f"`{role}` {source}: column '{VALUE}', line {row + 2} ({ID} {raw[ID].iloc[row]}): "
            f"{raw[VALUE].iloc[row]!r} is not a number"
        )
    for col in (c for c in raw.columns if c not in (ID, VALUE)):
        empty = raw[col] == ""
        if empty.any():
            row = int(np.flatnonzero(empty.to_numpy())[0])
            raise InputError(
                f"`{role}` {source}: column '{col}', line {row + 2} ({ID} {raw[ID].iloc[row]}): "
                f"empty condition; fill it in or pass `ignore` {col}"
            )
    raw[VALUE] = values.astype(float)
    return raw


def collapse(raw: pd.DataFrame, role: str, source: str,
             per_run: frozenset[str] = frozenset()) -> tuple[pd.DataFrame, list[str]]:
    """Average the replicate rows of each condition of a checked table (:func:`check_cells`).

    A column whose value differs between the replicate rows of one condition is not a
    condition of it. If it is in ``per_run`` (a column the other file lacks, such as the
    seed of each simulation) it is dropped; otherwise the table is refused.

    Returns
    -------
    table : pandas.DataFrame
        One row per ``condition_id``: the conditions as text, ``value`` (the mean of its
        rows) as float, ``n_rows`` the number of rows averaged.
    dropped : list of str
        The ``per_run`` columns dropped.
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
            f"`{role}` {source}: {ID} {differs}: replicate rows disagree in column '{col}' "
            f"({', '.join(sorted(set(cells)))}); if it is not a condition, pass `ignore` {col}"
        )
    conditions = [c for c in columns if c not in dropped]
    rows = [{ID: cid, **{c: g[c].iloc[0] for c in conditions}, VALUE: float(g[VALUE].mean()), "n_rows": len(g)}
            for cid, g in groups]
    return pd.DataFrame(rows, columns=[ID, *conditions, VALUE, "n_rows"]), dropped


def collapse_pair(m_raw: pd.DataFrame, s_raw: pd.DataFrame, m_source: str,
                  s_source: str) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, list[str]]]:
    """Both checked tables (:func:`check_cells`) with replicate rows averaged and per-run columns dropped.

    A column in one table only whose value differs between the replicate rows of a
    condition (a seed, a run number, a date) describes the run, not the condition: it is
    dropped and named in the third item.

    Returns
    -------
    measured, simulated : pandas.DataFrame
        As :func:`collapse` returns them.
    dropped : dict
        ``{"measured": [...], "simulated": [...]}``: the per-run columns dropped of each.
    """
    m, m_dropped = collapse(m_raw, "measured", m_source, frozenset(m_raw.columns) - frozenset(s_raw.columns))
    s, s_dropped = collapse(s_raw, "simulated", s_source, frozenset(s_raw.columns) - frozenset(m_raw.columns))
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
        Tables from :func:`collapse` (or :func:`collapse_pair`).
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
        raise InputError(f"`encodings` {unknown[0]}: not a condition column (conditions: {', '.join(conditions_raw)})")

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
                    f"column '{col}', {ID} {cid}: level {missing[0]!r} has no number in `encodings` "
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
                    f"pass `encodings` {col}=onehot or `encodings` {col}=level:number,... (or `ignore` {col})"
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


