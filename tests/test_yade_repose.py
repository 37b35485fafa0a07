"""The repose test end to end on the `tiny` profile, and its input checks (real YADE)."""
from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import pytest

from analysis.paths import YADE_PYTHON, YADE_SCRIPTS
from tests.yaderun import MIDDLE, listening_sockets, run_script, write_params

CONTRACT_KEYS = {"status", "stop_reason", "profile", "angle_height_deg", "angle_profile_deg",
                 "heap_height_mm", "grains_generated", "grains_on_chassis", "grains_removed",
                 "simulated_time_s", "steps", "time_step_s", "wall_time_s", "peak_memory_mb",
                 "seed", "yade_version", "params"}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """One complete tiny run, shared by the contract checks."""
    d = tmp_path_factory.mktemp("tiny")
    params = write_params(d / "in.json", profile="tiny", seed=7)
    cp = run_script("repose.py", params, d / "run")
    assert cp.returncode == 0, cp.stdout[-3000:] + cp.stderr[-3000:]
    return d / "run"


@pytest.mark.yade
def test_tiny_heap_writes_the_contract(tiny_run: Path) -> None:
    res = json.loads((tiny_run / "result.json").read_text())
    assert CONTRACT_KEYS <= set(res)
    assert res["status"] == "ok" and res["stop_reason"] == "rest"
    assert 10.0 < res["angle_height_deg"] < 60.0
    assert 10.0 < res["angle_profile_deg"] < 60.0
    assert res["grains_generated"] == res["params"]["n_grains"]
    assert res["grains_on_chassis"] + res["grains_removed"] == res["grains_generated"]
    assert res["grains_on_chassis"] > 50
    assert res["time_step_s"] == pytest.approx(0.20 * res["rayleigh_time_step_s"])
    echo = json.loads((tiny_run / "params.json").read_text())
    assert echo["params"] == res["params"] and echo["units"]["young_quinoa"] == "Pa"
    assert all(res["params"][k] == v for k, v in MIDDLE.items())
    heap = (tiny_run / "heap.csv").read_text().splitlines()
    assert heap[0].startswith("grain,x_m,y_m,z_m") and len(heap) == res["grains_on_chassis"] + 1
    vtk = (tiny_run / "heap.vtk").read_text().splitlines()
    assert vtk[0].startswith("# vtk DataFile") and f"POINTS {6 * res['grains_on_chassis']} double" in vtk
    assert "stop: rest" in (tiny_run / "yade.log").read_text()
    assert not (tiny_run / "checkpoint.yade.gz").exists()


@pytest.mark.yade
def test_same_seed_same_angle_and_finished_run_kept(tiny_run: Path, tmp_path: Path) -> None:
    params = write_params(tmp_path / "in.json", profile="tiny", seed=7)
    cp = run_script("repose.py", params, tmp_path / "again")
    assert cp.returncode == 0, cp.stderr[-3000:]
    a = json.loads((tiny_run / "result.json").read_text())
    b = json.loads((tmp_path / "again" / "result.json").read_text())
    assert a["angle_height_deg"] == b["angle_height_deg"]
    assert a["grains_on_chassis"] == b["grains_on_chassis"]
    # Started again on a finished folder: skipped, not re-run, file untouched.
    before = (tiny_run / "result.json").read_bytes()
    cp = run_script("repose.py", write_params(tmp_path / "same.json", profile="tiny", seed=7), tiny_run)
    assert cp.returncode == 0 and "already complete" in cp.stdout
    assert (tiny_run / "result.json").read_bytes() == before
    # Other parameters on the finished folder: refused, nothing overwritten.
    cp = run_script("repose.py", write_params(tmp_path / "other.json", profile="tiny", seed=8), tiny_run)
    assert cp.returncode == 4 and "refusing" in cp.stderr
    assert (tiny_run / "result.json").read_bytes() == before


@pytest.mark.yade
def test_killed_run_resumes_from_checkpoint(tmp_path: Path) -> None:
    params = write_params(tmp_path / "in.json", profile="tiny", seed=3, checkpoint_interval_s=0.05)
    out = tmp_path / "run"
    proc = subprocess.Popen([str(YADE_PYTHON), str(YADE_SCRIPTS / "repose.py"), str(params), str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ckpt = out / "checkpoint.yade.gz"
    deadline = time.time() + 300
    while not ckpt.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    time.sleep(1.0)
    # The module form of yade opens no port (the `yade` executable would open two on 0.0.0.0).
    assert listening_sockets(proc.pid) == []
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert ckpt.exists() and not (out / "result.json").exists()
    cp = run_script("repose.py", params, out)
    assert cp.returncode == 0, cp.stderr[-3000:]
    assert "resumed from checkpoint.yade.gz" in cp.stdout
    res = json.loads((out / "result.json").read_text())
    assert res["status"] == "ok" and res["run_segments"] == 2
    assert 10.0 < res["angle_height_deg"] < 60.0


BAD = [
    ({"mu_s_qq": -0.2}, "mu_s_qq", "[0, inf]"),
    ({"restitution_qp": 0.0}, "restitution_qp", "(0, 1]"),
    ({"restitution_qq": 1.5}, "restitution_qq", "(0, 1]"),
    ({"poisson_pla": 0.5}, "poisson_pla", "[0, 0.5)"),
    ({"n_grains": -3}, "n_grains", "[1,"),
    ({"young_quinoa": 0}, "young_quinoa", "(0, inf]"),
    ({"mu_r_qq": None}, "mu_r_qq", "not a number"),
    ({"frobnicate": 1}, "frobnicate", "unknown key"),
]


@pytest.mark.yade
@pytest.mark.parametrize("over,key,fragment", BAD)
def test_bad_input_is_rejected_before_running(tmp_path: Path, over: dict, key: str, fragment: str) -> None:
    params = write_params(tmp_path / "in.json", profile="tiny", **over)
    cp = run_script("repose.py", params, tmp_path / "run", timeout=60)
    assert cp.returncode == 2
    err = cp.stderr.strip().splitlines()
    assert len(err) == 1 and key in err[0] and fragment in err[0], cp.stderr
    assert "Traceback" not in cp.stderr
    assert not (tmp_path / "run" / "result.json").exists()


@pytest.mark.yade
def test_missing_key_and_broken_file(tmp_path: Path) -> None:
    raw = dict(MIDDLE)
    del raw["mu_s_qp"]
    (tmp_path / "a.json").write_text(json.dumps(raw))
    cp = run_script("repose.py", tmp_path / "a.json", tmp_path / "run", timeout=60)
    assert cp.returncode == 2 and "missing key 'mu_s_qp'" in cp.stderr
    (tmp_path / "b.json").write_text("{not json")
    cp = run_script("repose.py", tmp_path / "b.json", tmp_path / "run", timeout=60)
    assert cp.returncode == 2 and "not valid JSON" in cp.stderr
    assert not (tmp_path / "run" / "result.json").exists()
