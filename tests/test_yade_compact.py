"""The compact run state (yade_scripts/compact.py, ``state.npz``): a run continues from it alone (real YADE).

What git holds of an in-flight run is its compact state (docs/speed.md); these checks
show on tiny heaps that a run continues from it as from YADE's own checkpoint.  Driver of
the first two checks and the pair check: yade_scripts/compact_checks.py.  About 2 minutes of one core.
"""
from __future__ import annotations

import json
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from analysis.paths import ROOT, YADE_PYTHON, YADE_SCRIPTS
from tests.yaderun import run_script, write_params

# tests/test_yade_repose.py's tiny heap (200 grains fed by t = 0.1 s; checkpoints every 0.05 s).
TINY = {"profile": "tiny", "n_grains": 200, "seed": 3, "checkpoint_interval_s": 0.05}
# Still fed at the save (280 of 300 grains at t = 0.14 s), with 40 contacts: the generator's
# random state, the PyRunners' counters and the contacts' state all carry over.
FLOW = TINY | {"n_grains": 300}
# Apex angle of a TINY heap resumed once against the uninterrupted run [deg]: a resume is not
# bit-exact against the run that was never stopped (the collider is rebuilt and meets new
# contacts in another order; the heap's dynamics amplify the rounding), so the two are in
# effect independent heaps.  Seeds 3-8 of TINY gave 21.91, 21.92, 18.94, 20.75, 18.00,
# 20.08 deg (sd 1.6 deg; measured with repose.py on this code): two independent heaps
# differ by less than 7 deg but with odds of about 1 in 500 (3.1 sd of a difference).
ANGLE_TOL_DEG = 7.0


def driver(*args: str, timeout: float = 600) -> dict:
    cp = subprocess.run([str(YADE_PYTHON), str(YADE_SCRIPTS / "compact_checks.py"), *map(str, args)],
                        capture_output=True, text=True, timeout=timeout)
    assert cp.returncode == 0, cp.stdout[-3000:] + cp.stderr[-3000:]
    return json.loads(cp.stdout.strip().splitlines()[-1])


@pytest.mark.yade
def test_compact_resume_continues_as_the_checkpoint_resume(tmp_path: Path) -> None:
    """(a) bitwise equal to the checkpoint resume over >= 100 steps; (b) KE within 1 % of the
    uninterrupted run 0.01 s after the save."""
    res = driver("compare", write_params(tmp_path / "in.json", **FLOW), tmp_path / "run", 0.14, 100)
    assert res["restored_equal"], res  # step, time, grains alive, contacts, grains fed
    assert res["generated"] < FLOW["n_grains"] and res["contacts"] >= 10, res  # mid-flow
    assert res["poses_missing"] == 0
    first = res["first_difference_compact_vs_checkpoint"]
    assert first is None or first > res["steps"], res
    assert res["same_grains_at_steps"] and res["max_abs_difference_at_steps"] == 0.0
    # The checkpoint resume itself leaves the uninterrupted run within a few dozen steps.
    assert res["ke_compact_j"] == pytest.approx(res["ke_uninterrupted_j"], rel=0.01)
    assert res["ke_checkpoint_j"] == pytest.approx(res["ke_uninterrupted_j"], rel=0.01)
    assert res["grains_at_window"][0] == res["grains_at_window"][1]


@pytest.mark.yade
def test_compact_resume_of_a_contact_whose_grain_has_left_its_facet(tmp_path: Path) -> None:
    """A state saved as a grain leaves the chassis (its contact still real, its sphere already
    off the facet: the case that stopped both full-size proof runs resuming at t = 0.70 s)
    resumes with that contact virtual, in its place: after one step the same interactions in
    the same order as the checkpoint resume, and bit for bit as it over the 0.01 s window."""
    res = driver("compare", write_params(tmp_path / "in.json", **FLOW), tmp_path / "run", 0.14, 100, 20000)
    # Off the facet's plane is enough to have left it, not needed (a sphere beside an edge).
    assert res["contacts_off_facet"] >= 1 and res["contacts_virtual"] >= res["contacts_off_facet"], res
    assert res["restored_equal"], res  # the contacts restored plus those made virtual are the contacts saved
    assert res["same_interactions_after_first_step"], res
    assert res["first_difference_compact_vs_checkpoint"] is None, res
    assert res["ke_compact_j"] == res["ke_checkpoint_j"]


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> dict:
    d = tmp_path_factory.mktemp("whole")
    cp = run_script("repose.py", write_params(d / "in.json", **TINY), d / "run")
    assert cp.returncode == 0, cp.stdout[-3000:] + cp.stderr[-3000:]
    return json.loads((d / "run" / "result.json").read_text())


