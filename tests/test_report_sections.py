"""The report's side-study sections: speed, fewer runs, model error (``analysis/report/``).

Every input file here is a hand-made stand-in written into ``tmp_path`` with the columns
and keys of the scripts that write the real ones (``benchmarks/fidelity.py``,
``benchmarks/bench_profiles.py --json``, ``python -m analysis calibrate``,
``benchmarks/bench_calibrate.py``, ``python -m analysis model-error summary``); the
numbers are invented, chosen so that each figure the report prints can be checked. No
YADE run, no simulation: pure Python.
"""
from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from analysis import report
from analysis.tables import read_factors

FIDELITY_COLUMNS = ["study", "point", "group", "n", "angle_mean_deg", "angle_sd_deg", "profile_mean_deg",
                    "wall_median_s", "diff_deg", "diff_ci95_deg"]


def write_json(path: Path, obj: object) -> None:
    """``obj`` as JSON at ``path``, folders created."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj), encoding="utf-8")


def write_fidelity(results: Path) -> None:
    """A fidelity.csv: ``timestep`` with a paired difference whose CI excludes 0, ``modulus`` without its reference."""
    rows = [
        ("timestep", "low", "dt0.20", 2, 13.79, 0.73, 3.04, 26.4, 0.0, 0.0),
        ("timestep", "low", "dt0.35", 2, 10.24, 0.63, 0.04, 17.2, -3.55, 1.20),
        ("timestep", "high", "dt0.20", 2, 28.73, 2.00, 22.7, 45.0, 0.0, 0.0),
        ("timestep", "high", "dt0.50", 2, 24.53, 0.91, 16.4, 14.3, -4.20, 2.50),
        ("modulus", "low", "E2MPa", 2, 11.38, 2.18, 2.59, 30.5, float("nan"), float("nan")),
        ("modulus", "low", "E20MPa", 1, 14.99, float("nan"), 0.41, 70.1, float("nan"), float("nan")),
    ]
    (results / "fidelity").mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows, columns=FIDELITY_COLUMNS).to_csv(results / "fidelity" / "fidelity.csv", index=False)


def profiles(projected: bool) -> dict:
    """A profiles.json: fast medians of 3 runs, the paper run finished or projected."""
    fast = {"n": 3, "wall_time_s": 600.0, "wall_time_s_range": [550.0, 700.0], "steps_per_s": 200.0,
            "steps_per_s_range": [180.0, 210.0], "angle_height_deg": 27.5, "angle_height_deg_range": [27.0, 28.1]}
    if projected:
        paper = {"projected": True, "simulated_time_done_s": 0.42, "wall_time_done_s": 36000.0,
                 "cost_ratio_over_span": 55.0, "span_s": [0.3, 0.42], "wall_time_s": 90000.0,
                 "wall_time_range_s": [80000.0, 99000.0]}
        ratio = {"wall_time": 150.0}
    else:
        paper = {"n": 1, "wall_time_s": 90000.0, "steps_per_s": 4.0, "angle_height_deg": 28.0}
        ratio = {"wall_time": 150.0, "steps_per_s": 0.02}
    return {"point": {"mu_s_qq": 0.26, "mu_s_qp": 0.38}, "fast": fast, "paper": paper,
            "ratio_paper_over_fast": ratio}


def calibration() -> dict:
    """A calibration.json with the keys of ``analysis.study.calibrate.report``."""
    return {
        "target": 28.14, "tolerance_pct": 1.0, "factors": ["E", "F", "G"],
        "region": {"E": [0.2, 0.4], "F": [0.31, 0.45], "G": [0.04, 0.1]}, "fixed": {},
        "chosen": {"E": 0.2712, "F": 0.3777, "G": 0.0705, "coded": {}, "params": {}},
        "predicted_deg": 28.13, "predicted_sd_deg": 0.21, "interval_mean_deg": [27.72, 28.54],
        "interval_new_run_deg": [27.05, 29.21], "level": 0.95, "noise_sd_deg": 0.5, "n_simulations": 12,
        "budget": 12, "n_initial": 6, "n_sequential": 3, "n_verify": 3,
        "verification": {"n": 3, "mean": 28.31, "std": 0.4, "measured": 28.14, "relative_errors_pct": [1, 1, 1],
                         "mean_relative_error_pct": 1.37, "error_of_mean_pct": 0.3,
                         "relative_error_of_mean_pct": 0.604, "run_ids": ["cal_10", "cal_11", "cal_12"],
                         "angles_deg": [28.0, 28.2, 28.7]},
        "reached": True, "rule": "within 1 %",
        "consistent_set": {"criterion": "|mu - T| <= 1.960 * sqrt(s^2 + sd^2)", "share_of_region": 0.183,
                           "extent": {"E": [0.214, 0.377], "F": [0.312, 0.449], "G": [0.041, 0.099]},
                           "n_candidates": 4096, "sample": [], "sample_table": {}},
        "history": [], "settings": {},
    }


def write_chain(results: Path) -> None:
    """The chain's files the section reads: responses of the four stages, the optimum, the verification."""
    n_ok = {"pb": 13, "steepest": 6, "bbd": 14, "verify": 3}
    for stage, n in n_ok.items():
        d = results / stage
        d.mkdir(parents=True, exist_ok=True)
        status = ["ok"] * n + (["failed"] if stage == "bbd" else [])
        pd.DataFrame({"run_id": [f"{stage}_{i}" for i in range(len(status))], "status": status,
                      "angle_height_deg": 28.0, "angle_profile_deg": 25.0, "wall_time_s": 100.0}
                     ).to_csv(d / "responses.csv", index=False)
    write_json(results / "bbd" / "decisions.json", {"optimum": {
        "value": {"E": 0.262, "F": 0.381, "G": 0.079}, "automatic": True, "reason": "rule", "override": "--optimum",
        "predicted": 28.14, "prediction_interval": [27.31, 28.97]}})
    write_json(results / "verify" / "verify.json", {
        "n": 3, "mean": 27.62, "std": 0.5, "measured": 28.14, "relative_errors_pct": [1.0, 2.0, 2.5],
        "mean_relative_error_pct": 1.83, "error_of_mean_pct": 0.4, "relative_error_of_mean_pct": 1.848,
        "t": -1.8, "df": 2, "t_test_p": 0.21, "significant": False, "alpha": 0.05,
        "point": {"E": 0.262, "F": 0.381, "G": 0.079}, "predicted": 28.14, "prediction_interval": [27.31, 28.97]})


