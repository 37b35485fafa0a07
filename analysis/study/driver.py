"""The study driver: every row of a design table as one per-run process, in parallel.

``python -m analysis run DESIGN.csv --out DIR [--profile NAME] [--workers N]
[--threads K] [--timeout SECONDS] [--scheduler ADDRESS] [--set KEY=VALUE ...]``

Each row runs the per-run command (``/usr/bin/python3 yade_scripts/repose.py
DIR/<run_id>/input.json DIR/<run_id>``, YADE's module form) in its own process with
``OMP_NUM_THREADS=K`` (``--threads``, default 1); ``--workers`` such processes at a time
(default: one per core). One thread per run and one run per core is faster for sweeps;
``--threads`` is for a lone long run on an otherwise idle machine (YADE_NOTES: a settled
bed of 1944 clumps steps at 250/s with -j2 against 173-192/s with -j1).

Before anything runs the whole table is checked: ``run_id`` (unique, a plain folder
name), ``replicate``, ``seed``, one coded column per factor of ``factors.csv`` (named by
symbol), one actual-value column per factor (named by parameter), optionally ``step``
and the dummy columns J, K, L; any other column, a blank or non-numeric cell, and a
row that ``yade_scripts/params.py`` rejects (value outside its range) stop the driver
with one line and exit status 2.

Resume: a row whose folder holds ``result.json`` with status ok and echoed parameters
equal to the row's resolved parameters is skipped; a half-finished run resumes from its
checkpoint (the per-run command does that); a failed run is tried again. A folder
holding a result, checkpoint or echo of *other* parameters (the row changed) is never
reused or overwritten: it is moved to ``DIR/_superseded/<run_id>-<UTC time>/`` and the
driver says so.

Isolation: a run that exits non-zero, writes status failed (blow-up, no rest before
``max_time_s``), or exceeds ``--timeout`` seconds of wall time (its process group is
killed; the checkpoint stays for the next attempt) is recorded as failed with its
reason and log; the others go on. The run's stdout and stderr go to
``DIR/<run_id>/driver.log``; a progress line (finished/failed counts, time estimate)
goes to stderr.

``DIR/responses.csv`` (written atomically, after every finished run): the design's
columns, then ``status`` (ok, failed, or pending while the driver runs), ``failure``
(the driver's reason, empty when ok), ``stop_reason``, the three angle readings
[deg] ``angle_height_deg`` (Eq. 1 at the apex, the study's response),
``angle_profile_deg`` (flank line fit) and ``angle_top5_deg`` (Eq. 1 at the median of
the five highest grain tops) -- definitions in ``yade_scripts/heapmeasure.py``
``READINGS`` --, ``heap_height_mm`` (apex) and ``heap_height_top5_mm`` [mm], ``grains_generated``,
``grains_on_chassis``, ``grains_removed``, ``simulated_time_s`` [s], ``steps``,
``time_step_s`` [s], ``wall_time_s`` [s, the run's own], ``peak_memory_mb`` [MB],
``profile`` (as requested), ``profile_effective`` (the profile its physics settings equal,
or ``custom``; empty for runs made before it was recorded), ``yade_version`` (from
``result.json``) and ``log`` (the run's log, relative to DIR).

``--scheduler ADDRESS`` submits the same per-row function to an existing Dask
distributed scheduler (workers started with the project installed and DIR on a shared
file system); folders, resume and failure rules are the same; the cluster's worker
threads replace ``--workers``.

For tests only: the environment variable ``QUINOA_REPOSE_COMMAND`` (a command line,
split like a shell would) replaces the per-run command. It is the one place where the
simulator may be replaced (``tests/fake_repose.py``).

Exit status: 0 every row ok; 1 some row failed (the summary names them); 2 bad input
(nothing run).
"""
from __future__ import annotations

import fcntl
import json
import math
import os
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, Callable, Iterable, Iterator

import pandas as pd

from analysis import contract
from analysis.contract import RESULT_COLUMNS
from analysis.errors import InputError
from analysis.fileio import atomic_write
from analysis.layout import (CHECKPOINT, COMPACT_STATE, DRIVER_LOG, INPUT_JSON, PARAMS_JSON, RESPONSES, RESULT_JSON,
                             SUPERSEDED)
