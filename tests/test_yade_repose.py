"""The repose test end to end on the `tiny` profile, and its input checks (real YADE)."""
from __future__ import annotations

import json
import math
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from analysis.paths import YADE_PYTHON, YADE_SCRIPTS
from tests.yaderun import MIDDLE, listening_sockets, run_script, write_params

CONTRACT_KEYS = {"status", "stop_reason", "profile", "angle_height_deg", "angle_profile_deg",
                 "angle_top5_deg", "heap_height_mm", "heap_height_top5_mm", "angle_definitions",
                 "grains_generated", "grains_on_chassis", "grains_in_funnel", "grains_removed",
                 "simulated_time_s", "steps", "time_step_s", "wall_time_s", "peak_memory_mb",
                 "seed", "yade_version", "provenance", "params"}
# A smaller `tiny` heap for these checks (the physics is tested in test_yade_contacts.py).
TINY = {"profile": "tiny", "n_grains": 200, "seed": 3, "checkpoint_interval_s": 0.05}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """One complete, uninterrupted tiny run, shared by the contract and resume checks."""
    d = tmp_path_factory.mktemp("tiny")
    params = write_params(d / "in.json", **TINY)
    cp = run_script("repose.py", params, d / "run")
    assert cp.returncode == 0, cp.stdout[-3000:] + cp.stderr[-3000:]
    return d / "run"


def vtk_points(path: Path, n: int) -> list[float]:
    """The coordinates of the first ``n`` points of a legacy VTK file."""
    return [float(v) for line in path.read_text().splitlines()[5:5 + n] for v in line.split()]


def trace(run: Path) -> list[list[str]]:
    return [r.split(",") for r in (run / "trace.csv").read_text().splitlines()]


@pytest.mark.yade
def test_tiny_heap_writes_the_contract(tiny_run: Path, tmp_path: Path) -> None:
    res = json.loads((tiny_run / "result.json").read_text())
    assert CONTRACT_KEYS <= set(res)
    assert res["status"] == "ok" and res["stop_reason"] == "rest"
    # Every grain fed is on the chassis, in the funnel (at most the allowed share) or removed.
    assert res["grains_on_chassis"] + res["grains_in_funnel"] + res["grains_removed"] == res["grains_generated"]
    assert res["grains_in_funnel"] <= res["params"]["funnel_left_fraction"] * res["grains_generated"]
    # Eq. 1 recomputed from heap.csv by hand: l = the highest grain top whose centre lies
    # within max(0.1 R, 1.5 L) of the axis (the heap is at rest: every grain is resting).
    rows = [list(map(float, r.split(",")[1:])) for r in (tiny_run / "heap.csv").read_text().splitlines()[1:]]
    d, length = res["params"]["chassis_diameter"], res["params"]["grain_length"]
    zone = max(0.1 * d / 2, 1.5 * length)
    tops = sorted(r[7] for r in rows if math.hypot(r[0], r[1]) < zone and r[2] < res["funnel"]["outlet_z_m"])
    assert res["heap_height_mm"] == pytest.approx(tops[-1] * 1e3, abs=1e-6)
    assert res["angle_height_deg"] == pytest.approx(math.degrees(math.atan(2 * tops[-1] / d)), abs=1e-4)
    top5 = sorted(tops[-5:])[2]
    assert res["angle_top5_deg"] == pytest.approx(math.degrees(math.atan(2 * top5 / d)), abs=1e-4)
    assert res["angle_height_deg"] >= res["angle_top5_deg"]
    assert 0.0 < res["angle_profile_deg"] < 90.0 and set(res["angle_definitions"]) == {
        "angle_height_deg", "angle_top5_deg", "angle_profile_deg"}
    assert len(res["provenance"]["commit"]) in (40, 7) and res["provenance"]["dirty"] in (True, False)
    assert res["provenance"]["machine"]["cores"] >= 1 and res["provenance"]["machine"]["cpu"]
    # trace.csv carries the three readings once feeding has stopped, the last row the final ones.
    t = trace(tiny_run)
    head, rows_t = t[0], t[1:]
    assert head[-3:] == ["angle_height_deg", "angle_top5_deg", "angle_profile_deg"]
    fed = [r for r in rows_t if int(r[3]) >= res["grains_generated"]]
    assert fed and all(r[-3] != "" for r in fed) and all(r[-3] == "" for r in rows_t if r not in fed)
    assert res["grains_generated"] == res["params"]["n_grains"]
    assert res["grains_on_chassis"] + res["grains_removed"] == res["grains_generated"]
    assert res["grains_on_chassis"] > 50
    assert res["time_step_s"] == pytest.approx(0.25 * res["rayleigh_time_step_s"])  # the paper's repose model
    echo = json.loads((tiny_run / "params.json").read_text())
    assert echo["params"] == res["params"] and echo["units"]["young_quinoa"] == "Pa"
    assert all(res["params"][k] == v for k, v in MIDDLE.items())
    heap = (tiny_run / "heap.csv").read_text().splitlines()
    assert heap[0].startswith("grain,x_m,y_m,z_m") and len(heap) == res["grains_on_chassis"] + 1
    vtk = (tiny_run / "heap.vtk").read_text().splitlines()
    assert vtk[0].startswith("# vtk DataFile") and f"POINTS {6 * res['grains_on_chassis']} double" in vtk
    assert "stop: rest" in (tiny_run / "yade.log").read_text()
    # heap.vtk (not committed) is rebuilt from heap.csv by the documented command.
    rebuilt = tmp_path / "rebuilt"
    rebuilt.mkdir()
    for name in ("heap.csv", "params.json"):
        shutil.copy(tiny_run / name, rebuilt / name)
    cp = run_script("heap_vtk.py", rebuilt)
    assert cp.returncode == 0, cp.stderr[-2000:]
    # heap.csv keeps 8 significant digits of mm-sized coordinates: rounding below 1 nm.
    n = 6 * res["grains_on_chassis"]
    assert vtk_points(rebuilt / "heap.vtk", n) == pytest.approx(vtk_points(tiny_run / "heap.vtk", n), rel=1e-6, abs=1e-9)
    assert not (tiny_run / "checkpoint.yade.gz").exists()