def write_model_error(results: Path) -> None:
    """A model-error summary.json with both variants and the gain."""
    def variant(mean: float, source: str, settings: dict) -> dict:
        return {"n": 3, "angles_deg": [mean - 0.5, mean, mean + 0.5], "mean_deg": mean, "sd_deg": 0.5,
                "ci95_deg": [mean - 1.24, mean + 1.24], "error_deg": mean - 28.14,
                "error_pct": 100 * (mean - 28.14) / 28.14, "source": source, "settings": settings,
                "factors": {"mu_s_qq": 0.58}, "profile": "fast", "wall_time_s_median": 612.0}
    write_json(results / "model_error" / "summary.json", {
        "target_deg": 28.14,
        "variants": {"measured": variant(35.02, "measured coefficients", {}),
                     "extended": variant(29.40, "bench tests", {"grain_spheres": 12})},
        "gain": {"abs_error_before_deg": 6.88, "abs_error_after_deg": 1.26, "abs_error_reduction_deg": 5.62,
                 "mean_shift_deg": -5.62, "mean_shift_ci95_deg": [-6.73, -4.51], "welch_p": 0.00012}})


# ---------------------------------------------------------------- speed

def test_fidelity_tables_with_titles_and_largest_difference(tmp_path: Path) -> None:
    write_fidelity(tmp_path)
    text = "\n".join(report.speed_section(tmp_path))
    assert "### `timestep`: time step (reduced heap, fast modulus)" in text  # title from benchmarks/fidelity.py
    assert "### `modulus`: Young's modulus" in text
    assert "| high | dt0.50 |  | 2 | 24.53 | 0.91 | 16.40 | -4.20 | 2.50 | 14 |" in text
    assert "| low | dt0.20 | yes |" in text
    # largest |diff| of timestep: -4.20 +- 2.50 at high -> CI -6.70 to -1.70, excludes 0
    assert ("Largest |difference| to `dt0.20`: -4.20° (`dt0.50` at the high point), 95 % CI -6.70 to -1.70°: "
            "the interval does not contain 0") in text
    assert "No paired difference yet: `E390MPa` has no finished runs" in text
    assert "not run yet: `.venv/bin/python benchmarks/bench_profiles.py" in text  # no profiles.json