@pytest.fixture(scope="module")
def killed(tmp_path_factory) -> Path:
    """A TINY run SIGKILLed right after its first checkpoint and compact state (t = 0.05 s)."""
    d = tmp_path_factory.mktemp("killed")
    params = write_params(d / "in.json", **TINY)
    out = d / "run"
    proc = subprocess.Popen([str(YADE_PYTHON), str(YADE_SCRIPTS / "repose.py"), str(params), str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    # state.npz is written right after the checkpoint; the next pair comes 0.05 s (seconds) later.
    while not (out / "state.npz").exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert (out / "state.npz").exists() and (out / "checkpoint.yade.gz").exists()
    assert not (out / "result.json").exists()
    return d


def resumed_at(stdout: str, source: str) -> str:
    return stdout.split(f"resumed from {source} at t = ")[1].split(" s")[0]


@pytest.mark.yade
def test_killed_run_finishes_from_the_compact_state(killed: Path, uninterrupted: dict, tmp_path: Path) -> None:
    """(c) its checkpoint deleted, a killed run finishes from state.npz: as the checkpoint resume
    (bit for bit) and like the uninterrupted run."""
    a, b = tmp_path / "compact", tmp_path / "checkpoint"
    shutil.copytree(killed / "run", a)
    shutil.copytree(killed / "run", b)
    (a / "checkpoint.yade.gz").unlink()
    params = killed / "in.json"
    ca = run_script("repose.py", params, a)
    assert ca.returncode == 0, ca.stdout[-3000:] + ca.stderr[-3000:]
    assert "resumed from the compact state state.npz at t = " in ca.stdout
    assert "resumed from the compact state state.npz" in (a / "yade.log").read_text()
    res = json.loads((a / "result.json").read_text())
    assert res["status"] == "ok" and res["run_segments"] == 2 and len(res["provenance"]["segments"]) == 2
    assert not (a / "state.npz").exists() and not (a / "checkpoint.yade.gz").exists()  # finished: both gone
    assert res["grains_generated"] == uninterrupted["grains_generated"] == TINY["n_grains"]
    assert abs(res["angle_height_deg"] - uninterrupted["angle_height_deg"]) < ANGLE_TOL_DEG
    # The same kill resumed from YADE's checkpoint: the same heap, bit for bit (same machine).
    cb = run_script("repose.py", params, b)
    assert cb.returncode == 0, cb.stdout[-3000:] + cb.stderr[-3000:]
    assert resumed_at(cb.stdout, "checkpoint.yade.gz") == resumed_at(ca.stdout, "the compact state state.npz")
    assert (a / "heap.csv").read_bytes() == (b / "heap.csv").read_bytes()
    other = json.loads((b / "result.json").read_text())
    for key in ("angle_height_deg", "angle_top5_deg", "angle_profile_deg", "steps", "grains_on_chassis"):
        assert res[key] == other[key], key


@pytest.mark.yade
def test_pair_check_of_a_run_folder(killed: Path, tmp_path: Path) -> None:
    """``compact_checks.py pair`` (what checks the full-size proof runs' states,
    results/compact_state/full_size_pairs.jsonl) finds the killed run's two files of one instant
    and resumes both alike over 100 steps."""
    res = driver("pair", killed / "in.json", tmp_path / "pair", killed / "run", 100)
    assert res["t_saved_s"] == pytest.approx(0.05, abs=0.001) and res["steps"] == 100, res
    assert res["same_interactions_after_first_step"] and res["first_difference_compact_vs_checkpoint"] is None, res


@pytest.mark.yade
def test_truncated_state_or_checkpoint_is_refused(killed: Path, tmp_path: Path) -> None:
    """(d) exit 2 naming the file, no traceback, nothing deleted."""
    run = tmp_path / "run"
    run.mkdir()
    shutil.copy(killed / "run" / "params.json", run)
    whole = (killed / "run" / "state.npz").read_bytes()
    (run / "state.npz").write_bytes(whole[: len(whole) // 2])
    cp = run_script("repose.py", killed / "in.json", run, timeout=120)
    assert cp.returncode == 2, cp.stdout[-2000:] + cp.stderr[-2000:]
    assert f"{run / 'state.npz'}: not a readable compact state" in cp.stderr and "Traceback" not in cp.stderr
    assert (run / "state.npz").read_bytes() == whole[: len(whole) // 2]
    assert not (run / "result.json").exists()
    # A truncated checkpoint beside a good compact state: refused too, with the way out named.
    (run / "state.npz").write_bytes(whole)
    ckpt = (killed / "run" / "checkpoint.yade.gz").read_bytes()
    (run / "checkpoint.yade.gz").write_bytes(ckpt[: len(ckpt) // 2])
    cp = run_script("repose.py", killed / "in.json", run, timeout=120)
    assert cp.returncode == 2 and "Traceback" not in cp.stderr
    assert f"{run / 'checkpoint.yade.gz'}: not a readable YADE checkpoint" in cp.stderr
    assert "move it aside to resume from state.npz" in cp.stderr
    assert (run / "checkpoint.yade.gz").stat().st_size == len(ckpt) // 2 and (run / "state.npz").exists()


@pytest.mark.yade
def test_bad_arguments_of_the_checks_are_refused(tmp_path: Path) -> None:
    """Exit 2 naming the argument, no traceback: a negative OFF_FACET_WITHIN, a RUN_FOLDER without its files."""
    params = write_params(tmp_path / "in.json", **FLOW)
    for args, says in ((("compare", params, tmp_path / "c", 0.14, 100, -5), "OFF_FACET_WITHIN is -5; allowed"),
                       (("pair", params, tmp_path / "p", tmp_path, 100), "has no checkpoint.yade.gz")):
        cp = subprocess.run([str(YADE_PYTHON), str(YADE_SCRIPTS / "compact_checks.py"), *map(str, args)],
                            capture_output=True, text=True, timeout=120)
        assert cp.returncode == 2 and says in cp.stderr and "Traceback" not in cp.stderr, cp.stderr[-2000:]
