"""Response surface: the paper's Tables 7 and 8 and Eq. (5), hand checks, planted terms, solving."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyDOE3
import pytest
import statsmodels.formula.api as smf
from statsmodels.stats.anova import anova_lm

from analysis.stats import rsm
from analysis.errors import InputError
from analysis.tables import read_table
from tests.hand_stats import t_two_sided_p

DATA = Path(__file__).parent / "data"
FEG = ["E", "F", "G"]

# Source: paper, Table 7 (full quadratic): term -> (sum of squares, p-value).
TABLE7 = {
    "E": (113.85, 0.0001), "F": (21.06, 0.0001), "G": (25.92, 0.0001), "E:F": (1.03, 0.0406),
    "E:G": (1.11, 0.0357), "F:G": (0.18, 0.3025), "E^2": (1.55, 0.0200), "F^2": (2.56, 0.0075),
    "G^2": (0.23, 0.2555),
}
TABLE7_FIT = {"model_ss": 167.45, "resid_ss": 0.68, "lof_ss": 0.62, "pe_ss": 0.06, "total_ss": 168.13,
              "r2": 0.996, "r2_adj": 0.989, "r2_pred": 0.940, "cv_pct": 1.30, "adeq_precision": 39.962,
              "lack_of_fit_p": 0.1313}
# Source: paper, Table 8 (reduced model).
TABLE8 = {
    "E": (113.85, 0.0001), "F": (21.06, 0.0001), "G": (25.92, 0.0001), "E:F": (1.03, 0.0396),
    "E:G": (1.11, 0.0318), "E^2": (1.65, 0.0139), "F^2": (2.70, 0.0042),
}
TABLE8_FIT = {"model_ss": 167.04, "resid_ss": 1.09, "lof_ss": 1.03, "pe_ss": 0.06, "total_ss": 168.13,
              "r2": 0.994, "r2_adj": 0.987, "r2_pred": 0.955, "cv_pct": 1.39, "adeq_precision": 41.084,
              "lack_of_fit_p": 0.1347}


def _eq5(e, f, g):
    """Source: paper, Eq. (5), actual units."""
    return -14.25 + 37.88 * e + 133.56 * f + 7.25 * g + 72.50 * e * f + 175.83 * e * g - 66.69 * e**2 - 173.86 * f**2


# ---------------------------------------------------------------- an independent fit, by hand
# numpy least squares on the coded design matrix, with DESIGN.md's formulas written out; it
# shares no code with analysis.rsm. The test right after shows it reproduces the paper's
# Tables 7 and 8 to their printed digits, so the figures it gives for other tables (the printed
# Table 6, the p-values the paper rounds to "<0.0001") are checked values, not the code's output.
FULL_TERMS = ["E", "F", "G", "E:F", "E:G", "F:G", "E^2", "F^2", "G^2"]
REDUCED_TERMS = ["E", "F", "G", "E:F", "E:G", "E^2", "F^2"]  # Table 8's terms


def _coded(t: pd.DataFrame) -> dict[str, np.ndarray]:
    """x = (X - centre) / half-range, the centre and half-range from the column's min and max."""
    out = {}
    for sym in FEG:
        v = t[sym].to_numpy(float)
        out[sym] = (v - (v.min() + v.max()) / 2) / ((v.max() - v.min()) / 2)
    return out


def _column(x: dict[str, np.ndarray], term: str) -> np.ndarray:
    if term.endswith("^2"):
        return x[term[0]] ** 2
    if ":" in term:
        a, b = term.split(":")
        return x[a] * x[b]
    return x[term]


def _lstsq(x: dict[str, np.ndarray], y: np.ndarray, terms: list[str]) -> tuple[float, np.ndarray]:
    X = np.column_stack([np.ones(len(y))] + [_column(x, t) for t in terms])
    beta = np.linalg.lstsq(X, y, rcond=None)[0]
    e = y - X @ beta
    return float(e @ e), X


