"""The study driver (``python -m analysis run``) on a fake per-run command.

The simulator is replaced here: ``tests/fake_repose.py`` (selected through the
driver's ``QUINOA_REPOSE_COMMAND``) has the per-run command's CLI and output contract
and a known angle. What is tested is the driver: parallel runs, resume after SIGKILL,
superseded folders, failure isolation, rejection of bad design tables, Dask.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from analysis.study import driver
from analysis.cli import main
from analysis.paths import PB_CSV
from tests.yaderun import listening_sockets

FAKE = Path(__file__).with_name("fake_repose.py")


@pytest.fixture
def fake(monkeypatch, tmp_path) -> Path:
    """Route the driver to the fake command; return the file where it logs its invocations."""
    events = tmp_path / "events.log"
    monkeypatch.setenv(driver.COMMAND_ENV, f"{sys.executable} {FAKE}")
    monkeypatch.setenv("FAKE_REPOSE_LOG", str(events))
    monkeypatch.delenv("FAKE_REPOSE_FAIL", raising=False)
    monkeypatch.delenv("FAKE_REPOSE_SLEEP", raising=False)
    return events


def events(path: Path) -> list[tuple[str, str]]:
    """(run folder, event) per invocation of the fake."""
    if not path.exists():
        return []
    return [tuple(line.split()[:2]) for line in path.read_text().splitlines()]


def parents(path: Path) -> set[int]:
    """Process ids that launched the fake (the driver, or Dask workers)."""
    return {int(line.rsplit("ppid=", 1)[1]) for line in path.read_text().splitlines()}


def design(tmp_path: Path, n: int, **changes) -> Path:
    """The first ``n`` rows of the committed PB design, with cell changes {(row, column): value}."""
    table = pd.read_csv(PB_CSV).head(n)
    for (row, col), value in changes.get("cells", {}).items():
        table.loc[row, col] = value
    path = tmp_path / "design.csv"
    table.to_csv(path, index=False)
    return path


def cli(*args: str, env: dict | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "analysis", "run", *args], capture_output=True, text=True,
                          cwd="/", env={**os.environ, **(env or {})}, timeout=timeout)


def run_main(capsys, *args: str) -> tuple[int, str]:
    """``python -m analysis run ARGS`` in-process: (exit status, stderr)."""
    code = main(["run", *args])
    return code, capsys.readouterr().err


def test_every_row_runs_once_single_threaded_and_responses_join_the_design(fake, tmp_path):
    d = design(tmp_path, 4)
    out = tmp_path / "pb"
    p = cli(str(d), "--out", str(out), "--profile", "tiny", "--workers", "2")
    assert p.returncode == 0, p.stderr
    assert "4 rows, 4 ok" in p.stdout
    assert "[run pb] 4/4 finished" in p.stderr and "ETA" in p.stderr
    assert all("omp=1" in line for line in fake.read_text().splitlines())  # each process single-threaded
    resp = pd.read_csv(out / "responses.csv")
    table = pd.read_csv(d)
    assert list(resp.columns[: len(table.columns)]) == list(table.columns)
    assert (resp["status"] == "ok").all() and resp["failure"].isna().all()
    for _, row in resp.iterrows():
        res = json.loads((out / row["run_id"] / "result.json").read_text())
        assert row["angle_height_deg"] == pytest.approx(res["angle_height_deg"])
        assert res["params"]["profile"] == "tiny" and res["params"]["seed"] == row["seed"]
        assert (out / row["log"]).exists()
    # Again: nothing is run, nothing rewritten.
    before = {r: (out / r / "result.json").read_bytes() for r in table["run_id"]}
    p = cli(str(d), "--out", str(out), "--profile", "tiny")
    assert p.returncode == 0 and "4 were done before, 0 run now" in p.stdout
    assert len(events(fake)) == 4
    assert before == {r: (out / r / "result.json").read_bytes() for r in table["run_id"]}


def test_threads_option_sets_each_runs_openmp_threads(fake, tmp_path):
    # Needs 2 cores (the option is bounded by this machine's); CI has 2.
    if (os.cpu_count() or 1) < 2:
        pytest.skip("one core: --threads 2 is rejected here by design")
    p = cli(str(design(tmp_path, 2)), "--out", str(tmp_path / "pb"), "--profile", "tiny", "--workers", "1",
            "--threads", "2")
    assert p.returncode == 0, p.stderr
    lines = fake.read_text().splitlines()
    assert len(lines) == 2 and all("omp=2" in line for line in lines), lines


def test_resume_after_sigkill_repeats_no_finished_run_and_loses_none(fake, tmp_path):
    d = design(tmp_path, 8)
    out = tmp_path / "pb"
    # 3 s per run: a wide window, so the kill lands mid-run even on a loaded machine.
    proc = subprocess.Popen([sys.executable, "-m", "analysis", "run", str(d), "--out", str(out), "--workers", "2",
                             "--profile", "tiny"], env={**os.environ, "FAKE_REPOSE_SLEEP": "3"},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60

    def mid_design() -> bool:  # some runs finished, another one half-way (checkpoint, no result)
        return len(list(out.glob("*/result.json"))) >= 3 and any(
            not (c.parent / "result.json").exists() for c in out.glob("*/checkpoint.yade.gz"))

    while not mid_design() and time.time() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)  # the driver only, not its process group
    proc.wait()
    finished = {p.parent.name for p in out.glob("*/result.json")}
    in_flight = {p.parent.name for p in out.glob("*/checkpoint.yade.gz")}
    assert 3 <= len(finished) < 8 and in_flight
    # The runs in flight died with the driver (parent-death signal): none finishes later.
    time.sleep(1.5)
    assert {p.parent.name for p in out.glob("*/result.json")} == finished
    first = events(fake)

    p = cli(str(d), "--out", str(out), "--workers", "2", "--profile", "tiny")
    assert p.returncode == 0, p.stderr
    assert f"{len(finished)} were done before" in p.stdout
    second = events(fake)[len(first):]
    assert not {run for run, _ in second} & finished           # no finished run repeated
    assert {run for run, ev in second if ev == "resume"} == in_flight  # half-done runs resumed
    assert len({run for run, _ in first + second}) == 8
    resp = pd.read_csv(out / "responses.csv")
    assert len(resp) == 8 and (resp["status"] == "ok").all() and resp["angle_height_deg"].notna().all()


def test_one_failing_row_does_not_stop_the_others(fake, tmp_path, monkeypatch):
    d = design(tmp_path, 6)
    out = tmp_path / "pb"
    fail = "pb_02=blowup,pb_03=crash,pb_04=abort,pb_05=hang"
    # 20 s: a healthy fake run must never reach the limit on a loaded machine (3 s did once)
    p = cli(str(d), "--out", str(out), "--timeout", "20", "--profile", "tiny", env={"FAKE_REPOSE_FAIL": fail})
    assert p.returncode == 1
    assert "6 rows, 2 ok" in p.stdout and "4 failed" in p.stdout
    for rid in ("pb_02", "pb_03", "pb_04", "pb_05"):
        assert rid in p.stdout and f"{rid} failed" in p.stderr
    resp = pd.read_csv(out / "responses.csv").set_index("run_id")
    assert list(resp["status"]) == ["ok", "failed", "failed", "failed", "failed", "ok"]
    assert "blow_up_nonfinite_energy" in resp.at["pb_02", "failure"]
    assert resp.at["pb_02", "stop_reason"] == "blow_up_nonfinite_energy"
    assert "exit 1" in resp.at["pb_03", "failure"] and "planted crash" in resp.at["pb_03", "failure"]
    assert "SIGABRT" in resp.at["pb_04", "failure"]
    assert "wall-time limit" in resp.at["pb_05", "failure"]
    assert "Traceback" in (out / resp.at["pb_03", "log"]).read_text()
    assert (out / "pb_05" / "checkpoint.yade.gz").exists()  # kept for the next attempt
    assert subprocess.run(["pgrep", "-f", str(out / "pb_05")], capture_output=True).stdout == b""
    # The cause removed: only the failed rows run again; the hung one resumes.
    before = len(events(fake))
    p = cli(str(d), "--out", str(out), "--profile", "tiny")
    assert p.returncode == 0, p.stderr
    again = events(fake)[before:]
    assert sorted(run for run, _ in again) == ["pb_02", "pb_03", "pb_04", "pb_05"]
    assert ("pb_05", "resume") in again
    assert (pd.read_csv(out / "responses.csv")["status"] == "ok").all()


def test_a_changed_row_moves_the_old_folder_aside(fake, tmp_path):
    d = design(tmp_path, 3)
    out = tmp_path / "pb"
    assert cli(str(d), "--out", str(out), "--profile", "tiny").returncode == 0
    old = (out / "pb_01" / "result.json").read_bytes()
    # pb_03: a half-finished run of the old parameters (checkpoint + echo, no result).
    (out / "pb_03" / "result.json").unlink()
    (out / "pb_03" / "checkpoint.yade.gz").write_text("{}")
    d = design(tmp_path, 3, cells={(0, "mu_s_qq"): 0.65, (2, "seed"): 12345})
    p = cli(str(d), "--out", str(out), "--profile", "tiny")
    assert p.returncode == 0, p.stderr
    moved = sorted((out / "_superseded").iterdir())
    assert [m.name.split("-")[0] for m in moved] == ["pb_01", "pb_03"]
    assert "pb_01: the folder held a run of other parameters" in p.stderr and str(moved[0]) in p.stderr
    assert (moved[0] / "result.json").read_bytes() == old            # never overwritten
    assert (moved[1] / "checkpoint.yade.gz").exists()
    assert json.loads((out / "pb_01" / "result.json").read_text())["params"]["mu_s_qq"] == 0.65
    assert "2 run now" in p.stdout
    # A different profile is a different run too.
    p = cli(str(d), "--out", str(out), "--profile", "paper")
    assert p.returncode == 0 and len(list((out / "_superseded").iterdir())) == 5


def test_a_row_being_run_elsewhere_is_not_started_twice(fake, tmp_path):
    d = design(tmp_path, 2)
    out = tmp_path / "pb"
    (out / "pb_02").mkdir(parents=True)
    with driver.folder_lock(out / "pb_02") as fd:  # as a run of another driver would hold it
        assert fd is not None
        p = cli(str(d), "--out", str(out), "--profile", "tiny")
    assert p.returncode == 1 and "pb_02 (another process is running this row" in p.stdout
    assert [run for run, _ in events(fake)] == ["pb_01"]
    assert cli(str(d), "--out", str(out), "--profile", "tiny").returncode == 0


def test_a_process_forked_during_the_check_does_not_make_the_row_busy(fake, tmp_path, monkeypatch):
    # What another thread's run start does: fork, so that the child holds a copy of every
    # open descriptor -- the row's folder lock included -- until it execs.  Here the copy
    # lives 2 s; a driver that unlocked after its check and locked again found the row busy.
    children = []
    real_state = driver.folder_state

    def state_while_a_child_holds_copies(folder, resolved):
        pid = os.fork()
        if pid == 0:
            time.sleep(2.0)
            os._exit(0)
        children.append(pid)
        return real_state(folder, resolved)

    monkeypatch.setattr(driver, "folder_state", state_while_a_child_holds_copies)
    try:
        result = driver.run_design(design(tmp_path, 1), tmp_path / "pb", driver.RunOptions(profile="tiny", workers=1))
    finally:
        for pid in children:
            os.waitpid(pid, 0)
    assert children and not result.failed
    assert events(fake) == [("pb_01", "start")]


BAD = [
    ("unknown symbol", {"add": ("M", 1)}, "'M' is an unknown factor symbol"),
    ("unknown column", {"add": ("colour", "red")}, "unknown column 'colour'"),
    ("outside range", {"cells": {(1, "restitution_qq"): 1.5}},
     "restitution_qq = 1.5 is outside the allowed range (0, 1]"),
    ("negative friction", {"cells": {(2, "mu_s_qp"): -0.1}}, "mu_s_qp = -0.1 is outside"),
    ("duplicate run_id", {"cells": {(3, "run_id"): "pb_01"}}, "run_id 'pb_01' appears more than once"),
    ("missing actual column", {"drop": "mu_r_qp"}, "missing column 'mu_r_qp'"),
    ("missing seed", {"drop": "seed"}, "missing column 'seed'"),
    ("blank cell", {"cells": {(1, "mu_s_qq"): None}}, "column 'mu_s_qq', row 2 (run_id pb_02): value blank"),
    ("path in run_id", {"cells": {(1, "run_id"): "../x"}}, "run_id '../x' is not a folder name"),
    ("fractional seed", {"cells": {(0, "seed"): 1.5}}, "column 'seed', row 1"),
]


@pytest.mark.parametrize("name,change,fragment", BAD, ids=[b[0] for b in BAD])
def test_bad_design_is_rejected_before_any_run(fake, tmp_path, capsys, name, change, fragment):
    table = pd.read_csv(PB_CSV).head(4).astype(object)
    for (row, col), value in change.get("cells", {}).items():
        table.loc[row, col] = value
    if "add" in change:
        table[change["add"][0]] = change["add"][1]
    if "drop" in change:
        table = table.drop(columns=change["drop"])
    path = tmp_path / "bad.csv"
    table.to_csv(path, index=False)
    code, err = run_main(capsys, str(path), "--out", str(tmp_path / "out"))
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], err
    assert not fake.exists()                          # the fake never ran
    assert not (tmp_path / "out").exists()            # nothing written


@pytest.mark.parametrize("opt,fragment", [
    (["--set", "mu_s_qq=0.3"], "set by the design table"),
    (["--set", "frobnicate=1"], "unknown setting"),
    (["--set", "max_time_s=long"], "not a number"),
    (["--set", "n_grains=0"], "n_grains = 0 is outside"),
    (["--workers", "0"], "--workers"),
    (["--threads", "0"], "--threads: 0 is outside 1.."),
    (["--threads", str((os.cpu_count() or 1) + 1)], "(the cores of this machine)"),
])
def test_bad_options_are_rejected(fake, tmp_path, capsys, opt, fragment):
    code, err = run_main(capsys, str(PB_CSV), "--out", str(tmp_path / "out"), *opt)
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1, err
    assert not fake.exists()


def test_dask_local_cluster_same_folders_resume_and_failures(fake, tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setenv("FAKE_REPOSE_FAIL", "pb_03=blowup")  # before the workers start: they inherit it
    d = design(tmp_path, 5)
    out = tmp_path / "pb"
    # Listeners on the loopback only: nothing reachable from outside this machine.
    # The test's own client is not the default one: the command line has none either.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address="127.0.0.1:0") as cluster, \
            distributed.Client(cluster.scheduler_address, set_as_default=False) as client:
        workers = set(client.run(os.getpid).values())
        assert len(workers) == 2
        for pid in [os.getpid(), *workers]:
            for sock in listening_sockets(pid):
                assert sock.split()[1].startswith("0100007F:"), sock
        opts = driver.RunOptions(profile="tiny", scheduler=cluster.scheduler_address)
        result = driver.run_design(d, out, opts)
        assert result.failed.keys() == {"pb_03"} and "blow_up_nonfinite_energy" in result.failed["pb_03"]
        assert parents(fake) <= workers                      # the runs ran on the workers
        first = len(events(fake))
        result = driver.run_design(d, out, opts)             # resume: only the failed row again
        assert [run for run, _ in events(fake)[first:]] == ["pb_03"] and result.skipped == 4
    # The same folders serve a local resume (here without the planted failure).
    monkeypatch.setenv("FAKE_REPOSE_FAIL", "")
    result = driver.run_design(d, out, driver.RunOptions(profile="tiny"))
    assert result.ran == 1 and not result.failed
    resp = pd.read_csv(out / "responses.csv")
    assert (resp["status"] == "ok").all() and len(resp) == 5


def test_run_script_kills_the_process_group_at_its_time_limit(tmp_path: Path) -> None:
    # The runner of every simulation that is not a design row (the virtual bench tests):
    # its child and grandchild die at the limit, as a row's run does.
    marker = tmp_path / "survived"
    cmd = ["sh", "-c", f"(sleep 3; touch {marker}) & echo started; sleep 30"]
    cp = driver.run_script(cmd, timeout_s=0.5)
    assert cp.returncode == -9 and cp.stdout.startswith("started") and "wall-time limit" in cp.stderr
    time.sleep(3.5)
    assert not marker.exists()
    assert driver.run_script(["sh", "-c", "echo out; echo err >&2; exit 3"]).returncode == 3


@pytest.mark.parametrize("saved", [driver.CHECKPOINT, driver.COMPACT_STATE])
def test_a_saved_state_without_its_echo_is_not_taken_for_the_row(tmp_path: Path, saved: str) -> None:
    # A checkpoint or compact state (state.npz, what git holds of an in-flight run) with no
    # params.json beside it cannot be told apart from another run's: stale, never resumed as
    # this row's; with this row's echo it is the row's own unfinished run.
    from analysis import contract

    resolved = contract.resolve(dict(contract.middle_levels(), profile="tiny"))
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / saved).write_bytes(b"state")
    assert driver.folder_state(folder, resolved) == "stale"
    (folder / "params.json").write_text(json.dumps({"params": resolved}))
    assert driver.folder_state(folder, resolved) == "run"
