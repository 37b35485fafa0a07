"""Quadratic response surface: ANOVA, reduction, diagnostics, solving for a target.

``python -m analysis rsm TABLE.csv --response COL --factors E,F,G [--alpha 0.10] [--target T]
[--rule centre|reference --reference E=0.468,...] [--json]``

Where a factor's actual values come from: for a symbol such as ``E``, the column
named by its parameter in the factors table (``mu_s_qq``) if the table has one
(as design tables do), else the column named by the symbol itself (as in the
paper's Table 6, ``tests/data/paper_table6_bbd.csv``). Coding takes each factor's
centre and half-range from the table: x = (X − (max+min)/2) / ((max−min)/2).

Statistics follow Design-Expert (DESIGN.md, "Statistics conventions"), checked
against the paper's Tables 7 and 8 in ``tests/test_rsm.py``:

- terms in coded units, named ``E``, ``E:F``, ``E^2``; Type III (partial) SS of a
  one-df term j is b_j² / [(XᵀX)⁻¹]_jj, F against the residual mean square;
- lack of fit: pure error from runs at identical factor settings,
  F = MS_LOF/MS_PE;
- std. dev. = √MS_res, CV % = 100·std.dev./ȳ, adj R² and pred R² (PRESS) as usual,
  adequate precision = (max ŷ − min ŷ)/√(p·MS_res/n) over the design points;
- reduction: backward elimination at ``--alpha`` (default 0.10) of the least
  significant term whose removal keeps the model hierarchical (a main effect stays
  while an interaction or square containing it does).

Diagnostics per run: residual, leverage h, internally and externally studentized
residuals, Cook's distance. A run is flagged influential when its externally
studentized residual exceeds the Bonferroni outlier limit t(1 − 0.05/(2n); n−p−1)
(so at most 5 % of models with nothing wrong get any flag) or h ≈ 1 (the model
passes through it); runs whose Cook's distance exceeds the median of F(p, n−p)
are listed separately. Normality: Shapiro–Wilk on the residuals.

Solving for a target T with the reduced model: the iso-surface ŷ(x) = T in the coded
cube [−1, 1]^k is sampled exactly (ŷ is quadratic along each axis, so each grid line
is solved in closed form); ``solution_set`` is the per-factor (min, max) of that
surface in actual units. The chosen point is the point of the surface closest, in
coded units, to the design centre (``--rule centre``, default) or to a reference
point given in actual units (``--rule reference --reference E=...``), refined by
SLSQP from the nearest sample. If T is not reached in the cube, the point whose
prediction is closest to T is reported with ``target_reached: false``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
import pandas as pd
from scipy import optimize, stats

from analysis.errors import InputError
from analysis.tables import numeric_column, require_columns

__all__ = ["Term", "full_quadratic_terms", "term_name", "model_matrix", "Coding", "ModelFit", "fit_model",
           "backward_eliminate", "solve_target", "factor_columns", "fit_table", "analyse"]

Term = tuple[int, ...]  # () intercept, (i,) linear, (i, j) i<j interaction, (i, i) square


def full_quadratic_terms(k: int) -> list[Term]:
    """Terms of the full quadratic in Design-Expert's order: intercept, linear, interactions, squares."""
    return (
        [()]
        + [(i,) for i in range(k)]
        + [(i, j) for i in range(k) for j in range(i + 1, k)]
        + [(i, i) for i in range(k)]
    )


def term_name(term: Term, symbols: Sequence[str]) -> str:
    """``()`` → ``Intercept``, ``(0,)`` → ``E``, ``(0, 1)`` → ``E:F``, ``(0, 0)`` → ``E^2``."""
    if not term:
        return "Intercept"
    if len(term) == 1:
        return symbols[term[0]]
    i, j = term
    return f"{symbols[i]}^2" if i == j else f"{symbols[i]}:{symbols[j]}"


