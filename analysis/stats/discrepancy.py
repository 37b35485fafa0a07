"""Model-error study: what the simulation gets wrong, which conditions explain it, and a fix.

``python -m analysis discrepancy --measured M.csv --simulated S.csv [--alpha 0.05] [--json]``

``--quantity Q [--pair P]``: ``M.csv`` is in the measured-data format of
``doe_tables/measured.csv`` (``analysis/measured.py``, e.g. a lab's own series at several
conditions); its rows of quantity Q are taken, ``measurement_id`` as ``condition_id``.

Inputs
------
Two CSV files, one row per condition (rows repeating a ``condition_id`` are
replicates and are averaged):

``condition_id``
    Joins the files; only ids present in both are analysed.
``value``
    The measured resp. simulated value, same unit in both files.
any other column
    A condition variable (e.g. ``moisture_pct``, ``chassis_diameter_mm``),
    except those passed to ``--ignore``. A column present in only one file is
    taken from that file; where both have it, they must agree for every id.
    A column in one file only whose value differs between the replicate rows
    of an id (the seed of each simulation, a run number) describes the run,
    not the condition: it is dropped and named under ``per_run_columns``. A
    column in both files must agree between an id's replicate rows.
    Conditions must be numbers (or the same text for every id, then a
    constant) unless an encoding is given: ``--encode
    COL=a:0,b:1`` maps the text levels to numbers (every level must be mapped),
    ``--encode COL=onehot`` makes one 0/1 indicator ``COL=level`` per level
    except the alphabetically first (the reference).

Method
------
Discrepancy ``d = measured - simulated`` (positive: the simulation is too low;
the corrected prediction is ``simulated + d_hat``). ``bias`` = mean d, ``rmse``
= sqrt(mean d^2), both in the unit of ``value``.

Candidate causes, for the condition variables that vary: the linear term of
each variable, the quadratic term of each variable with at least 3 distinct
values, and every pairwise interaction. Each is tested by an exact partial F
test (OLS on d, Gaussian errors) against a base model of a constant plus the
linear terms of all variables (linear terms: drop-one; quadratic and
interaction terms: add-one, so given the main effects). With too few
conditions for all main effects (fewer than k + 5 for k variables) the base
holds only the tested term's own linear terms. A term that adds nothing to the
rank of its model (aliased, e.g. two variables changed together) is reported as
untestable.

Multiplicity: Benjamini-Hochberg at ``alpha`` across all candidates. Under the
global null (d a constant plus noise) BH rejects anything only when the Simes
test does, so the chance that a null dataset names any cause is about
``alpha`` (exactly, for independent p-values; 5.4 +- 0.5 % measured over 2000
null datasets of 30 conditions and 4 variables at alpha 0.05); the Simes
p-value is reported as ``structure_p_value`` ("is there any structure beyond
a constant bias"). When causes are found, their higher-order terms join the
base model and all candidates are tested again (up to a few rounds, until the
selection is stable), so the other candidates are judged with the found
causes accounted for.

Confirmation: the BH selection is kept only if the extension it leads to
predicts left-out conditions better than the bias alone (leave-one-out, the
selection redone in every fold, mean squared error). A term that BH selects
but that does not predict is listed in ``rejected_by_cv``, not in ``causes``.
On the same 2000 null datasets this brings the rate of naming any cause from
5.4 % to 1.9 % (1.35 % with 20 conditions, 3 variables); it costs power only
on effects near the detection limit.

Causes are the confirmed terms, most important first: by ``contribution_sd``,
the standard deviation over the conditions of the term's part of the fitted
discrepancy (d-units). Each has ``variable`` (``a:b`` for an interaction, with
``variables`` [a, b]), ``form``, ``p_value`` (partial F, last round),
``q_value`` (BH-adjusted) and ``effect``: the coefficient in the extension in
the variable's units (d-units per unit of x, per unit^2 for a quadratic, per
unit_a*unit_b for an interaction, variables centred at ``centers``; a linear
coefficient beside a quadratic is the slope at the centre) and
``effect_standardized``: the same coefficient per standard deviation of the
variable(s), in d-units, comparable across variables.

Extension: OLS of d on a constant plus the causes and the linear terms of the
variables in them (hierarchy); ``extended`` maps term name to coefficient
(``const``, ``x``, ``x^2``, ``a:b``), all in centred variables: ``measured ~
simulated + const + sum coef * prod(x - center)``. With no cause it is
``{"const": bias}``.

Gain: ``rmse_before`` = RMSE of the raw simulation (no correction),
``rmse_after`` = in-sample RMSE of the extended model. ``cv_rmse_before`` =
leave-one-out RMSE of the raw simulation (it fits nothing, so it equals
``rmse_before``); ``cv_rmse_after`` = leave-one-out RMSE of the delivered
extension with its whole construction (tests, BH, fit) redone without the
left-out condition, so it measures the gain on data not used to build the
extension (the bias-only LOO RMSE when no cause is confirmed). The bias-only
correction is reported beside them (``rmse_bias_only``, ``cv_rmse_bias_only``),
with the mean and standard error over conditions of the reduction of the
squared LOO error from the bias-only to the extended model, and
``cv_cause_frequency``, the share of folds that selected each term. (The
folds do not repeat the confirmation step: that would be a nested LOO.)
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats
from statsmodels.stats.multitest import multipletests

from analysis.errors import InputError

__all__ = ["ID", "VALUE", "ONEHOT", "RESERVED", "Term", "TermTest", "Selection", "candidate_terms",
           "select_causes", "Extension", "extension_terms", "fit_extension", "loo_predictions", "Finding",
           "find_causes", "analyse"]

ID = "condition_id"
VALUE = "value"
MIN_DF_RESID = 2  # residual df below which a test is too weak to be worth reporting
MAX_ROUNDS = 5  # re-test rounds after causes join the base model
ONEHOT = "onehot"
RESERVED: tuple[str, ...] = ("measured", "simulated", "n_rows", "n_measured", "n_simulated", "const")


# ----------------------------------------------------------------------------- terms


@dataclass(frozen=True)
class Term:
    """A candidate cause: a linear or quadratic term of one variable, or a pairwise interaction."""

    variables: tuple[str, ...]
    form: str

    @property
    def name(self) -> str:
        """``x``, ``x^2`` or ``a:b``."""
        if self.form == "quadratic":
            return f"{self.variables[0]}^2"
        return ":".join(self.variables)

    @property
    def parents(self) -> tuple[Term, ...]:
        """Linear terms this term's test is conditioned on (hierarchy)."""
        if self.form == "linear":
            return ()
        return tuple(Term((v,), "linear") for v in dict.fromkeys(self.variables))

    def column(self, z: pd.DataFrame) -> np.ndarray:
        """The term's column, built from centred (and scaled) variables ``z``."""
        if self.form == "quadratic":
            return z[self.variables[0]].to_numpy() ** 2
        return np.prod([z[v].to_numpy() for v in self.variables], axis=0)


