"""The default screening design is the paper's Table 3, row by row (a decision of the
study: docs/study.md).

Reference: ``tests/data/paper_table3_pb.csv``, Table 3 of the paper transcribed by hand
(columns A-H, dummies J, K, L; run 5 the centre point), the same file that reproduces
the paper's Table 4 in ``tests/test_screening.py``.
"""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from analysis.stats import designs
from analysis.errors import InputError
from analysis.paths import FACTORS_CSV
from analysis.tables import read_factors

TABLE3 = pd.read_csv(__import__("pathlib").Path(__file__).parent / "data" / "paper_table3_pb.csv")
COLUMNS = list("ABCDEFGHJKL")


@pytest.fixture(scope="module")
def factors() -> pd.DataFrame:
    return read_factors(FACTORS_CSV)


def test_default_design_is_table3_row_by_row(factors: pd.DataFrame) -> None:
    t = designs.plackett_burman(factors, base_seed=3)
    assert len(t) == len(TABLE3) == 13
    for k, (ours, paper) in enumerate(zip(t[COLUMNS].to_numpy(), TABLE3[COLUMNS].to_numpy())):
        np.testing.assert_array_equal(ours, paper, err_msg=f"run {k + 1}")
    # actual values follow the coded ones: low at -1, high at +1 (run 1: A high, B low)
    row1 = t.iloc[0]
    assert row1["poisson_quinoa"] == factors.at["A", "high"]
    assert row1["poisson_pla"] == factors.at["B", "low"]
    assert (t.loc[4, COLUMNS] == 0).all() and t.loc[4, "mu_s_qq"] == pytest.approx(factors.at["E", "centre"])


def test_table3_factorial_rows_are_a_plackett_burman_design() -> None:
    # Independent of the code: 12 rows, balanced and orthogonal columns (X'X = 12 I).
    x = TABLE3[COLUMNS].to_numpy()[TABLE3[COLUMNS].abs().sum(axis=1).to_numpy() > 0]
    assert x.shape == (12, 11)
    np.testing.assert_array_equal(x.sum(axis=0), 0)
    np.testing.assert_array_equal(x.T @ x, 12 * np.eye(11))


def test_centre_points_other_than_one(factors: pd.DataFrame) -> None:
    none = designs.plackett_burman(factors, n_centre=0)
    assert len(none) == 12 and (none[COLUMNS].abs().sum(axis=1) > 0).all()
    three = designs.plackett_burman(factors, n_centre=3)
    assert len(three) == 15 and (three[COLUMNS].iloc[[4, 13, 14]] == 0).all().all()
    assert list(three["replicate"].iloc[[4, 13, 14]]) == [1, 2, 3]


def test_generated_matrix_stays_available_and_differs(factors: pd.DataFrame) -> None:
    gen = designs.plackett_burman(factors, matrix="generated")
    paper = designs.plackett_burman(factors)
    assert not np.array_equal(gen[COLUMNS].to_numpy(), paper[COLUMNS].to_numpy())
    with pytest.raises(InputError, match="Table 3 has the columns"):
        designs.plackett_burman(factors, symbols=list("EFG"), dummies=["J"])
    with pytest.raises(InputError, match="`matrix`"):
        designs.plackett_burman(factors, matrix="other")
