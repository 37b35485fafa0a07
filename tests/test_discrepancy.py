"""The model-error study's statistics (analysis.stats.discrepancy) and the measured data (analysis.measured).

Planted effects: the data generators below know the effect; the code under
test sees only condition columns and values. Values mimic repose angles (°):
a simulation near 25-27°, a measurement about 2.5° higher, noise sd 0.5° on
the discrepancy, 30 conditions over 4 lab variables.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.stats.discrepancy import ID, analyse, find_causes
from analysis.study.discrepancy_io import read_table
from analysis.errors import InputError
from analysis.measured import condition_table, load_measured, lookup
from analysis.paths import MEASURED_CSV, ROOT

PYTHON = ROOT / ".venv" / "bin" / "python"
if not PYTHON.exists():
    PYTHON = Path(sys.executable)

# Lab variables and their ranges (the centre of each range is where a planted curve is centred).
RANGES: dict[str, tuple[float, float]] = {
    "moisture_pct": (6.0, 14.0),
    "chassis_diameter_mm": (40.0, 80.0),
    "fill_mass_g": (20.0, 60.0),
    "outlet_diameter_mm": (8.0, 14.0),
}
NOISE_SD = 0.5  # deg, on the discrepancy


def planted(rng: np.random.Generator, effect: str, n: int = 30, k: int = 4) -> pd.DataFrame:
    """A joined table with one planted dependence of measured - simulated on the conditions.

    ``effect``: ``none`` (constant bias + noise), ``linear`` (chassis diameter,
    0.075 deg/mm), ``quadratic`` (fill mass, 0.005625 deg/g^2 about 40 g, no
    slope there), ``interaction`` (moisture x outlet diameter,
    0.1875 deg/(%·mm) about the range centres, no main effects there).
    """
    names = list(RANGES)[:k]
    x = pd.DataFrame({v: rng.uniform(*RANGES[v], n) for v in names})
    centre = {v: float(np.mean(RANGES[v])) for v in names}
    # The simulation itself depends on moisture, which the discrepancy must not inherit.
    simulated = 25.0 + 0.15 * (x["moisture_pct"] - 6.0) + rng.normal(0.0, 0.1, n)
    bias = rng.uniform(1.5, 3.5)
    if effect == "none":
        delta = np.zeros(n)
    elif effect == "linear":
        delta = 0.075 * (x["chassis_diameter_mm"] - centre["chassis_diameter_mm"])
    elif effect == "quadratic":
        delta = 0.005625 * ((x["fill_mass_g"] - 40.0) ** 2 - 400.0 / 3.0)
    elif effect == "interaction":
        delta = 0.1875 * (x["moisture_pct"] - 10.0) * (x["outlet_diameter_mm"] - 11.0)
    else:
        raise ValueError(effect)
    measured = simulated + bias + delta + rng.normal(0.0, NOISE_SD, n)
    return pd.DataFrame(
        {ID: [f"c{i:02d}" for i in range(n)], **x, "measured": measured, "simulated": simulated}
    )


EXPECTED = {  # effect -> (variable, form) of the primary cause
    "linear": ("chassis_diameter_mm", "linear"),
    "quadratic": ("fill_mass_g", "quadratic"),
    "interaction": ("moisture_pct:outlet_diameter_mm", "interaction"),
}


# ----------------------------------------------------------------------------- planted effects


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("effect", list(EXPECTED))
def test_planted_effect_is_found_named_and_cuts_cv_rmse(effect: str, seed: int) -> None:
    table = planted(np.random.default_rng(1000 * seed + 7), effect)
    result = analyse(table, list(RANGES))
    assert result["causes"], f"{effect} seed {seed}: nothing found"
    primary = result["causes"][0]
    assert (primary["variable"], primary["form"]) == EXPECTED[effect]
    if effect == "interaction":
        assert primary["variables"] == ["moisture_pct", "outlet_diameter_mm"]
    gain = result["gain"]
    assert gain["cv_rmse_after"] < gain["cv_rmse_bias_only"] < gain["cv_rmse_before"]
    assert gain["rmse_after"] < gain["rmse_before"]
    # The extension holds the named terms under their names.
    term = primary["variable"] + ("^2" if primary["form"] == "quadratic" else "")
    assert term in result["extended"]


def test_planted_effect_size_is_recovered() -> None:
    table = planted(np.random.default_rng(11), "linear")
    result = analyse(table, list(RANGES))
    slope = result["causes"][0]["effect"]
    assert slope == pytest.approx(0.075, abs=0.015)  # deg/mm, planted 0.075
    assert result["causes"][0]["effect_standardized"] == pytest.approx(
        slope * table["chassis_diameter_mm"].std(ddof=0)
    )


def test_null_data_name_no_cause_in_at_least_95_percent_of_seeds() -> None:
    """Noise plus a constant bias: a cause may be named in at most 5 % of datasets."""
    seeds = range(300)
    named = 0
    for seed in seeds:
        n, k = (30, 4) if seed % 2 else (20, 3)
        table = planted(np.random.default_rng(50_000 + seed), "none", n=n, k=k)
        d = (table["measured"] - table["simulated"]).to_numpy()
        named += bool(find_causes(d, table[list(RANGES)[:k]]).causes)
    assert named / len(seeds) <= 0.05, f"{named} of {len(seeds)} null datasets named a cause"


def test_null_result_keeps_only_the_bias() -> None:
    table = planted(np.random.default_rng(3), "none")
    result = analyse(table, list(RANGES))
    assert result["causes"] == []
    assert list(result["extended"]) == ["const"]
    assert result["extended"]["const"] == pytest.approx(result["bias"])
    assert result["bias"] > 1.0  # the planted constant bias, measured - simulated


def test_aliased_variables_are_untestable_not_causes() -> None:
    rng = np.random.default_rng(5)
    table = planted(rng, "linear", k=2)
    table["chassis_copy"] = 2.0 * table["chassis_diameter_mm"]  # changed together: cannot be told apart
    result = analyse(table, ["moisture_pct", "chassis_diameter_mm", "chassis_copy"])
    assert "chassis_diameter_mm" in result["untestable"]
    assert all(c["variable"] != "chassis_diameter_mm" for c in result["causes"])


# ----------------------------------------------------------------------------- CLI


def _write(path: Path, frame: pd.DataFrame) -> Path:
    frame.to_csv(path, index=False)
    return path


def _run(*args: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(PYTHON), "-m", "analysis", "discrepancy", *map(str, args)],
        capture_output=True, text=True, cwd=ROOT, timeout=120,
    )


@pytest.fixture
def files(tmp_path: Path) -> tuple[Path, Path]:
    """Measured and simulated files of a planted categorical effect (surface) and a linear one."""
    rng = np.random.default_rng(21)
    table = planted(rng, "linear", n=24, k=2)
    surface = np.where(np.arange(24) % 2 == 0, "PLA", "steel")
    table["measured"] += np.where(surface == "steel", 1.5, 0.0)
    conditions = {ID: table[ID], "surface": surface, "moisture_pct": table["moisture_pct"],
                  "chassis_diameter_mm": table["chassis_diameter_mm"]}
    m = _write(tmp_path / "m.csv", pd.DataFrame({**conditions, "value": table["measured"]}))
    # The simulated file need not repeat the conditions.
    s = _write(tmp_path / "s.csv", pd.DataFrame({ID: table[ID], "value": table["simulated"]}))
    return m, s


def test_cli_json_output(files: tuple[Path, Path]) -> None:
    m, s = files
    proc = _run("--measured", m, "--simulated", s, "--encode", "surface=onehot", "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert {"bias", "rmse", "causes", "extended", "gain"} <= set(result)
    assert set(result["gain"]) >= {"rmse_before", "rmse_after", "cv_rmse_before", "cv_rmse_after"}
    named = {(c["variable"], c["form"]) for c in result["causes"]}
    assert {("surface=steel", "linear"), ("chassis_diameter_mm", "linear")} <= named
    # The same via a level:number mapping, and the readable summary.
    proc = _run("--measured", m, "--simulated", s, "--encode", "surface=PLA:0,steel:1")
    assert proc.returncode == 0, proc.stderr
    assert "surface" in proc.stdout and "causes" in proc.stdout


def _assert_one_line_error(proc: subprocess.CompletedProcess[str], *words: str) -> None:
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    for word in words:
        assert word in lines[0]


def test_cli_no_shared_conditions(files: tuple[Path, Path], tmp_path: Path) -> None:
    m, _ = files
    s = _write(tmp_path / "other.csv", pd.DataFrame({ID: ["x1", "x2"], "value": [1.0, 2.0]}))
    _assert_one_line_error(_run("--measured", m, "--simulated", s, "--encode", "surface=onehot"), "no shared")


def test_cli_missing_value_column(files: tuple[Path, Path], tmp_path: Path) -> None:
    m, s = files
    bad = pd.read_csv(s).rename(columns={"value": "angle"})
    _assert_one_line_error(_run("--measured", m, "--simulated", _write(tmp_path / "bad.csv", bad)), "'value'")


def test_cli_text_condition_needs_encoding(files: tuple[Path, Path]) -> None:
    m, s = files
    _assert_one_line_error(_run("--measured", m, "--simulated", s), "surface", "--encode")


def test_cli_conditions_must_agree(files: tuple[Path, Path], tmp_path: Path) -> None:
    m, s = files
    sim = pd.read_csv(s)
    sim["moisture_pct"] = pd.read_csv(m)["moisture_pct"] + 1.0
    _assert_one_line_error(
        _run("--measured", m, "--simulated", _write(tmp_path / "s2.csv", sim), "--encode", "surface=onehot"),
        "moisture_pct",
    )


def test_cli_non_numeric_value(files: tuple[Path, Path], tmp_path: Path) -> None:
    m, s = files
    sim = pd.read_csv(s).astype({"value": object})
    sim.loc[3, "value"] = "n/a"
    _assert_one_line_error(_run("--measured", m, "--simulated", _write(tmp_path / "s3.csv", sim)), "line 5")


def test_replicate_rows_are_averaged(tmp_path: Path) -> None:
    path = _write(tmp_path / "r.csv", pd.DataFrame({ID: ["a", "a", "b"], "h": [1, 1, 2], "value": [1.0, 3.0, 5.0]}))
    table = read_table(path, "measured")
    assert table["value"].tolist() == [2.0, 5.0]
    assert table["n_rows"].tolist() == [2, 1]


def test_cli_seeds_of_replicate_simulations_are_not_conditions(files: tuple[Path, Path], tmp_path: Path) -> None:
    """Three seeds per condition in the simulated file: the seed column is dropped, the values averaged."""
    m, s = files
    sim = pd.read_csv(s)
    reps = pd.concat([sim.assign(seed=k, value=sim["value"] + d) for k, d in ((1, -0.2), (2, 0.0), (3, 0.2))])
    base = _run("--measured", m, "--simulated", s, "--encode", "surface=onehot", "--json")
    proc = _run("--measured", m, "--simulated", _write(tmp_path / "reps.csv", reps), "--encode", "surface=onehot",
                "--json")
    assert base.returncode == 0 and proc.returncode == 0, proc.stderr
    a, b = json.loads(base.stdout), json.loads(proc.stdout)
    assert b["per_run_columns"] == {"measured": [], "simulated": ["seed"]}
    # the mean of the seeds is the original file
    assert b["bias"] == pytest.approx(a["bias"])
    assert [(c["variable"], c["form"]) for c in b["causes"]] == [(c["variable"], c["form"]) for c in a["causes"]]
    assert [c["effect"] for c in b["causes"]] == pytest.approx([c["effect"] for c in a["causes"]])


def test_cli_replicates_disagreeing_on_a_shared_condition(files: tuple[Path, Path], tmp_path: Path) -> None:
    """A column in both files that differs between one condition's rows is an error, not dropped."""
    m, s = files
    sim = pd.read_csv(s).assign(moisture_pct=pd.read_csv(m)["moisture_pct"])
    reps = pd.concat([sim, sim.assign(moisture_pct=sim["moisture_pct"] + 1.0)])
    _assert_one_line_error(
        _run("--measured", m, "--simulated", _write(tmp_path / "reps.csv", reps), "--encode", "surface=onehot"),
        "replicate rows disagree", "'moisture_pct'", "--ignore moisture_pct",
    )


