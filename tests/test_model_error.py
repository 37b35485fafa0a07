"""The model-error study's comparison of variants (hand-made run tables; no YADE).

Responses are written by the test (stand-ins for finished runs, by design); the gain
and its Welch interval are checked against a hand computation, p-values and t quantiles
against closed forms, a printed t table and ``tests/hand_stats.py`` (never scipy's call).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.cli import main as cli_main
from analysis.study import model_error as M
from analysis.errors import InputError
from tests.hand_stats import T975, t_quantile_975, t_two_sided_p


def write_variant(results: Path, name: str, angles: list[float], heap: str = "full",
                  flanks: list[float] | None = None) -> None:
    """A finished variant; the flanks' angles default to Eq. 1's minus 2 deg."""
    d = M.variant_folder(results, name, heap)
    d.mkdir(parents=True)
    pd.DataFrame({"run_id": [f"{name}_{i}" for i in range(len(angles))], "status": "ok",
                  "angle_height_deg": angles,
                  "angle_profile_deg": [a - 2.0 for a in angles] if flanks is None else flanks,
                  "wall_time_s": 100.0}).to_csv(d / "responses.csv", index=False)
    (d / "variant.json").write_text(json.dumps({"source": "test", "settings": {}, "factors": {},
                                                "profile": "fast"}))


def test_the_t_helpers_against_closed_forms_and_the_table() -> None:
    """The p-values and quantiles below come from tests/hand_stats.py (Simpson on the t density),
    not from scipy as the code's do; the helpers first reproduce a printed t table and closed forms."""
    for nu, q in T975.items():
        assert t_quantile_975(nu) == pytest.approx(q, abs=5e-4), nu
    # ν = 1 (Cauchy): P(|T| > t) = 1 − 2 arctan(t)/π; at t = 1 exactly 1/2
    assert t_two_sided_p(1.0, 1) == pytest.approx(0.5, abs=1e-12)
    # ν = 4: F(t) = 1/2 + (3/8) · t/√(1 + t²/4) · (1 − t²/(12 (1 + t²/4)))
    t = 3.0
    cdf = 0.5 + 3 / 8 * t / math.sqrt(1 + t**2 / 4) * (1 - t**2 / (12 * (1 + t**2 / 4)))
    assert t_two_sided_p(t, 4) == pytest.approx(2 * (1 - cdf), abs=1e-12)


@pytest.mark.parametrize("column", M.SUMMARY_COLUMNS)
def test_responses_without_a_column_name_it(tmp_path: Path, column: str) -> None:
    write_variant(tmp_path, "measured", [30.0, 31.0])
    path = M.variant_folder(tmp_path, "measured") / "responses.csv"
    pd.read_csv(path).drop(columns=column).to_csv(path, index=False)
    with pytest.raises(InputError, match=f"responses.csv: missing column '{column}';"):
        M.summarize(tmp_path, 28.14)


def test_gain_against_hand_computation(tmp_path: Path) -> None:
    write_variant(tmp_path, "measured", [30.0, 31.0, 32.0])   # mean 31, sd 1
    write_variant(tmp_path, "extended", [28.0, 28.5, 29.0])   # mean 28.5, sd 0.5
    s = M.summarize(tmp_path, 28.14)
    g = s["gain"]
    assert s["variants"]["measured"]["error_deg"] == pytest.approx(2.86)
    assert g["abs_error_before_deg"] == pytest.approx(2.86) and g["abs_error_after_deg"] == pytest.approx(0.36)
    assert g["abs_error_reduction_deg"] == pytest.approx(2.5)
    # Welch: se^2 = 1/3 + 0.25/3; dof = se^4 / ((1/3)^2/2 + (0.25/3)^2/2) = 2.941
    se = math.sqrt(1 / 3 + 0.25 / 3)
    dof = se ** 4 / ((1 / 3) ** 2 / 2 + (0.25 / 3) ** 2 / 2)
    assert dof == pytest.approx(2.941, abs=1e-3)
    # t = 2.5 / se = 3.873 on 2.941 df; quantile and p from the density (helpers above)
    half = t_quantile_975(dof) * se
    assert g["mean_shift_deg"] == pytest.approx(-2.5)
    assert g["mean_shift_ci95_deg"] == pytest.approx([-2.5 - half, -2.5 + half], abs=1e-6)
    assert g["welch_p"] == pytest.approx(t_two_sided_p(2.5 / se, dof), abs=1e-9)
    assert 0.02 < g["welch_p"] < 0.05   # between the 4-df (0.018) and 2-df (0.061) p of t = 3.873
    # pooled: s^2 = (2 + 0.5) / 4 = 0.625, se^2 = 0.625 (1/3 + 1/3) = 5/12, 4 df, t = 2.5/se = √15;
    # two-sided p from the 4-df closed form F(t) = 1/2 + (3/8) t/√(1+t²/4) (1 − t²/(12(1+t²/4))):
    # F(√15) = 1/2 + 0.375 · 1.777047 · 0.736842 = 0.991026, p = 0.017948
    pooled = g["pooled"]
    se = math.sqrt(0.625 * 2 / 3)
    assert pooled["df"] == 4 and pooled["sd_deg"] == pytest.approx(math.sqrt(0.625))
    assert pooled["mean_shift_ci95_deg"] == pytest.approx([-2.5 - T975[4] * se, -2.5 + T975[4] * se], abs=5e-4)
    t = math.sqrt(15)
    assert 2.5 / se == pytest.approx(t)
    cdf = 0.5 + 3 / 8 * t / math.sqrt(1 + t**2 / 4) * (1 - t**2 / (12 * (1 + t**2 / 4)))
    assert pooled["p"] == pytest.approx(2 * (1 - cdf), rel=1e-9)
    assert pooled["p"] == pytest.approx(0.017948, abs=5e-7)