def test_fidelity_ci_containing_zero_and_single_pair(tmp_path: Path) -> None:
    rows = [("timestep", "low", "dt0.20", 2, 13.0, 0.5, 3.0, 26.0, 0.0, 0.0),
            ("timestep", "low", "dt0.35", 2, 12.0, 0.5, 3.0, 17.0, -1.0, 3.0),
            ("feed_rate", "middle", "rate2000", 1, 27.0, float("nan"), 20.0, 500.0, 0.0, float("nan")),
            ("feed_rate", "middle", "rate3000", 1, 27.4, float("nan"), 20.0, 400.0, 0.4, float("nan"))]
    (tmp_path / "fidelity").mkdir()
    pd.DataFrame(rows, columns=FIDELITY_COLUMNS).to_csv(tmp_path / "fidelity" / "fidelity.csv", index=False)
    text = "\n".join(report.fidelity_section(tmp_path))
    assert "-1.00° (`dt0.35` at the low point), 95 % CI -4.00 to +2.00°: the interval contains 0" in text
    assert "+0.40° (`rate3000` at the middle point); no 95 % interval (fewer than two seed pairs)." in text


@pytest.mark.parametrize("projected", [True, False])
def test_profiles_table_with_ratio_and_projection(tmp_path: Path, projected: bool) -> None:
    write_json(tmp_path / "speed" / "profiles.json", profiles(projected))
    text = "\n".join(report.profiles_section(tmp_path))
    assert "mu_s_qq = 0.26, mu_s_qp = 0.38" in text
    assert "3 fast run(s)" in text
    assert ("A paper-profile run costs 150 times the wall time of a fast one (90,000 s = 25 h against 600 s)."
            in text)
    if projected:
        assert "| wall time [s] | 600 | 550–700 | 90,000 (projected) | 150 |" in text
        assert "**projection**" in text
        assert "simulated 0.42 s in 36,000 s (10 h)" in text
        assert "55 times the fast runs" in text
        assert "(range over the fast runs 80,000–99,000 s, 22.2–27.5 h)" in text
        assert "| steps per second | 200 | 180–210 | – | – |" in text
    else:
        assert "| wall time [s] | 600 | 550–700 | 90,000 | 150 |" in text
        assert "| steps per second | 200 | 180–210 | 4 | 0.02 |" in text
        assert "projection" not in text
        assert "1 finished run(s)" in text


# ---------------------------------------------------------------- fewer runs

def test_calibration_beside_the_chain_with_benchmark(tmp_path: Path) -> None:
    write_json(tmp_path / "calibrate" / "calibration.json", calibration())
    write_chain(tmp_path)
    bench = tmp_path / "calibration_benchmark" / "fake_benchmark.md"
    bench.parent.mkdir()
    bench.write_text("# Sequential vs. chain\n\n| fake | method |\n|---|---|\n| paper | full chain |\n")
    study = report.load_study(tmp_path)
    text = "\n".join(report.calibration_section(tmp_path, study, read_factors()))
    lines = text.splitlines()
    row = {ln.split("|")[1].strip(): [c.strip() for c in ln.split("|")[2:-1]] for ln in lines
           if ln.startswith("| ") and "|---" not in ln}
    assert row["runs used (finished)"] == ["12 (6 initial, 3 sequential, 3 verification; budget 12)",
                                           "36 (pb 13, steepest 6, bbd 14, verify 3)"]
    assert row["chosen point"] == ["E = 0.2712, F = 0.3777, G = 0.0705", "E = 0.262, F = 0.381, G = 0.079"]
    assert row["predicted angle"][0] == ("28.13° (95 % interval of the mean 27.72 to 28.54°, "
                                         "of a new run 27.05 to 29.21°)")
    assert row["predicted angle"][1] == "28.14° (prediction interval of a new run 27.31 to 28.97°)"
    assert row["verification mean"] == ["28.31° (n = 3)", "27.62° (n = 3)"]
    assert row["verification error [%] (of the mean)"] == ["0.60", "1.85"]
    assert row["paper's average error [%] (mean of per-run errors)"] == ["1.37", "1.83"]
    assert row["reached (mean within 1 % of the target)"] == ["yes", "no"]
    # the consistent set's extent per factor
    assert "covers 18.3 % of the region" in text
    assert "| E | mu_s_qq | 0.2 to 0.4 | 0.2712 | 0.214 | 0.377 |" in text
    # the benchmark included, its heading nested under the section
    assert "### Sequential vs. chain" in lines
    assert "| paper | full chain |" in text
    assert "(calibration_benchmark/fake_benchmark.md)" in text
    assert "not run yet" not in text