def model_matrix(x: np.ndarray, terms: Sequence[Term]) -> np.ndarray:
    """Columns of the model for coded points ``x`` (n × k)."""
    x = np.atleast_2d(x)
    cols = [np.prod(x[:, list(t)], axis=1) if t else np.ones(len(x)) for t in terms]
    return np.column_stack(cols)


@dataclass(frozen=True)
class Coding:
    """Coding of actual factor values: x = (X − centre)/half_range.

    Attributes
    ----------
    symbols
        Factor symbols, in model order.
    centre, half_range
        Actual units, one per factor.
    """

    symbols: tuple[str, ...]
    centre: np.ndarray
    half_range: np.ndarray

    @classmethod
    def from_actual(cls, symbols: Sequence[str], actual: np.ndarray) -> "Coding":
        """Centre and half-range from each column's min and max."""
        lo, hi = actual.min(axis=0), actual.max(axis=0)
        return cls(tuple(symbols), (lo + hi) / 2, (hi - lo) / 2)

    def code(self, actual: np.ndarray) -> np.ndarray:
        """Actual → coded."""
        return (np.asarray(actual, dtype=float) - self.centre) / self.half_range

    def decode(self, coded: np.ndarray) -> np.ndarray:
        """Coded → actual."""
        return self.centre + self.half_range * np.asarray(coded, dtype=float)