def test_flanks_shift_apart_from_eq1(tmp_path: Path) -> None:
    # Eq. 1 moves by -2.5 deg; the flanks by -1 deg with a missing (NaN) fit left out
    write_variant(tmp_path, "measured", [30.0, 31.0, 32.0], flanks=[27.0, 28.0, float("nan")])
    write_variant(tmp_path, "extended", [28.0, 28.5, 29.0], flanks=[26.0, 26.5, 27.0])
    s = M.summarize(tmp_path, 28.14)
    f = s["gain"]["flanks"]
    assert f["mean_shift_deg"] == pytest.approx(26.5 - 27.5)
    # Welch by hand: variances 0.25 (n 3) and 0.5 (n 2): se² = 0.25/3 + 0.5/2 = 1/3, t = −1/√(1/3) = −√3;
    # dof = (1/3)² / ((1/12)²/2 + (1/4)²/1) = 1.6842
    va, vb = 0.5 / 2, 0.25 / 3
    dof = (va + vb) ** 2 / (va**2 / 1 + vb**2 / 2)
    assert dof == pytest.approx(1.6842, abs=1e-4)
    assert f["welch_p"] == pytest.approx(t_two_sided_p(math.sqrt(3), dof), abs=1e-9)
    # pooled: ss = 0.5 + 0.5 = 1 on 3 df; se = sqrt(1/3 (1/2 + 1/3))
    se = math.sqrt((1 / 3) * (1 / 2 + 1 / 3))
    assert f["pooled"]["df"] == 3 and f["pooled"]["sd_deg"] == pytest.approx(math.sqrt(1 / 3))
    assert f["pooled"]["mean_shift_ci95_deg"] == pytest.approx([-1 - T975[3] * se, -1 + T975[3] * se], abs=5e-4)
    assert s["variants"]["measured"]["flanks"]["n"] == 2
    assert s["variants"]["measured"]["profile"] == "fast"   # the run profile, not the flanks
    assert s["variants"]["measured"]["flanks"]["mean_deg"] == pytest.approx(27.5)
    assert s["gain"]["mean_shift_deg"] == pytest.approx(-2.5)


def test_one_variant_alone_has_no_gain(tmp_path: Path) -> None:
    write_variant(tmp_path, "measured", [30.0, 31.0])
    s = M.summarize(tmp_path, 28.14)
    assert "gain" not in s and s["variants"]["measured"]["n"] == 2


def test_single_runs_give_a_point_gain_without_interval(tmp_path: Path) -> None:
    write_variant(tmp_path, "measured", [30.0])
    write_variant(tmp_path, "extended", [27.5, 28.5])   # mean 28.0
    s = M.summarize(tmp_path, 28.14)
    assert "gain" not in s and "shifts" not in s
    pooled = s["gain_provisional"].pop("pooled")
    assert s["gain_provisional"] == pytest.approx({"n_measured": 1, "n_extended": 2, "abs_error_before_deg": 1.86,
                                                   "abs_error_after_deg": 0.14, "abs_error_reduction_deg": 1.72,
                                                   "mean_shift_deg": -2.0})
    # the single run adds no degree of freedom: s^2 = 0.5 / 1, se = s sqrt(1 + 1/2)
    se = math.sqrt(0.5 * 1.5)
    assert pooled["df"] == 1 and pooled["sd_deg"] == pytest.approx(math.sqrt(0.5))
    assert pooled["mean_shift_ci95_deg"] == pytest.approx([-2 - 12.7062 * se, -2 + 12.7062 * se], abs=1e-3)
    # 1 df is Cauchy: P(|T| > t) = 1 − 2 arctan(t)/π, t = 2/√0.75 = 2.3094, arctan 1.16216 -> p = 0.2601
    assert pooled["p"] == pytest.approx(1 - 2 * math.atan(2 / se) / math.pi, rel=1e-9)
    assert pooled["p"] == pytest.approx(0.2601, abs=5e-5)
    write_variant(tmp_path, "measured", [31.0], heap="reduced")
    write_variant(tmp_path, "extended", [29.0], heap="reduced")
    assert "gain_provisional" not in M.summarize(tmp_path, 28.14)["reduced"]   # no target, no error there