@dataclass(frozen=True)
class TermTest:
    """Partial F test of one term."""

    term: Term
    f: float
    df_num: int
    df_resid: int
    p_value: float


@dataclass(frozen=True)
class Selection:
    """Result of :func:`select_causes`."""

    tests: list[TermTest]  # testable candidates, last round
    q_values: dict[str, float]  # BH-adjusted p per term name, last round
    causes: list[Term]  # BH rejections, smallest p first
    untestable: list[Term]
    structure_p_value: float  # Simes p of the first round


def candidate_terms(x: pd.DataFrame, sources: dict[str, str] | None = None) -> list[Term]:
    """All candidate terms of the condition variables.

    Parameters
    ----------
    x
        Numeric condition variables, one column each (constant columns should
        be removed before).
    sources
        Column -> original column, for one-hot indicators; indicators of the
        same column get no interaction (their product is identically zero).

    Returns
    -------
    list of Term
        Linear terms, then quadratic terms (variables with >= 3 distinct
        values), then pairwise interactions.
    """
    sources = sources or {}
    names = list(x.columns)
    linear = [Term((v,), "linear") for v in names]
    quadratic = [Term((v,), "quadratic") for v in names if x[v].nunique() >= 3]
    interaction = [
        Term((a, b), "interaction")
        for a, b in itertools.combinations(names, 2)
        if sources.get(a, a) != sources.get(b, b)
    ]
    return linear + quadratic + interaction


