"""Design tables: Plackett–Burman, steepest ascent, Box–Behnken, verification.

``python -m analysis design KIND ... --base-seed N --out FILE.csv``

Every table has the same layout (DESIGN.md, "Data contracts"):

``run_id``
    ``<kind>_<nn>``, e.g. ``pb_01``; names the run folder ``results/<stage>/<run_id>/``.
one coded column per factor, named by symbol (``A`` … ``H``; ``J, K, L`` for PB dummies)
    Coded level x = (X − centre)/half-range of *this design's* range: the factors
    table's low/high for PB, steepest ascent and verification, the chosen low/high
    for a Box–Behnken design. Factors not in the design are at 0.
one actual-value column per factor, named by parameter (``poisson_quinoa`` … ``mu_r_qp``)
    Actual units (all of Table 2's parameters are dimensionless); factors not in the
    design sit at the middle of their factors-table range, as in the paper.
``step`` (steepest ascent only)
    1, 2, … along the path.
``replicate``
    1 for the first run at a design point, 2, 3, … for its repeats (centre points,
    verification repeats).
``seed``
    A distinct positive 31-bit integer per run, derived from ``--base-seed`` and the
    design kind only, so regenerating a table gives the same seeds.

Runs are in standard (not randomised) order: a simulation's result depends on its
seed, not on when it is run.
"""
from __future__ import annotations

import zlib
from typing import Sequence

import numpy as np
import pandas as pd
import pyDOE3

from analysis.errors import InputError

__all__ = ["DUMMIES_DEFAULT", "derive_seeds", "plackett_burman", "steepest_ascent", "box_behnken",
           "verification"]

DUMMIES_DEFAULT: tuple[str, ...] = ("J", "K", "L")

# The paper's Table 3 (columns A-H, J, K, L; run 5 is its centre point): the default
# screening design, so that the interaction aliasing -- signs included -- is the paper's.
PAPER_PB_COLUMNS: tuple[str, ...] = ("A", "B", "C", "D", "E", "F", "G", "H", "J", "K", "L")
PAPER_PB_ROWS: tuple[tuple[int, ...], ...] = (
    (1, -1, -1, -1, 1, -1, 1, 1, -1, 1, 1),
    (-1, 1, 1, -1, 1, 1, 1, -1, -1, -1, 1),
    (1, 1, -1, -1, -1, 1, -1, 1, 1, -1, 1),
    (1, -1, 1, 1, 1, -1, -1, -1, 1, -1, 1),
    (0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0),
    (1, 1, 1, -1, -1, -1, 1, -1, 1, 1, -1),
    (1, 1, -1, 1, 1, 1, -1, -1, -1, 1, -1),
    (-1, 1, 1, 1, -1, -1, -1, 1, -1, 1, 1),
    (-1, -1, 1, -1, 1, 1, -1, 1, 1, 1, -1),
    (-1, 1, -1, 1, 1, -1, 1, 1, 1, -1, -1),
    (1, -1, 1, 1, -1, 1, 1, 1, -1, -1, -1),
    (-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1),
    (-1, -1, -1, 1, -1, 1, 1, -1, 1, 1, 1),
)
PB_MATRICES: tuple[str, ...] = ("paper", "generated")


def derive_seeds(base_seed: int, kind: str, n: int) -> np.ndarray:
    """Distinct seeds for ``n`` runs of a design ``kind``, reproducible from ``base_seed``.

    Parameters
    ----------
    base_seed
        Non-negative integer given by the user.
    kind
        Design kind (``pb``, ``steepest``, ...); different kinds get unrelated seeds.
    n
        Number of runs.

    Returns
    -------
    numpy.ndarray
        ``n`` distinct integers in [1, 2**31 − 1].
    """
    if base_seed < 0:
        raise InputError(f"`base_seed`: {base_seed} is negative; give a non-negative integer")
    ss = np.random.SeedSequence(entropy=base_seed, spawn_key=(zlib.crc32(kind.encode()),))
    count = n
    while True:  # a 31-bit collision is rare; draw more words until n distinct ones
        words = ss.generate_state(count, dtype=np.uint32) & np.uint32(0x7FFFFFFF)
        _, first = np.unique(words, return_index=True)
        seeds = words[np.sort(first)]
        seeds = seeds[seeds > 0]
        if len(seeds) >= n:
            return seeds[:n].astype(np.int64)
        count += n