from analysis.paths import FACTORS_CSV, REPOSE_SCRIPT, YADE_PYTHON
from analysis.stats.designs import DUMMIES_DEFAULT
from analysis.study.config import RunDesignConfig, RunOptions
from analysis.tables import SYMBOL_RE, numeric_column, read_table, require_columns


COMMAND_ENV = "QUINOA_REPOSE_COMMAND"
STRUCTURAL = ("run_id", "replicate", "seed", "step")
# A run_id names a folder: no separators, not hidden, not the superseded folder.
RUN_ID_CHARS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.-")
EXIT_MEANING = {1: "crash (Python exception, see the log's traceback)",
                2: "bad input (or a resume under another model) rejected by the per-run command",
                3: "simulation failed without a result.json of this row",
                4: "the folder holds another run (refused)", 134: "abort in YADE's C++ code (SIGABRT)"}
SIGNAL_MEANING = {signal.SIGABRT: "abort in YADE's C++ code", signal.SIGKILL: "out of memory, or killed by hand",
                  signal.SIGSEGV: "segmentation fault"}


@dataclass(frozen=True)
class RunSpec:
    """One row, ready to run anywhere (plain data: it travels to Dask workers).

    Attributes
    ----------
    run_id
        The row's ``run_id``.
    raw
        The per-run command's input: the 8 factors, ``profile``, ``seed``, overrides.
    resolved
        ``params.resolve(raw)``: what the run folder's echo must equal.
    folder
        Absolute run folder ``DIR/<run_id>``.
    command
        Per-run command before its two arguments; ``None``: the default, resolved where it runs.
    timeout_s
        Wall-time limit [s] or ``None``.
    threads
        ``OMP_NUM_THREADS`` of the run's process.
    """

    run_id: str
    raw: dict[str, Any]
    resolved: dict[str, Any]
    folder: str
    command: tuple[str, ...] | None
    timeout_s: float | None
    threads: int = 1


def per_run_command() -> tuple[str, ...] | None:
    """The test replacement of the per-run command (``QUINOA_REPOSE_COMMAND``), else ``None``."""
    text = os.environ.get(COMMAND_ENV, "").strip()
    return tuple(shlex.split(text)) if text else None


def load_design(
    path: Path,
    options: RunOptions,
    factors_csv: Path = FACTORS_CSV,
) -> tuple[pd.DataFrame, list[dict[str, Any]], list[dict[str, Any]]]:
    """Read and check a design table; every row's parameters, resolved.

    Parameters
    ----------
    path
        Design table (``analysis/stats/designs.py`` layout).
    options
        Profile and overrides applied to every row.
    factors_csv
        Symbol-to-parameter map.

    Returns
    -------
    tuple
        The table, each row's raw per-run input and its resolved parameters.

    Raises
    ------
    InputError
        Unknown or missing column, duplicate or unusable ``run_id``, non-numeric cell,
        value rejected by ``params.resolve`` (named by row and run_id).
    """
    table = read_table(path)
    factors = contract.factors(factors_csv)
    symbols, names = list(factors.index), list(factors["name"])
    require_columns(table, ["run_id", "replicate", "seed", *symbols, *names])
    allowed = set(STRUCTURAL) | set(symbols) | set(names) | set(DUMMIES_DEFAULT)
    for col in table.columns:
        if col in allowed:
            continue
        if SYMBOL_RE.match(col):
            raise InputError(f"{path}: column '{col}' is an unknown factor symbol; factors are "
                             f"{', '.join(symbols)} ({factors_csv.name}), dummies {', '.join(DUMMIES_DEFAULT)}")
        raise InputError(f"{path}: unknown column '{col}'; a design table has {', '.join(STRUCTURAL)}, "
                         f"coded {', '.join(symbols)}, dummies {', '.join(DUMMIES_DEFAULT)} and {', '.join(names)}")
    run_ids = table["run_id"].astype(str).str.strip()
    for i, rid in enumerate(run_ids):
        if table["run_id"].isna().iloc[i] or not rid or rid[0] in "._" or not set(rid) <= RUN_ID_CHARS:
            raise InputError(f"{path}: row {i + 1}: run_id {rid!r} is not a folder name "
                             "(letters, digits, _ . -; not starting with _ or .)")
    dup = run_ids[run_ids.duplicated()]
    if len(dup):
        raise InputError(f"{path}: run_id {dup.iloc[0]!r} appears more than once; each run needs its own folder")
    table = table.assign(run_id=run_ids)
    for col in [*symbols, *names, *(c for c in (*DUMMIES_DEFAULT, "step") if c in table.columns)]:
        numeric_column(table, col)
    for col in ("seed", "replicate"):
        values = numeric_column(table, col)
        bad = [i for i, v in enumerate(values) if v != int(v) or v < 0]
        if bad:
            raise InputError(f"{path}: column '{col}', row {bad[0] + 1} (run_id {run_ids.iloc[bad[0]]}): "
                             f"{values[bad[0]]:g} is not a non-negative integer")
    seeds = [int(v) for v in numeric_column(table, "seed")]
    raws, resolved = [], []
    for i in range(len(table)):
        raw: dict[str, Any] = {n: float(table[n].iloc[i]) for n in names}
        raw.update(profile=options.profile, seed=seeds[i], **options.overrides)
        try:
            resolved.append(contract.resolve(raw))
        except contract.ParamError as exc:
            raise InputError(f"{path}: row {i + 1} (run_id {run_ids.iloc[i]}): {exc}") from None
        raws.append(raw)
    return table, raws, resolved