@dataclass
class ModelFit:
    """A least-squares fit of ``terms`` in coded units, with Design-Expert's statistics.

    Attributes
    ----------
    terms
        Model terms (see :data:`Term`).
    coding
        Coding of the factors.
    x, y
        Coded design points (n × k) and responses.
    coef
        Coded-unit coefficients, one per term.
    xtx_inv
        (XᵀX)⁻¹.
    groups
        Index of the distinct design point of each run (for pure error).
    run_ids
        Run labels for the diagnostics.
    """

    terms: list[Term]
    coding: Coding
    x: np.ndarray
    y: np.ndarray
    coef: np.ndarray
    xtx_inv: np.ndarray
    groups: np.ndarray
    run_ids: list[str]
    X: np.ndarray = field(repr=False)

    @property
    def n(self) -> int:
        return len(self.y)

    @property
    def p(self) -> int:
        return len(self.terms)

    @property
    def fitted(self) -> np.ndarray:
        return self.X @ self.coef

    @property
    def resid(self) -> np.ndarray:
        return self.y - self.fitted

    @property
    def df_resid(self) -> int:
        return self.n - self.p

    @property
    def ss_resid(self) -> float:
        return float(self.resid @ self.resid)

    @property
    def ms_resid(self) -> float:
        return self.ss_resid / self.df_resid

    @property
    def leverage(self) -> np.ndarray:
        return np.einsum("ij,jk,ik->i", self.X, self.xtx_inv, self.X)

    def names(self) -> list[str]:
        """Term names, ``Intercept`` first."""
        return [term_name(t, self.coding.symbols) for t in self.terms]

    def predict(self, coded: np.ndarray) -> np.ndarray:
        """Predicted response at coded points (m × k)."""
        return model_matrix(np.atleast_2d(coded), self.terms) @ self.coef

    def type3(self) -> pd.DataFrame:
        """Type III ANOVA of the terms: ``sum_sq``, ``df``, ``mean_sq``, ``F``, ``p_value``, by term name."""
        ss = self.coef**2 / np.diag(self.xtx_inv)
        f = ss / self.ms_resid
        p = stats.f.sf(f, 1, self.df_resid)
        df = pd.DataFrame({"sum_sq": ss, "df": 1, "mean_sq": ss, "F": f, "p_value": p}, index=self.names())
        return df.drop(index="Intercept")

    def lack_of_fit(self) -> dict[str, float]:
        """Lack of fit vs pure error: SS, df, mean squares, F and p (NaN parts if not testable)."""
        means = np.bincount(self.groups, weights=self.y) / np.bincount(self.groups)
        ss_pe = float(np.sum((self.y - means[self.groups]) ** 2))
        df_pe = self.n - int(self.groups.max()) - 1
        ss_lof = self.ss_resid - ss_pe
        df_lof = self.df_resid - df_pe
        ok = df_pe > 0 and df_lof > 0
        f = (ss_lof / df_lof) / (ss_pe / df_pe) if ok and ss_pe > 0 else float("nan")
        p = float(stats.f.sf(f, df_lof, df_pe)) if np.isfinite(f) else float("nan")
        return {"ss_lof": ss_lof, "df_lof": df_lof, "ss_pe": ss_pe, "df_pe": df_pe, "F": f, "p_value": p}

    def summary_stats(self) -> dict[str, float]:
        """R², adjusted and predicted R², PRESS, std. dev., mean, CV % and adequate precision."""
        ss_tot = float(np.sum((self.y - self.y.mean()) ** 2))
        h = self.leverage
        with np.errstate(divide="ignore", invalid="ignore"):
            press = float(np.sum((self.resid / (1 - h)) ** 2)) if np.all(h < 1 - 1e-10) else float("nan")
        s = float(np.sqrt(self.ms_resid))
        fit = self.fitted
        return {
            "r2": 1 - self.ss_resid / ss_tot,
            "r2_adj": 1 - (self.ss_resid / self.df_resid) / (ss_tot / (self.n - 1)),
            "r2_pred": 1 - press / ss_tot,
            "press": press,
            "std_dev": s,
            "mean": float(self.y.mean()),
            "cv_pct": 100 * s / float(self.y.mean()),
            "adeq_precision": float((fit.max() - fit.min()) / np.sqrt(self.p * self.ms_resid / self.n)),
            "ss_total": ss_tot,
        }

    def coef_actual(self) -> dict[str, float]:
        """Coefficients of the same polynomial in actual units (substituting x = (X − c)/h)."""
        a = 1 / self.coding.half_range
        d = -self.coding.centre / self.coding.half_range
        out = {t: 0.0 for t in self.terms}
        for t, b in zip(self.terms, self.coef):
            if not t:
                out[()] += b
            elif len(t) == 1:
                (i,) = t
                out[(i,)] += b * a[i]
                out[()] += b * d[i]
            else:  # b·(a_i X_i + d_i)(a_j X_j + d_j); i == j for a square
                i, j = t
                out[t] += b * a[i] * a[j]
                out[(i,)] += b * a[i] * d[j]
                out[(j,)] += b * d[i] * a[j]
                out[()] += b * d[i] * d[j]
        return {term_name(t, self.coding.symbols): float(v) for t, v in out.items()}

    def prediction_interval(self, coded: np.ndarray, level: float = 0.95) -> tuple[float, float]:
        """Interval for one new run at a coded point: ŷ ± t·s·√(1 + x₀ᵀ(XᵀX)⁻¹x₀)."""
        x0 = model_matrix(np.atleast_2d(coded), self.terms)[0]
        half = stats.t.ppf((1 + level) / 2, self.df_resid) * np.sqrt(self.ms_resid * (1 + x0 @ self.xtx_inv @ x0))
        yhat = float(x0 @ self.coef)
        return yhat - half, yhat + half

    def diagnostics(self) -> dict[str, Any]:
        """Residual diagnostics per run, flagged influential runs and Shapiro–Wilk normality."""
        h = self.leverage
        e = self.resid
        n, p = self.n, self.p
        with np.errstate(divide="ignore", invalid="ignore"):
            r = e / np.sqrt(self.ms_resid * (1 - h))
            dfe = n - p - 1
            t_ext = r * np.sqrt(dfe / (n - p - r**2)) if dfe > 0 else np.full(n, np.nan)
            cook = r**2 * h / (p * (1 - h))
        t_lim = float(stats.t.ppf(1 - 0.05 / (2 * n), dfe)) if dfe > 0 else float("nan")
        cook_lim = float(stats.f.ppf(0.5, p, n - p))
        # Cook's median-F rule flags often in small designs with high-leverage edge
        # points (about 1 null BBD in 5), so it is listed but does not decide "influential".
        flag = (h > 1 - 1e-8) | (np.abs(t_ext) > t_lim)
        high_cook = cook > cook_lim
        sw = stats.shapiro(e) if n >= 3 and np.ptp(e) > 0 else None
        runs = [
            {
                "run_id": self.run_ids[i], "actual": self.y[i], "predicted": self.fitted[i], "residual": e[i],
                "leverage": h[i], "studentized": r[i], "ext_studentized": t_ext[i], "cooks_d": cook[i],
                "influential": bool(flag[i]),
            }
            for i in range(n)
        ]
        return {
            "shapiro_w": float(sw.statistic) if sw else float("nan"),
            "shapiro_p": float(sw.pvalue) if sw else float("nan"),
            "ext_studentized_limit": t_lim,
            "cooks_d_limit": cook_lim,
            "influential": [self.run_ids[i] for i in np.flatnonzero(flag)],
            "cooks_d_above_limit": [self.run_ids[i] for i in np.flatnonzero(high_cook)],
            "runs": runs,
        }

    def report(self) -> dict[str, Any]:
        """The JSON-ready summary: terms, coefficients, ANOVA, fit statistics, diagnostics."""
        anova = self.type3()
        lof = self.lack_of_fit()
        st = self.summary_stats()
        ss_model = st["ss_total"] - self.ss_resid
        df_model = self.p - 1
        f_model = (ss_model / df_model) / self.ms_resid if df_model else float("nan")
        names = self.names()
        return {
            "terms": names[1:],
            "coef_coded": dict(zip(names, self.coef.tolist())),
            "coef_actual": self.coef_actual(),
            "anova": {t: {k: row[k] for k in ("sum_sq", "df", "mean_sq", "F", "p_value")}
                      for t, row in anova.iterrows()},
            "anova_summary": {
                "model": {"sum_sq": ss_model, "df": df_model, "F": f_model,
                          "p_value": float(stats.f.sf(f_model, df_model, self.df_resid)) if df_model else None},
                "residual": {"sum_sq": self.ss_resid, "df": self.df_resid, "mean_sq": self.ms_resid},
                "lack_of_fit": {"sum_sq": lof["ss_lof"], "df": lof["df_lof"], "F": lof["F"],
                                "p_value": lof["p_value"]},
                "pure_error": {"sum_sq": lof["ss_pe"], "df": lof["df_pe"]},
                "total": {"sum_sq": st["ss_total"], "df": self.n - 1},
            },
            **{k: st[k] for k in ("r2", "r2_adj", "r2_pred", "press", "std_dev", "mean", "cv_pct", "adeq_precision")},
            "lack_of_fit_p": lof["p_value"],
            "diagnostics": self.diagnostics(),
        }