def test_one_run_each_has_no_pooled_interval(tmp_path: Path) -> None:
    write_variant(tmp_path, "measured", [30.0])
    write_variant(tmp_path, "extended", [28.0])
    g = M.summarize(tmp_path, 28.14)["gain_provisional"]
    assert "pooled" not in g and g["mean_shift_deg"] == pytest.approx(-2.0)
    with pytest.raises(ValueError, match="3 in all, got 1 and 1"):
        M.pooled_shift(np.array([30.0]), np.array([28.0]))


def test_measured_inputs_come_from_measured_csv() -> None:
    f = M.measured_factors()
    assert (f["mu_s_qq"], f["mu_s_qp"], f["mu_r_qq"], f["mu_r_qp"]) == (0.468, 0.545, 0.141, 0.124)
    assert (f["restitution_qq"], f["restitution_qp"]) == (0.347, 0.455)
    assert (f["poisson_quinoa"], f["poisson_pla"]) == pytest.approx((0.25, 0.36))
    t = M.design(f, 3)
    assert len(set(t["seed"])) == 3 and (t["mu_s_qp"] == 0.545).all()


def test_extended_variant_needs_its_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="extension.json does not exist"):
        M.variant_inputs("extended", tmp_path)
    (tmp_path / "model_error").mkdir()
    (tmp_path / "model_error" / "extension.json").write_text(json.dumps({"settings": {}, "factors": {"mu_s_qq": 0.4},
                                                                          "source": "x"}))
    with pytest.raises(InputError, match="factors lack"):
        M.variant_inputs("extended", tmp_path)


def test_reduced_heap_gives_the_shift_apart_and_no_error(tmp_path: Path) -> None:
    write_variant(tmp_path, "measured", [30.0, 31.0, 32.0])
    write_variant(tmp_path, "extended", [28.0, 28.5, 29.0])
    write_variant(tmp_path, "measured", [18.0, 19.0, 20.0, 21.0], heap="reduced")  # mean 19.5
    write_variant(tmp_path, "extended", [20.0, 22.0, 24.0], heap="reduced")        # mean 22
    s = M.summarize(tmp_path, 28.14)
    assert s["gain"]["mean_shift_deg"] == pytest.approx(-2.5)  # the full heap's, untouched by the reduced runs
    r = s["reduced"]
    assert r["settings"]["chassis_diameter"] == 0.02
    assert r["variants"]["measured"]["mean_deg"] == pytest.approx(19.5) and r["variants"]["extended"]["n"] == 3
    assert "error_deg" not in r["variants"]["measured"] and "abs_error_before_deg" not in r["gain"]
    # Welch by hand: var 5/3 over 4 and 4 over 3
    va, vb = (5 / 3) / 4, 4.0 / 3
    dof = (va + vb) ** 2 / (va ** 2 / 3 + vb ** 2 / 2)
    half = t_quantile_975(dof) * math.sqrt(va + vb)
    assert r["gain"]["mean_shift_ci95_deg"] == pytest.approx([2.5 - half, 2.5 + half], abs=1e-6)


def test_no_reduced_runs_no_reduced_key(tmp_path: Path) -> None:
    write_variant(tmp_path, "measured", [30.0, 31.0])
    assert "reduced" not in M.summarize(tmp_path, 28.14)


def test_unknown_heap_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="`heap`: 'half'; allowed: full, reduced"):
        M.variant_folder(tmp_path, "measured", "half")


def test_shifts_of_every_part_against_measured(tmp_path: Path) -> None:
    write_variant(tmp_path, "measured", [30.0, 31.0, 32.0], heap="reduced")
    write_variant(tmp_path, "shape_only", [27.0, 28.0, 29.0], heap="reduced")
    write_variant(tmp_path, "inputs_only", [31.0], heap="reduced")  # one run: no interval, no shift
    r = M.summarize(tmp_path, 28.14)["reduced"]
    assert set(r["shifts"]) == {"shape_only"} and "gain" not in r
    se = math.sqrt(2 / 3)  # equal variances 1 and n 3: Welch dof 4
    assert r["shifts"]["shape_only"]["mean_shift_ci95_deg"] == pytest.approx(
        [-3 - T975[4] * se, -3 + T975[4] * se], abs=5e-4)