def test_calibration_missing_says_not_run_yet(tmp_path: Path) -> None:
    text = "\n".join(report.calibration_section(tmp_path, report.load_study(tmp_path), read_factors()))
    assert "Sequential calibration: not run yet: `.venv/bin/python -m analysis calibrate --target 28.14 --out " in text
    assert f"The full chain: not run yet: `./run_all.sh --results {tmp_path}`" in text
    assert ("Many-seed comparison on analytic fakes: not run yet: `.venv/bin/python benchmarks/bench_calibrate.py"
            in text)
    assert "| runs used" not in text


def test_chain_alone_is_tabulated(tmp_path: Path) -> None:
    write_chain(tmp_path)
    text = "\n".join(report.calibration_section(tmp_path, report.load_study(tmp_path), read_factors()))
    assert "Sequential calibration: not run yet" in text
    assert "|  | full chain |" in text
    assert "36 (pb 13, steepest 6, bbd 14, verify 3)" in text


def test_calibration_with_too_few_verification_runs(tmp_path: Path) -> None:
    cal = calibration()
    cal["verification"] = {"n": 1, "run_ids": ["cal_12"], "angles_deg": [28.0],
                           "note": "fewer than 2 verification runs succeeded"}
    cal["reached"] = False
    write_json(tmp_path / "calibrate" / "calibration.json", cal)
    text = "\n".join(report.calibration_section(tmp_path, report.load_study(tmp_path), read_factors()))
    assert "| verification mean | fewer than 2 verification runs succeeded |" in text
    assert "| reached (mean within 1 % of the target) | no |" in text


# ---------------------------------------------------------------- model error

def test_model_error_table_gain_and_included_files(tmp_path: Path) -> None:
    write_model_error(tmp_path)
    (tmp_path / "model_error" / "bench.md").write_text("## Bench tests\n\n| test | before | after |\n"
                                                       "|---|---|---|\n| sliding qq | 0.31 | 0.58 |\n")
    (tmp_path / "model_error" / "cause.md").write_text("The grains roll too easily.\n\n```\n# not a heading\n```\n")
    text = "\n".join(report.model_error_section(tmp_path))
    assert ("| measured | 3 | fast | 35.02 | 0.50 | 33.78 to 36.26° | 28.14 | +6.88 | +24.4 | 612 |") in text
    assert ("| extended | 3 | fast | 29.40 | 0.50 | 28.16 to 30.64° | 28.14 | +1.26 | +4.5 | 612 |") in text
    assert "- `extended`: bench tests; settings grain_spheres = 12; inputs mu_s_qq = 0.58." in text
    assert "- `measured`: measured coefficients; settings those of the profile" in text
    assert ("Gain of the extension: |error| 6.88° → 1.26° (reduction +5.62°); mean shift -5.62°, Welch 95 % CI "
            "-6.73 to -4.51°, p = 0.00012; the interval excludes 0.") in text
    assert "#### Bench tests" in text.splitlines()  # heading moved two levels down
    assert "| sliding qq | 0.31 | 0.58 |" in text
    assert "The grains roll too easily." in text
    assert "# not a heading" in text.splitlines()  # code fences untouched


def test_model_error_grain_table_with_errors(tmp_path: Path) -> None:
    write_model_error(tmp_path)
    s = json.loads((tmp_path / "model_error" / "summary.json").read_text())
    s["measured_grain"] = {"length_mm": 2.0, "mass_mg": 2.0}  # the file's other quantities missing
    s["variants"]["measured"]["grain"] = {"length_mm": 1.8, "width_mm": 1.7, "mass_mg": 1.5}
    write_json(tmp_path / "model_error" / "summary.json", s)
    text = "\n".join(report.model_error_section(tmp_path))
    assert "| quantity | measured | `measured` |" in text  # extended has no grain record: no column
    assert "| length [mm] | 2.000 | 1.800 (-10.0 %) |" in text
    assert "| width [mm] | – | 1.700 |" in text
    assert "| thickness [mm] | – | – |" in text
    assert "| 2.000 | 1.500 (-25.0 %) |" in text


def test_model_error_without_grain_records_has_no_grain_table(tmp_path: Path) -> None:
    write_model_error(tmp_path)
    assert "The grain itself" not in "\n".join(report.model_error_section(tmp_path))


def test_model_error_missing_says_not_run_yet(tmp_path: Path) -> None:
    text = "\n".join(report.model_error_section(tmp_path))
    assert "not run yet: `.venv/bin/python -m analysis model-error summary --results" in text
    assert "not written yet" in text and "model_error/bench.md" in text and "model_error/cause.md" in text