def fit_model(
    x: np.ndarray,
    y: np.ndarray,
    terms: Sequence[Term],
    coding: Coding,
    run_ids: Sequence[str] | None = None,
    require_lack_of_fit: bool = True,
) -> ModelFit:
    """Least-squares fit of ``terms`` at coded points ``x``.

    Parameters
    ----------
    x
        Coded design points, n × k.
    y
        Responses, length n.
    terms
        Model terms, intercept first.
    coding
        Coding used (for names and actual-unit coefficients).
    run_ids
        Labels of the runs (default 1…n).
    require_lack_of_fit
        Raise unless lack of fit can be tested (replicated points and df_LOF > 0).

    Returns
    -------
    ModelFit
    """
    terms = list(terms)
    n, p = len(y), len(terms)
    names = [term_name(t, coding.symbols) for t in terms]
    if n <= p:
        raise InputError(f"too few runs for the model: {n} runs for {p} terms ({', '.join(names)}); "
                         f"need at least {p + 1}")
    X = model_matrix(x, terms)
    for j in range(1, p + 1):  # name the first term the design cannot separate from the earlier ones
        if np.linalg.matrix_rank(X[:, :j]) < j:
            raise InputError(f"the design cannot estimate term {names[j - 1]}: its column depends on "
                             f"{', '.join(names[:j - 1])} (too few distinct levels or runs)")
    xtx_inv = np.linalg.inv(X.T @ X)
    coef = xtx_inv @ X.T @ y
    _, groups = np.unique(np.round(x, 9), axis=0, return_inverse=True)
    groups = groups.ravel()
    fit = ModelFit(terms, coding, np.asarray(x, float), np.asarray(y, float), coef, xtx_inv, groups,
                   list(run_ids) if run_ids is not None else [str(i + 1) for i in range(n)], X)
    if require_lack_of_fit:
        lof = fit.lack_of_fit()
        if lof["df_pe"] == 0:
            raise InputError("lack of fit needs replicated points (runs at identical factor settings, e.g. "
                             "centre points); the table has none (pass `require_lack_of_fit=False` to skip it)")
        if lof["df_lof"] <= 0:
            raise InputError(f"lack of fit has no degrees of freedom: the model has {p} terms for "
                             f"{int(groups.max()) + 1} distinct design points")
    return fit


