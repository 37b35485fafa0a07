"""Design tables: layout, balance, orthogonality, paper levels, seeds, committed tables."""
from __future__ import annotations

from itertools import combinations
from pathlib import Path

import numpy as np
import pandas as pd
import pyDOE3
import pytest

from analysis.stats import designs
from analysis.errors import InputError
from analysis.paths import BBD_CSV, DOE_TABLES, FACTORS_CSV, PB_CSV, STEEPEST_CSV, VERIFY_CSV
from analysis.tables import read_factors

SYMBOLS = list("ABCDEFGH")
NAMES = ["poisson_quinoa", "poisson_pla", "restitution_qq", "restitution_qp",
         "mu_s_qq", "mu_s_qp", "mu_r_qq", "mu_r_qp"]


@pytest.fixture(scope="module")
def factors() -> pd.DataFrame:
    return read_factors(FACTORS_CSV)


def test_factors_table_is_papers_table2(factors):
    # Source: paper, Table 2 (low and high levels of A-H).
    assert list(factors.index) == SYMBOLS
    assert list(factors["name"]) == NAMES
    low = [0.2, 0.25, 0.22, 0.32, 0.24, 0.32, 0.05, 0.03]
    high = [0.3, 0.47, 0.54, 0.68, 0.70, 0.66, 0.19, 0.19]
    np.testing.assert_allclose(factors["low"], low)
    np.testing.assert_allclose(factors["high"], high)
    # The paper's "medium levels" of the non-significant factors (Results, PB test).
    np.testing.assert_allclose(factors.loc[list("ABCDH"), "centre"], [0.25, 0.36, 0.38, 0.50, 0.11])


def _layout_ok(table: pd.DataFrame, coded: list[str]) -> None:
    assert table.columns[0] == "run_id"
    assert list(table.columns[-2:]) == ["replicate", "seed"]
    for s in SYMBOLS:
        assert s in table.columns
    for n in NAMES:
        assert n in table.columns
    assert table["run_id"].is_unique
    assert table["seed"].is_unique and (table["seed"] > 0).all()
    assert set(coded) <= set(table.columns)


@pytest.mark.parametrize("n_columns", [7, 11, 15, 19])
def test_pydoe3_plackett_burman_is_balanced_and_orthogonal(n_columns):
    x = pyDOE3.pbdesign(n_columns)
    n = x.shape[0]
    assert n % 4 == 0 and n > n_columns
    assert set(np.unique(x)) == {-1.0, 1.0}
    np.testing.assert_array_equal(x.sum(axis=0), 0)  # balance: n/2 runs at each level
    np.testing.assert_array_equal(x.T @ x, n * np.eye(n_columns))  # orthogonality


def test_pb_table(factors):
    t = designs.plackett_burman(factors, n_centre=1, base_seed=7, matrix="generated")
    _layout_ok(t, SYMBOLS + list("JKL"))
    assert len(t) == 13
    cols = SYMBOLS + list("JKL")
    x = t[cols].to_numpy()
    fac, centre = x[:12], x[12]
    np.testing.assert_array_equal(centre, 0)
    np.testing.assert_array_equal(fac.sum(axis=0), 0)
    np.testing.assert_array_equal(fac.T @ fac, 12 * np.eye(11))
    # actual = low at -1, high at +1, middle at 0
    for s, name in zip(SYMBOLS, NAMES):
        lo, hi = factors.at[s, "low"], factors.at[s, "high"]
        expected = np.where(t[s] > 0, hi, np.where(t[s] < 0, lo, (lo + hi) / 2))
        np.testing.assert_allclose(t[name], expected)
    assert list(t["replicate"]) == [1] * 13
    assert "mu_s_qq" in t and "J" in t and "J_name" not in t


def test_seeds_are_deterministic_and_depend_on_base_and_kind(factors):
    a = designs.plackett_burman(factors, base_seed=1)["seed"]
    b = designs.plackett_burman(factors, base_seed=1)["seed"]
    c = designs.plackett_burman(factors, base_seed=2)["seed"]
    pd.testing.assert_series_equal(a, b)
    assert not set(a) & set(c)
    v = designs.verification(factors, {"E": 0.26}, 13, base_seed=1)["seed"]
    assert not set(a) & set(v)
    s = designs.derive_seeds(5, "verify", 1000)
    assert len(np.unique(s)) == 1000 and s.min() >= 1 and s.max() < 2**31