def test_model_error_one_variant_no_gain(tmp_path: Path) -> None:
    write_model_error(tmp_path)
    s = json.loads((tmp_path / "model_error" / "summary.json").read_text())
    del s["variants"]["extended"], s["gain"]
    s["variants"]["measured"].update(n=1, sd_deg=float("nan"), ci95_deg=[float("nan"), float("nan")])
    (tmp_path / "model_error" / "summary.json").write_text(json.dumps(s))  # NaN as json.dumps writes it
    text = "\n".join(report.model_error_section(tmp_path))
    assert "| measured | 1 | fast | 35.02 | – | – | 28.14 |" in text
    assert "Gain of the extension: needs both variants" in text


def test_model_error_single_runs_point_gain(tmp_path: Path) -> None:
    write_model_error(tmp_path)
    s = json.loads((tmp_path / "model_error" / "summary.json").read_text())
    del s["gain"]
    s["gain_provisional"] = {"n_measured": 1, "n_extended": 1, "abs_error_before_deg": 1.86,
                             "abs_error_after_deg": 0.03, "abs_error_reduction_deg": 1.83, "mean_shift_deg": -1.89}
    (tmp_path / "model_error" / "summary.json").write_text(json.dumps(s))
    text = "\n".join(report.model_error_section(tmp_path))
    assert ("Gain of the extension so far, a point value from 1 `measured` and 1 `extended` finished runs (no "
            "Welch interval before both have at least 2): |error| 1.86° → 0.03° (reduction +1.83°), mean shift -1.89°."
            ) in text
    assert "needs both variants" not in text
    assert "pooled over both variants" not in text   # one run each: no interval at all


def test_model_error_pooled_interval_beside_the_point_gain(tmp_path: Path) -> None:
    write_model_error(tmp_path)
    s = json.loads((tmp_path / "model_error" / "summary.json").read_text())
    del s["gain"]
    s["gain_provisional"] = {"n_measured": 2, "n_extended": 1, "abs_error_before_deg": 1.86,
                             "abs_error_after_deg": 0.03, "abs_error_reduction_deg": 1.83, "mean_shift_deg": -1.89,
                             "pooled": {"mean_shift_deg": -1.89, "mean_shift_ci95_deg": [-9.1, 5.3], "sd_deg": 0.61,
                                        "df": 1, "p": 0.31}}
    (tmp_path / "model_error" / "summary.json").write_text(json.dumps(s))
    text = "\n".join(report.model_error_section(tmp_path))
    assert ("mean shift -1.89°. With the run-to-run variance pooled over both variants (equal spreads assumed; "
            "sd 0.61°, 1 degree of freedom), the shift's 95 % CI is -9.10 to +5.30°, p = 0.31; the interval "
            "contains 0: no shift shown at these seeds.") in text


def test_model_error_flanks_shift_beside_the_gain(tmp_path: Path) -> None:
    write_model_error(tmp_path)
    text = "\n".join(report.model_error_section(tmp_path))
    assert "read by the line fitted to their flanks" not in text   # no flank record: no sentence
    s = json.loads((tmp_path / "model_error" / "summary.json").read_text())
    s["gain"]["flanks"] = {"mean_shift_deg": -1.55, "mean_shift_ci95_deg": [-4.13, 1.03], "welch_p": 0.137,
                            "pooled": {"mean_shift_deg": -1.55, "mean_shift_ci95_deg": [-4.37, 1.27], "sd_deg": 0.97,
                                       "df": 3, "p": 0.178}}
    write_json(tmp_path / "model_error" / "summary.json", s)
    text = "\n".join(report.model_error_section(tmp_path))
    assert ("The same heaps read by the line fitted to their flanks (the profile angle, not the paper's Eq. 1): "
            "mean shift -1.55°, Welch 95 % CI -4.13 to +1.03°, p = 0.137; the interval contains 0: no shift shown "
            "at these seeds. With the run-to-run variance pooled over both variants (equal spreads assumed; sd "
            "0.97°, 3 degrees of freedom), the shift's 95 % CI is -4.37 to +1.27°, p = 0.178; the interval contains "
            "0: no shift shown at these seeds.") in text