def _hand(t: pd.DataFrame, terms: list[str]) -> dict:
    """ANOVA and fit statistics of the model ``terms`` (coded units) by DESIGN.md's formulas.

    Type III SS of a term = SSE without it - SSE with it; F = SS / MS_resid, p from t² with the
    residual df (tests/hand_stats.py); pure error from the 3 centre runs (2 df), lack of fit
    p = P(F(d, 2) > F) = 1 - (1 + 2/(d F))^(-d/2) (closed form for 2 denominator df);
    PRESS = Σ(e_i / (1 - h_ii))²; adequate precision = (max ŷ - min ŷ) / √(p MS_resid / n) with
    p the model's parameters, intercept included (that p gives the paper's 39.962 and 41.084).
    """
    y, x = t["angle_deg"].to_numpy(float), _coded(t)
    n = len(y)
    sse, X = _lstsq(x, y, terms)
    p = X.shape[1]
    df = n - p
    mse = sse / df
    anova = {}
    for term in terms:
        ss = _lstsq(x, y, [u for u in terms if u != term])[0] - sse
        anova[term] = {"sum_sq": ss, "p_value": t_two_sided_p(np.sqrt(ss / mse), df)}
    H = X @ np.linalg.solve(X.T @ X, X.T)
    fitted, h = H @ y, np.diag(H)
    press = float((((y - fitted) / (1 - h)) ** 2).sum())
    sst = float(((y - y.mean()) ** 2).sum())
    centre = np.all([np.abs(x[s]) < 1e-9 for s in FEG], axis=0)
    pe = float(((y[centre] - y[centre].mean()) ** 2).sum())
    assert centre.sum() == 3
    lof, d = sse - pe, df - 2
    f_lof = (lof / d) / (pe / 2)
    return {"anova": anova, "model_ss": sst - sse, "resid_ss": sse, "lof_ss": lof, "pe_ss": pe, "total_ss": sst,
            "r2": 1 - sse / sst, "r2_adj": 1 - (sse / df) / (sst / (n - 1)), "r2_pred": 1 - press / sst,
            "std_dev": float(np.sqrt(mse)), "cv_pct": 100 * float(np.sqrt(mse)) / y.mean(),
            "adeq_precision": (fitted.max() - fitted.min()) / np.sqrt(p * mse / n),
            "lack_of_fit_p": 1 - (1 + 2 / (d * f_lof)) ** (-d / 2)}


def test_the_hand_fit_reproduces_tables_7_and_8():
    """The hand fit of Table 6 as analysed gives every printed figure of Tables 7 and 8 (sourced),
    except Table 8's E:F p-value (printed 0.0396; 0.0369 by hand and by the code)."""
    t = pd.read_csv(DATA / "paper_table6_bbd_analysed.csv")
    for terms, table, fit in ((FULL_TERMS, TABLE7, TABLE7_FIT), (REDUCED_TERMS, TABLE8, TABLE8_FIT)):
        h = _hand(t, terms)
        for term, (ss, p) in table.items():
            assert h["anova"][term]["sum_sq"] == pytest.approx(ss, abs=_digits(ss)), term
            if p == 0.0001:
                assert h["anova"][term]["p_value"] < 0.0001, term
            elif (terms, term) != (REDUCED_TERMS, "E:F"):
                assert h["anova"][term]["p_value"] == pytest.approx(p, abs=_digits(p)), term
        for key, value in fit.items():
            assert h[key] == pytest.approx(value, abs=_digits(value)), key
    assert _hand(t, REDUCED_TERMS)["anova"]["E:F"]["p_value"] == pytest.approx(0.0369, abs=5e-5)