# ----------------------------------------------------------------------------- measured data


def test_measured_csv_holds_the_papers_values() -> None:
    """Values from the paper (seed/000_4016977fcf42ea72.txt, Materials and methods, Table 1)."""
    df = load_measured(MEASURED_CSV)
    assert lookup(df, "repose_angle") == 28.14
    assert df.loc[df["quantity"] == "repose_angle", "n_repeats"].iloc[0] == 10
    assert lookup(df, "static_friction", "quinoa-quinoa") == 0.468
    assert lookup(df, "static_friction", "quinoa-PLA") == 0.545
    assert lookup(df, "rolling_friction", "quinoa-quinoa") == 0.141
    assert lookup(df, "rolling_friction", "quinoa-PLA") == 0.124
    assert lookup(df, "restitution", "quinoa-quinoa") == 0.347
    assert lookup(df, "restitution", "quinoa-PLA") == 0.455
    assert (lookup(df, "grain_length"), lookup(df, "grain_width"), lookup(df, "grain_thickness")) == (
        1.803, 1.711, 1.150,
    )
    assert lookup(df, "sphericity") == 0.85
    assert lookup(df, "density", "quinoa") == 870.0
    tkw = df[df["quantity"] == "thousand_kernel_weight"].iloc[0]
    assert (tkw["value_min"], tkw["value_max"]) == (2.27, 2.35)
    assert lookup(df, "moisture_content") == 8.0
    assert lookup(df, "youngs_modulus", "quinoa") == 390.0
    assert lookup(df, "youngs_modulus", "PLA") == 2350.0
    assert (lookup(df, "outlet_diameter"), lookup(df, "chassis_diameter"), lookup(df, "outlet_height")) == (
        10.0, 50.0, 50.0,
    )
    repose = condition_table(df, "repose_angle")
    assert repose.loc[0, "chassis_diameter_mm"] == 50.0 and repose.loc[0, "method"] == "injection"