def _assemble(
    kind: str,
    factors: pd.DataFrame,
    coded: pd.DataFrame,
    actual_centre: dict[str, float],
    actual_half: dict[str, float],
    base_seed: int,
    extra: dict[str, np.ndarray] | None = None,
) -> pd.DataFrame:
    """Build the tidy table from coded design columns (others filled at 0/centre)."""
    n = len(coded)
    out = pd.DataFrame({"run_id": [f"{kind}_{i + 1:02d}" for i in range(n)]})
    for sym in factors.index:
        out[sym] = coded[sym].to_numpy(dtype=float) if sym in coded else np.zeros(n)
    for sym in coded.columns:  # dummies: coded only
        if sym not in factors.index:
            out[sym] = coded[sym].to_numpy(dtype=float)
    for sym, row in factors.iterrows():
        c = actual_centre.get(sym, row["centre"])
        h = actual_half.get(sym, row["half_range"])
        # round away binary noise such as 0.30000000000000004
        out[row["name"]] = np.round(c + h * out[sym].to_numpy(), 10)
    for name, values in (extra or {}).items():
        out[name] = values
    design_cols = list(coded.columns)
    out["replicate"] = out.groupby(design_cols, sort=False).cumcount() + 1
    out["seed"] = derive_seeds(base_seed, kind, n)
    return out


def plackett_burman(
    factors: pd.DataFrame,
    symbols: Sequence[str] | None = None,
    dummies: Sequence[str] = DUMMIES_DEFAULT,
    n_centre: int = 1,
    base_seed: int = 0,
    matrix: str = "paper",
) -> pd.DataFrame:
    """Plackett–Burman screening design plus centre points.

    Parameters
    ----------
    factors
        Factors table from :func:`analysis.tables.read_factors`.
    symbols
        Real factors, default every factor of the table (A–H).
    dummies
        Dummy (virtual) columns whose effects estimate the error.
    n_centre
        Centre points appended after the factorial runs (all coded 0).
    base_seed
        Base of the run seeds.
    matrix
        ``"paper"`` (default): the paper's Table 3, rows and signs as printed, its centre
        point as run 5 (needs the factors A–H and dummies J, K, L; ``n_centre`` other than
        1 drops run 5 or appends further centre points); ``"generated"``: pyDOE3's
        matrix for any number of columns, centre points appended.

    Returns
    -------
    pandas.DataFrame
        The design table; for 8 factors + 3 dummies, 12 factorial runs + ``n_centre``.
    """
    symbols = list(factors.index) if symbols is None else list(symbols)
    _check_symbols(factors, symbols)
    clash = sorted(set(dummies) & set(factors.index))
    if clash:
        raise InputError(f"`dummies`: {', '.join(clash)} is a real factor in the factors table")
    if n_centre < 0:
        raise InputError("`n_centre`: the number of centre points cannot be negative")
    columns = symbols + list(dummies)
    if matrix == "paper":
        if tuple(columns) != PAPER_PB_COLUMNS:
            raise InputError(f"`matrix` paper: Table 3 has the columns {','.join(PAPER_PB_COLUMNS)}; "
                             f"got {','.join(columns)} (use `matrix` generated for other factors)")
        rows = np.array(PAPER_PB_ROWS, dtype=float)
        if n_centre == 0:
            rows = rows[np.any(rows != 0, axis=1)]
        coded_rows = np.vstack([rows, np.zeros((max(n_centre - 1, 0), len(columns)))])
    elif matrix == "generated":
        coded_rows = np.vstack([pyDOE3.pbdesign(len(columns)).astype(float), np.zeros((n_centre, len(columns)))])
    else:
        raise InputError(f"`matrix`: {matrix!r} is unknown; allowed: {', '.join(PB_MATRICES)}")
    coded = pd.DataFrame(coded_rows, columns=columns)
    return _assemble("pb", factors, coded, {}, {}, base_seed)


def steepest_ascent(
    factors: pd.DataFrame,
    symbols: Sequence[str],
    start: Sequence[float],
    n_steps: int,
    step: Sequence[float] | None = None,
    direction: Sequence[float] | None = None,
    coded_step: float = 1.0,
    base_seed: int = 0,
) -> pd.DataFrame:
    """A steepest-ascent (or descent) path: ``n_steps`` points from ``start``.

    Parameters
    ----------
    factors
        Factors table.
    symbols
        Factors moved along the path (e.g. E, F, G); the others stay at their middle.
    start
        Actual value of each moved factor at step 1.
    n_steps
        Number of points on the path (≥ 2).
    step
        Actual-unit increment of each factor per step (the paper's Table 5:
        0.1, 0.07, 0.03). Give either this or ``direction``.
    direction
        Direction in coded units (e.g. the screening effects); the factor with the
        largest |component| moves ``coded_step`` coded units per step and the others
        proportionally (Montgomery, *Design and Analysis of Experiments*, §11.2).
    coded_step
        Coded-unit step of the leading factor when ``direction`` is used.
    base_seed
        Base of the run seeds.

    Returns
    -------
    pandas.DataFrame
        Design table with a ``step`` column; coded columns are relative to the
        factors table's ranges, so they run beyond ±1 along a long path.
    """
    symbols = list(symbols)
    _check_symbols(factors, symbols)
    k = len(symbols)
    if len(start) != k:
        raise InputError(f"`start`: expected {k} values (one per factor of `symbols`), got {len(start)}")
    if n_steps < 2:
        raise InputError("`n_steps`: a path needs at least 2 steps")
    if (step is None) == (direction is None):
        raise InputError("give exactly one of `step` (actual increments) or `direction` (coded)")
    half = factors.loc[symbols, "half_range"].to_numpy()
    if step is not None:
        if len(step) != k:
            raise InputError(f"`step`: expected {k} values, got {len(step)}")
        increment = np.asarray(step, dtype=float)
    else:
        d = np.asarray(direction, dtype=float)
        if len(d) != k:
            raise InputError(f"`direction`: expected {k} values, got {len(d)}")
        if not np.any(d):
            raise InputError("`direction`: all components are zero")
        increment = coded_step * d / np.max(np.abs(d)) * half
    if not np.any(increment):
        raise InputError("`step`: all increments are zero; the path would not move")
    actual = np.asarray(start, dtype=float) + np.outer(np.arange(n_steps), increment)
    centre = factors.loc[symbols, "centre"].to_numpy()
    coded = pd.DataFrame(np.round((actual - centre) / half, 10), columns=symbols)
    return _assemble("steepest", factors, coded, {}, {}, base_seed, {"step": np.arange(1, n_steps + 1)})