@pytest.mark.parametrize("name", ["paper_table6_bbd_analysed.csv", "paper_table6_bbd.csv"])
def test_the_code_equals_the_hand_fit(name):
    """Every ANOVA and fit figure of the code (full and reduced model) equals the hand fit's to
    1e-6 (the p-values to 1e-6 absolute: Simpson's rule in tests/hand_stats.py)."""
    t = read_table(DATA / name)
    r = rsm.analyse(t, "angle_deg", FEG, target=28.14)
    for key, terms in (("full", FULL_TERMS), ("reduced", REDUCED_TERMS)):
        h, got = _hand(pd.read_csv(DATA / name), terms), r[key]
        assert got["terms"] == terms
        for term in terms:
            assert got["anova"][term]["sum_sq"] == pytest.approx(h["anova"][term]["sum_sq"], rel=1e-9, abs=1e-9)
            assert got["anova"][term]["p_value"] == pytest.approx(h["anova"][term]["p_value"], abs=1e-6)
        figures = _fit_figures(got) | {"std_dev": got["std_dev"]}
        for k, v in figures.items():
            assert v == pytest.approx(h[k], rel=1e-6), (key, k)


@pytest.fixture(scope="module")
def analysed() -> dict:
    # Table 6 with run 10 at 27.83° instead of the printed 27.93° (see test_printed_table6_...).
    return rsm.analyse(read_table(DATA / "paper_table6_bbd_analysed.csv"), "angle_deg", FEG, target=28.14)


@pytest.fixture(scope="module")
def printed() -> dict:
    return rsm.analyse(read_table(DATA / "paper_table6_bbd.csv"), "angle_deg", FEG, target=28.14)


def _fit_figures(r: dict) -> dict:
    s = r["anova_summary"]
    return {"model_ss": s["model"]["sum_sq"], "resid_ss": s["residual"]["sum_sq"],
            "lof_ss": s["lack_of_fit"]["sum_sq"], "pe_ss": s["pure_error"]["sum_sq"],
            "total_ss": s["total"]["sum_sq"], **{k: r[k] for k in ("r2", "r2_adj", "r2_pred", "cv_pct",
                                                                   "adeq_precision", "lack_of_fit_p")}}


def _digits(printed_value: float) -> float:
    """Half a unit of the printed value's last digit."""
    text = f"{printed_value}"
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10**-decimals + 1e-12


def _check(result: dict, table: dict, fit: dict, skip_p: tuple[str, ...] = ()) -> None:
    for term, (ss, p) in table.items():
        a = result["anova"][term]
        assert a["sum_sq"] == pytest.approx(ss, abs=_digits(ss)), term
        if p == 0.0001:
            assert a["p_value"] < 0.0001, term  # printed "<0.0001"
        elif term not in skip_p:
            assert a["p_value"] == pytest.approx(p, abs=_digits(p)), term
    got = _fit_figures(result)
    for key, value in fit.items():
        assert got[key] == pytest.approx(value, abs=_digits(value)), key


def test_table7_and_table8_reproduced_from_table6_as_analysed(analysed):
    """With run 10 = 27.83°, every figure of Tables 7 and 8 is reproduced to its printed
    digits, except Table 8's E:F p-value: printed 0.0396, computed 0.0369 (two digits swapped)."""
    full, reduced = analysed["full"], analysed["reduced"]
    assert full["terms"] == ["E", "F", "G", "E:F", "E:G", "F:G", "E^2", "F^2", "G^2"]
    _check(full, TABLE7, TABLE7_FIT)
    assert reduced["terms"] == ["E", "F", "G", "E:F", "E:G", "E^2", "F^2"]  # FG and G² dropped
    _check(reduced, TABLE8, TABLE8_FIT, skip_p=("E:F",))
    # 0.0369 and the std. dev. 0.3946 (not printed; Table 8's residual MS 0.16 gives 0.40) were
    # first copied from the code; the hand fit gives both (test_the_hand_fit_reproduces_...).
    assert reduced["anova"]["E:F"]["p_value"] == pytest.approx(0.0369, abs=5e-5)
    assert analysed["full"]["anova_summary"]["model"]["p_value"] < 0.0001
    assert reduced["std_dev"] == pytest.approx(0.3946, abs=1e-4)
    assert _hand(pd.read_csv(DATA / "paper_table6_bbd_analysed.csv"), REDUCED_TERMS)["std_dev"] == pytest.approx(
        0.3946, abs=1e-4)