def _measured_with(tmp_path: Path, **changes: object) -> Path:
    df = pd.read_csv(MEASURED_CSV, dtype=str, keep_default_na=False)
    for key, value in changes.items():
        if key == "drop":
            df = df.drop(columns=[value])
        elif key == "add":
            df[value] = ""
        else:
            df.loc[2, key] = value
    return _write(tmp_path / "measured.csv", df)


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"drop": "unit"}, ["missing", "unit"]),
        ({"add": "colour"}, ["unknown", "colour", "cond_"]),
        ({"value": "abc"}, ["'value'", "line 4", "not a number"]),
        ({"n_repeats": "2.5"}, ["'n_repeats'", "line 4"]),
        ({"moisture_pct": "wet"}, ["'moisture_pct'", "line 4"]),
        ({"unit": "deg"}, ["'unit'", "line 4", "static_friction"]),
    ],
)
def test_measured_loader_rejects_bad_files(tmp_path: Path, changes: dict, words: list[str]) -> None:
    with pytest.raises(InputError) as info:
        load_measured(_measured_with(tmp_path, **changes))
    for word in words:
        assert word in str(info.value)


def test_measured_format_takes_a_lab_series(tmp_path: Path) -> None:
    """A user's repose angles at three chassis diameters and two moistures, with a free condition."""
    rows = [
        {"measurement_id": f"r{d}_{w}", "quantity": "repose_angle", "test": "repose_test", "pair": "quinoa",
         "method": "injection", "chassis_diameter_mm": d, "moisture_pct": w, "cond_fill_mass_g": 40,
         "value": 28.0 + 0.02 * d + 0.3 * w, "unit": "deg", "spread": 0.4, "n_repeats": 5, "source": "lab"}
        for d in (40, 50, 60) for w in (8, 12)
    ]
    df = load_measured(_write(tmp_path / "series.csv", pd.DataFrame(rows)))
    series = condition_table(df, "repose_angle")
    assert list(series.columns) == [
        ID, "method", "chassis_diameter_mm", "moisture_pct", "cond_fill_mass_g", "value",
    ]
    assert len(series) == 6 and series["cond_fill_mass_g"].dtype == float