def test_model_error_reduced_heap_shift_without_errors(tmp_path: Path) -> None:
    write_model_error(tmp_path)
    s = json.loads((tmp_path / "model_error" / "summary.json").read_text())
    v = {k: x for k, x in s["variants"]["measured"].items() if k not in ("error_deg", "error_pct")}
    s["reduced"] = {"settings": {"chassis_diameter": 0.02, "n_grains": 600},
                    "variants": {"measured": v | {"mean_deg": 18.5, "n": 6}, "extended": v | {"mean_deg": 17.9, "n": 6}},
                    "gain": {"mean_shift_deg": -0.6, "mean_shift_ci95_deg": [-1.9, 0.7], "welch_p": 0.32},
                    "shifts": {"extended": {"mean_shift_deg": -0.6, "mean_shift_ci95_deg": [-1.9, 0.7], "welch_p": 0.32},
                               "shape_only": {"mean_shift_deg": -2.0, "mean_shift_ci95_deg": [-3.0, -1.0],
                                              "welch_p": 0.001}},
                    "parts": {"residual_sd_deg": 1.1, "df_resid": 20,
                              "terms": {"shape": {"effect_deg": -0.8, "ci95_deg": [-2.2, 0.6], "p_value": 0.25}}}}
    write_json(tmp_path / "model_error" / "summary.json", s)
    text = "\n".join(report.model_error_section(tmp_path))
    reduced = text[text.index("reduced heap (chassis_diameter = 0.02, n_grains = 600"):]
    assert "| measured | 6 | fast | 18.50 | 0.50 |" in reduced and "| extended | 6 | fast | 17.90 |" in reduced
    header = next(line for line in reduced.splitlines() if line.startswith("| variant"))
    assert "error" not in header and "measured [°]" not in header  # no error columns
    assert ("- Reduced heap: `extended` against `measured`, the whole extension (grain and inputs): mean shift "
            "-0.60°, Welch 95 % CI -1.90 to +0.70°, p = 0.32; the interval contains 0: no shift shown at these "
            "seeds.") in text
    assert "residual sd 1.10°, 20 degrees of freedom" in reduced
    assert "| shape | the extension's grain, at the measured inputs | -0.80 | -2.20 to +0.60° | 0.25 |" in reduced
    assert ("- Reduced heap: `shape_only` against `measured`, the grain's shape alone: mean shift -2.00°, Welch "
            "95 % CI -3.00 to -1.00°, p = 0.001; the interval excludes 0.") in text


# ---------------------------------------------------------------- the whole report

SECTIONS = ("## Speed: the fast profile against the paper profile",
            "## Fewer runs: sequential calibration against the full chain",
            "## Model error: what the simulation gets wrong")


def test_report_of_an_empty_results_folder(tmp_path: Path) -> None:
    text = report.build_report(tmp_path)
    positions = [text.index(h) for h in ("## Run costs", *SECTIONS)]
    assert positions == sorted(positions)  # after "Run costs", in this order
    # verify, study profile, fidelity, profiles, calibrate, chain, benchmark, model error
    assert text.count("not run yet: `") == 8
    for stage in ("pb", "steepest", "bbd"):  # the chain's stages name both commands
        assert (f"Not run yet: `./run_all.sh --results {tmp_path}` runs it with the stages before it (this stage "
                f"alone: `.venv/bin/python -m analysis stage {stage} --results {tmp_path}`).") in text
    assert f"Verification: not run yet: `./run_all.sh --results {tmp_path}`" in text


def test_report_with_only_the_side_studies(tmp_path: Path) -> None:
    write_fidelity(tmp_path)
    write_json(tmp_path / "speed" / "profiles.json", profiles(True))
    write_json(tmp_path / "calibrate" / "calibration.json", calibration())
    write_model_error(tmp_path)
    text = report.build_report(tmp_path)
    speed, fewer, model = (text.split(h)[1] for h in SECTIONS)
    assert "-4.20° (`dt0.50` at the high point)" in speed and "**projection**" in speed
    assert "12 (6 initial, 3 sequential, 3 verification; budget 12)" in fewer
    assert "The full chain: not run yet" in fewer
    assert "mean shift -5.62°" in model