def test_printed_table6_differs_from_tables7_8_beyond_rounding(printed):
    """Table 6 as printed (run 10 = 27.93°) does not give Tables 7/8; the differences are far
    larger than two-decimal rounding of the responses (±0.005°) could make:

    figure          printed Table 7   refit of printed Table 6   difference
    SS F            21.06             21.39                       +0.33
    SS G            25.92             25.56                       -0.36
    SS FG           0.18              0.14                        -0.04
    pred R²         0.940             0.945                       +0.005
    CV %            1.30              1.25                        -0.05
    Adeq. prec.     39.962            41.541                      +1.58
    LOF p           0.1313            0.1416                      +0.010
    (Table 8: pred R² 0.955 vs 0.957, CV 1.39 vs 1.34, AP 41.084 vs 42.380, LOF p 0.1347 vs 0.1432.)
    R², adj. R², E's SS and the EF, EG sums of squares agree. A change of run 10 alone by −0.10°
    (to 27.83°) reproduces every figure (test above), so the paper's analysis used 27.83°.

    The refit column was first taken from the code's output; it has since been recomputed
    independently (the hand fit ``_hand``: numpy least squares, DESIGN.md's formulas) and is
    right -- asserted here for the hand fit as well as for the code. By hand, too: run 10 sits at
    x_F = +1, x_G = −1, so its +0.10° moves Σ x_F y by +0.10 and Σ x_G y by −0.10; with the BBD's
    orthogonal linear columns (Σ x² = 8) SS_F = (Σ x_F y)²/8 goes from 21.06 to 21.39.
    """
    h = _hand(pd.read_csv(DATA / "paper_table6_bbd.csv"), FULL_TERMS)
    hr = _hand(pd.read_csv(DATA / "paper_table6_bbd.csv"), REDUCED_TERMS)
    for got, value in ((h["anova"]["F"]["sum_sq"], 21.39), (h["anova"]["G"]["sum_sq"], 25.56),
                       (h["anova"]["F:G"]["sum_sq"], 0.14), (h["r2_pred"], 0.945), (h["cv_pct"], 1.25),
                       (h["adeq_precision"], 41.541), (h["lack_of_fit_p"], 0.1416), (hr["adeq_precision"], 42.380)):
        assert got == pytest.approx(value, abs=_digits(value))
    y = pd.read_csv(DATA / "paper_table6_bbd.csv")["angle_deg"].to_numpy()
    x_f = _coded(pd.read_csv(DATA / "paper_table6_bbd.csv"))["F"]
    assert (x_f @ y) ** 2 / 8 == pytest.approx(21.39, abs=0.005) and (x_f @ y - 0.10) ** 2 / 8 == pytest.approx(
        TABLE7["F"][0], abs=0.005)
    f, r = printed["full"], printed["reduced"]
    assert f["anova"]["F"]["sum_sq"] == pytest.approx(21.39, abs=0.005)
    assert f["anova"]["G"]["sum_sq"] == pytest.approx(25.56, abs=0.005)
    assert f["anova"]["F:G"]["sum_sq"] == pytest.approx(0.14, abs=0.005)
    assert f["r2_pred"] == pytest.approx(0.945, abs=0.0005)
    assert f["cv_pct"] == pytest.approx(1.25, abs=0.005)
    assert f["adeq_precision"] == pytest.approx(41.541, abs=0.0005)
    assert f["lack_of_fit_p"] == pytest.approx(0.1416, abs=0.0005)
    assert r["adeq_precision"] == pytest.approx(42.380, abs=0.0005)
    for key, value in (("r2", 0.996), ("r2_adj", 0.989)):
        assert f[key] == pytest.approx(value, abs=0.0005)
    for term in ("E", "E:F", "E:G"):
        assert f["anova"][term]["sum_sq"] == pytest.approx(TABLE7[term][0], abs=0.005)
    assert r["terms"] == ["E", "F", "G", "E:F", "E:G", "E^2", "F^2"]


