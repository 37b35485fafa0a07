"""The model-error comparison's files and text (``python -m analysis discrepancy``).

Reads the two input files, a CSV of conditions (``condition_id``, ``value``, condition
columns; the format of :mod:`analysis.stats.discrepancy`) or a measured file in the
measured-data format of ``doe_tables/measured.csv``, into checked tables for
:mod:`analysis.stats.joining`; parses the ``--encode`` rules; and writes the readable
text of :func:`analysis.stats.discrepancy.analyse`'s result. Reads files, writes none.
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis.errors import InputError
from analysis.measured import condition_table, load_measured, read_text_csv
from analysis.stats.discrepancy import ID, ONEHOT
from analysis.stats.joining import check_cells, collapse, collapse_pair

__all__ = ["parse_encoding", "read_cells", "read_table", "read_pair", "format_summary"]


def parse_encoding(spec: str) -> tuple[str, str | dict[str, float]]:
    """Parse ``COL=onehot`` or ``COL=a:0,b:1``.

    Parameters
    ----------
    spec
        One encoding as text (the command line's ``--encode``).

    Returns
    -------
    tuple
        Column name and either ``"onehot"`` or a level -> number mapping.
    """
    column, sep, rule = spec.partition("=")
    column, rule = column.strip(), rule.strip()
    if not sep or not column or not rule:
        raise InputError(f"`encodings` {spec!r}: expected COL=onehot or COL=level:number,...")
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
            raise InputError(f"`encodings` {spec!r}: {item!r} is not level:number")
    return column, mapping


def read_cells(path: Path | str, role: str, ignore: tuple[str, ...] = (), quantity: str | None = None,
               pair: str | None = None) -> pd.DataFrame:
    """One input file as checked text cells (:func:`analysis.stats.joining.check_cells`), every row kept.

    With ``quantity`` the file is in the measured-data format (``analysis/measured.py``)
    and its rows of that quantity (and ``pair``, if given) are taken, ``measurement_id``
    as ``condition_id``.

    Returns
    -------
    pandas.DataFrame
        ``condition_id`` and the condition columns as stripped text, ``value`` as float.
    """
    path = Path(path)
    if quantity is not None:
        series = condition_table(load_measured(path), quantity, pair)
        raw = series.astype(object).where(series.notna(), "").astype(str)
    else:
        raw = read_text_csv(path, f"`{role}` {path}")
        if ID not in raw.columns and {"measurement_id", "quantity"} <= set(raw.columns):
            quantities = ", ".join(dict.fromkeys(raw["quantity"].str.strip()))
            raise InputError(f"`{role}` {path}: a measured-data file (measurement_id, quantity, ...); pass "
                             f"`quantity` Q [`pair` P] to take one series of it (quantities: {quantities})")
    return check_cells(raw, role, str(path), ignore)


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
    return collapse(read_cells(path, role, ignore), role, str(path))[0]


def read_pair(
    measured: Path | str, simulated: Path | str, ignore: tuple[str, ...] = (),
    quantity: str | None = None, pair: str | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, list[str]]]:
    """Both input files as :func:`read_table` reads them, with per-run columns dropped.

    With ``quantity`` (and ``pair``) the measured file is in the measured-data format
    and one series of it is taken (see :func:`read_cells`).

    Returns
    -------
    measured, simulated : pandas.DataFrame
        As :func:`read_table` returns them.
    dropped : dict
        ``{"measured": [...], "simulated": [...]}``: the columns of one file only that differ
        between the replicate rows of a condition (a seed, a run number, a date), dropped.
    """
    m_raw = read_cells(measured, "measured", ignore, quantity, pair)
    s_raw = read_cells(simulated, "simulated", ignore)
    return collapse_pair(m_raw, s_raw, str(measured), str(simulated))


def format_summary(result: dict) -> str:
    """Readable text of an :func:`analyse` result."""
    g = result["gain"]
    lines = [
        f"conditions: {result['n']}   ({result['sign_convention']})",
        f"bias  {result['bias']:+.4g} (se {result['bias_se']:.3g}, p {result['bias_p_value']:.3g})   "
        f"rmse {result['rmse']:.4g}",
        f"structure beyond a constant bias: Simes p = {result['structure_p_value']:.3g} "
        f"(BH at alpha {result['alpha']})",
    ]
    if result["causes"]:
        lines.append("causes (most important first):")
        for c in result["causes"]:
            lines.append(
                f"  {c['variable']:<28} {c['form']:<11} p {c['p_value']:.3g}  q {c['q_value']:.3g}  "
                f"effect {c['effect']:+.4g}  per sd {c['effect_standardized']:+.4g}"
            )
    else:
        lines.append("causes: none found")
    terms = " ".join(
        f"{'-' if v < 0 else '+'} {abs(v):.4g}" + ("" if k == "const" else f"*[{k}]")
        for k, v in result["extended"].items()
    )
    centers = ", ".join(f"{k} = {v:.4g}" for k, v in result["centers"].items())
    lines.append(f"extension: measured ~ simulated {terms}" + (f"   (centred at {centers})" if centers else ""))
    lines.append(
        f"gain: rmse {g['rmse_before']:.4g} -> {g['rmse_after']:.4g} in-sample "
        f"(bias only {g['rmse_bias_only']:.4g}); leave-one-out {g['cv_rmse_before']:.4g} -> "
        f"{g['cv_rmse_after']:.4g} (bias only {g['cv_rmse_bias_only']:.4g})"
    )
    if result["rejected_by_cv"]:
        lines.append("significant but not confirmed by cross-validation: " + ", ".join(result["rejected_by_cv"]))
    if result["untestable"]:
        lines.append("untestable (aliased or too few conditions): " + ", ".join(result["untestable"]))
    if result["constant_conditions"]:
        lines.append("conditions that do not vary (not tested): " + ", ".join(result["constant_conditions"]))
    for role, cols in (result.get("per_run_columns") or {}).items():
        if cols:
            lines.append(f"not conditions (they differ between the replicate rows of a condition, {role} file only; "
                         f"dropped): {', '.join(cols)}")
    unmatched = result.get("unmatched", {})
    for key, ids in unmatched.items():
        if ids:
            lines.append(f"{key.replace('_', ' ')}: {', '.join(map(str, ids))}")
    return "\n".join(lines)
