"""Verification statistics against the paper's three repeats and planted biases."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from analysis.errors import InputError
from analysis.tables import read_table
from analysis.stats.verification import verify, verify_values

DATA = Path(__file__).parent / "data"


def test_paper_verification():
    """Source: paper, "Determination of the optimal parameter combination": 28.55°, 28.05°,
    28.37° vs 28.14°, "average error of 0.86 %", not significantly different (P > 0.05).

    0.86 % is the mean of the three relative errors (1.457, 0.320, 0.817 → 0.8647 %). The error
    of the mean angle, |28.323 − 28.14|/28.14 = 0.651 %, does not give 0.86; nor does the paper's
    Conclusions' "28.32° … error of 0.86 %" (28.32° is 0.64 % from 28.14°).
    """
    r = verify(read_table(DATA / "paper_verification.csv"), "angle_deg", 28.14)
    np.testing.assert_allclose(r["relative_errors_pct"], [1.4570, 0.3198, 0.8173], atol=5e-4)
    assert r["mean_relative_error_pct"] == pytest.approx(0.8647, abs=5e-5)
    assert round(r["mean_relative_error_pct"], 2) == 0.86
    assert r["relative_error_of_mean_pct"] == pytest.approx(0.6515, abs=5e-5)
    # s.e. of the mean relative error: sd(1.457, 0.320, 0.817)/√3
    assert r["error_of_mean_pct"] == pytest.approx(np.std([1.45700, 0.31983, 0.81734], ddof=1) / np.sqrt(3), abs=1e-4)
    # hand: mean 28.3233, sd 0.25325, t = 0.18333/(0.25325/√3) = 1.2539, df 2
    assert r["t"] == pytest.approx(1.2539, abs=5e-4) and r["df"] == 2
    assert r["t_test_p"] == pytest.approx(2 * stats.t.sf(1.2539, 2), abs=5e-4)
    assert r["t_test_p"] > 0.05 and not r["significant"]


def test_nothing_planted_t_test_rejects_at_alpha():
    rng = np.random.default_rng(31)
    n = 500
    hits = sum(verify_values(rng.normal(28.14, 0.3, 5), 28.14)["t_test_p"] < 0.05 for _ in range(n))
    assert abs(hits / n - 0.05) < 3 * np.sqrt(0.05 * 0.95 / n)


def test_planted_bias_is_found():
    rng = np.random.default_rng(32)
    found = sum(verify_values(rng.normal(28.14 + 1.0, 0.3, 5), 28.14)["significant"] for _ in range(200))
    assert found / 200 > 0.95


@pytest.mark.parametrize("table, measured, message", [
    (pd.DataFrame({"angle_deg": [28.5]}), 28.14, "at least 2"),
    (pd.DataFrame({"angle_deg": [28.5, 28.1]}), 0.0, "non-zero"),
    (pd.DataFrame({"angle_deg": [28.5, None, 28.0]}), 28.14, "row 2: value blank"),
    (pd.DataFrame({"angle_deg": ["28.5", "n/a"]}), 28.14, "row 2: value 'n/a'"),
    (pd.DataFrame({"angle": [28.5, 28.0]}), 28.14, "missing column 'angle_deg'"),
])
def test_malformed_input_raises(table, measured, message):
    with pytest.raises(InputError, match=message):
        verify(table, "angle_deg", measured)


def test_no_spread():
    r = verify_values(np.array([28.14, 28.14]), 28.14)
    assert r["t_test_p"] == 1.0 and r["mean_relative_error_pct"] == 0.0