def test_rounding_of_table6_cannot_explain_the_differences():
    # Perturb every printed response by up to ±0.005° (its rounding): AP stays far from 39.962.
    t = read_table(DATA / "paper_table6_bbd.csv")
    rng = np.random.default_rng(6)
    aps = []
    for _ in range(50):
        u = t.assign(angle_deg=t["angle_deg"] + rng.uniform(-0.005, 0.005, len(t)))
        aps.append(rsm.fit_table(u, "angle_deg", FEG).summary_stats()["adeq_precision"])
    assert min(aps) > 41.0


def test_equation5_predictions(analysed, printed):
    """The reduced model in actual units is Eq. (5): predictions agree within 0.002° over the
    design cube (Eq. 5's coefficients are rounded to 2 decimals); from the printed Table 6 they
    agree within 0.05° (max 0.045°, because of run 10)."""
    grid = np.stack(np.meshgrid(*[np.linspace(-1, 1, 11)] * 3, indexing="ij"), -1).reshape(-1, 3)
    for result, tol in ((analysed, 0.002), (printed, 0.05)):
        c = result["reduced"]["coef_actual"]
        lo = np.array([0.20, 0.31, 0.04]); hi = np.array([0.40, 0.45, 0.10])
        x = (lo + hi) / 2 + (hi - lo) / 2 * grid
        e, f, g = x.T
        ours = (c["Intercept"] + c["E"] * e + c["F"] * f + c["G"] * g + c["E:F"] * e * f + c["E:G"] * e * g
                + c["E^2"] * e**2 + c["F^2"] * f**2)
        assert np.max(np.abs(ours - _eq5(e, f, g))) < tol
    c = analysed["reduced"]["coef_actual"]
    for term, value in (("Intercept", -14.25), ("E", 37.88), ("F", 133.56), ("G", 7.25), ("E:F", 72.50),
                        ("E:G", 175.83), ("E^2", -66.69), ("F^2", -173.86)):
        assert c[term] == pytest.approx(value, abs=0.006), term
    # Eq. (4) (full model) prints G² as 247.53; the fit gives 274.53 (digits swapped). By hand:
    # numpy least squares of the full quadratic in actual units on Table 6 as analysed.
    t = pd.read_csv(DATA / "paper_table6_bbd_analysed.csv")
    e, f, g = (t[s].to_numpy(float) for s in FEG)
    X = np.column_stack([np.ones(len(t)), e, f, g, e * f, e * g, f * g, e**2, f**2, g**2])
    beta = np.linalg.lstsq(X, t["angle_deg"].to_numpy(float), rcond=None)[0]
    assert beta[-1] == pytest.approx(274.537, abs=0.001)
    assert analysed["full"]["coef_actual"]["G^2"] == pytest.approx(beta[-1], abs=1e-6)