def _standardize(x: pd.DataFrame) -> tuple[pd.DataFrame, pd.Series, pd.Series]:
    """Centre at the mean and scale by the standard deviation (tests are invariant; the numerics are not)."""
    centers = x.mean()
    scales = x.std(ddof=0).replace(0.0, 1.0)
    return (x - centers) / scales, centers, scales


def _design(z: pd.DataFrame, terms: list[Term]) -> np.ndarray:
    """Constant plus the terms' columns."""
    return np.column_stack([np.ones(len(z))] + [t.column(z) for t in terms])


def _fit(design: np.ndarray, d: np.ndarray) -> tuple[float, int]:
    """Residual sum of squares and rank of an OLS fit."""
    coef, _, rank, _ = np.linalg.lstsq(design, d, rcond=None)
    resid = d - design @ coef
    return float(resid @ resid), int(rank)


def _partial_f(
    d: np.ndarray,
    z: pd.DataFrame,
    reduced: list[Term],
    full: list[Term],
    term: Term,
    cache: dict[tuple[Term, ...], tuple[float, int]],
) -> TermTest | None:
    """F test of ``full`` against ``reduced``; None if the term is aliased or df too small."""
    for terms in (reduced, full):
        if tuple(terms) not in cache:
            cache[tuple(terms)] = _fit(_design(z, terms), d)
    rss_r, rank_r = cache[tuple(reduced)]
    rss_f, rank_f = cache[tuple(full)]
    df_num = rank_f - rank_r
    df_resid = len(d) - rank_f
    if df_num < 1 or df_resid < MIN_DF_RESID:
        return None
    scale = max(rss_r, float(d @ d - len(d) * d.mean() ** 2), np.finfo(float).tiny)
    if rss_f <= 1e-12 * scale:
        # Noise-free data: an exact fit explains what the reduced model cannot.
        f = math.inf if rss_r > 1e-12 * scale else 0.0
    else:
        f = max(rss_r - rss_f, 0.0) / df_num / (rss_f / df_resid)
    p = 0.0 if math.isinf(f) else float(stats.f.sf(f, df_num, df_resid))
    return TermTest(term, f, df_num, df_resid, p)


def _test_round(
    d: np.ndarray, z: pd.DataFrame, candidates: list[Term], selected: frozenset[Term]
) -> tuple[list[TermTest], list[Term]]:
    """Test every candidate given the base model and the higher-order terms already selected."""
    n_linear = sum(t.form == "linear" for t in candidates)
    all_mains = len(d) >= n_linear + 5  # room for the mains, one candidate and MIN_DF_RESID + 1 df
    model: list[Term] = [t for t in candidates if t.form == "linear"] if all_mains else []
    for t in sorted(selected, key=candidates.index):
        for u in (*t.parents, t):
            if u not in model:
                model.append(u)
    tests: list[TermTest] = []
    untestable: list[Term] = []
    cache: dict[tuple[Term, ...], tuple[float, int]] = {}  # the add-one tests share their reduced model
    for term in candidates:
        base = model + [p for p in term.parents if p not in model]
        if term in base:
            reduced, full = [u for u in base if u != term], base
        else:
            reduced, full = base, base + [term]
        result = _partial_f(d, z, reduced, full, term, cache)
        if result is None:
            untestable.append(term)
        else:
            tests.append(result)
    return tests, untestable


