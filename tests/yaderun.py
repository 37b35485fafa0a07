"""Helpers for tests that run real YADE scripts (Debian's python3, module form)."""
from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import Callable

from analysis import contract
from analysis.paths import YADE_PYTHON, YADE_SCRIPTS

MIDDLE = contract.middle_levels()  # Table 2's middle levels (doe_tables/factors.csv)

# bench_tests.py's default inputs: the paper's measured coefficients (doe_tables/measured.csv),
# Poisson's ratios at Table 2's middle levels.
MEASURED_INPUTS: dict[str, float] = {"poisson_quinoa": MIDDLE["poisson_quinoa"], "poisson_pla": MIDDLE["poisson_pla"],
                                     **contract.measured_coefficients()}


def run_script(name: str, *args: str, timeout: float = 900) -> subprocess.CompletedProcess:
    """Run ``yade_scripts/NAME`` with Debian's python3 (no yade network listeners)."""
    return subprocess.run([str(YADE_PYTHON), str(YADE_SCRIPTS / name), *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def check(name: str, *args: str, profile: str = "paper", rolling_model: int | None = None,
          fix_period: int | None = None) -> dict:
    """Run a contact check at ``profile``'s moduli and time step; its JSON line.

    ``rolling_model`` / ``fix_period``: another rolling model or pass period than the study's
    (``None``: the study's; the spring models 0 and 1 run with a pass every step unless told).
    """
    model = [] if rolling_model is None else ["--rolling-model", str(rolling_model)]
    period = [] if fix_period is None else ["--fix-period", str(fix_period)]
    cp = run_script("contact_checks.py", "--profile", profile, *model, *period, name, *args, timeout=300)
    assert cp.returncode == 0, cp.stderr[-2000:]
    return json.loads(cp.stdout.strip().splitlines()[-1])


def bench_runner(folder: Path) -> Callable[..., dict]:
    """Run ``bench_tests.py ARGS --profile tiny`` once per distinct call (cached); overrides of
    :data:`MEASURED_INPUTS` as keywords.  Returns the run's JSON line."""
    cache: dict = {}

    def run(*args: str, **over: float) -> dict:
        key = (args, tuple(sorted(over.items())))
        if key not in cache:
            extra: list[str] = []
            if over:
                path = folder / f"p{len(cache)}.json"
                path.write_text(json.dumps({**MEASURED_INPUTS, **over}))
                extra = ["--params", str(path)]
            cp = run_script("bench_tests.py", *args, *extra, "--profile", "tiny", timeout=600)
            assert cp.returncode == 0, cp.stderr[-3000:]
            cache[key] = json.loads(cp.stdout.strip().splitlines()[-1])
        return cache[key]

    return run


def write_params(path: Path, **over) -> Path:
    path.write_text(json.dumps({**MIDDLE, **over}))
    return path


def listening_sockets(pid: int) -> list[str]:
    """TCP/UDP sockets in LISTEN state (or bound UDP) owned by process ``pid``, as 'addr:port'."""
    import os

    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    found = []
    for table, listen_state in (("tcp", "0A"), ("tcp6", "0A"), ("udp", "07"), ("udp6", "07")):
        try:
            rows = Path(f"/proc/net/{table}").read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            f = row.split()
            if f[3] == listen_state and f[9] in inodes:
                found.append(f"{table} {f[1]}")
    return found
