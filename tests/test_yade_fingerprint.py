"""One run, one model: the physics fingerprint, resume under another one refused (real YADE); bad input."""
from __future__ import annotations

import json
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from analysis.contract import yade_module
from analysis.paths import YADE_PYTHON, YADE_SCRIPTS
from tests.yaderun import MIDDLE, run_script, write_params

R = yade_module("runfiles")
# As tests/test_yade_repose.py's TINY: a small heap, a checkpoint early; stopped at 0.12 s
# (max_time: the mark is under test, not the heap, which rests at ~0.3 s or, seen once after
# a resume, never: a grain on its end spinning about the vertical at 69 rad/s).
TINY = {"profile": "tiny", "n_grains": 200, "seed": 3, "checkpoint_interval_s": 0.05, "max_time_s": 0.12}


def test_fingerprint_covers_the_physics_files_the_parameters_and_yade(tmp_path: Path) -> None:
    for name in ("quinoa.py", "repose.py", "heapmeasure.py", "runfiles.py"):
        shutil.copy(YADE_SCRIPTS / name, tmp_path / name)
    p = {"profile": "tiny", "seed": 3, "young_quinoa": 5e6}
    fp = R.physics_fingerprint(p, "2023.02a", root=tmp_path)  # compact.py may be absent: no error
    assert len(fp) == 16 and int(fp, 16) >= 0
    assert fp == R.physics_fingerprint(dict(reversed(list(p.items()))), "2023.02a", root=tmp_path)  # key order
    assert fp != R.physics_fingerprint({**p, "seed": 4}, "2023.02a", root=tmp_path)
    assert fp != R.physics_fingerprint(p, "2024.01", root=tmp_path)
    (tmp_path / "runfiles.py").write_text("# not physics\n")
    assert fp == R.physics_fingerprint(p, "2023.02a", root=tmp_path)
    for name in ("quinoa.py", "compact.py"):  # a byte changed, a file added
        with open(tmp_path / name, "a") as fh:
            fh.write("\n")
        assert fp != R.physics_fingerprint(p, "2023.02a", root=tmp_path)
        fp = R.physics_fingerprint(p, "2023.02a", root=tmp_path)
    assert R.physics_fingerprint(p, "2023.02a") == R.physics_fingerprint(p, "2023.02a", root=YADE_SCRIPTS)


@pytest.mark.yade
def test_a_parameter_file_that_is_not_utf8_is_refused_with_its_name(tmp_path: Path) -> None:
    f = tmp_path / "latin1.json"
    f.write_bytes(json.dumps({**MIDDLE, "profile": "tiny"}).encode()[:-1] + b', "note": "gr\xe4in"}')  # Latin-1
    cp = run_script("repose.py", f, tmp_path / "run", timeout=60)
    assert cp.returncode == 2, cp.stderr
    assert str(f) in cp.stderr and "not UTF-8" in cp.stderr and "Traceback" not in cp.stderr
    assert not (tmp_path / "run" / "result.json").exists()


@pytest.mark.yade
def test_resume_under_another_model_is_refused_unless_allowed(tmp_path: Path) -> None:
    """SIGKILLed after its first checkpoint; the physics code then changes under it (a comment).

    The resume stops with exit 2 and says what to do, the run folder untouched; with
    ``--allow-model-change`` it runs to its stop (``max_time``, exit 3: see TINY) and
    result.json says ``model_changed``.
    """
    code = tmp_path / "yade_scripts"
    shutil.copytree(YADE_SCRIPTS, code, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(YADE_SCRIPTS.parent / "doe_tables", tmp_path / "doe_tables")  # the measured grain size
    params = write_params(tmp_path / "in.json", **TINY)
    out = tmp_path / "run"
    cmd = [str(YADE_PYTHON), str(code / "repose.py"), str(params), str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ckpt = out / "checkpoint.yade.gz"
    deadline = time.time() + 300
    # state.npz is written right after the checkpoint: waiting for the checkpoint alone, a
    # loaded machine once killed the run between the two.
    while not (out / "state.npz").exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert ckpt.exists() and (out / "state.npz").exists() and not (out / "result.json").exists()

    with open(code / "quinoa.py", "a") as fh:
        fh.write("# a change of the physics code between two segments\n")
    before = ckpt.read_bytes()
    cp = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert cp.returncode == 2, cp.stdout[-2000:] + cp.stderr[-2000:]
    assert "Traceback" not in cp.stderr and str(out) in cp.stderr and "--allow-model-change" in cp.stderr
    last = cp.stderr.strip().splitlines()[-1]  # what the study driver quotes as the failure
    assert last.startswith("error: refusing to resume") and str(out) in last
    assert ckpt.read_bytes() == before and not (out / "result.json").exists()
    assert "resume refused" in (out / "yade.log").read_text()
    # The compact state carries the fingerprint too: refused from it alone as well.
    aside = tmp_path / "checkpoint.aside"
    ckpt.rename(aside)
    cp = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert cp.returncode == 2 and "compact state" in cp.stdout, cp.stdout[-2000:] + cp.stderr[-2000:]
    assert cp.stderr.strip().splitlines()[-1] == last
    aside.rename(ckpt)

    cp = subprocess.run(cmd + ["--allow-model-change"], capture_output=True, text=True, timeout=600)
    assert cp.returncode == 3, cp.stdout[-2000:] + cp.stderr[-2000:]
    res = json.loads((out / "result.json").read_text())
    first, second = res["provenance"]["segments"]
    assert res["stop_reason"] == "max_time" and res["model_changed"] is True
    assert first["model_changed"] is False and second["model_changed"] is True
    assert first["fingerprint"] != second["fingerprint"] == res["fingerprint"]
    assert first["fingerprint"] in last and second["fingerprint"] in last
    assert res["fingerprint"] == R.physics_fingerprint(res["params"], res["yade_version"], root=code)
    assert res["profile"] == res["profile_effective"] == "tiny" and res["profile_overrides"] == {
        "n_grains": 200, "checkpoint_interval_s": 0.05, "max_time_s": 0.12}