def _bh(tests: list[TermTest], alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """Benjamini-Hochberg rejections and adjusted p-values."""
    if not tests:
        return np.zeros(0, dtype=bool), np.zeros(0)
    reject, q, _, _ = multipletests([t.p_value for t in tests], alpha=alpha, method="fdr_bh")
    return reject, q


def select_causes(
    d: np.ndarray, x: pd.DataFrame, alpha: float = 0.05, sources: dict[str, str] | None = None
) -> Selection:
    """Which condition terms explain the discrepancy, with BH control across candidates.

    Parameters
    ----------
    d
        Discrepancy per condition (measured - simulated).
    x
        Numeric condition variables, one row per condition, no constant column.
    alpha
        BH false discovery rate (and, under the global null, the chance of
        naming any cause).
    sources
        Column -> original column for one-hot indicators (see
        :func:`candidate_terms`).

    Returns
    -------
    Selection
        Tests of the last round, BH q-values, causes (smallest p first),
        untestable candidates and the first round's Simes p-value.
    """
    d = np.asarray(d, dtype=float)
    candidates = candidate_terms(x, sources)
    if len(d) < 3 or not candidates:
        return Selection([], {}, [], candidates, 1.0)
    if np.ptp(d) <= 1e-12 * max(1.0, float(np.abs(d).max())):
        return Selection([], {}, [], [], 1.0)  # a constant discrepancy: nothing beyond the bias to explain
    z, _, _ = _standardize(x)
    selected: frozenset[Term] = frozenset()
    structure_p = 1.0
    for round_no in range(MAX_ROUNDS):
        tests, untestable = _test_round(d, z, candidates, selected)
        reject, q = _bh(tests, alpha)
        if round_no == 0:
            structure_p = float(q.min()) if len(q) else 1.0  # the smallest BH-adjusted p is Simes' p
        rejected = frozenset(t.term for t, r in zip(tests, reject) if r)
        if rejected == selected:
            break
        selected = rejected
    ordered = sorted(
        (t for t, r in zip(tests, reject) if r), key=lambda t: (t.p_value, -t.f)
    )
    return Selection(
        tests=tests,
        q_values={t.term.name: float(v) for t, v in zip(tests, q)},
        causes=[t.term for t in ordered],
        untestable=untestable,
        structure_p_value=structure_p,
    )


# ----------------------------------------------------------------------------- extension


@dataclass(frozen=True)
class Extension:
    """OLS of d on a constant and terms in centred, scaled variables."""

    terms: list[Term]
    coef_standardized: np.ndarray  # const first; per standard deviation of the variables
    centers: pd.Series
    scales: pd.Series

    def predict(self, x: pd.DataFrame) -> np.ndarray:
        """Fitted discrepancy at new conditions.

        Parameters
        ----------
        x
            Conditions in actual units, holding at least the fitted variables.

        Returns
        -------
        numpy.ndarray
            d-hat per row of ``x``; add it to the simulated value.
        """
        z = (x[self.centers.index] - self.centers) / self.scales
        return _design(z, self.terms) @ self.coef_standardized

    def coefficients(self, standardized: bool = False) -> dict[str, float]:
        """The fitted coefficients by term name, variables centred at ``centers``.

        Parameters
        ----------
        standardized
            False: in the variables' units (d-units per unit, per unit^2, per
            unit_a*unit_b). True: per standard deviation of each variable in
            the term, in d-units.

        Returns
        -------
        dict
            ``const`` first, then the terms in fit order.
        """
        out = {"const": float(self.coef_standardized[0])}
        for term, c in zip(self.terms, self.coef_standardized[1:]):
            # A quadratic's column is z^2, so its scale is sd^2, like an interaction's sd_a*sd_b.
            columns = term.variables * 2 if term.form == "quadratic" else term.variables
            scale = 1.0 if standardized else float(np.prod([self.scales[v] for v in columns]))
            out[term.name] = float(c) / scale
        return out


def extension_terms(causes: list[Term]) -> list[Term]:
    """The causes plus the linear terms of their variables (hierarchy), causes' order."""
    terms: list[Term] = []
    for cause in causes:
        for t in (*cause.parents, cause):
            if t not in terms:
                terms.append(t)
    return terms


def fit_extension(d: np.ndarray, x: pd.DataFrame, causes: list[Term]) -> Extension:
    """Fit ``d ~ const + extension_terms(causes)`` by OLS.

    Parameters
    ----------
    d
        Discrepancy per condition.
    x
        Condition variables (at least those in ``causes``).
    causes
        Named causes; empty gives the bias-only model.

    Returns
    -------
    Extension
        The fit, able to predict at new conditions.
    """
    terms = extension_terms(causes)
    used = list(dict.fromkeys(v for t in terms for v in t.variables))
    z, centers, scales = _standardize(x[used])
    coef, *_ = np.linalg.lstsq(_design(z, terms), np.asarray(d, dtype=float), rcond=None)
    return Extension(terms, coef, centers, scales)


def loo_predictions(
    d: np.ndarray, x: pd.DataFrame, alpha: float, sources: dict[str, str] | None = None
) -> tuple[np.ndarray, dict[str, int]]:
    """Leave-one-out predictions of d, the selection redone in every fold.

    Parameters
    ----------
    d, x, alpha, sources
        As in :func:`select_causes`.

    Returns
    -------
    predictions : numpy.ndarray
        Prediction of d at each condition by the extension (BH selection and
        fit) built without it.
    frequency : dict
        Cause name -> number of folds that selected it.
    """
    n = len(d)
    predictions = np.full(n, np.nan)
    frequency: dict[str, int] = {}
    for i in range(n):
        keep = np.arange(n) != i
        x_fold = x.iloc[keep]
        varying = [c for c in x.columns if x_fold[c].nunique() > 1]
        selection = select_causes(d[keep], x_fold[varying], alpha, sources)
        for cause in selection.causes:
            frequency[cause.name] = frequency.get(cause.name, 0) + 1
        model = fit_extension(d[keep], x_fold[varying], selection.causes)
        predictions[i] = model.predict(x.iloc[[i]])[0]
    return predictions, frequency


# ----------------------------------------------------------------------------- analysis


@dataclass(frozen=True)
class Finding:
    """Result of :func:`find_causes`: confirmed causes and the extension built on them."""

    selection: Selection
    causes: list[Term]  # confirmed, most important first
    extension: Extension
    importance: dict[str, float]  # term name -> sd over the conditions of its fitted contribution
    rejected_by_cv: list[Term]  # BH-significant but not confirmed by cross-validation
    loo_extended: np.ndarray | None  # LOO predictions of the selection procedure (None: nothing selected)
    loo_bias_only: np.ndarray
    cv_frequency: dict[str, int]  # cause name -> folds that selected it


def _importance(model: Extension, x: pd.DataFrame) -> dict[str, float]:
    """Standard deviation over the conditions of each term's part of the fitted discrepancy."""
    z = (x[model.centers.index] - model.centers) / model.scales
    return {
        t.name: float(np.std(c * t.column(z)))
        for t, c in zip(model.terms, model.coef_standardized[1:])
    }


def find_causes(
    d: np.ndarray, x: pd.DataFrame, alpha: float = 0.05, sources: dict[str, str] | None = None
) -> Finding:
    """Select causes, confirm them by cross-validation and fit the extension.

    The BH selection of :func:`select_causes` is confirmed only if the
    extension it leads to, rebuilt without each condition in turn, predicts the
    left-out conditions better (lower mean squared error) than the bias alone;
    otherwise no cause is named and the extension is the bias.

    Parameters
    ----------
    d, x, alpha, sources
        As in :func:`select_causes`.

    Returns
    -------
    Finding
        Confirmed causes ordered by importance (the standard deviation of
        their fitted contribution, largest first), the extension, and the
        leave-one-out predictions.
    """
    d = np.asarray(d, dtype=float)
    selection = select_causes(d, x, alpha, sources)
    n = len(d)
    loo_bias = (d.sum() - d) / (n - 1) if n > 1 else np.full(n, np.nan)
    loo_ext: np.ndarray | None = None
    frequency: dict[str, int] = {}
    confirmed: list[Term] = []
    if selection.causes:
        loo_ext, frequency = loo_predictions(d, x, alpha, sources)
        if np.mean(np.square(d - loo_ext)) < np.mean(np.square(d - loo_bias)):
            confirmed = selection.causes
    model = fit_extension(d, x, confirmed)
    importance = _importance(model, x)
    confirmed = sorted(confirmed, key=lambda t: -importance[t.name])
    return Finding(
        selection=selection,
        causes=confirmed,
        extension=model,
        importance=importance,
        rejected_by_cv=[t for t in selection.causes if t not in confirmed],
        loo_extended=loo_ext,
        loo_bias_only=loo_bias,
        cv_frequency=frequency,
    )


def _bias_p_value(d: np.ndarray) -> float:
    """Two-sided one-sample t test of mean d = 0 (NaN with one condition)."""
    if len(d) < 2:
        return math.nan
    se = float(np.std(d, ddof=1) / math.sqrt(len(d)))
    if se == 0.0:
        return 0.0 if d.mean() != 0.0 else 1.0
    return float(2 * stats.t.sf(abs(d.mean()) / se, len(d) - 1))


def _rmse(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(e)))) if len(e) else math.nan


