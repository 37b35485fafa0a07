"""Verification statistics: repeated simulations at the chosen point vs a measured value.

``python -m analysis verify SIMULATED.csv --response COL --measured VALUE [--alpha 0.05] [--json]``

Definitions (the paper's, checked in ``tests/test_verification.py``):

- relative error of run i: e_i = 100·|y_i − m|/m, in %;
- ``mean_relative_error_pct``: the mean of the e_i — the paper's "average error"
  (28.55°, 28.05°, 28.37° vs 28.14° give 0.865 %, printed 0.86 %; the error of the
  mean angle, 100·|ȳ − m|/m = 0.65 %, is reported as ``relative_error_of_mean_pct``);
- ``error_of_mean_pct``: the standard error of that mean, sd(e_i)/√n (ddof = 1), in
  percentage points;
- ``t_test_p``: two-sided one-sample t-test of the y_i against m (n − 1 df).
"""
from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from analysis.errors import InputError
from analysis.tables import numeric_column

__all__ = ["verify_values", "verify"]


def verify_values(values: np.ndarray, measured: float, alpha: float = 0.05) -> dict[str, Any]:
    """Relative errors and the one-sample t-test of simulated ``values`` against ``measured``.

    Parameters
    ----------
    values
        Simulated responses (e.g. repose angles, degrees), at least 2.
    measured
        The measured value, same unit, non-zero.
    alpha
        Level of the t-test's ``significant`` flag.

    Returns
    -------
    dict
        ``n``, ``mean``, ``std``, ``measured``, ``relative_errors_pct`` (list),
        ``mean_relative_error_pct``, ``error_of_mean_pct``,
        ``relative_error_of_mean_pct``, ``t``, ``df``, ``t_test_p``,
        ``significant`` (p < alpha: the simulation differs from the measurement).
    """
    y = np.asarray(values, dtype=float)
    if len(y) < 2:
        raise InputError(f"too few runs: {len(y)}; a t-test needs at least 2 repeated simulations")
    if measured == 0 or not np.isfinite(measured):
        raise InputError(f"`measured`: {measured} cannot be a reference for relative errors (non-zero, finite)")
    rel = 100 * np.abs(y - measured) / abs(measured)
    if np.ptp(y) == 0:  # no spread: the t statistic is undefined unless the mean equals m
        t, p = (0.0, 1.0) if y[0] == measured else (float("inf") * np.sign(y[0] - measured), 0.0)
    else:
        res = stats.ttest_1samp(y, measured)
        t, p = float(res.statistic), float(res.pvalue)
    return {
        "n": len(y),
        "mean": float(y.mean()),
        "std": float(y.std(ddof=1)),
        "measured": measured,
        "relative_errors_pct": rel.tolist(),
        "mean_relative_error_pct": float(rel.mean()),
        "error_of_mean_pct": float(rel.std(ddof=1) / np.sqrt(len(y))),
        "relative_error_of_mean_pct": float(100 * abs(y.mean() - measured) / abs(measured)),
        "t": t,
        "df": len(y) - 1,
        "t_test_p": p,
        "alpha": alpha,
        "significant": bool(p < alpha),
    }


def verify(table: pd.DataFrame, response: str, measured: float, alpha: float = 0.05) -> dict[str, Any]:
    """:func:`verify_values` on a table's response column (every row is used; bad cells raise)."""
    if not 0 < alpha < 1:
        raise InputError(f"`alpha`: {alpha} is not between 0 and 1")
    out = verify_values(numeric_column(table, response), measured, alpha)
    if "run_id" in table.columns:
        out["run_ids"] = table["run_id"].astype(str).tolist()
    return {"response": response, **out}