def test_type3_matches_statsmodels_on_unbalanced_data():
    # Independent implementation: statsmodels' Type III ANOVA on a non-orthogonal design.
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, (20, 3))
    x = np.vstack([x, x[:3]])
    y = 5 + x @ [1, 2, -1] + 0.8 * x[:, 0] * x[:, 1] + x[:, 2] ** 2 + rng.normal(0, 0.3, len(x))
    coding = rsm.Coding(tuple("ABC"), np.zeros(3), np.ones(3))
    fit = rsm.fit_model(x, y, rsm.full_quadratic_terms(3), coding)
    d = pd.DataFrame(x, columns=list("ABC")).assign(y=y)
    m = smf.ols("y ~ A + B + C + A:B + A:C + B:C + I(A**2) + I(B**2) + I(C**2)", d).fit()
    ref = anova_lm(m, typ=3)
    ours = fit.type3()
    for name, sm in zip(ours.index, ref.index[1:-1]):
        assert ours.at[name, "sum_sq"] == pytest.approx(ref.at[sm, "sum_sq"], rel=1e-9)
        assert ours.at[name, "p_value"] == pytest.approx(ref.at[sm, "PR(>F)"], rel=1e-7)
    infl = m.get_influence()
    diag = fit.diagnostics()
    np.testing.assert_allclose([r["ext_studentized"] for r in diag["runs"]], infl.resid_studentized_external)
    np.testing.assert_allclose([r["cooks_d"] for r in diag["runs"]], infl.cooks_distance[0])
    st = fit.summary_stats()
    assert st["r2_adj"] == pytest.approx(m.rsquared_adj)
    # PI at a new point against statsmodels' obs interval
    x0 = np.array([[0.2, -0.4, 0.7]])
    lo, hi = fit.prediction_interval(x0[0], 0.95)
    new = pd.DataFrame(x0, columns=list("ABC"))
    sf = m.get_prediction(new).summary_frame(alpha=0.05)
    assert (lo, hi) == pytest.approx((sf["obs_ci_lower"].iloc[0], sf["obs_ci_upper"].iloc[0]))


def test_actual_coefficients_reproduce_coded_predictions(analysed):
    t = read_table(DATA / "paper_table6_bbd_analysed.csv")
    fit = rsm.fit_table(t, "angle_deg", FEG)
    c = fit.coef_actual()
    e, f, g = (t[s].to_numpy() for s in FEG)
    cols = {"Intercept": 1, "E": e, "F": f, "G": g, "E:F": e * f, "E:G": e * g, "F:G": f * g,
            "E^2": e**2, "F^2": f**2, "G^2": g**2}
    np.testing.assert_allclose(sum(c[k] * v for k, v in cols.items()), fit.fitted, atol=1e-9)


# ---------------------------------------------------------------- planted terms
BBD = pyDOE3.bbdesign(3, center=3)
CODING = rsm.Coding(tuple(FEG), np.zeros(3), np.ones(3))


def _bbd_y(rng, extra: dict[str, float], sigma: float = 0.3) -> np.ndarray:
    e, f, g = BBD.T
    y = 29 + 3.8 * e + 1.6 * f + 1.8 * g + rng.normal(0, sigma, len(BBD))
    terms = {"F:G": f * g, "G^2": g**2, "E:F": e * f}
    return y + sum(v * terms[k] for k, v in extra.items())


def test_planted_interaction_and_square_are_kept():
    # The paper found FG and G² insignificant; plant both (5σ-ish) and require the reduced model to keep them.
    rng = np.random.default_rng(21)
    kept, n = 0, 100
    for _ in range(n):
        fit = rsm.fit_model(BBD, _bbd_y(rng, {"F:G": 1.0, "G^2": 1.2}), rsm.full_quadratic_terms(3), CODING)
        names = rsm.backward_eliminate(fit, 0.10).names()
        kept += "F:G" in names and "G^2" in names
    assert kept / n > 0.9


def test_nothing_planted_false_positive_rate_of_each_term():
    """Linear truth: each of the 6 second-order terms of the full model is significant at α
    at rate α (exact F tests), over 300 seeds."""
    rng = np.random.default_rng(22)
    n, alpha = 300, 0.10
    hits = 0
    for _ in range(n):
        fit = rsm.fit_model(BBD, _bbd_y(rng, {}), rsm.full_quadratic_terms(3), CODING)
        p = fit.type3()["p_value"]
        hits += int((p[["E:F", "E:G", "F:G", "E^2", "F^2", "G^2"]] < alpha).sum())
    rate = hits / (6 * n)
    assert abs(rate - alpha) < 3 * np.sqrt(alpha * (1 - alpha) / (6 * n))