@pytest.mark.yade
def test_finished_run_kept(tiny_run: Path, tmp_path: Path) -> None:
    # Started again on a finished folder: skipped, not re-run, file untouched.
    before = (tiny_run / "result.json").read_bytes()
    cp = run_script("repose.py", write_params(tmp_path / "same.json", **TINY), tiny_run)
    assert cp.returncode == 0 and "already complete" in cp.stdout
    assert (tiny_run / "result.json").read_bytes() == before
    # Other parameters on the finished folder: refused, nothing overwritten.
    cp = run_script("repose.py", write_params(tmp_path / "other.json", **(TINY | {"seed": 8})), tiny_run)
    assert cp.returncode == 4 and "refusing" in cp.stderr
    assert (tiny_run / "result.json").read_bytes() == before


@pytest.mark.yade
def test_killed_run_resumes_from_checkpoint(tiny_run: Path, tmp_path: Path) -> None:
    """SIGKILLed after its first checkpoint and started again, against the uninterrupted run.

    Up to the checkpoint the two are the same run, bit for bit (same seed: every trace row
    equal).  Resume is not bit-exact: the collider is rebuilt on load and meets new contacts
    in another order, so forces are summed in another order and the heap's chaotic dynamics
    amplify the rounding (measured: kinetic energy 3e-4 apart 0.01 s after the resume, the
    final apex 3.6 deg apart on a 150-grain heap).  So after the resume the bound is the
    resume's own: the next trace row has the same grain counts and a kinetic energy within
    1 %, and the run finishes at rest with the contract's keys.
    """
    params = write_params(tmp_path / "in.json", **TINY)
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
    assert res["status"] == "ok" and res["run_segments"] == 2 and CONTRACT_KEYS <= set(res)
    assert len(res["provenance"]["segments"]) == 2
    a, b = trace(tiny_run)[1:], trace(out)[1:]
    t_resume = float(cp.stdout.split("resumed from checkpoint.yade.gz at t = ")[1].split()[0])
    before = [k for k, r in enumerate(a) if float(r[0]) <= t_resume]
    assert before, "the checkpoint came before the first trace row"
    for k in before:  # the same run up to the checkpoint (wall time aside)
        assert a[k][:2] + a[k][3:] == b[k][:2] + b[k][3:]
    nxt = before[-1] + 1
    assert a[nxt][3:7] == b[nxt][3:7]  # generated, alive, in funnel, removed
    assert float(b[nxt][7]) == pytest.approx(float(a[nxt][7]), rel=0.01)


BAD = [
    ({"rolling_stability": 1.5}, "rolling_stability", "(0, 1]"),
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
