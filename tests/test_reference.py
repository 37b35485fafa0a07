"""The reference tables (``doe_tables/measured.csv``, ``doe_tables/reference.csv``) and their readers.

Each number the code once copied is written here once more with its source in the paper
(seed text, "000_4016977fcf42ea72.txt"), so that reading it from the table is checked
against what the code used before the tables replaced its copies.
"""
from __future__ import annotations

import ast
import json
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import contract, reference
from analysis.errors import InputError
from analysis.measured import load_measured
from analysis.paths import MEASURED_CSV, REFERENCE_CSV, YADE_PYTHON, YADE_SCRIPTS
from analysis.stats import analytic_response
from analysis.study import calibrate, extension
from tests.yaderun import MEASURED_INPUTS

R = contract.yade_module("reference")  # the YADE side's reader (standard-library csv)

# The paper's results as analysis/contract.py held them before they moved to doe_tables/reference.csv.
PAPER_BEFORE = {
    "significant": ["E", "F", "G"],  # the text after Table 4
    "effect": {"A": -0.14, "B": 0.48, "C": -1.62, "D": -1.80, "E": 10.79, "F": 3.62, "G": 9.21, "H": 2.19},  # Table 4
    "contribution_pct": {"A": 0.01, "B": 0.10, "C": 1.16, "D": 1.38, "E": 49.14, "F": 5.53, "G": 35.82,
                         "H": 2.03},  # Table 4
    "best_step": 2,  # Table 5: E 0.3, F 0.38, G 0.07, relative error 2.07 %
    "best_step_point": {"E": 0.30, "F": 0.38, "G": 0.07},
    "bbd_levels": {"E": (0.20, 0.40), "F": (0.31, 0.45), "G": (0.04, 0.10)},  # Table 6
    "reduced_terms": ["E", "F", "G", "E:F", "E:G", "E^2", "F^2"],  # Table 8
    "reduced_fit": {"r2": 0.994, "r2_adj": 0.987, "r2_pred": 0.955, "cv_pct": 1.39, "adeq_precision": 41.084,
                    "lack_of_fit_p": 0.1347},  # Table 8
    "equation": "θ = −14.25 + 37.88E + 133.56F + 7.25G + 72.50EF + 175.83EG − 66.69E² − 173.86F²",  # Eq. (5)
    "optimum": {"E": 0.26, "F": 0.38, "G": 0.08},  # abstract, conclusions
    "middle": {"A": 0.25, "B": 0.36, "C": 0.38, "D": 0.50, "H": 0.11},  # the text after Table 4
    "verification": [28.55, 28.05, 28.37],  # "Determination of the optimal parameter combination ..."
    "mean_relative_error_pct": 0.86,  # same paragraph, abstract
}

# The paper's measured coefficients as bench_tests.py, tests/yaderun.py and extension.py copied them
# ("Determination of the friction coefficient", "... of the restitution coefficient"; 20 repeats each).
MEASURED_BEFORE = {"restitution_qq": 0.347, "restitution_qp": 0.455, "mu_s_qq": 0.468, "mu_s_qp": 0.545,
                   "mu_r_qq": 0.141, "mu_r_qp": 0.124}


def test_the_paper_results_read_from_the_table_equal_what_the_contract_held() -> None:
    assert contract.PAPER == PAPER_BEFORE
    assert list(contract.PAPER) == list(PAPER_BEFORE)


def test_every_reference_row_names_a_source_in_the_paper() -> None:
    table = reference.load_reference()
    assert len(table) == 52
    for entry in table.values():
        assert entry.source.startswith("paper, ") and entry.unit in ("deg", "%", "-"), entry
    # Eq. (5), printed as "θ = −14.25 + 37.88E + 133.56F + 7.25G + 72.50EF + 175.83EG − 66.69E² − 173.86F²"
    assert contract.eq5() == {"1": -14.25, "E": 37.88, "F": 133.56, "G": 7.25, "E:F": 72.50, "E:G": 175.83,
                              "E^2": -66.69, "F^2": -173.86}