def test_steepest_reproduces_paper_table5_levels(factors):
    # Source: paper, Table 5 (E, F, G of steps 1-6).
    t = designs.steepest_ascent(factors, list("EFG"), [0.2, 0.31, 0.04], 6, step=[0.1, 0.07, 0.03])
    _layout_ok(t, SYMBOLS)
    np.testing.assert_allclose(t["mu_s_qq"], [0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    np.testing.assert_allclose(t["mu_s_qp"], [0.31, 0.38, 0.45, 0.52, 0.59, 0.66])
    np.testing.assert_allclose(t["mu_r_qq"], [0.04, 0.07, 0.10, 0.13, 0.16, 0.19])
    assert list(t["step"]) == [1, 2, 3, 4, 5, 6]
    np.testing.assert_allclose(t["poisson_pla"], 0.36)  # others at the middle
    # coded columns relative to the factors table: E = (0.2 - 0.47)/0.23
    assert t["E"].iloc[0] == pytest.approx((0.2 - 0.47) / 0.23)


def test_steepest_from_direction_moves_leading_factor_by_coded_step(factors):
    t = designs.steepest_ascent(factors, list("EFG"), [0.47, 0.49, 0.12], 4,
                                direction=[10.79, 3.62, 9.21], coded_step=0.5)
    dE = np.diff(t["E"])
    dF, dG = np.diff(t["F"]), np.diff(t["G"])
    np.testing.assert_allclose(dE, 0.5)
    np.testing.assert_allclose(dF, 0.5 * 3.62 / 10.79)
    np.testing.assert_allclose(dG, 0.5 * 9.21 / 10.79)


@pytest.mark.parametrize("k", [3, 4, 5])
def test_bbd_structure(factors, k):
    syms = SYMBOLS[4:4 + k] if k <= 4 else SYMBOLS[2:2 + k]
    t = designs.box_behnken(factors, syms, n_centre=3)
    x = t[syms].to_numpy()
    centre = np.all(x == 0, axis=1)
    assert centre.sum() == 3
    edge = x[~centre]
    assert set(np.unique(edge)) == {-1.0, 0.0, 1.0}
    np.testing.assert_array_equal(edge.sum(axis=0), 0)  # balance
    np.testing.assert_array_equal(x.T @ x, np.diag(np.diag(x.T @ x)))  # linear columns orthogonal
    if k == 3:  # each edge run moves exactly two factors; each pair is a full 2^2 at the others' centre
        assert len(edge) == 12 and np.all(np.sum(edge != 0, axis=1) == 2)
        for i, j in combinations(range(k), 2):
            sub = edge[(edge[:, i] != 0) & (edge[:, j] != 0)][:, [i, j]]
            assert sorted(map(tuple, sub)) == [(-1, -1), (-1, 1), (1, -1), (1, 1)]
    assert list(t.loc[centre, "replicate"]) == [1, 2, 3]


def test_bbd_paper_levels(factors):
    # Source: paper, Table 6 (coded levels -1/0/+1 of E, F, G with actual values in brackets).
    t = designs.box_behnken(factors, list("EFG"), [0.20, 0.31, 0.04], [0.40, 0.45, 0.10], 3)
    for sym, name, levels in (("E", "mu_s_qq", (0.20, 0.30, 0.40)), ("F", "mu_s_qp", (0.31, 0.38, 0.45)),
                              ("G", "mu_r_qq", (0.04, 0.07, 0.10))):
        for code, value in zip((-1, 0, 1), levels):
            np.testing.assert_allclose(t.loc[t[sym] == code, name], value)
    assert len(t) == 15
    np.testing.assert_allclose(t["restitution_qp"], 0.50)


def test_verification_table(factors):
    t = designs.verification(factors, {"E": 0.26, "F": 0.38, "G": 0.08}, 3, base_seed=3)
    _layout_ok(t, SYMBOLS)
    assert len(t) == 3 and list(t["replicate"]) == [1, 2, 3]
    np.testing.assert_allclose(t["mu_s_qq"], 0.26)
    np.testing.assert_allclose(t["mu_r_qq"], 0.08)
    np.testing.assert_allclose(t["poisson_quinoa"], 0.25)


@pytest.mark.parametrize("call, message", [
    (lambda f: designs.box_behnken(f, ["E", "F"]), "at least 3 factors"),
    (lambda f: designs.box_behnken(f, list("EFG"), [0.4, 0.3, 0.1], [0.2, 0.5, 0.2]), "factor E: low must be below"),
    (lambda f: designs.steepest_ascent(f, ["E", "Q"], [0.1, 0.2], 3, step=[0.1, 0.1]), "Q not in the factors table"),
    (lambda f: designs.steepest_ascent(f, ["E"], [0.1], 3, step=[0.0]), "increments are zero"),
    (lambda f: designs.plackett_burman(f, dummies=["E"]), "real factor"),
    (lambda f: designs.verification(f, {"E": 0.3}, 0), "at least 1 run"),
])
def test_bad_design_requests_raise(factors, call, message):
    with pytest.raises(InputError, match=message):
        call(factors)


# The commands that wrote the committed doe_tables/ (base seed 20240501).
COMMITTED = {
    PB_CSV: ["pb"],
    STEEPEST_CSV: ["steepest", "--factors", "E,F,G", "--start", "0.2,0.31,0.04", "--step", "0.1,0.07,0.03",
                   "--steps", "6"],
    BBD_CSV: ["bbd", "--factors", "E,F,G", "--low", "0.20,0.31,0.04", "--high", "0.40,0.45,0.10", "--centre", "3"],
    VERIFY_CSV: ["verify", "--point", "E=0.26,F=0.38,G=0.08", "--repeats", "3"],
}


@pytest.mark.parametrize("path", list(COMMITTED), ids=lambda p: p.name)
def test_committed_tables_are_regenerated_exactly(path: Path, tmp_path):
    from analysis.cli import main

    out = tmp_path / path.name
    assert main(["design", *COMMITTED[path], "--base-seed", "20240501", "--out", str(out)]) == 0
    assert out.read_text() == path.read_text(), f"{path} differs from what its command writes"
    assert path.parent == DOE_TABLES