def backward_eliminate(fit: ModelFit, alpha: float = 0.10, require_lack_of_fit: bool = True) -> ModelFit:
    """Backward elimination keeping hierarchy.

    Repeatedly refit without the term of largest Type III p-value above ``alpha``
    among the terms no other remaining term contains.

    Parameters
    ----------
    fit
        The starting (full) model.
    alpha
        Terms with p ≥ ``alpha`` are candidates for removal.
    require_lack_of_fit
        Passed to :func:`fit_model`.

    Returns
    -------
    ModelFit
        The reduced model.
    """
    current = fit
    while True:
        pvals = dict(zip(current.terms[1:], current.type3()["p_value"].to_numpy()))
        removable = [
            t for t in current.terms[1:]
            if not any(len(o) == 2 and len(t) == 1 and t[0] in o for o in current.terms)
        ]
        candidates = [t for t in removable if pvals[t] >= alpha]
        if not candidates:
            return current
        drop = max(candidates, key=lambda t: pvals[t])
        terms = [t for t in current.terms if t != drop]
        current = fit_model(current.x, current.y, terms, current.coding, current.run_ids, require_lack_of_fit)


def _surface_samples(fit: ModelFit, target: float, n_points: int = 20000) -> np.ndarray:
    """Points of the iso-surface ŷ = target inside [−1, 1]^k, solved exactly along grid lines."""
    k = len(fit.coding.symbols)
    g = max(3, int(round(n_points ** (1 / max(k - 1, 1))))) if k > 1 else 1
    axis = np.linspace(-1, 1, g)
    found = []
    for j in range(k):
        others = [i for i in range(k) if i != j]
        if others:
            mesh = np.stack(np.meshgrid(*[axis] * len(others), indexing="ij"), -1).reshape(-1, len(others))
        else:
            mesh = np.zeros((1, 0))
        pts = np.zeros((len(mesh), k))
        pts[:, others] = mesh
        f = []
        for v in (0.0, 1.0, -1.0):
            pts[:, j] = v
            f.append(fit.predict(pts))
        c0, f1, fm1 = f
        a, b, c = (f1 + fm1) / 2 - c0, (f1 - fm1) / 2, c0 - target
        for sign in (1.0, -1.0):
            with np.errstate(divide="ignore", invalid="ignore"):
                disc = b**2 - 4 * a * c
                quad = np.abs(a) > 1e-12 * (np.abs(b) + 1)
                root = np.where(quad, (-b + sign * np.sqrt(disc)) / (2 * a), -c / b)
            ok = np.isfinite(root) & (np.abs(root) <= 1) & (disc >= 0)
            if sign < 0:
                ok &= quad  # the linear case has one root, already taken
            sel = pts[ok].copy()
            sel[:, j] = root[ok]
            found.append(sel)
    return np.vstack(found) if found else np.zeros((0, k))