def test_measured_inputs_equal_the_copies_they_replace() -> None:
    assert contract.measured_coefficients() == MEASURED_BEFORE
    # tests/yaderun.py before: Poisson's ratios 0.25 / 0.36 (Table 2's middle levels), then the measured ones
    assert MEASURED_INPUTS == {"poisson_quinoa": 0.25, "poisson_pla": 0.36, **MEASURED_BEFORE}
    assert list(MEASURED_INPUTS) == ["poisson_quinoa", "poisson_pla", *MEASURED_BEFORE]
    # extension.py's drop levels started at 0.455 (quinoa-PLA) and 0.347 (quinoa-quinoa)
    levels = {inv.input_name: inv.levels for inv in extension.INVERSIONS}
    assert levels["restitution_qp"] == (0.455, 0.65) and levels["restitution_qq"] == (0.347, 0.65)
    assert [j.name for j in extension.jobs() if j.test == "drop"] == [
        "drop_qp_restitution_qp_0.455", "drop_qp_restitution_qp_0.65",
        "drop_qq_restitution_qq_0.347", "drop_qq_restitution_qq_0.65"]


def test_both_pythons_read_the_same_numbers() -> None:
    measured = load_measured(MEASURED_CSV)
    assert R.read_values(R.MEASURED_CSV, "measurement_id") == dict(zip(measured["measurement_id"], measured["value"]))
    assert R.read_values(R.REFERENCE_CSV, "name") == {k: e.value for k, e in reference.load_reference().items()}
    assert R.MEASURED_CSV == MEASURED_CSV and R.REFERENCE_CSV == REFERENCE_CSV
    assert R.measured_row("static_friction_qp")["n_repeats"] == "20"  # 20 repeats: bench_tests.PAPER_REPEATS


def test_the_simulation_profiles_agree_with_the_measured_table() -> None:
    """``params.py``'s ``paper`` profile keeps Table 1 and the apparatus in SI units (its values must not move
    while the full-size study runs): checked here against ``measured.csv``'s rows, in their units."""
    values = R.read_values(R.MEASURED_CSV, "measurement_id")
    paper = contract.PROFILES["paper"]
    assert paper["young_quinoa"] == pytest.approx(values["youngs_modulus_quinoa"] * 1e6)  # MPa
    assert paper["young_pla"] == pytest.approx(values["youngs_modulus_pla"] * 1e6)
    assert paper["density_quinoa"] == values["density_quinoa"] and paper["density_pla"] == values["density_pla"]
    for key in ("chassis_diameter", "outlet_height"):
        assert paper[key] == pytest.approx(values[key] * 1e-3)  # mm
    assert paper["outlet_diameter"] == pytest.approx(values["funnel_outlet_diameter"] * 1e-3)


@pytest.mark.parametrize("text, said", [
    ("name,value,unit,source\nx,1,-,paper\n", "columns"),
    ("name,value,unit,source,note\nx,1,-,paper,\nx,2,-,paper,\n", "'x' is not unique"),
    ("name,value,unit,source,note\nx,one,-,paper,\n", "value 'one' of x is not a number"),
    ("name,value,unit,source,note\nx,1,-,,\n", "source of x is empty"),
    ("name,value,unit,source,note\n1x,1,-,paper,\n", "name '1x'"),
])
def test_a_malformed_reference_table_is_refused(tmp_path: Path, text: str, said: str) -> None:
    path = tmp_path / "reference.csv"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError, match=said):
        reference.load_reference(path)


def test_a_missing_row_is_named() -> None:
    with pytest.raises(InputError, match="no row named 'paper_nothing'"):
        reference.value("paper_nothing")
    with pytest.raises(R.ReferenceError, match="no measurement_id 'nothing'"):
        R.measured("nothing")


def _paper_angle_before(params: pd.DataFrame) -> np.ndarray:
    """analytic_response.paper_angle as it was, with its hand-halved Table 4 (H: 1.10 for 2.19 / 2)."""
    t2 = contract.factors().set_index("name")
    e, f, g = (params[n].to_numpy(dtype=float) for n in ("mu_s_qq", "mu_s_qp", "mu_r_qq"))
    e_max, f_max = e, f
    for _ in range(30):
        f = np.minimum(f_max, (133.56 + 72.50 * e) / (2 * 173.86))
        e = np.minimum(e_max, (37.88 + 72.50 * f + 175.83 * g) / (2 * 66.69))
    theta = (-14.25 + 37.88 * e + 133.56 * f + 7.25 * g + 72.50 * e * f + 175.83 * e * g
             - 66.69 * e**2 - 173.86 * f**2)
    others = {"poisson_quinoa": -0.07, "poisson_pla": 0.24, "restitution_qq": -0.81, "restitution_qp": -0.90,
              "mu_r_qp": 1.10}
    for name, c in others.items():
        theta = theta + c * (params[name].to_numpy(dtype=float) - t2.at[name, "centre"]) / t2.at[name, "half_range"]
    return theta


