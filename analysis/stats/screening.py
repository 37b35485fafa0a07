"""Plackett–Burman screening: effects, their significance, curvature.

``python -m analysis screen TABLE.csv --response COL [--factors A,B,...] [--dummies J,K,L] [--alpha 0.05] [--json]``

Conventions (Design-Expert's, checked against the paper's Table 4 in
``tests/test_screening.py``), for N factorial (±1) runs and n_c centre runs:

- effect = mean(y at +1) − mean(y at −1);
- SS = N·effect²/4;
- contribution % = 100·SS / total corrected SS of *all* runs, centre points included
  (this is what reproduces Table 4's percentages);
- error: the dummy columns' SS pooled with the centre points' pure error,
  df = n_dummies + n_c − 1; t = effect/√(4·MS_E/N), two-sided p with the error df;
- Lenth's pseudo standard error (Lenth 1989, *Technometrics* 31:469) from all
  factor and dummy effects: s0 = 1.5·median|e|, PSE = 1.5·median{|e| : |e| < 2.5·s0},
  margin of error ME = t(1 − α/2; m/3)·PSE, simultaneous SME with
  γ = (1 + (1 − α)^(1/m))/2; an effect is significant when |e| > ME;
- curvature: SS = N·n_c·(ȳ_c − ȳ_f)²/(N + n_c), F against the same error.

The significant list uses the dummy-error t-test; when the error has no degrees of
freedom (no dummies, one centre point) it falls back to Lenth's test and says so.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import pandas as pd
from scipy import stats

from analysis.errors import InputError
from analysis.tables import SYMBOL_RE, coded_column, numeric_column, require_columns, row_label

__all__ = ["DEFAULT_DUMMIES", "lenth", "screen_arrays", "screen", "effects_table"]

DEFAULT_DUMMIES: tuple[str, ...] = ("J", "K", "L")


def lenth(effects: np.ndarray, alpha: float = 0.05) -> dict[str, float]:
    """Lenth's pseudo standard error and margins of error for unreplicated contrasts.

    Parameters
    ----------
    effects
        All m estimated effects (factors and dummies).
    alpha
        Significance level of the individual margin of error ME.

    Returns
    -------
    dict
        ``pse``, ``df`` (= m/3), ``me`` (individual) and ``sme`` (simultaneous).
    """
    a = np.abs(np.asarray(effects, dtype=float))
    m = len(a)
    s0 = 1.5 * np.median(a)
    trimmed = a[a < 2.5 * s0]
    pse = 1.5 * np.median(trimmed) if len(trimmed) else float("nan")
    d = m / 3.0
    gamma = (1 + (1 - alpha) ** (1 / m)) / 2
    return {
        "pse": float(pse),
        "df": d,
        "me": float(stats.t.ppf(1 - alpha / 2, d) * pse),
        "sme": float(stats.t.ppf(gamma, d) * pse),
    }


def screen_arrays(
    coded: np.ndarray,
    y: np.ndarray,
    names: Sequence[str],
    n_dummies: int,
    alpha: float = 0.05,
) -> dict[str, Any]:
    """Screening statistics from a coded matrix whose last ``n_dummies`` columns are dummies.

    Parameters
    ----------
    coded
        n × m coded levels; rows all ±1 are factorial runs, rows all 0 centre points.
        The factorial part must be balanced and orthogonal (checked).
    y
        Response, one per row.
    names
        Column symbols, factors first, then dummies.
    n_dummies
        How many trailing columns are dummies.
    alpha
        Significance level.

    Returns
    -------
    dict
        The JSON-ready result (see :func:`screen`).
    """
    coded = np.asarray(coded, dtype=float)
    y = np.asarray(y, dtype=float)
    m = coded.shape[1]
    names = list(names)
    centre = np.all(coded == 0, axis=1)
    factorial = ~centre
    xf, yf, yc = coded[factorial], y[factorial], y[centre]
    n_f, n_c = len(yf), len(yc)
    if n_f < m + 1:
        raise InputError(
            f"too few runs for the model: {n_f} factorial runs cannot estimate {m} effects and the mean"
        )
    effects = 2 * xf.T @ yf / n_f  # mean(+) − mean(−) for a balanced column
    sum_sq = n_f * effects**2 / 4
    ss_total = float(np.sum((y - y.mean()) ** 2))

    pe_ss = float(np.sum((yc - yc.mean()) ** 2)) if n_c > 1 else 0.0
    err_ss = float(sum_sq[m - n_dummies:].sum()) + pe_ss
    err_df = n_dummies + max(n_c - 1, 0)
    ms_err = err_ss / err_df if err_df > 0 else float("nan")
    if ms_err == 0:
        raise InputError("`response`: the dummy columns and centre points show no error at all (a response "
                         "the design explains exactly, such as a factor column): nothing to test the effects against")
    with np.errstate(divide="ignore", invalid="ignore"):
        t = effects / np.sqrt(4 * ms_err / n_f) if err_df > 0 else np.full(m, np.nan)
    p = 2 * stats.t.sf(np.abs(t), err_df) if err_df > 0 else np.full(m, np.nan)

    n_fac = m - n_dummies
    fac_names = names[:n_fac]
    order = np.argsort(-np.abs(effects[:n_fac]), kind="stable")
    rank = np.empty(n_fac, dtype=int)
    rank[order] = np.arange(1, n_fac + 1)

    len_stats = lenth(effects, alpha)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_lenth = effects / len_stats["pse"]
    by_rank = [fac_names[i] for i in order]
    lenth_sig = [s for s in by_rank if abs(effects[names.index(s)]) > len_stats["me"]]
    if err_df > 0:
        significant = [s for s in by_rank if p[names.index(s)] < alpha]
        basis = "t-test with the dummy/pure error"
    else:
        significant = lenth_sig
        basis = "Lenth (the error has no degrees of freedom)"

    def row(i: int) -> dict[str, Any]:
        return {
            "effect": effects[i],
            "coefficient": effects[i] / 2,
            "sum_sq": sum_sq[i],
            "contribution_pct": 100 * sum_sq[i] / ss_total if ss_total > 0 else float("nan"),
            "t": t[i],
            "p_value": p[i],
            "lenth_t": t_lenth[i],
        }

    effects_out = {s: {**row(i), "rank": int(rank[i])} for i, s in enumerate(fac_names)}
    dummies_out = {s: row(n_fac + j) for j, s in enumerate(names[n_fac:])}

    mean_f = float(yf.mean())
    if n_c:
        diff = float(yc.mean()) - mean_f
        ss_curv = n_f * n_c * diff**2 / (n_f + n_c)
        f_curv = ss_curv / ms_err if err_df > 0 else float("nan")
        p_curv = float(stats.f.sf(f_curv, 1, err_df)) if err_df > 0 else float("nan")
        curvature = {
            "centre_mean": float(yc.mean()),
            "factorial_mean": mean_f,
            "difference": diff,
            "sum_sq": ss_curv,
            "F": f_curv,
            "p_value": p_curv,
            "significant": bool(err_df > 0 and p_curv < alpha),
            "n_centre": n_c,
        }
    else:
        curvature = {
            "centre_mean": None, "factorial_mean": mean_f, "difference": None, "sum_sq": None,
            "F": None, "p_value": None, "significant": False, "n_centre": 0,
            "note": "no centre points: curvature cannot be tested",
        }
    return {
        "n_runs": len(y),
        "n_factorial": n_f,
        "n_centre": n_c,
        "alpha": alpha,
        "effects": effects_out,
        "dummies": dummies_out,
        "error": {"sum_sq": err_ss, "df": err_df, "mean_sq": ms_err},
        "total_sum_sq": ss_total,
        "significant": significant,
        "significance_basis": basis,
        "lenth": {**len_stats, "significant": lenth_sig},
        "curvature": curvature,
    }


def screen(
    table: pd.DataFrame,
    response: str,
    factors: Sequence[str] | None = None,
    dummies: Sequence[str] | None = None,
    alpha: float = 0.05,
) -> dict[str, Any]:
    """Screen a Plackett–Burman (or any balanced orthogonal two-level) table.

    Parameters
    ----------
    table
        One row per run: coded columns (−1/0/+1) named by symbol, the response;
        centre points have every coded column at 0. Other columns are ignored.
    response
        Response column (e.g. ``angle_height_deg``, degrees).
    factors
        Real factors. Default: every column named like a symbol (``A``, ``X1``)
        that is not a dummy or the response.
    dummies
        Dummy columns for the error. Default: those of J, K, L the table has.
    alpha
        Significance level of the t-tests, Lenth's ME and the curvature test.

    Returns
    -------
    dict
        ``effects`` (by factor: ``effect``, ``coefficient`` = effect/2, ``sum_sq``,
        ``contribution_pct``, ``t``, ``p_value``, ``lenth_t``, ``rank`` by |effect|),
        ``dummies`` (the same without rank), ``error``, ``significant`` (factors by
        rank), ``significance_basis``, ``lenth`` (``pse``, ``df``, ``me``, ``sme``,
        ``significant``), ``curvature`` (``centre_mean``, ``factorial_mean``,
        ``difference`` = centre − factorial, ``sum_sq``, ``F``, ``p_value``,
        ``significant``), run counts and ``alpha``.
    """
    if not 0 < alpha < 1:
        raise InputError(f"`alpha`: {alpha} is not between 0 and 1")
    require_columns(table, [response], "response column")
    if dummies is None:
        dummies = [d for d in DEFAULT_DUMMIES if d in table.columns]
    dummies = list(dummies)
    if factors is None:
        factors = [c for c in table.columns if SYMBOL_RE.match(c) and c not in dummies and c != response]
        if not factors:
            raise InputError(
                f"{table.attrs.get('source', 'table')}: no coded factor columns (named like A or X1) found"
            )
    factors = list(factors)
    both = sorted(set(factors) & set(dummies))
    if both:
        raise InputError(f"`factors`/`dummies`: {', '.join(both)} named as both factor and dummy")
    if response in factors + dummies:
        raise InputError(f"`response`: '{response}' is also a factor or dummy column")
    columns = factors + dummies
    require_columns(table, columns, "coded column")
    coded = np.column_stack([coded_column(table, c) for c in columns])
    y = numeric_column(table, response)
    _check_two_level(table, coded, columns)
    out = screen_arrays(coded, y, columns, len(dummies), alpha)
    return {"response": response, "factors": factors, "dummy_columns": dummies, **out}


def effects_table(result: dict[str, Any]) -> pd.DataFrame:
    """The factors' effects of a :func:`screen` result as a tidy table, by rank.

    Columns: ``symbol``; ``effect`` and ``coefficient`` (response units, e.g. degrees);
    ``sum_sq`` (response units squared); ``contribution_pct`` (%); ``t``; ``p_value``;
    ``lenth_t``; ``rank`` (1 = largest |effect|).
    """
    df = pd.DataFrame(result["effects"]).T.rename_axis("symbol").reset_index()
    return df.astype({c: float for c in df.columns if c not in ("symbol", "rank")}).astype({"rank": int}) \
        .sort_values("rank", ignore_index=True)


def _check_two_level(table: pd.DataFrame, coded: np.ndarray, columns: list[str]) -> None:
    """Rows all ±1 or all 0; factorial columns balanced and mutually orthogonal."""
    zero = coded == 0
    mixed = zero.any(axis=1) & ~zero.all(axis=1)
    if mixed.any():
        i = int(np.flatnonzero(mixed)[0])
        raise InputError(
            f"{row_label(table, i)}: mixes 0 with ±1; a screening run is all ±1 (factorial) or all 0 (centre)"
        )
    xf = coded[~zero.all(axis=1)]
    if len(xf) == 0:
        raise InputError("the table has only centre points; a screening design needs ±1 runs")
    if len(xf) < len(columns) + 1:
        raise InputError(f"too few runs for the model: {len(xf)} factorial runs cannot estimate "
                         f"{len(columns)} effects ({', '.join(columns)}) and the mean")
    sums = xf.sum(axis=0)
    if np.any(sums != 0):
        j = int(np.flatnonzero(sums != 0)[0])
        n_plus = int(np.sum(xf[:, j] > 0))
        raise InputError(
            f"coded column '{columns[j]}' is unbalanced ({n_plus} runs at +1, {len(xf) - n_plus} at -1); "
            "a Plackett-Burman column has as many +1 as -1"
        )
    gram = xf.T @ xf
    off = np.abs(gram - np.diag(np.diag(gram))) > 1e-9
    if off.any():
        i, j = map(int, np.argwhere(off)[0])
        raise InputError(
            f"coded columns '{columns[i]}' and '{columns[j]}' are not orthogonal; "
            "effects of a non-orthogonal design are confounded"
        )