def _lab_series(tmp_path: Path, seed: int) -> tuple[Path, Path]:
    """A lab's repose angles at 5 chassis diameters x 4 moistures in the measured-data format, and
    simulations (two seeds each) that follow the chassis but miss a planted +0.25 deg per % moisture."""
    rng = np.random.default_rng(seed)
    rows, sims = [], []
    for d in (40, 50, 60, 70, 80):
        for w in (8, 10, 12, 14):
            mid, true = f"r{d}_{w}", 27.0 + 0.03 * (d - 60) + rng.normal(0.0, NOISE_SD)
            rows.append({"measurement_id": mid, "quantity": "repose_angle", "test": "repose_test", "pair": "quinoa",
                         "method": "injection", "chassis_diameter_mm": d, "moisture_pct": w,
                         "value": true + 0.25 * (w - 11), "unit": "deg", "spread": "", "n_repeats": 5,
                         "source": "lab"})
            sims += [{ID: mid, "seed": k, "value": true + rng.normal(0.0, 0.2)} for k in (1, 2)]
    return _write(tmp_path / "lab.csv", pd.DataFrame(rows)), _write(tmp_path / "sim.csv", pd.DataFrame(sims))


def test_cli_takes_a_series_of_the_measured_data_format(tmp_path: Path) -> None:
    m, s = _lab_series(tmp_path, 4)
    proc = _run("--measured", m, "--simulated", s, "--quantity", "repose_angle", "--json")
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout)
    assert r["n"] == 20 and r["per_run_columns"] == {"measured": [], "simulated": ["seed"]}
    assert [(c["variable"], c["form"]) for c in r["causes"]] == [("moisture_pct", "linear")]
    assert r["causes"][0]["effect"] == pytest.approx(0.25, abs=0.05)
    assert r["gain"]["cv_rmse_after"] < 0.5 * r["gain"]["cv_rmse_before"]


def test_cli_measured_data_format_needs_a_quantity(tmp_path: Path) -> None:
    m, s = _lab_series(tmp_path, 4)
    _assert_one_line_error(_run("--measured", m, "--simulated", s), "--quantity", "repose_angle")
    _assert_one_line_error(_run("--measured", m, "--simulated", s, "--quantity", "restitution"),
                           "no rows of restitution")
    _assert_one_line_error(_run("--measured", m, "--simulated", s, "--pair", "quinoa"), "--pair", "--quantity")