def test_study_profile_verdict_and_default(tmp_path: Path) -> None:
    """The rule's verdict from profile_check/fidelity.csv, with DEFAULT_PROFILE beside it."""
    from analysis import contract

    assert "not run yet" in report.speed_section(tmp_path)[0]
    rows = [("profile", "low", "paper", 12, 21.0, 1.1, 8.0, 1500.0, 0.0, 0.0, 0.0, 0.0),
            ("profile", "low", "fast", 12, 21.4, 1.2, 8.3, 90.0, 0.4, 0.6, 0.1, 0.5),
            ("profile", "high", "paper", 12, 37.2, 1.3, 27.0, 2100.0, 0.0, 0.0, 0.0, 0.0),
            ("profile", "high", "fast", 12, 36.5, 1.2, 26.6, 140.0, -0.7, 0.8, -0.3, float("nan"))]
    (tmp_path / "profile_check").mkdir()
    table = pd.DataFrame(rows, columns=[*FIDELITY_COLUMNS, "diff_top5_deg", "diff_top5_ci95_deg"])
    table.to_csv(tmp_path / "profile_check" / "fidelity.csv", index=False)
    text = "\n".join(report.speed_section(tmp_path))
    assert "| high | fast | 12 | – | 36.50 | 1.20 | -0.70 | 0.80 | 140 | -0.30 |" in text  # one pair: no ±
    assert "| low | fast | 12 | – | 21.40 | 1.20 | +0.40 | 0.60 | 90 | +0.10 ± 0.50 |" in text
    assert 'Study profile by the profile rule (docs/model.md "Profiles"): **`fast`**' in text
    assert "+0.40 ± 0.60° at the low point; -0.70 ± 0.80° at the high point" in text
    assert f"`DEFAULT_PROFILE` stays `{contract.DEFAULT_PROFILE}` until the comparison is decisive" in text
    table["pairs"] = 24  # decisive: every group's pairs at every point
    table.to_csv(tmp_path / "profile_check" / "fidelity.csv", index=False)
    text = "\n".join(report.speed_section(tmp_path))
    assert f"`DEFAULT_PROFILE` is `{contract.DEFAULT_PROFILE}`" in text
    assert ("as the rule says" in text) == (contract.DEFAULT_PROFILE == "fast")


def test_profile_bias_is_stated_at_the_top_of_the_report(tmp_path: Path) -> None:
    """A planted `fast` bias outside +-1 deg is stated, with its intervals; within, it says so; `paper` has none."""
    from analysis import contract
    from analysis.report.differences import profile_bias

    assert profile_bias(tmp_path, "fast") is None  # no comparison yet
    rows = [("profile", p, g, 12, 20.0, 1.0, 8.0, w, d, ci)
            for p, g, w, d, ci in (("low", "paper", 1500.0, 0.0, 0.0), ("low", "fast", 90.0, -2.5, 0.8),
                                   ("high", "paper", 2100.0, 0.0, 0.0), ("high", "fast", 140.0, -0.6, 0.9),
                                   ("low", "mid", 300.0, -0.4, 0.9), ("high", "mid", 450.0, 0.3, 1.4))]
    (tmp_path / "profile_check").mkdir()
    pd.DataFrame(rows, columns=FIDELITY_COLUMNS).to_csv(tmp_path / "profile_check" / "fidelity.csv", index=False)
    fast = profile_bias(tmp_path, "fast")
    assert "-2.50 ± 0.80° at the design's low point; -0.60 ± 0.90° at the design's high point" in fast
    assert "carry that bias" in fast and "not decisive yet" in fast  # mid's high interval is 1.4 wide
    assert "The means are within ±1°; the intervals reach +1.70°" in profile_bias(tmp_path, "mid")
    narrow = pd.read_csv(tmp_path / "profile_check" / "fidelity.csv")
    narrow.loc[narrow["group"] == "mid", "diff_ci95_deg"] = 0.5  # -0.4 +- 0.5 and +0.3 +- 0.5
    narrow.to_csv(tmp_path / "profile_check" / "fidelity.csv", index=False)
    assert "That is within ±1°, intervals included." in profile_bias(tmp_path, "mid")
    assert profile_bias(tmp_path, "paper") is None
    assert profile_bias(tmp_path, "tiny") is None  # not compared
    top = report.build_report(tmp_path).split("## Decisions")[0]
    assert ("**Profile bias**" in top) == (contract.DEFAULT_PROFILE in ("fast", "mid")), top