# -- one row ------------------------------------------------------------------------------

def read_json(path: Path) -> dict[str, Any] | None:
    """A JSON object from ``path``, ``None`` if absent; an unreadable file counts as ``{}``."""
    try:
        obj = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (json.JSONDecodeError, UnicodeDecodeError):
        return {}
    return obj if isinstance(obj, dict) else {}


def folder_state(folder: Path, resolved: dict[str, Any]) -> str:
    """What a run folder holds for a row.

    Returns
    -------
    str
        ``done`` (result ok, same parameters), ``stale`` (a result, checkpoint or echo of
        other parameters: must not be touched), or ``run`` (empty, or this row's own
        unfinished or failed attempt).
    """
    result = read_json(folder / RESULT_JSON)
    echo = read_json(folder / PARAMS_JSON)
    if result is not None:
        if not contract.same_run(result.get("params"), resolved):
            return "stale"
        return "done" if result.get("status") == "ok" else "run"
    if echo is not None and not contract.same_run(echo.get("params"), resolved):
        return "stale"
    if echo is None and ((folder / CHECKPOINT).exists() or (folder / COMPACT_STATE).exists()):
        return "stale"  # a checkpoint or compact state without its echo: cannot tell whose it is
    return "run"


def supersede(folder: Path) -> Path:
    """Move a stale run folder to ``<DIR>/_superseded/<run_id>-<UTC time>[-n]/``; return the new path."""
    root = folder.parent / SUPERSEDED
    root.mkdir(exist_ok=True)
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    target = root / f"{folder.name}-{stamp}"
    n = 1
    while target.exists():
        n += 1
        target = root / f"{folder.name}-{stamp}-{n}"
    os.rename(folder, target)
    return target


# Process groups of the runs in flight here, killed if the driver is interrupted.
_RUNNING: dict[int, subprocess.Popen] = {}
_RUNNING_LOCK = threading.Lock()


def _launch(cmd: list[str], log: IO[str] | int, env: dict[str, str], lock_fd: int | None,
            stdout: IO[str] | int | None = None) -> subprocess.Popen:
    # Own session: a timeout kills the whole group. setpriv's parent-death signal kills the
    # run if the driver itself dies (SIGKILL included), so no orphan writes into a folder
    # that the next driver resumes; the inherited folder lock covers what remains (a Dask
    # task abandoned by its client).
    prefix = ["setpriv", "--pdeathsig", "KILL", "--"] if shutil.which("setpriv") else []
    proc = subprocess.Popen(prefix + cmd, stdout=log if stdout is None else stdout,
                            stderr=subprocess.STDOUT if stdout is None else log, stdin=subprocess.DEVNULL,
                            env=env, start_new_session=True, pass_fds=() if lock_fd is None else (lock_fd,),
                            text=True)
    with _RUNNING_LOCK:
        _RUNNING[proc.pid] = proc
    return proc