def box_behnken(
    factors: pd.DataFrame,
    symbols: Sequence[str],
    low: Sequence[float] | None = None,
    high: Sequence[float] | None = None,
    n_centre: int = 3,
    base_seed: int = 0,
) -> pd.DataFrame:
    """Box–Behnken design (pyDOE3) for k ≥ 3 factors with ``n_centre`` centre points.

    Parameters
    ----------
    factors
        Factors table.
    symbols
        The design's factors (e.g. E, F, G).
    low, high
        Actual values at coded −1 and +1 (default: the factors table's). The paper
        uses E 0.20–0.40, F 0.31–0.45, G 0.04–0.10 (steps 1 and 3 of Table 5).
    n_centre
        Centre points (the paper: 3).
    base_seed
        Base of the run seeds.

    Returns
    -------
    pandas.DataFrame
        Design table, 12 + ``n_centre`` runs for k = 3.
    """
    symbols = list(symbols)
    _check_symbols(factors, symbols)
    k = len(symbols)
    if k < 3:
        raise InputError(f"`symbols`: a Box-Behnken design needs at least 3 factors, got {k}")
    if n_centre < 1:
        raise InputError("`n_centre`: a Box-Behnken design needs at least 1 centre point")
    lo = factors.loc[symbols, "low"].to_numpy() if low is None else np.asarray(low, dtype=float)
    hi = factors.loc[symbols, "high"].to_numpy() if high is None else np.asarray(high, dtype=float)
    if len(lo) != k or len(hi) != k:
        raise InputError(f"`low`/`high`: expected {k} values each (one per factor)")
    if np.any(lo >= hi):
        sym = symbols[int(np.flatnonzero(lo >= hi)[0])]
        raise InputError(f"`low`/`high`: factor {sym}: low must be below high")
    coded = pd.DataFrame(pyDOE3.bbdesign(k, center=n_centre), columns=symbols)
    centre = dict(zip(symbols, (lo + hi) / 2))
    half = dict(zip(symbols, (hi - lo) / 2))
    return _assemble("bbd", factors, coded, centre, half, base_seed)


def verification(
    factors: pd.DataFrame,
    point: dict[str, float],
    n_repeats: int = 3,
    base_seed: int = 0,
) -> pd.DataFrame:
    """Repeated runs at one point, each with its own seed.

    Parameters
    ----------
    factors
        Factors table.
    point
        Actual value by symbol for the set factors (e.g. E=0.26, F=0.38, G=0.08);
        the others are at their middle level.
    n_repeats
        Number of runs (the paper: 3).
    base_seed
        Base of the run seeds.

    Returns
    -------
    pandas.DataFrame
        Design table; coded columns relative to the factors table's ranges.
    """
    _check_symbols(factors, list(point), "point")
    if n_repeats < 1:
        raise InputError("`n_repeats`: need at least 1 run")
    coded = pd.DataFrame(
        {s: np.full(n_repeats, round((v - factors.at[s, "centre"]) / factors.at[s, "half_range"], 10))
         for s, v in point.items()}
    )
    return _assemble("verify", factors, coded, {}, {}, base_seed)


def _check_symbols(factors: pd.DataFrame, symbols: Sequence[str], parameter: str = "symbols") -> None:
    """Refuse no factors, or a symbol not in the factors table (the message names ``parameter``)."""
    if not symbols:
        raise InputError(f"`{parameter}`: no factors given")
    unknown = [s for s in symbols if s not in factors.index]
    if unknown:
        raise InputError(
            f"`{parameter}`: {', '.join(unknown)} not in the factors table; allowed are {', '.join(factors.index)}"
        )
