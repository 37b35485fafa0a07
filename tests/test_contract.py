"""The contract with the simulator (``analysis.contract``): factors.csv and params.FACTORS must agree."""
from __future__ import annotations

from pathlib import Path

import pytest

from analysis import contract
from analysis.paths import FACTORS_CSV


def test_the_committed_factors_table_agrees_with_params() -> None:
    table = contract.factors()
    assert list(table["name"]) == list(contract.FACTORS)  # A-H in params.FACTORS' order
    assert list(table.index) == list("ABCDEFGH")


def write_factors(tmp_path: Path, edit: tuple[str, str]) -> Path:
    text = FACTORS_CSV.read_text(encoding="utf-8").replace(*edit)
    assert text != FACTORS_CSV.read_text(encoding="utf-8")
    path = tmp_path / "factors.csv"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("edit, said", [
    (("E,mu_s_qq,", "E,mu_s_q,"), "only in the table: mu_s_q; only in params.FACTORS: mu_s_qq"),
    (("A,poisson_quinoa", "X,poisson_quinoa"), "poisson_quinoa is factor X in the table, A in params.FACTORS"),
    (("0.24,0.70", "0.24,0.80"), "mu_s_qq's middle level is 0.52 in the table"),
])
def test_a_factors_table_that_disagrees_with_params_stops_naming_both(tmp_path: Path, edit: tuple[str, str],
                                                                       said: str) -> None:
    path = write_factors(tmp_path, edit)
    with pytest.raises(contract.ContractError) as err:
        contract.factors(path)
    assert said in str(err.value)
    assert str(path) in str(err.value) and "params.py" in str(err.value)


def test_the_paper_optimum_and_middle_levels_come_from_the_tables() -> None:
    # Paper: E 0.26, F 0.38, G 0.08 (abstract), the others at the middle levels of the text after Table 4.
    assert contract.PAPER_OPTIMUM == {"poisson_quinoa": 0.25, "poisson_pla": 0.36, "restitution_qq": 0.38,
                                      "restitution_qp": 0.50, "mu_s_qq": 0.26, "mu_s_qp": 0.38, "mu_r_qq": 0.08,
                                      "mu_r_qp": 0.11}
    assert contract.middle_levels() == pytest.approx(contract.params.TABLE2_MIDDLE, abs=1e-12)


def test_same_run_ignores_the_provenance_of_a_result() -> None:
    resolved = contract.resolve(dict(contract.middle_levels(), seed=3))
    result = {"status": "ok", "params": dict(resolved), "provenance": {"commit": "abc", "dirty": True}}
    assert contract.same_run(result["params"], resolved)
    assert not contract.same_run(dict(resolved, mu_s_qq=0.3), resolved)