def _forget(proc: subprocess.Popen) -> None:
    with _RUNNING_LOCK:
        _RUNNING.pop(proc.pid, None)


def kill_running() -> None:
    """Kill the process group of every run started here that is still going."""
    with _RUNNING_LOCK:
        procs = list(_RUNNING.values())
    for proc in procs:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def _classify(code: int, folder: Path, resolved: dict[str, Any]) -> tuple[str, str, dict[str, Any] | None]:
    """(status, failure reason, result) of a run that exited with ``code``."""
    result = read_json(folder / RESULT_JSON)
    if result is not None and not contract.same_run(result.get("params"), resolved):
        result = None
    if code == 0:
        if result is None:
            return "failed", "exit 0 but no result.json with this row's parameters", None
        if result.get("status") != "ok":
            return "failed", f"exit 0 but result.json has status {result.get('status')!r}", result
        return "ok", "", result
    if code == 3 and result is not None:
        return "failed", f"simulation failed: {result.get('stop_reason')}", result
    if code < 0:
        sig = signal.Signals(-code)
        return "failed", f"killed by {sig.name} ({SIGNAL_MEANING.get(sig, 'signal')})", result
    return "failed", f"exit {code}: {EXIT_MEANING.get(code, 'unexpected exit status')}", result


def _last_line(path: Path) -> str:
    """The log's last non-empty line that is not the driver's own (for the failure message)."""
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except FileNotFoundError:
        return ""
    lines = [ln.strip() for ln in lines if ln.strip() and not ln.startswith("[driver")]
    return lines[-1][:200] if lines else ""


@contextmanager
def folder_lock(folder: Path) -> Iterator[int | None]:
    """An exclusive lock on the run folder itself (no lock file); yields its descriptor, or
    ``None`` while another process holds it. The run inherits the descriptor, so the lock
    lasts as long as the run, even beyond the thread or Dask task that started it."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        yield None
        return
    try:
        yield fd
    finally:
        os.close(fd)


def _outcome(spec: RunSpec, **values: Any) -> dict[str, Any]:
    """A row's outcome (see :func:`run_row`), ok unless ``values`` say otherwise."""
    return {"run_id": spec.run_id, "status": "ok", "failure": "", "skipped": False, "superseded": None,
            "log": str(Path(spec.folder) / DRIVER_LOG), "wall_s": 0.0, "result": None, **values}


BUSY = "another process is running this row right now (its folder is locked); not started"


def run_row(spec: RunSpec) -> dict[str, Any]:
    """Run one row in its folder (or skip it): the function the threads and Dask workers call.

    Parameters
    ----------
    spec
        The row.

    Returns
    -------
    dict
        ``run_id``, ``status`` (ok/failed), ``failure`` (reason, empty when ok), ``skipped``
        (already done), ``superseded`` (where a stale folder went, or ``None``), ``log``,
        ``wall_s`` (this attempt, driver's clock) and ``result`` (``result.json`` or ``None``).
    """
    folder = Path(spec.folder)
    folder.mkdir(parents=True, exist_ok=True)
    # The lock that checked the folder is the one the run inherits: never unlock and lock
    # again.  A process that another thread forks in between holds a copy of the lock until
    # it execs, and would make the second attempt find the row "busy" (seen under load).
    with folder_lock(folder) as fd:
        if fd is None:
            return _outcome(spec, status="failed", failure=BUSY)
        state = folder_state(folder, spec.resolved)
        if state == "done":
            return _outcome(spec, skipped=True, result=read_json(folder / RESULT_JSON))
        if state != "stale":
            return _outcome(spec, **_execute(spec, fd))
        moved = str(supersede(folder))
    folder.mkdir(exist_ok=True)  # a new directory: no copy of its lock can exist yet
    with folder_lock(folder) as fd:
        if fd is None:
            return _outcome(spec, status="failed", failure=BUSY, superseded=moved)
        return _outcome(spec, superseded=moved, **_execute(spec, fd))


