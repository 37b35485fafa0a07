"""The extension's inputs from the bench tests: line fit, inversion, resume, fallbacks, the bench table.

The bench runs are replaced here by a stand-in for ``driver.run_script`` that answers each
bench_tests.py command line with a planted linear relation in bench_tests.py's JSON
format (this test says so: the simulator is not run); everything else -- the command
line, ``inputs.json``, reuse of finished files, atomic writes -- is the real code.  The
real bench tests have their own tests in tests/test_bench_{tests,rolling,drops}.py.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from analysis import contract
from analysis.errors import InputError
from analysis.paths import MEASURED_CSV, RESULTS
from analysis.study import extension

ROOT = Path(__file__).resolve().parents[1]
BASE = {"poisson_quinoa": 0.25, "poisson_pla": 0.36, "restitution_qq": 0.347, "restitution_qp": 0.455,
        "mu_s_qq": 0.468, "mu_s_qp": 0.545, "mu_r_qq": 0.141, "mu_r_qp": 0.124}


class FakeBench:
    """Stand-in for driver.run_script: model coefficient = a + b * input per (test, pair), planted.

    ``direct``: direct collisions per drop run (the drop statistic of the lab's way);
    ``none_at``: input levels at which no repeat shows the motion; ``factor``: per
    grain size, a multiplier of the coefficient (bench check).
    """

    def __init__(self, planted: dict, direct: dict | None = None, none_at: tuple = (), factor: dict | None = None):
        self.planted, self.direct, self.none_at = planted, direct or {}, none_at
        self.factor = factor or {}
        self.calls: list[list[str]] = []

    def __call__(self, cmd: list[str], **kwargs) -> subprocess.CompletedProcess:
        self.calls.append(cmd)
        test, pair = cmd[2], cmd[cmd.index("--pair") + 1]
        repeats = int(cmd[cmd.index("--repeats") + 1])
        params = json.loads(Path(cmd[cmd.index("--params") + 1]).read_text())
        params["profile"] = cmd[cmd.index("--profile") + 1]
        for i, a in enumerate(cmd):
            if a == "--set":
                k, v = cmd[i + 1].split("=")
                params[k] = int(v) if k == "grain_spheres" else float(v)
        x = params[f"{extension.INPUT_OF[test]}_{pair}"]
        a, b = self.planted.get((test, pair), (0.0, 1.0))
        mean = (a + b * x) * self.factor.get(params["grain_spheres"], 1.0)
        none = any(abs(x - v) < 1e-12 for v in self.none_at)
        model = {"mean": None if none else mean, "sd": None if none else 0.02, "n": 0 if none else repeats}
        # bench_tests.py echoes the resolved parameters (params.resolve of its command line)
        out = {"test": test, "pair": pair, "repeats": repeats, "params": contract.resolve(params), "model": model}
        if test == "drop":
            n = self.direct.get(pair, repeats)
            out["model_direct_only"] = {"mean": mean if n else None, "sd": 0.02 if n else None, "n": n}
            out["model"] = dict(model, mean=0.8 * mean)  # oblique bounces lose more
        return subprocess.CompletedProcess(cmd, 0, stdout="a log line\n" + json.dumps(out) + "\n", stderr="")


PLANTED = {("rolling", "qp"): (0.05, 0.8), ("drop", "qp"): (0.0, 0.9)}


def derive(tmp_path: Path, monkeypatch, fake: FakeBench, base: dict = BASE, spheres: int = 12) -> dict:
    monkeypatch.setattr(extension.driver, "run_script", fake)
    return extension.derive(tmp_path, MEASURED_CSV, spheres, "tiny", 2, base)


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


def test_derive_inverts_the_planted_relations(tmp_path: Path, monkeypatch) -> None:
    fake = FakeBench(PLANTED, direct={"qp": 4, "qq": 0})
    ext = derive(tmp_path, monkeypatch, fake)
    f, rec = ext["factors"], {d["input"]: d for d in ext["derivation"]}
    assert ext["settings"] == {"grain_spheres": 12} and ext["derived_profile"] == "tiny"
    assert f["mu_r_qp"] == pytest.approx((0.124 - 0.05) / 0.8)
    assert f["mu_r_qq"] == pytest.approx((0.141 - 0.05) / 0.8)  # the flat-surface relation
    assert f["restitution_qp"] == pytest.approx(0.455 / 0.9)    # direct collisions, not the all-bounce 0.8x
    # no direct collision on the glued plate: the measured value is kept, and the record says why
    assert f["restitution_qq"] == 0.347 and not rec["restitution_qq"]["inverted"]
    assert "0 of 2 levels" in rec["restitution_qq"]["reason"]
    assert f["mu_s_qq"] == 0.468 and f["mu_s_qp"] == 0.545 and f["poisson_pla"] == 0.36
    # seed noise on the input: mean standard error of the bench means over the slope
    assert rec["mu_r_qp"]["input_se"] == pytest.approx(0.02 / 2.0 / 0.8)
    assert not rec["mu_r_qp"]["extrapolated"] and not rec["mu_r_qp"]["clamped"]
    assert len(fake.calls) == 3 + 2 + 2  # the rolling relation is shared by both rolling inputs
    assert all(c[0] == str(extension.YADE_PYTHON) and c[1] == str(extension.BENCH_SCRIPT) for c in fake.calls)
    folder = tmp_path / "model_error" / "derive" / "n12"
    assert not list(folder.glob("*.tmp")) and not list(folder.glob(".*.tmp"))
    assert json.loads((folder / "inputs.json").read_text()) == dict(BASE, profile="tiny")


def test_derive_reuses_finished_runs_and_reruns_changed_ones(tmp_path: Path, monkeypatch) -> None:
    fake = FakeBench(PLANTED)
    derive(tmp_path, monkeypatch, fake)
    n = len(fake.calls)
    derive(tmp_path, monkeypatch, fake)
    assert len(fake.calls) == n  # a killed or repeated derivation runs nothing again
    derive(tmp_path, monkeypatch, fake, base=dict(BASE, mu_s_qp=0.5))
    assert len(fake.calls) == 2 * n  # another base input: every bench run again
    derive(tmp_path, monkeypatch, fake, spheres=24)
    assert len(fake.calls) == 3 * n  # another grain: its own folder and runs
    f = tmp_path / "model_error" / "derive" / "n12" / "rolling_qp_mu_r_qp_0.1.json"
    d = json.loads(f.read_text())
    f.write_text(json.dumps(dict(d, repeats=d["repeats"] + 1)))  # a file of other repeats
    derive(tmp_path, monkeypatch, fake, base=dict(BASE, mu_s_qp=0.5))
    assert len(fake.calls) == 3 * n + 1
    f.write_text("{half a file")
    derive(tmp_path, monkeypatch, fake, base=dict(BASE, mu_s_qp=0.5))
    assert len(fake.calls) == 3 * n + 2


def test_a_level_without_the_motion_carries_no_point(tmp_path: Path, monkeypatch) -> None:
    ext = derive(tmp_path, monkeypatch, FakeBench(PLANTED, none_at=(0.19,)))
    rec = {d["input"]: d for d in ext["derivation"]}["mu_r_qp"]
    assert rec["levels_without_enough_onsets"] == [0.19] and rec["inverted"]
    assert rec["input_used"] == pytest.approx((0.124 - 0.05) / 0.8)  # the line through 0.03 and 0.10


def test_an_input_below_its_bound_is_clamped_and_flagged(tmp_path: Path, monkeypatch) -> None:
    ext = derive(tmp_path, monkeypatch, FakeBench({("rolling", "qp"): (0.2, 0.6), ("drop", "qp"): (0.0, 0.9)}))
    rec = {d["input"]: d for d in ext["derivation"]}["mu_r_qp"]
    assert rec["input_raw"] == pytest.approx((0.124 - 0.2) / 0.6) and rec["input_used"] == 0.0
    assert rec["clamped"] and rec["extrapolated"]


def test_a_failed_bench_run_is_an_error_that_names_it(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(extension.driver, "run_script",
                        lambda cmd, **kw: subprocess.CompletedProcess(cmd, 3, stdout="", stderr="segfault"))
    with pytest.raises(RuntimeError, match="failed \\(exit 3\\): segfault"):
        extension.derive(tmp_path, MEASURED_CSV, 12, "tiny", 1, BASE)
    assert not list((tmp_path / "model_error" / "derive" / "n12").glob("*_*.json"))


def test_bench_check_tabulates_each_variant_beside_the_measurement(tmp_path: Path, monkeypatch) -> None:
    # planted: the 6-sphere grain shows twice its input, the 12-sphere one its input
    fake = FakeBench({}, direct={"qp": 4, "qq": 0}, factor={6: 2.0, 12: 1.0})
    monkeypatch.setattr(extension.driver, "run_script", fake)
    ext = dict(BASE, mu_r_qp=0.1)
    check = extension.bench_check(tmp_path, MEASURED_CSV, "tiny", 1, {"measured": (6, BASE), "extended": (12, ext)})
    rows = {(r["test"], r["pair"]): r for r in check["rows"]}
    assert set(rows) == set(extension.BENCH) and len(fake.calls) == 12
    r = rows[("rolling", "qp")]
    before, after = r["variants"]["measured"], r["variants"]["extended"]
    assert r["lab"] == pytest.approx(0.124)
    assert (before["spheres"], before["input"], before["mean"]) == (6, pytest.approx(0.124), pytest.approx(0.248))
    assert (after["spheres"], after["input"], after["mean"]) == (12, pytest.approx(0.1), pytest.approx(0.1))
    assert (before["error"], after["error"]) == pytest.approx((0.124, -0.024))
    d = rows[("drop", "qp")]["variants"]["extended"]
    assert (d["mean"], d["all_bounces_mean"]) == pytest.approx((0.455, 0.8 * 0.455))  # direct collisions count
    text = extension.bench_markdown(check)
    assert "| drop | qq | 0.347 | 0.347 | no direct collision [all 0.555] | - |" in text
    assert text.count("\n| ") == 1 + 6  # header and one row per test


@pytest.mark.parametrize("argv,fragment", [(["derive", "--spheres", "7"], "--spheres: 7"),
                                           (["derive", "--spheres", "4"], "--spheres: 4"),
                                           (["derive", "--spheres", "66"], "--spheres: 66"),
                                           (["derive", "--workers", "0"], "--workers: 0"),
                                           (["bench", "--workers", "0"], "--workers: 0")])
def test_bad_options_are_named_before_any_run(argv: list, fragment: str, tmp_path: Path) -> None:
    cp = subprocess.run([sys.executable, "-m", "analysis", "model-error", *argv, "--results", str(tmp_path)],
                        capture_output=True, text=True, cwd=ROOT)
    assert cp.returncode != 0 and fragment in cp.stderr
    assert not (tmp_path / "model_error").exists()


def test_the_committed_bench_runs_of_the_old_rolling_model_are_not_reused(tmp_path: Path, monkeypatch) -> None:
    # results/model_error/derive/n12/ as committed was made on the old rolling spring (its bench files echo
    # the old rolling settings): through the one "same run?" check it is another model today, so
    # the extension runs its bench tests again instead of reusing them (stopped here at the first).
    src = RESULTS / "model_error" / "derive" / "n12"
    inputs = json.loads((src / "inputs.json").read_text())
    profile = inputs.pop("profile")
    shutil.copytree(src, tmp_path / "model_error" / "derive" / "n12")
    calls: list[list[str]] = []

    class Stop(Exception):
        pass

    def record(cmd: list[str], **kwargs) -> subprocess.CompletedProcess:
        calls.append(cmd)
        raise Stop

    monkeypatch.setattr(extension.driver, "run_script", record)
    with pytest.raises(Stop):
        extension.derive(tmp_path, MEASURED_CSV, 12, profile, 1, inputs)
    assert calls and "bench_tests.py" in calls[0][1]