def solve_target(
    fit: ModelFit,
    target: float,
    reference: np.ndarray | None = None,
    level: float = 0.95,
) -> dict[str, Any]:
    """The point of the iso-surface ŷ = target in [−1, 1]^k chosen by an explicit rule.

    Parameters
    ----------
    fit
        The model to solve (normally the reduced one).
    target
        Response to hit (e.g. 28.14°).
    reference
        Coded reference point; ``None`` means the design centre (0, …, 0).
    level
        Coverage of the prediction interval.

    Returns
    -------
    dict
        One key per factor symbol (actual value), ``coded`` (by symbol),
        ``predicted``, ``target``, ``target_reached``, ``rule``, ``distance_coded``,
        ``prediction_interval`` ([low, high]), ``prediction_interval_level``,
        ``solution_set`` ({symbol: [min, max]} in actual units, ``None`` if not
        reached) and ``n_surface_points``.
    """
    symbols = fit.coding.symbols
    k = len(symbols)
    ref = np.zeros(k) if reference is None else np.asarray(reference, dtype=float)
    where = "the design centre" if reference is None else "the reference point"
    samples = _surface_samples(fit, target)
    bounds = [(-1.0, 1.0)] * k
    if len(samples):
        start = samples[np.argmin(np.sum((samples - ref) ** 2, axis=1))]
        res = optimize.minimize(
            lambda z: float(np.sum((z - ref) ** 2)), start, method="SLSQP", bounds=bounds,
            constraints=[{"type": "eq", "fun": lambda z: float(fit.predict(z)[0] - target)}],
            options={"ftol": 1e-12, "maxiter": 200},
        )
        z = np.clip(res.x, -1, 1)
        good = abs(fit.predict(z)[0] - target) < 1e-7 and np.sum((z - ref) ** 2) <= np.sum((start - ref) ** 2)
        chosen = z if good else start
        reached = True
        rule = f"point of the surface predicted = {target:g} inside the coded cube closest (coded units) to {where}"
    else:
        grid = np.stack(np.meshgrid(*[np.linspace(-1, 1, 11)] * k, indexing="ij"), -1).reshape(-1, k)
        start = grid[np.argmin(np.abs(fit.predict(grid) - target))]
        res = optimize.minimize(lambda z: float((fit.predict(z)[0] - target) ** 2), start,
                                method="L-BFGS-B", bounds=bounds)
        chosen = np.clip(res.x, -1, 1)
        reached = False
        rule = f"target {target:g} not reached inside the coded cube: point of closest prediction"
    actual = fit.coding.decode(chosen)
    pi = fit.prediction_interval(chosen, level)
    solution = None
    if reached:
        pts = fit.coding.decode(np.vstack([samples, chosen]))
        solution = {s: [float(pts[:, i].min()), float(pts[:, i].max())] for i, s in enumerate(symbols)}
    return {
        **{s: float(actual[i]) for i, s in enumerate(symbols)},
        "coded": {s: float(chosen[i]) for i, s in enumerate(symbols)},
        "predicted": float(fit.predict(chosen)[0]),
        "target": target,
        "target_reached": reached,
        "rule": rule,
        "distance_coded": float(np.sqrt(np.sum((chosen - ref) ** 2))),
        "prediction_interval": [float(pi[0]), float(pi[1])],
        "prediction_interval_level": level,
        "solution_set": solution,
        "n_surface_points": int(len(samples)),
    }


def factor_columns(table: pd.DataFrame, symbols: Sequence[str], factors: pd.DataFrame | None) -> dict[str, str]:
    """Which column holds each factor's actual values (see the module docstring)."""
    out = {}
    for s in symbols:
        name = factors.at[s, "name"] if factors is not None and s in factors.index else None
        if name is not None and name in table.columns:
            out[s] = name
        elif s in table.columns:
            out[s] = s
        else:
            wanted = f"'{name}' or '{s}'" if name else f"'{s}'"
            raise InputError(f"{table.attrs.get('source', 'table')}: no actual-value column for factor {s}: "
                             f"expected {wanted}; the table has {', '.join(table.columns)}")
    return out