def analyse(
    table: pd.DataFrame, conditions: list[str], alpha: float = 0.05, sources: dict[str, str] | None = None
) -> dict:
    """The whole study on a joined table.

    Parameters
    ----------
    table
        One row per condition: ``condition_id``, the numeric ``conditions``,
        ``measured``, ``simulated`` (as from :func:`join_tables`).
    conditions
        Names of the condition variables in ``table``.
    alpha
        BH level.
    sources
        Column -> original column for one-hot indicators.

    Returns
    -------
    dict
        JSON-ready result; keys described in the module docstring.
    """
    if not 0.0 < alpha < 1.0:
        raise InputError(f"`alpha` {alpha}: must be between 0 and 1")
    d = (table["measured"] - table["simulated"]).to_numpy(dtype=float)
    n = len(d)
    constant = [c for c in conditions if table[c].nunique() <= 1]
    varying = [c for c in conditions if c not in constant]
    x = table[varying].astype(float)

    finding = find_causes(d, x, alpha, sources)
    selection, model = finding.selection, finding.extension
    fitted = model.predict(x)
    coefficients = model.coefficients()
    standardized = model.coefficients(standardized=True)
    p_by_name = {t.term.name: t.p_value for t in selection.tests}
    causes = []
    for cause in finding.causes:
        entry = {
            "variable": cause.variables[0] if cause.form == "quadratic" else cause.name,
            "form": cause.form,
            "p_value": p_by_name[cause.name],
            "q_value": selection.q_values[cause.name],
            "effect": coefficients[cause.name],
            "effect_standardized": standardized[cause.name],
            "contribution_sd": finding.importance[cause.name],
        }
        if cause.form == "interaction":
            entry["variables"] = list(cause.variables)
        causes.append(entry)

    e_bias = d - finding.loo_bias_only
    # The delivered extension is the bias alone unless causes were confirmed.
    e_ext = d - finding.loo_extended if finding.causes else e_bias
    diff = np.square(e_bias) - np.square(e_ext)
    bias_se = float(np.std(d, ddof=1) / math.sqrt(n)) if n > 1 else math.nan
    per_condition = table[[ID, *conditions, "measured", "simulated"]].copy()
    per_condition["d"] = d
    per_condition["d_fitted"] = fitted
    per_condition["residual_after"] = d - fitted
    if finding.loo_extended is not None:
        per_condition["d_loo"] = finding.loo_extended

    return {
        "n": n,
        "alpha": alpha,
        "method": (
            "partial F tests of linear, quadratic and interaction terms (OLS on d), "
            "Benjamini-Hochberg across candidates, confirmed by leave-one-out CV with reselection"
        ),
        "sign_convention": "d = measured - simulated; corrected = simulated + fitted d",
        "bias": float(d.mean()),
        "bias_se": bias_se,
        "bias_p_value": _bias_p_value(d),
        "rmse": _rmse(d),
        "structure_p_value": selection.structure_p_value,
        "causes": causes,
        "extended": coefficients,
        "centers": {k: float(v) for k, v in model.centers.items()},
        "gain": {
            "rmse_before": _rmse(d),
            "rmse_bias_only": _rmse(d - d.mean()),
            "rmse_after": _rmse(d - fitted),
            "cv_rmse_before": _rmse(d),
            "cv_rmse_bias_only": _rmse(e_bias),
            "cv_rmse_after": _rmse(e_ext),
            "cv_rmse_selection": None if finding.loo_extended is None else _rmse(d - finding.loo_extended),
            "cv_mse_reduction_vs_bias_only": float(np.mean(diff)) if n > 1 else math.nan,
            "cv_mse_reduction_se": float(np.std(diff, ddof=1) / math.sqrt(n)) if n > 2 else math.nan,
            "cv": "leave-one-out, selection redone in every fold",
            "cv_cause_frequency": {
                k: v / n for k, v in sorted(finding.cv_frequency.items(), key=lambda kv: -kv[1])
            },
        },
        "rejected_by_cv": [t.name for t in finding.rejected_by_cv],
        "candidates": [
            {
                "term": t.term.name,
                "form": t.term.form,
                "f": t.f,
                "df": [t.df_num, t.df_resid],
                "p_value": t.p_value,
                "q_value": selection.q_values[t.term.name],
            }
            for t in selection.tests
        ],
        "untestable": [t.name for t in selection.untestable],
        "constant_conditions": constant,
        "per_condition": per_condition.to_dict(orient="records"),
    }
