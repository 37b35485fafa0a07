"""The extension's inputs from the bench tests: line fit, inversion, resume, clamping.

The bench runs are replaced here by a planted linear relation written in bench_tests.py's
JSON format (this test says so: the simulator is not run); the real bench tests have
their own tests in tests/test_bench_tests.py.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from analysis import extension
from analysis.errors import InputError
from analysis.paths import MEASURED_CSV

# planted: model coefficient = a + b * input, per (test, pair)
PLANTED = {("rolling", "qp"): (0.05, 0.8), ("drop", "qp"): (0.0, 0.8), ("drop", "qq"): (-0.05, 0.3)}
BASE = {"poisson_quinoa": 0.25, "poisson_pla": 0.36, "restitution_qq": 0.347, "restitution_qp": 0.455,
        "mu_s_qq": 0.468, "mu_s_qp": 0.545, "mu_r_qq": 0.141, "mu_r_qp": 0.124}


def fake_run_job(calls: list):
    def run(job: extension.Job, folder: Path, inputs: dict, spheres: int, profile: str) -> Path:
        out = folder / f"{job.name}.json"
        if out.exists() and extension._matches(out, job, spheres, profile, inputs):
            return out
        calls.append(job.name)
        a, b = PLANTED[(job.test, job.pair)]
        params = dict(inputs, grain_spheres=spheres, profile=profile)
        params[job.input_name] = job.value
        out.write_text(json.dumps({"test": job.test, "pair": job.pair, "repeats": job.repeats, "params": params,
                                   "model": {"mean": a + b * job.value, "sd": 0.01, "n": job.repeats}}))
        return out
    return run


def test_fit_inverse_solves_the_line_by_hand() -> None:
    # points (0.1, 0.3), (0.3, 0.7): y = 0.1 + 2 x; y = 0.5 at x = 0.2
    f = extension.fit_inverse(np.array([0.1, 0.3]), np.array([0.3, 0.7]), 0.5)
    assert f["slope"] == pytest.approx(2.0) and f["intercept"] == pytest.approx(0.1)
    assert f["input"] == pytest.approx(0.2)


def test_fit_inverse_rejects_one_level_and_a_flat_relation() -> None:
    with pytest.raises(InputError, match="two distinct"):
        extension.fit_inverse(np.array([0.1, 0.1]), np.array([0.3, 0.4]), 0.5)
    with pytest.raises(InputError, match="does not change"):
        extension.fit_inverse(np.array([0.1, 0.2]), np.array([0.3, 0.3]), 0.5)


def test_derive_inverts_the_planted_relations_and_resumes(tmp_path: Path, monkeypatch) -> None:
    calls: list = []
    monkeypatch.setattr(extension, "run_job", fake_run_job(calls))
    ext = extension.derive(tmp_path, MEASURED_CSV, 12, "tiny", 2, BASE)
    f = ext["factors"]
    assert ext["settings"] == {"grain_spheres": 12}
    assert f["mu_r_qp"] == pytest.approx((0.124 - 0.05) / 0.8)
    assert f["mu_r_qq"] == pytest.approx((0.141 - 0.05) / 0.8)  # the flat-surface relation
    assert f["restitution_qp"] == pytest.approx(0.455 / 0.8)
    assert f["restitution_qq"] == pytest.approx(0.99) and (0.347 + 0.05) / 0.3 > 1.0
    clamped = {d["input"]: d["clamped"] for d in ext["derivation"]}
    assert clamped == {"mu_r_qp": False, "mu_r_qq": False, "restitution_qp": False, "restitution_qq": True}
    assert f["mu_s_qq"] == 0.468 and f["mu_s_qp"] == 0.545 and f["poisson_pla"] == 0.36
    n_runs = len(calls)
    assert n_runs == 3 + 2 + 2  # the rolling relation is shared by both rolling inputs
    extension.derive(tmp_path, MEASURED_CSV, 12, "tiny", 1, BASE)
    assert len(calls) == n_runs  # finished bench files are reused
    extension.derive(tmp_path, MEASURED_CSV, 24, "tiny", 1, BASE)
    assert len(calls) == 2 * n_runs  # another grain is another set of runs


def test_a_bench_file_of_other_inputs_is_not_reused(tmp_path: Path) -> None:
    job = extension.Job("rolling_qp_mu_r_qp_0.100", "rolling", "qp", "mu_r_qp", 0.10, 4)
    f = tmp_path / "x.json"
    f.write_text(json.dumps({"test": "rolling", "pair": "qp", "repeats": 4,
                             "params": {"grain_spheres": 12, "profile": "tiny", "mu_r_qp": 0.10}}))
    assert extension._matches(f, job, 12, "tiny")
    assert not extension._matches(f, job, 6, "tiny")
    assert not extension._matches(f, job, 12, "paper")
    assert not extension._matches(f, extension.Job(job.name, "rolling", "qp", "mu_r_qp", 0.19, 4), 12, "tiny")
    f.write_text("{half")
    assert not extension._matches(f, job, 12, "tiny")


def test_bench_check_tabulates_each_variant_beside_the_measurement(tmp_path: Path, monkeypatch) -> None:
    def run(job: extension.Job, folder: Path, inputs: dict, spheres: int, profile: str) -> Path:
        out = folder / f"{job.name}.json"
        key = f"{extension.INPUT_OF[job.test]}_{job.pair}"
        # planted: the 6-sphere grain shows twice its input, the 12-sphere one its input
        mean = inputs[key] * (2.0 if spheres == 6 else 1.0)
        one = spheres == 12 and job.test == "sliding"  # a single onset of the motion: no sd
        out.write_text(json.dumps({"model": {"mean": mean, "sd": None if one else 0.01, "n": 1 if one else job.repeats}}))
        return out
    monkeypatch.setattr(extension, "run_job", run)
    ext = dict(BASE, mu_r_qp=0.1)
    check = extension.bench_check(tmp_path, MEASURED_CSV, "tiny", 1, {"measured": (6, BASE), "extended": (12, ext)})
    rows = {(r["test"], r["pair"]): r for r in check["rows"]}
    assert set(rows) == set(extension.BENCH)
    r = rows[("rolling", "qp")]
    assert r["lab"] == pytest.approx(0.124)
    before, after = r["variants"]["measured"], r["variants"]["extended"]
    assert (before["spheres"], before["input"], before["mean"]) == (6, pytest.approx(0.124), pytest.approx(0.248))
    assert (after["spheres"], after["input"], after["mean"]) == (12, pytest.approx(0.1), pytest.approx(0.1))
    assert (before["error"], after["error"]) == pytest.approx((0.124, -0.024))
    d = rows[("drop", "qq")]
    assert (d["lab"], d["variants"]["measured"]["mean"]) == pytest.approx((0.347, 0.694))
    text = extension.bench_markdown(check)
    assert "| drop | qq | 0.347 | 0.347 | 0.694 (0.010, 10) | +0.347 |" in text
    assert text.count("\n| ") == 1 + 6  # header and one row per test
    assert "| sliding | qp | 0.545 | 0.545 | 1.090 (0.010, 5) | +0.545 | 0.545 | 0.545 (-, 1) | +0.000 |" in text


@pytest.mark.parametrize("argv,fragment", [(["derive", "--spheres", "7"], "--spheres: 7"),
                                           (["derive", "--spheres", "66"], "--spheres: 66"),
                                           (["derive", "--workers", "0"], "--workers: 0"),
                                           (["bench", "--workers", "0"], "--workers: 0")])
def test_bad_options_are_named_before_any_run(argv: list, fragment: str, tmp_path: Path) -> None:
    import subprocess
    import sys
    cp = subprocess.run([sys.executable, "-m", "analysis", "model-error", *argv, "--results", str(tmp_path)],
                        capture_output=True, text=True, cwd=Path(__file__).resolve().parents[1])
    assert cp.returncode != 0 and fragment in cp.stderr
    assert not (tmp_path / "model_error").exists()
