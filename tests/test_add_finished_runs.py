"""tools/add_finished_runs.py: a finished run's small files are staged; checkpoints, big files and unfinished runs never."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from analysis.paths import ROOT

TOOL = ROOT / "tools" / "add_finished_runs.py"
ENV = {"GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@t",
       "PATH": os.environ["PATH"]}


def git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, text=True, env=ENV).stdout


def tool(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True, cwd=cwd, env=ENV)


def run_folder(folder: Path, status: str | None) -> None:
    folder.mkdir(parents=True)
    for name in ("heap.csv", "trace.csv", "yade.log", "driver.log", "input.json", "params.json"):
        (folder / name).write_text("x\n")
    (folder / "checkpoint.yade.gz").write_bytes(b"\0" * 1000)
    (folder / "heap.vtk").write_text("vtk\n")
    if status is not None:
        (folder / "result.json").write_text(json.dumps({"status": status}))


def staged(repo: Path) -> set[str]:
    return set(git(repo, "diff", "--cached", "--name-only").split())


def test_only_the_small_files_of_finished_runs_are_staged(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    git(tmp_path, "init", "-q", str(repo))
    study = repo / "results" / "study"
    run_folder(study / "done", "ok")
    run_folder(study / "failed", "failed")
    run_folder(study / "running", None)  # no result yet
    run_folder(study / "_superseded" / "done-20261221T000000Z", "ok")

    dry = tool("results/study", "--dry-run", cwd=repo)
    assert dry.returncode == 0, dry.stderr
    assert staged(repo) == set()
    cp = tool("results/study", cwd=repo)
    assert cp.returncode == 0, cp.stderr
    names = ("result.json", "heap.csv", "trace.csv", "yade.log", "driver.log", "input.json", "params.json")
    assert staged(repo) == {f"results/study/done/{n}" for n in names}
    assert "left out (not a run file): results/study/done/checkpoint.yade.gz" in cp.stdout
    assert "1 finished runs, 7 files staged, 2 left out" in cp.stdout


def test_a_file_over_5_mb_stops_it_with_nothing_staged(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    git(tmp_path, "init", "-q", str(repo))
    run_folder(repo / "results" / "a", "ok")
    run_folder(repo / "results" / "b", "ok")
    with open(repo / "results" / "b" / "heap.csv", "wb") as fh:
        fh.truncate(5_000_001)  # one byte over 5 MB (10**6 bytes each)
    cp = tool("results", cwd=repo)
    assert cp.returncode == 1 and "results/b/heap.csv is 5.0 MB, over the 5 MB limit" in cp.stderr
    assert "Traceback" not in cp.stderr and staged(repo) == set()


def test_a_missing_folder_is_bad_input(tmp_path: Path) -> None:
    cp = tool(str(tmp_path / "nowhere"), cwd=tmp_path)
    assert cp.returncode == 2 and "error: results:" in cp.stderr and "Traceback" not in cp.stderr


def in_flight_folder(folder: Path) -> None:
    """A run folder between two stretches of work: compact state, checkpoint, logs and echoes."""
    folder.mkdir(parents=True)
    for name in ("yade.log", "driver.log", "input.json", "params.json"):
        (folder / name).write_text("x\n")
    (folder / "state.npz").write_bytes(b"PK" + b"\0" * 500)
    (folder / "checkpoint.yade.gz").write_bytes(b"\0" * 1000)
    (folder / ".tmp.123.state.npz").write_bytes(b"\0" * 10)


def test_in_flight_compact_states_are_staged_and_dropped_once_finished(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    git(tmp_path, "init", "-q", str(repo))
    study = repo / "results" / "study"
    in_flight_folder(study / "a")
    in_flight_folder(study / "b")
    in_flight_folder(study / "_superseded" / "c-20261221T000000Z")
    # End of a stretch of work: every in-flight run's compact state and small files, never a checkpoint.
    cp = tool("results/study", cwd=repo)
    assert cp.returncode == 0, cp.stderr
    small = ("state.npz", "yade.log", "driver.log", "input.json", "params.json")
    assert staged(repo) == {f"results/study/{r}/{n}" for r in "ab" for n in small}
    assert "staged (in flight): results/study/a/state.npz" in cp.stdout
    assert "0 finished runs" in cp.stdout and "2 runs in flight, 10 of their files staged" in cp.stdout
    assert "(largest compact state 0.00 MB)" in cp.stdout and "warning" not in cp.stderr
    git(repo, "commit", "-q", "-m", "stretch 1")
    # Next stretch: run a finishes (repose.py deletes its state.npz and writes result.json); b goes on.
    (study / "a" / "state.npz").unlink()
    (study / "a" / "checkpoint.yade.gz").unlink()
    for name in ("result.json", "heap.csv", "trace.csv"):
        (study / "a" / name).write_text(json.dumps({"status": "ok"}) if name == "result.json" else "x\n")
    (study / "b" / "state.npz").write_bytes(b"PK" + b"\1" * 500)  # overwritten by the next checkpoint
    dry = tool("results/study", "--dry-run", cwd=repo)
    assert dry.returncode == 0 and staged(repo) == set()
    assert "would remove from the index (run finished): results/study/a/state.npz" in dry.stdout
    cp = tool("results/study", cwd=repo)
    assert cp.returncode == 0, cp.stderr
    status = git(repo, "status", "--porcelain").splitlines()
    assert "D  results/study/a/state.npz" in status and "M  results/study/b/state.npz" in status
    assert {f"A  results/study/a/{n}" for n in ("result.json", "heap.csv", "trace.csv")} <= set(status)
    assert not any("checkpoint" in line or ".tmp." in line for line in status if not line.startswith("??"))
    assert "1 compact states of finished runs removed from the index" in cp.stdout


def repo_with_a_state_of(tmp_path: Path, size: int) -> Path:
    """A repository whose one in-flight run, ``results/big``, has a compact state of ``size`` bytes."""
    repo = tmp_path / "repo"
    git(tmp_path, "init", "-q", str(repo))
    in_flight_folder(repo / "results" / "big")
    with open(repo / "results" / "big" / "state.npz", "wb") as fh:
        fh.truncate(size)
    return repo


def test_an_in_flight_file_over_5_mb_stops_it_with_nothing_staged(tmp_path: Path) -> None:
    repo = repo_with_a_state_of(tmp_path, 5_000_001)  # one byte over 5 MB (10**6 bytes each)
    run_folder(repo / "results" / "done", "ok")
    cp = tool("results", cwd=repo)
    assert cp.returncode == 1 and "results/big/state.npz is 5.0 MB, over the 5 MB limit" in cp.stderr
    assert staged(repo) == set()


def test_an_in_flight_compact_state_over_2_mb_is_staged_with_a_warning(tmp_path: Path) -> None:
    repo = repo_with_a_state_of(tmp_path, 2_000_001)
    cp = tool("results", cwd=repo)
    assert cp.returncode == 0, cp.stderr
    assert "warning: results/big/state.npz is 2.00 MB, over the 2 MB a compact state may take" in cp.stderr
    assert "(largest compact state 2.00 MB)" in cp.stdout
    assert "results/big/state.npz" in staged(repo)


def test_a_compact_state_of_exactly_2_mb_is_within_the_limit(tmp_path: Path) -> None:
    # 2 MB is 2,000,000 bytes (decimal, as the rule is written), not 2 MiB = 2,097,152.
    cp = tool("results", cwd=repo_with_a_state_of(tmp_path, 2_000_000))
    assert cp.returncode == 0 and "warning" not in cp.stderr, cp.stderr
    assert "(largest compact state 2.00 MB)" in cp.stdout