def _execute(spec: RunSpec, lock_fd: int) -> dict[str, Any]:
    """Start the per-run command on the row's folder, wait (or kill at the time limit), classify."""
    folder = Path(spec.folder)
    atomic_write(folder / INPUT_JSON, json.dumps(spec.raw, indent=2) + "\n")
    command = list(spec.command or (str(YADE_PYTHON), str(REPOSE_SCRIPT)))
    cmd = command + [str(folder / INPUT_JSON), str(folder)]
    env = {**os.environ, "OMP_NUM_THREADS": str(spec.threads)}
    t0 = time.monotonic()
    with open(folder / DRIVER_LOG, "a", encoding="utf-8") as log:
        log.write(f"[driver {time.strftime('%Y-%m-%d %H:%M:%S')}] start: {shlex.join(cmd)}\n")
        log.flush()
        proc = _launch(cmd, log, env, lock_fd)
        try:
            code = proc.wait(timeout=spec.timeout_s)
            timed_out = False
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            code = proc.wait()
            timed_out = True
        finally:
            _forget(proc)
        wall = time.monotonic() - t0
        if timed_out:
            status, failure, result = "failed", (f"wall-time limit exceeded: killed after {spec.timeout_s:g} s "
                                                 "(a checkpoint, if any, is kept for the next attempt)"), None
        else:
            status, failure, result = _classify(code, folder, spec.resolved)
            if status == "failed" and result is None and code != 0:
                tail = _last_line(folder / DRIVER_LOG)
                failure += f": {tail}" if tail else ""
        log.write(f"[driver {time.strftime('%Y-%m-%d %H:%M:%S')}] end: {status}"
                  f"{' (' + failure + ')' if failure else ''}, {wall:.1f} s\n")
    return {"status": status, "failure": failure, "result": result, "wall_s": wall}


# -- a YADE script that is not a design row ---------------------------------------------

def run_script(cmd: list[str], *, timeout_s: float | None = None, threads: int = 1) -> subprocess.CompletedProcess:
    """Run one YADE script that is not a design row (e.g. a virtual bench test) under the driver's protections.

    Like a row's run, the process gets its own session (a timeout kills the whole group),
    dies with the driver (``setpriv --pdeathsig``), is killed by :func:`kill_running` when
    the driver is interrupted, and runs with ``OMP_NUM_THREADS=threads``.

    Parameters
    ----------
    cmd
        The command, e.g. ``[YADE_PYTHON, yade_scripts/bench_tests.py, "drop", ...]``.
    timeout_s
        Wall-time limit [s]; ``None``: none.
    threads
        YADE threads of the process.

    Returns
    -------
    subprocess.CompletedProcess
        ``returncode`` (negative: killed by that signal; ``-9`` after a timeout), ``stdout``
        and ``stderr`` as text.
    """
    env = {**os.environ, "OMP_NUM_THREADS": str(threads)}
    proc = _launch(list(cmd), subprocess.PIPE, env, None, stdout=subprocess.PIPE)
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        err += f"\n[driver] wall-time limit exceeded: killed after {timeout_s:g} s\n"
    finally:
        _forget(proc)
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def map_runs(function: Callable[[Any], Any], items: Iterable[Any], workers: int) -> list[Any]:
    """``[function(item) for item in items]``, ``workers`` at a time, in the items' order.

    The thread pool of every simulation that is not a design row: an exception or Ctrl-C
    starts nothing new and kills the processes in flight (:func:`kill_running`), as for rows.
    """
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        futures = [pool.submit(function, item) for item in items]
        try:
            return [f.result() for f in futures]
        except BaseException:
            for f in futures:
                f.cancel()
            kill_running()
            raise


# -- the whole design ---------------------------------------------------------------------