def test_calibrated_point_angle_comes_from_the_committed_runs(tmp_path: Path) -> None:
    """The full-size angle at the paper's point is the mean of the final model's finished runs (a failed
    one left out); the old model's kept runs only while none has finished, and said to be the old model's."""
    from analysis.report.differences import calibrated_point_angle

    assert calibrated_point_angle(tmp_path) is None
    (tmp_path / "calibrated_point").mkdir()

    def write(rows: list[tuple[str, str, float]]) -> None:
        pd.DataFrame([{"study": "calibrated", "group": g, "run_id": f"paper_s{i}", "profile": "fast", "status": st,
                       "angle_height_deg": a} for i, (g, st, a) in enumerate(rows)]).to_csv(
            tmp_path / "calibrated_point" / "fidelity_runs.csv", index=False)

    rows = [("old_model", "ok", 30.0), ("old_model", "ok", 31.0)]
    write(rows)
    text = calibrated_point_angle(tmp_path)
    assert "2 full-size YADE heaps (`fast`, the model before the quinoa–quinoa rolling fix" in text
    assert "measured 30.50°" in text
    write(rows + [("default", "ok", 26.0), ("default", "ok", 27.5), ("default", "failed", 99.0), ("default", "ok", 26.9)])
    text = calibrated_point_angle(tmp_path)
    assert "3 full-size YADE heaps (`fast`, `calibrated_point/`)" in text
    assert "measured 26.80° against the paper's 28.32°" in text
    top = report.build_report(tmp_path).split("## Decisions")[0]  # no stage run: a bullet of its own
    assert "**The paper's calibrated point in YADE**: at the paper's point 3 full-size YADE heaps" in top


def write_run(folder: Path, trace: list[tuple], final: tuple[float, float], wall: float,
              status: str = "ok", stop: str = "rest") -> None:
    """A run folder: trace rows (wall_s, ke_norm, apex, top5; None before feeding stops) and its result."""
    folder.mkdir(parents=True)
    pd.DataFrame([{"t_s": i * 0.02, "wall_s": w, "ke_norm": ke, "angle_height_deg": a, "angle_top5_deg": t5}
                  for i, (w, ke, a, t5) in enumerate(trace)]).to_csv(folder / "trace.csv", index=False)
    write_json(folder / "result.json", {"status": status, "stop_reason": stop, "angle_height_deg": final[0],
                                        "angle_top5_deg": final[1], "wall_time_s": wall})


def test_settling_finds_a_planted_late_move_and_its_saving(tmp_path: Path) -> None:
    from analysis.report.settling import settling_section, settling_table

    g = tmp_path / "profile_check" / "profile" / "fast"
    # moves: the apex is 2 deg high while KE is 5e-3 and 0.5 deg at 5e-4, final 30; top-5 moves by half
    write_run(g / "low_s1", [(10.0, 1e-5, None, None), (50.0, 5e-3, 32.0, 29.0), (70.0, 5e-4, 30.5, 28.25),
                             (90.0, 5e-5, 30.0, 28.0)], (30.0, 28.0), 100.0)
    # null: nothing moves after feeding
    write_run(g / "low_s2", [(40.0, 2e-3, 25.0, 24.0), (80.0, 9e-5, 25.0, 24.0)], (25.0, 24.0), 80.0)
    write_run(g / "low_s3", [(40.0, 2e-3, 99.0, 99.0)], (20.0, 20.0), 80.0, status="failed")
    write_run(g / "low_s4", [(40.0, 2e-3, 99.0, 99.0)], (20.0, 20.0), 80.0, stop="max_time")
    t = settling_table({"fast": sorted(p for p in g.iterdir())}).set_index("stop")
    assert t.loc[1e-2, "runs"] == 2  # the failed run and the one that never came to rest left out
    assert t.loc[1e-2, "apex_max_abs_deg"] == pytest.approx(2.0)          # first row under 1e-2: 32 - 30
    assert t.loc[1e-2, "apex_mean_deg"] == pytest.approx((2.0 + 0.0) / 2)
    assert t.loc[1e-2, "top5_max_abs_deg"] == pytest.approx(1.0)
    assert t.loc[1e-2, "wall_saved_median"] == pytest.approx((0.5 + 0.5) / 2)  # 1 - 50/100, 1 - 40/80
    assert t.loc[1e-3, "apex_max_abs_deg"] == pytest.approx(0.5)           # row at 5e-4: 30.5 - 30
    assert t.loc[1e-3, "apex_mean_deg"] == pytest.approx(0.25)              # run 2: its 9e-5 row, no change
    assert t.loc[3e-4, "apex_max_abs_deg"] == pytest.approx(0.0)           # 5e-5 row: the final reading
    assert t.loc[3e-4, "wall_saved_min"] == pytest.approx(0.0)             # 1 - 80/80
    text = "\n".join(settling_section(tmp_path))
    assert "| `profile_check/profile/fast` | 0.01 | 2 | 2.00 | +1.00 | 1.00 | 50% (50%) |" in text
    assert settling_section(tmp_path / "empty") == ["Settling: no finished run with the readings in its trace yet."]