def test_parts_take_grain_and_inputs_from_their_sides(tmp_path: Path) -> None:
    ext = {n: 0.1 for n in M.measured_factors()}
    (tmp_path / "model_error").mkdir()
    (tmp_path / "model_error" / "extension.json").write_text(json.dumps(
        {"settings": {"grain_spheres": 12}, "factors": ext, "source": "bench"}))
    f, settings, _ = M.variant_inputs("shape_only", tmp_path)
    assert settings == {"grain_spheres": 12} and f == M.measured_factors()
    f, settings, _ = M.variant_inputs("inputs_only", tmp_path)
    assert settings == {} and f == ext
    f, settings, _ = M.variant_inputs("extended", tmp_path)
    assert settings == {"grain_spheres": 12} and f == ext


def test_two_by_two_parts_against_cell_means(tmp_path: Path) -> None:
    cells = {"measured": [30.0, 31.0, 32.0], "shape_only": [29.0, 30.0, 31.0],
             "inputs_only": [27.0, 28.0, 29.0], "extended": [24.0, 25.0, 26.0]}
    for name, angles in cells.items():
        write_variant(tmp_path, name, angles, heap="reduced")
    parts = M.summarize(tmp_path, 28.14)["reduced"]["parts"]
    t = parts["terms"]
    # 0/1 codes: the coefficients are differences of cell means (31, 30, 28, 25)
    assert t["shape"]["effect_deg"] == pytest.approx(-1.0) and t["inputs"]["effect_deg"] == pytest.approx(-3.0)
    assert t["shape:inputs"]["effect_deg"] == pytest.approx(25 - 30 - 28 + 31)
    # pooled variance 1 on 12 - 4 = 8 dof; se of a difference of two cells sqrt(2/3), of the contrast sqrt(4/3)
    q = T975[8]
    assert parts["df_resid"] == 8 and parts["residual_sd_deg"] == pytest.approx(1.0)
    assert t["shape"]["ci95_deg"] == pytest.approx([-1 - q * math.sqrt(2 / 3), -1 + q * math.sqrt(2 / 3)], abs=5e-4)
    assert t["shape:inputs"]["ci95_deg"] == pytest.approx([-2 - q * math.sqrt(4 / 3), -2 + q * math.sqrt(4 / 3)],
                                                          abs=5e-4)
    # t = 3/√(2/3) = 3.674 on 8 df
    assert t["inputs"]["p_value"] == pytest.approx(t_two_sided_p(3 / math.sqrt(2 / 3), 8), abs=1e-9)


def test_no_parts_without_all_four(tmp_path: Path) -> None:
    for name in ("measured", "shape_only", "extended"):
        write_variant(tmp_path, name, [30.0, 31.0], heap="reduced")
    assert "parts" not in M.summarize(tmp_path, 28.14)["reduced"]


def test_grain_beside_the_measured_grain(tmp_path: Path) -> None:
    write_variant(tmp_path, "measured", [30.0, 31.0])
    run = M.variant_folder(tmp_path, "measured") / "measured_0"
    run.mkdir()
    # extents in any order; mass in kg
    (run / "result.json").write_text(json.dumps({"grain_extents_mm": [1.1, 1.8, 1.7], "grain_mass_kg": 1.5e-6}))
    s = M.summarize(tmp_path, 28.14)
    g = s["variants"]["measured"]["grain"]
    assert (g["length_mm"], g["width_mm"], g["thickness_mm"]) == (1.8, 1.7, 1.1)
    assert g["sphericity"] == pytest.approx((1.8 * 1.7 * 1.1) ** (1 / 3) / 1.8) and g["mass_mg"] == pytest.approx(1.5)
    # doe_tables/measured.csv: the paper's 1.803 x 1.711 x 1.150 mm, 0.85, 2.27-2.35 g per 1000 grains
    assert s["measured_grain"] == pytest.approx({"length_mm": 1.803, "width_mm": 1.711, "thickness_mm": 1.150,
                                                 "sphericity": 0.85, "mass_mg": 2.31})


def test_run_without_grain_record_has_no_grain(tmp_path: Path) -> None:
    write_variant(tmp_path, "measured", [30.0, 31.0])
    assert "grain" not in M.summarize(tmp_path, 28.14)["variants"]["measured"]


def test_single_run_summary_is_strict_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # one finished run has no sd: the file must hold null (NaN is not JSON) and the text a dash
    write_variant(tmp_path, "measured", [30.0])
    assert cli_main(["model-error", "summary", "--results", str(tmp_path)]) == 0
    assert "30.00 ± – deg (n = 1)" in capsys.readouterr().out
    text = (M.folder(tmp_path) / "summary.json").read_text()
    s = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    v = s["variants"]["measured"]
    assert v["sd_deg"] is None and v["ci95_deg"] == [None, None] and v["error_deg"] == pytest.approx(1.86)