class Progress:
    """Finished/failed counts and a time estimate on stderr, one line per event."""

    def __init__(self, label: str, total: int, skipped: int, slots: int, stream=sys.stderr) -> None:
        self.label, self.total, self.skipped, self.slots, self.stream = label, total, skipped, slots, stream
        self.ok = self.failed = 0
        self.durations: list[float] = []
        self.t0 = time.monotonic()
        self.tty = stream.isatty()

    def done(self, outcome: dict[str, Any]) -> None:
        """Count one finished run and redraw."""
        self.durations.append(outcome["wall_s"])
        if outcome["status"] == "ok":
            self.ok += 1
        else:
            self.failed += 1
        self.draw()

    def draw(self) -> None:
        """Write the progress line."""
        finished = self.skipped + self.ok + self.failed
        left = self.total - finished
        elapsed = time.monotonic() - self.t0
        if not left:
            eta = "done"
        elif self.durations:
            per_run = sum(self.durations) / len(self.durations)
            eta = _clock(per_run * math.ceil(left / self.slots))
        else:
            eta = "unknown until a run finishes"
        line = (f"[run {self.label}] {finished}/{self.total} finished: {self.ok + self.skipped} ok "
                f"({self.skipped} done before), {self.failed} failed | {min(left, self.slots)} running | "
                f"elapsed {_clock(elapsed)} | ETA {eta}")
        if self.tty:
            self.stream.write("\r\033[K" + line + ("\n" if not left else ""))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def say(self, message: str) -> None:
        """A message of its own line (a failure, a superseded folder)."""
        self.stream.write(("\r\033[K" if self.tty else "") + message + "\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


def responses_table(table: pd.DataFrame, outcomes: dict[str, dict[str, Any]], out: Path) -> pd.DataFrame:
    """The design joined with each row's outcome (``pending`` where none yet); see the module doc."""
    rows = []
    for rid in table["run_id"]:
        o = outcomes.get(rid)
        res = (o or {}).get("result") or {}
        rows.append({
            "status": o["status"] if o else "pending",
            "failure": o["failure"] if o else "",
            **{k: res.get(k) for k in RESULT_COLUMNS},
            "log": os.path.relpath(o["log"], out) if o else "",
        })
    return pd.concat([table.reset_index(drop=True), pd.DataFrame(rows)], axis=1)


def write_responses(df: pd.DataFrame, out: Path) -> Path:
    """``out/responses.csv``, atomically (``%.10g`` numbers)."""
    path = out / RESPONSES
    atomic_write(path, df.to_csv(index=False, float_format="%.10g"))
    return path


@dataclass
class DesignResult:
    """What a design run gives back.

    Attributes
    ----------
    responses
        The ``responses.csv`` table.
    failed
        run_id to failure reason, for the failed rows.
    ran, skipped
        Rows run in this call, rows found done.
    """

    responses: pd.DataFrame
    failed: dict[str, str]
    ran: int
    skipped: int


class _DirLock:
    """An exclusive lock on DIR (``DIR/.driver.lock``, removed when done): two drivers never
    run the same folders."""

    def __init__(self, out: Path) -> None:
        self.path = out / ".driver.lock"

    def __enter__(self) -> "_DirLock":
        for _ in range(5):
            self.fh = open(self.path, "a+")
            try:
                fcntl.flock(self.fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                self.fh.close()
                raise InputError(f"{self.path.parent} is being run by another driver; wait for it or "
                                 "use another --out") from None
            try:
                if os.stat(self.path).st_ino == os.fstat(self.fh.fileno()).st_ino:
                    return self
            except FileNotFoundError:
                pass
            self.fh.close()  # locked a file the previous holder had just removed: take the new one
        raise InputError(f"{self.path}: could not take the lock; is another driver starting there?")

    def __exit__(self, *exc: object) -> None:
        self.path.unlink(missing_ok=True)  # while still holding it (see the inode check above)
        fcntl.flock(self.fh, fcntl.LOCK_UN)
        self.fh.close()


def run_design(design: Path, out: Path, options: RunOptions, label: str | None = None,
               stream=sys.stderr) -> DesignResult:
    """Run (or resume) every row of ``design`` in ``out``; write ``out/responses.csv``.

    Parameters
    ----------
    design
        Design table.
    out
        Stage folder; run folders are ``out/<run_id>/``.
    options
        See :class:`RunOptions`.
    label
        Name in the progress line (default: ``out``'s name).
    stream
        Where progress and messages go.

    Returns
    -------
    DesignResult
    """
    table, raws, resolved = load_design(design, options)
    out = out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    command = per_run_command()
    specs = [RunSpec(rid, raw, res, str(out / rid), command, options.timeout_s, options.threads)
             for rid, raw, res in zip(table["run_id"], raws, resolved)]
    with _DirLock(out):
        outcomes: dict[str, dict[str, Any]] = {}
        todo, moved = [], []
        for spec in specs:
            state = folder_state(Path(spec.folder), spec.resolved)
            if state == "done":
                outcomes[spec.run_id] = run_row(spec)  # reads the finished result, runs nothing
                continue
            if state == "stale":  # before any run starts, so the user learns it at once
                with folder_lock(Path(spec.folder)) as fd:
                    if fd is not None:  # else run_row reports the row busy
                        moved.append((spec.run_id, supersede(Path(spec.folder))))
            todo.append(spec)
        slots = 1 if options.scheduler else max(1, min(options.workers or os.cpu_count() or 1, len(todo) or 1))
        progress = Progress(label or out.name, len(specs), len(outcomes), slots, stream)
        for rid, where in moved:
            progress.say(f"{rid}: the folder held a run of other parameters (the row changed); "
                         f"moved to {where}, never overwritten")
        progress.draw()

        def finished(o: dict[str, Any]) -> None:
            outcomes[o["run_id"]] = o
            if o["superseded"]:
                progress.say(f"{o['run_id']}: the folder held a run of other parameters; moved to {o['superseded']}")
            if o["status"] != "ok":
                progress.say(f"{o['run_id']} failed: {o['failure']} (log: {o['log']})")
            progress.done(o)
            write_responses(responses_table(table, outcomes, out), out)

        write_responses(responses_table(table, outcomes, out), out)
        if todo and options.scheduler:
            _run_dask(todo, options.scheduler, finished, progress)
        elif todo:
            _run_threads(todo, slots, finished)
    responses = responses_table(table, outcomes, out)
    failed = {o["run_id"]: o["failure"] for o in outcomes.values() if o["status"] != "ok"}
    return DesignResult(responses, failed, len(todo), len(specs) - len(todo))


def _run_threads(specs: list[RunSpec], workers: int, finished: Callable[[dict[str, Any]], None]) -> None:
    """Each row in a thread that waits for its process; ``workers`` at a time."""
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(run_row, s) for s in specs]
        try:
            for fut in as_completed(futures):
                finished(fut.result())
        except BaseException:  # Ctrl-C or a bug: stop what runs, start nothing new
            for f in futures:
                f.cancel()
            kill_running()
            raise


def _run_dask(specs: list[RunSpec], address: str, finished: Callable[[dict[str, Any]], None],
              progress: Progress) -> None:
    """The same rows as Dask tasks on an existing scheduler (its worker threads set the ETA)."""
    from distributed import Client, as_completed as dask_completed

    with Client(address, set_as_default=False) as client:
        progress.slots = max(1, sum(client.nthreads().values()))
        tag = f"{os.getpid()}-{time.time_ns()}"  # task keys unique per driver call
        futures = {client.submit(run_row, s, pure=False, key=f"quinoa-run-{s.run_id}-{tag}"): s for s in specs}
        try:
            # This client's loop: with set_as_default=False there is no default client to find
            # (the command line has none; a test that holds one hid it).
            for fut in dask_completed(list(futures), loop=client.loop):
                spec = futures[fut]
                try:
                    outcome = fut.result()
                except Exception as exc:  # worker lost, cancelled: the row failed, the others go on
                    outcome = _outcome(spec, status="failed", failure=f"dask: {type(exc).__name__}: {exc}")
                finished(outcome)
        except BaseException:  # Ctrl-C: start nothing new (runs already going hold their folder locks)
            client.cancel(list(futures))
            raise


def summary(result: DesignResult, label: str) -> str:
    """One paragraph: how many ran, were done, failed, and which."""
    n = len(result.responses)
    text = (f"{label}: {n} rows, {n - len(result.failed)} ok ({result.skipped} were done before, "
            f"{result.ran} run now), {len(result.failed)} failed")
    if result.failed:
        text += ": " + "; ".join(f"{rid} ({why})" for rid, why in result.failed.items())
    return text


def main(config: RunDesignConfig) -> int:
    """``python -m analysis run``: run the design and print the summary; 1 if any row failed, 130 on Ctrl-C."""
    try:
        result = run_design(config.design, config.out, config.run)
    except KeyboardInterrupt:
        print("interrupted: the runs in flight were killed; run the same command again to resume", file=sys.stderr)
        return 130
    print(summary(result, str(config.out)))
    print(f"responses: {config.out / RESPONSES}")
    return 1 if result.failed else 0