def test_planted_outlier_is_flagged_and_null_rarely_flags():
    """A 10σ outlier on run 5 is named when the model leaves residual df (linear model, 11 df).

    With the full quadratic (5 residual df) a BBD cannot single out an edge run: the
    residuals of runs 5 (-1, 0, -1) and 8 (+1, 0, +1) are exact mirrors, so an outlier
    on either is seen on both (asserted below).
    """
    rng = np.random.default_rng(23)
    linear = [(), (0,), (1,), (2,)]
    named, n = 0, 100
    for _ in range(n):
        y = _bbd_y(rng, {})
        y[4] += 3.0
        named += rsm.fit_model(BBD, y, linear, CODING).diagnostics()["influential"] == ["5"]
    assert named / n > 0.9
    full = rsm.fit_model(BBD, y, rsm.full_quadratic_terms(3), CODING).diagnostics()["runs"]
    assert full[4]["ext_studentized"] == pytest.approx(-full[7]["ext_studentized"])
    any_flag = sum(bool(rsm.fit_model(BBD, _bbd_y(rng, {}), linear, CODING).diagnostics()["influential"])
                   for _ in range(300))
    assert any_flag / 300 < 0.05 + 3 * np.sqrt(0.05 * 0.95 / 300)


def test_backward_elimination_keeps_hierarchy():
    # y depends on F:G only (plus noise): F and G must stay although their main effects are zero.
    rng = np.random.default_rng(24)
    e, f, g = BBD.T
    y = 10 + 2.0 * f * g + rng.normal(0, 0.1, len(BBD))
    fit = rsm.backward_eliminate(rsm.fit_model(BBD, y, rsm.full_quadratic_terms(3), CODING), 0.10)
    assert "F:G" in fit.names() and "F" in fit.names() and "G" in fit.names()
    assert "E:F" not in fit.names() and "E:G" not in fit.names()


