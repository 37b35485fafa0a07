"""The committed design tables (``doe_tables/``) checked against their definitions and the paper.

``tests/test_designs.py`` compares each committed table with what ``analysis.designs`` writes
today, so a wrong design function would pass there. These tests read the committed CSVs with
pandas and check them without calling ``analysis.designs``: the Box–Behnken structure from its
definition (Box & Behnken 1960), the Plackett–Burman properties (±1, balance, X'X = 12 I), the
steepest-ascent path against the paper's Table 5, the Box–Behnken settings against Table 6,
the verification point against the paper's calibrated point, every level against Table 2.
"""
from __future__ import annotations

from itertools import combinations
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.paths import BBD_CSV, FACTORS_CSV, PB_CSV, STEEPEST_CSV, VERIFY_CSV

SYMBOLS = list("ABCDEFGH")
NAMES = ["poisson_quinoa", "poisson_pla", "restitution_qq", "restitution_qp",
         "mu_s_qq", "mu_s_qp", "mu_r_qq", "mu_r_qp"]


def _layout_ok(table: pd.DataFrame) -> None:
    """DESIGN.md's design-table layout: run_id first, coded A-H and actual columns, replicate and seed last."""
    assert table.columns[0] == "run_id"
    assert list(table.columns[-2:]) == ["replicate", "seed"]
    assert set(SYMBOLS) | set(NAMES) <= set(table.columns)
    assert table["run_id"].is_unique
    assert table["seed"].is_unique and (table["seed"] > 0).all()


TABLE2 = {  # Source: paper, Table 2 (low, high) of A-H
    "poisson_quinoa": (0.2, 0.3), "poisson_pla": (0.25, 0.47), "restitution_qq": (0.22, 0.54),
    "restitution_qp": (0.32, 0.68), "mu_s_qq": (0.24, 0.70), "mu_s_qp": (0.32, 0.66),
    "mu_r_qq": (0.05, 0.19), "mu_r_qp": (0.03, 0.19),
}
# The paper's "medium levels" (Results, PB test), by hand: (low + high) / 2 of Table 2.
MIDDLE = {"poisson_quinoa": 0.25, "poisson_pla": 0.36, "restitution_qq": 0.38, "restitution_qp": 0.50,
          "mu_s_qq": 0.47, "mu_s_qp": 0.49, "mu_r_qq": 0.12, "mu_r_qp": 0.11}
DATA = Path(__file__).parent / "data"


def _read(path: Path) -> pd.DataFrame:
    return pd.read_csv(path)


def _others_at_the_middle(t: pd.DataFrame, moved: list[str]) -> None:
    for sym, name in zip(SYMBOLS, NAMES):
        if name not in moved:
            assert (t[sym] == 0).all(), sym
            np.testing.assert_allclose(t[name], MIDDLE[name], err_msg=name)


def _coded_on_table2(t: pd.DataFrame, names: list[str]) -> None:
    for name in names:
        lo, hi = TABLE2[name]
        np.testing.assert_allclose(t[SYMBOLS[NAMES.index(name)]], (t[name] - (lo + hi) / 2) / ((hi - lo) / 2),
                                   atol=1e-9, err_msg=name)


def check_bbd(t: pd.DataFrame) -> None:
    """Box & Behnken (1960), 3 factors: for each pair of factors the four (±1, ±1) runs with the
    third at 0 -- 12 edge midpoints of the cube -- plus 3 centre runs (replicates 1, 2, 3)."""
    efg = ["E", "F", "G"]
    definition = []
    for i, j in combinations(range(3), 2):
        for a in (-1, 1):
            for b in (-1, 1):
                row = [0, 0, 0]
                row[i], row[j] = a, b
                definition.append(tuple(row))
    definition += [(0, 0, 0)] * 3
    assert len(t) == 15
    assert sorted(map(tuple, t[efg].to_numpy().astype(int))) == sorted(definition)
    assert t["run_id"].tolist() == [f"bbd_{i:02d}" for i in range(1, 16)]
    centre = (t[efg] == 0).all(axis=1)
    assert t.loc[centre, "replicate"].tolist() == [1, 2, 3] and (t.loc[~centre, "replicate"] == 1).all()
    # actual values: the paper's Table 6 levels (-1/0/+1 = 0.20/0.30/0.40, 0.31/0.38/0.45, 0.04/0.07/0.10)
    for sym, name, (lo, mid, hi) in (("E", "mu_s_qq", (0.20, 0.30, 0.40)), ("F", "mu_s_qp", (0.31, 0.38, 0.45)),
                                     ("G", "mu_r_qq", (0.04, 0.07, 0.10))):
        np.testing.assert_allclose(t[name], np.select([t[sym] < 0, t[sym] > 0], [lo, hi], mid), err_msg=name)
    # the same 15 settings as the paper's Table 6 (which lists them in another order)
    paper = pd.read_csv(DATA / "paper_table6_bbd.csv")
    ours = sorted(map(tuple, t[["mu_s_qq", "mu_s_qp", "mu_r_qq"]].round(6).to_numpy()))
    assert ours == sorted(map(tuple, paper[["E", "F", "G"]].round(6).to_numpy()))
    _others_at_the_middle(t, ["mu_s_qq", "mu_s_qp", "mu_r_qq"])
    assert t["seed"].is_unique