def test_the_analytic_paper_response_is_the_one_it_was() -> None:
    t = contract.factors()
    rng = np.random.default_rng(0)
    rows = pd.DataFrame({n: rng.uniform(lo, hi, 200) for n, lo, hi in zip(t["name"], t["low"], t["high"])})
    new = calibrate.analytic_responses()["paper"].true_angle(rows)
    old = _paper_angle_before(rows)
    # Only H's half effect moved: 2.19 / 2 = 1.095 (Table 4) where the hand-halved copy said 1.10.
    x_h = (rows["mu_r_qp"].to_numpy() - 0.11) / 0.08
    assert new == pytest.approx(old - 0.005 * x_h, abs=1e-9)
    at_centre = rows.assign(mu_r_qp=0.11)
    assert calibrate.analytic_responses()["paper"].true_angle(at_centre) == pytest.approx(
        _paper_angle_before(at_centre), abs=1e-12)


def test_the_analytic_responses_take_their_numbers_as_arguments() -> None:
    inputs = calibrate.analytic_inputs()
    assert inputs.effects == {"poisson_quinoa": -0.14, "poisson_pla": 0.48, "restitution_qq": -1.62,
                              "restitution_qp": -1.80, "mu_r_qp": 2.19}  # Table 4
    # θ = 30 − E² − F²: its maximum over e <= E, f <= F is 30 for E, F >= 0 (a heap never flattens)
    bowl = {k: 0.0 for k in analytic_response.EQ5_KEYS} | {"1": 30.0, "E^2": -1.0, "F^2": -1.0}
    rows = pd.DataFrame({n: [c] for n, c in inputs.coding.centre.items()})
    plain = analytic_response.ResponseInputs(inputs.coding, bowl, {})
    assert analytic_response.paper_angle(rows, plain) == pytest.approx([30.0])
    tilted = analytic_response.ResponseInputs(inputs.coding, bowl, {"mu_r_qp": 2.0})  # +1 deg per coded unit
    assert analytic_response.paper_angle(rows.assign(mu_r_qp=0.19), tilted) == pytest.approx([31.0])
    with pytest.raises(InputError, match="lack the term"):
        analytic_response.ResponseInputs(inputs.coding, {"1": 1.0}, {})
    with pytest.raises(InputError, match="concave"):
        analytic_response.ResponseInputs(inputs.coding, bowl | {"F^2": 0.0}, {})
    with pytest.raises(InputError, match="unknown analytic response 'x'"):
        analytic_response.check_name("x")


def test_the_stats_module_no_longer_imports_the_contract() -> None:
    """Joint 4: the contract runs params.py and reads factors.csv on import; the pure module takes arguments."""
    tree = ast.parse(Path(analytic_response.__file__).read_text(encoding="utf-8"))
    imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names}
    imported |= {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert not {"contract", "analysis.contract", "reference", "analysis.reference"} & imported


@pytest.mark.yade
def test_bench_tests_reads_the_measured_table_in_debians_python() -> None:
    code = ("import json, bench_tests as B; print(json.dumps({'measured': {'/'.join(k): v for k, v in "
            "B.MEASURED.items()}, 'inputs': B.MEASURED_INPUTS, 'repeats': sorted(set(B.PAPER_REPEATS.values()))}))")
    cp = subprocess.run([str(YADE_PYTHON), "-c", code], capture_output=True, text=True, timeout=120,
                        env=contract.yade_env())
    assert cp.returncode == 0, cp.stderr[-2000:]
    out = json.loads(cp.stdout.strip().splitlines()[-1])
    # bench_tests.py's MEASURED before: sliding 0.468 / 0.545, rolling 0.141 / 0.124, drop 0.347 / 0.455
    assert out["measured"] == {"sliding/qq": 0.468, "sliding/qp": 0.545, "rolling/qq": 0.141, "rolling/qp": 0.124,
                               "drop/qq": 0.347, "drop/qp": 0.455}
    assert out["inputs"] == {"poisson_quinoa": 0.25, "poisson_pla": 0.36, **MEASURED_BEFORE}
    assert out["repeats"] == [20]
    assert (YADE_SCRIPTS / "reference.py").is_file()