# ---------------------------------------------------------------- solving for a target
def test_optimum_is_on_the_surface_inside_the_cube_and_closest_to_centre(analysed):
    o = analysed["optimum"]
    fit = rsm.backward_eliminate(rsm.fit_table(read_table(DATA / "paper_table6_bbd_analysed.csv"),
                                               "angle_deg", FEG))
    z = np.array([o["coded"][s] for s in FEG])
    assert np.all(np.abs(z) <= 1)
    assert fit.predict(z)[0] == pytest.approx(28.14, abs=1e-6) and o["predicted"] == pytest.approx(28.14, abs=1e-6)
    assert o["target_reached"] and "design centre" in o["rule"]
    # Brute force: bisect 20000 random rays from the centre onto the surface; none is closer.
    rng = np.random.default_rng(0)
    d = rng.normal(size=(20000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    lo, hi = np.zeros(len(d)), np.full(len(d), np.sqrt(3))
    f0 = fit.predict(np.zeros(3))[0] - 28.14
    for _ in range(40):
        mid = (lo + hi) / 2
        same = np.sign(fit.predict(d * mid[:, None]) - 28.14) == np.sign(f0)
        lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
    pts = d * hi[:, None]
    on = np.abs(fit.predict(pts) - 28.14) < 1e-6
    assert np.min(np.linalg.norm(pts[on], axis=1)) >= o["distance_coded"] - 1e-6
    # the paper's own pick lies on the same surface: Eq. (5) gives 28.14 at (0.26, 0.38, 0.08)
    assert _eq5(0.26, 0.38, 0.08) == pytest.approx(28.14, abs=0.005)
    lo_pi, hi_pi = o["prediction_interval"]
    assert lo_pi < o["predicted"] < hi_pi and o["prediction_interval_level"] == 0.95
    for s, (smin, smax) in o["solution_set"].items():
        assert smin <= o[s] <= smax
    # E cannot be below ~0.23 anywhere on the surface inside the region. By hand from the paper's
    # Eq. (5): bisect the smallest E at which the maximum of θ over the (F, G) rectangle (a
    # 1401 x 601 grid) reaches 28.14: 0.22967, at G = 0.10 and F = 0.432 (θ falls again towards
    # F = 0.45: ∂θ/∂F = 133.56 + 72.5 E − 347.72 F). Eq. (5) and the fit agree within 0.002°
    # and ∂θ/∂E ≈ 56 °/unit there, so the two can differ by about 4e-5 in E.
    fg = np.meshgrid(np.linspace(0.31, 0.45, 1401), np.linspace(0.04, 0.10, 601), indexing="ij")
    lo_e, hi_e = 0.20, 0.30
    for _ in range(40):
        mid = (lo_e + hi_e) / 2
        lo_e, hi_e = (lo_e, mid) if _eq5(mid, *fg).max() >= 28.14 else (mid, hi_e)
    assert hi_e == pytest.approx(0.22967, abs=1e-5)
    assert o["solution_set"]["E"][0] == pytest.approx(hi_e, abs=5e-4)


def test_reference_rule_returns_a_reference_point_on_the_surface():
    t = read_table(DATA / "paper_table6_bbd_analysed.csv")
    fit = rsm.backward_eliminate(rsm.fit_table(t, "angle_deg", FEG))
    ref = fit.coding.code(np.array([0.26, 0.38, 0.08]))
    target = float(fit.predict(ref)[0])
    o = rsm.solve_target(fit, target, ref)
    assert o["distance_coded"] == pytest.approx(0, abs=1e-5)
    assert (o["E"], o["F"], o["G"]) == pytest.approx((0.26, 0.38, 0.08), abs=1e-6)
    assert "reference" in o["rule"]


def test_unreachable_target_is_reported_not_faked():
    t = read_table(DATA / "paper_table6_bbd_analysed.csv")
    o = rsm.analyse(t, "angle_deg", FEG, target=50.0)["optimum"]
    assert o["target_reached"] is False and o["solution_set"] is None
    fit = rsm.backward_eliminate(rsm.fit_table(t, "angle_deg", FEG))
    grid = np.stack(np.meshgrid(*[np.linspace(-1, 1, 41)] * 3, indexing="ij"), -1).reshape(-1, 3)
    assert o["predicted"] == pytest.approx(fit.predict(grid).max(), abs=1e-3)  # the cube's maximum


@pytest.mark.parametrize("edit, kwargs, message", [
    (lambda t: t.drop(columns="G"), {}, "no actual-value column for factor G"),
    (lambda t: t.assign(E=t["E"].astype(object).where(t.index != 3, "x")), {}, "column 'E', row 4"),
    (lambda t: t.iloc[:9], {}, "too few runs for the model: 9 runs for 10 terms"),
    (lambda t: t.drop(index=[8, 10]), {}, "lack of fit needs replicated points"),
    (lambda t: t.assign(G=0.07), {}, "single value"),
    (lambda t: t.assign(E=np.where(t["E"] > 0.3, 0.4, 0.2)), {}, "cannot estimate term E\\^2"),
])
def test_malformed_tables_raise(edit, kwargs, message):
    t = edit(read_table(DATA / "paper_table6_bbd_analysed.csv"))
    with pytest.raises(InputError, match=message):
        rsm.analyse(t, "angle_deg", FEG, **kwargs)


def test_no_lack_of_fit_option_allows_unreplicated_tables():
    t = read_table(DATA / "paper_table6_bbd_analysed.csv").drop(index=[8, 10])
    r = rsm.analyse(t, "angle_deg", FEG, require_lack_of_fit=False)
    assert r["full"]["lack_of_fit_p"] != r["full"]["lack_of_fit_p"]  # NaN -> null in JSON