def check_steepest(t: pd.DataFrame) -> None:
    """The paper's Table 5 path (tests/data/paper_table5_steepest.csv), coded on Table 2."""
    paper = pd.read_csv(DATA / "paper_table5_steepest.csv")
    assert t["step"].tolist() == paper["step"].tolist() == [1, 2, 3, 4, 5, 6]
    for sym, name in (("E", "mu_s_qq"), ("F", "mu_s_qp"), ("G", "mu_r_qq")):
        np.testing.assert_allclose(t[name], paper[sym], err_msg=name)
    _coded_on_table2(t, ["mu_s_qq", "mu_s_qp", "mu_r_qq"])
    # e.g. E at step 1: (0.20 - 0.47) / 0.23 = -1.1739 (below Table 2's low, as in the paper)
    assert t["E"].iloc[0] == pytest.approx(-1.173913, abs=1e-6)
    _others_at_the_middle(t, ["mu_s_qq", "mu_s_qp", "mu_r_qq"])
    assert t["seed"].is_unique


def check_verify(t: pd.DataFrame) -> None:
    """Three repeats at the paper's calibrated point E = 0.26, F = 0.38, G = 0.08 (paper, text after
    Fig. 6), the others at the middle, each its own seed."""
    assert len(t) == 3 and t["replicate"].tolist() == [1, 2, 3] and t["seed"].is_unique
    for name, value in (("mu_s_qq", 0.26), ("mu_s_qp", 0.38), ("mu_r_qq", 0.08)):
        np.testing.assert_allclose(t[name], value, err_msg=name)
    _coded_on_table2(t, ["mu_s_qq", "mu_s_qp", "mu_r_qq"])
    _others_at_the_middle(t, ["mu_s_qq", "mu_s_qp", "mu_r_qq"])


def check_pb(t: pd.DataFrame) -> None:
    """A Plackett-Burman design by definition: 12 runs of ±1 in 11 columns (A-H, dummies J, K, L),
    each column balanced and every two orthogonal (X'X = 12 I), then one centre run; actual values
    Table 2's low at -1, high at +1, middle at 0. Which 12 rows (the paper's Table 3 ones or a
    library's) is the study's decision (docs/study.md) and not checked here."""
    cols = SYMBOLS + ["J", "K", "L"]
    x = t[cols].to_numpy()
    assert x.shape == (13, 11)
    centre = (x == 0).all(axis=1)
    assert centre.sum() == 1  # wherever it stands (the paper's Table 3 has it as run 5)
    fac = x[~centre]
    assert set(np.unique(fac)) == {-1, 1}
    assert (fac.sum(axis=0) == 0).all()
    assert (fac.T @ fac == 12 * np.eye(11)).all()
    for sym, name in zip(SYMBOLS, NAMES):
        lo, hi = TABLE2[name]
        np.testing.assert_allclose(t[name], np.select([t[sym] < 0, t[sym] > 0], [lo, hi], (lo + hi) / 2),
                                   err_msg=name)
    assert t["replicate"].tolist() == [1] * 13 and t["seed"].is_unique


@pytest.mark.parametrize("path, check", [(PB_CSV, check_pb), (STEEPEST_CSV, check_steepest), (BBD_CSV, check_bbd),
                                         (VERIFY_CSV, check_verify)], ids=lambda v: getattr(v, "name", ""))
def test_committed_table_against_its_definition_and_the_paper(path, check):
    t = _read(path)
    _layout_ok(t)
    check(t)


def test_factors_csv_is_table2_read_directly():
    """doe_tables/factors.csv read without analysis.tables: the low/high of Table 2."""
    f = pd.read_csv(FACTORS_CSV)
    assert list(f["name"]) == list(TABLE2)
    for name, lo, hi in zip(f["name"], f["low"], f["high"]):
        assert (lo, hi) == pytest.approx(TABLE2[name]), name