def fit_table(
    table: pd.DataFrame,
    response: str,
    symbols: Sequence[str],
    factors: pd.DataFrame | None = None,
    require_lack_of_fit: bool = True,
) -> ModelFit:
    """Full quadratic fit of a table with actual-unit factor columns (validated).

    Parameters
    ----------
    table
        One row per run: actual-unit factor columns and the response.
    response
        Response column.
    symbols
        Factor symbols, e.g. ``["E", "F", "G"]``.
    factors
        Factors table used to find parameter-named columns (``None``: symbols only).
    require_lack_of_fit
        See :func:`fit_model`.

    Returns
    -------
    ModelFit
        The full quadratic model in coded units.
    """
    symbols = list(symbols)
    if not symbols:
        raise InputError("`symbols`: no factors given")
    cols = factor_columns(table, symbols, factors)
    require_columns(table, [response], "response column")
    if response in cols.values():
        raise InputError(f"`response`: '{response}' is also a factor column")
    actual = np.column_stack([numeric_column(table, cols[s]) for s in symbols])
    y = numeric_column(table, response)
    for i, s in enumerate(symbols):
        if np.ptp(actual[:, i]) == 0:
            raise InputError(f"column '{cols[s]}' (factor {s}) has a single value; a factor needs at least 2 levels")
    coding = Coding.from_actual(symbols, actual)
    run_ids = (table["run_id"].astype(str).tolist() if "run_id" in table.columns
               else [str(i + 1) for i in range(len(table))])
    return fit_model(coding.code(actual), y, full_quadratic_terms(len(symbols)), coding, run_ids,
                     require_lack_of_fit)


def analyse(
    table: pd.DataFrame,
    response: str,
    symbols: Sequence[str],
    alpha: float = 0.10,
    target: float | None = None,
    reference: dict[str, float] | None = None,
    factors: pd.DataFrame | None = None,
    require_lack_of_fit: bool = True,
    level: float = 0.95,
) -> dict[str, Any]:
    """Full and reduced quadratic models and, with ``target``, the chosen optimum.

    Parameters
    ----------
    table, response, symbols, factors, require_lack_of_fit
        See :func:`fit_table`.
    alpha
        Significance level of the backward elimination.
    target
        Response to solve for with the reduced model (``None``: no solving).
    reference
        Actual values by symbol of the reference point of the ``reference`` rule
        (``None``: closest to the design centre).
    level
        Coverage of the prediction interval.

    Returns
    -------
    dict
        ``factors``, ``response``, ``alpha``, ``coding`` (centre, half_range by symbol),
        ``full``, ``reduced`` (see :meth:`ModelFit.report`) and, with a target, ``optimum``.
    """
    if not 0 < alpha < 1:
        raise InputError(f"`alpha`: {alpha} is not between 0 and 1")
    full = fit_table(table, response, symbols, factors, require_lack_of_fit)
    reduced = backward_eliminate(full, alpha, require_lack_of_fit)
    out: dict[str, Any] = {
        "response": response,
        "factors": list(symbols),
        "alpha": alpha,
        "coding": {s: {"centre": float(full.coding.centre[i]), "half_range": float(full.coding.half_range[i])}
                   for i, s in enumerate(symbols)},
        "full": full.report(),
        "reduced": reduced.report(),
    }
    if target is not None:
        ref = None
        if reference is not None:
            missing = [s for s in symbols if s not in reference]
            extra = [s for s in reference if s not in symbols]
            if missing or extra:
                raise InputError(f"`reference`: give exactly one value per factor ({', '.join(symbols)})")
            ref = full.coding.code(np.array([reference[s] for s in symbols]))
        out["optimum"] = solve_target(reduced, target, ref, level)
    return out
