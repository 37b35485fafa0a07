"""Stage the small files of every finished run under a results folder for a commit, and every
in-flight run's compact state.

    .venv/bin/python tools/add_finished_runs.py results/calibrated_point [--dry-run]

A run is finished when its folder holds ``result.json`` with status ``ok``. Of such a
folder it stages the files a finished run commits (:data:`analysis.layout.RUN_FILES`), never a checkpoint
and never a file over :data:`MAX_BYTES` (the project's results rules: docs/development.md,
"Results hygiene"). Any other file in a finished folder is named and left unstaged.

A run is in flight when its folder holds ``state.npz`` (the compact state,
``yade_scripts/compact.py``) and no ok ``result.json``: of it the compact state and the small
files beside it (:data:`IN_FLIGHT_FILES`) are staged, so that a new machine continues the run
from what git holds; never its checkpoint. A finished run whose ``state.npz`` is still
tracked gets that file's removal staged (``git rm --cached``; ``repose.py`` deletes it when the
run ends ok). Superseded folders and failed runs without a compact state are left alone.
Nothing is committed: ``git commit`` is yours, with the regenerated tables beside it.

It prints the largest in-flight compact state's size, and warns (staging it all the
same) of one over :data:`STATE_MAX_BYTES`.

Exit status: 0 staged (or nothing to stage); 1 a file over the limit (nothing staged);
2 bad input.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from analysis.layout import (COMPACT_STATE, DRIVER_LOG, INPUT_JSON, PARAMS_JSON, RESULT_JSON, RUN_FILES, SUPERSEDED,
                             TRACE_CSV, YADE_LOG)

# Of an in-flight run: its compact state and the small files beside it (logs, echoes).
IN_FLIGHT_FILES = (COMPACT_STATE, TRACE_CSV, YADE_LOG, DRIVER_LOG, INPUT_JSON, PARAMS_JSON)
# Sizes in decimal megabytes (1 MB = 10**6 bytes), as the limits are written in the rules.
MB = 1_000_000
MAX_BYTES = 5 * MB
# A committed compact state's limit (issue 32; docs/speed.md): over it, a warning, but it is
# staged all the same -- it is what lets the run continue on another machine.
STATE_MAX_BYTES = 2 * MB


def _ok(result: Path) -> bool:
    try:
        return json.loads(result.read_text(encoding="utf-8")).get("status") == "ok"
    except (OSError, ValueError, AttributeError):
        return False  # missing, half-written or foreign: not a finished run


def finished_runs(results: Path) -> list[Path]:
    """Run folders under ``results`` whose ``result.json`` says status ok, sorted; superseded ones left out."""
    return [path.parent for path in sorted(results.rglob(RESULT_JSON))
            if SUPERSEDED not in path.relative_to(results).parts and _ok(path)]


def in_flight_runs(results: Path) -> list[Path]:
    """Run folders under ``results`` with a compact state and no ok ``result.json``, sorted; superseded left out."""
    return [path.parent for path in sorted(results.rglob(COMPACT_STATE))
            if SUPERSEDED not in path.relative_to(results).parts and not _ok(path.parent / RESULT_JSON)]


def in_flight_plan(runs: list[Path]) -> tuple[list[Path], list[Path]]:
    """``(to_stage, too_big)``: the compact states and small files of the in-flight run folders ``runs``."""
    stage, big = [], []
    for folder in runs:
        for f in (folder / n for n in IN_FLIGHT_FILES):
            if f.is_file():
                (big if f.stat().st_size > MAX_BYTES else stage).append(f)
    return stage, big


def tracked_states_of_finished(results: Path, finished: list[Path]) -> list[Path]:
    """The ``state.npz`` files git still tracks in the finished run folders ``finished``."""
    cp = subprocess.run(["git", "-C", str(results), "ls-files", "-z", "--", "."], capture_output=True, text=True)
    if cp.returncode != 0:
        return []
    done = {f.resolve() for f in finished}
    return sorted(results / rel for rel in cp.stdout.split("\0")
                  if rel and Path(rel).name == COMPACT_STATE and (results / rel).parent.resolve() in done)


def plan(runs: list[Path]) -> tuple[list[Path], list[Path], list[Path]]:
    """``(to_stage, too_big, left_out)``: the files of the run folders ``runs``, by what becomes of them."""
    stage, big, other = [], [], []
    for folder in runs:
        for f in sorted(p for p in folder.iterdir() if p.is_file()):
            if f.name not in RUN_FILES:
                other.append(f)  # checkpoints, heap.vtk, temporary files, anything unexpected
            elif f.stat().st_size > MAX_BYTES:
                big.append(f)
            else:
                stage.append(f)
    return stage, big, other


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", type=Path, help="a results folder, e.g. results/calibrated_point")
    ap.add_argument("--dry-run", action="store_true", help="list what would be staged, stage nothing")
    a = ap.parse_args(argv)
    if not a.results.is_dir():
        print(f"error: results: {a.results} is not a folder", file=sys.stderr)
        return 2
    runs = finished_runs(a.results)
    stage, big, other = plan(runs)
    flying = in_flight_runs(a.results)
    fly_stage, fly_big = in_flight_plan(flying)
    drop = tracked_states_of_finished(a.results, runs)
    for f in other:
        print(f"left out (not a run file): {f}")
    if big or fly_big:
        for f in big + fly_big:
            print(f"error: {f} is {f.stat().st_size / MB:.1f} MB, over the {MAX_BYTES // MB} MB limit; "
                  "nothing staged", file=sys.stderr)
        return 1
    states = [f for f in fly_stage if f.name == COMPACT_STATE]
    for f in states:
        if f.stat().st_size > STATE_MAX_BYTES:
            print(f"warning: {f} is {f.stat().st_size / MB:.2f} MB, over the {STATE_MAX_BYTES // MB} MB "
                  "a compact state may take; staged all the same (the run continues from it)", file=sys.stderr)
    largest = max((f.stat().st_size for f in states), default=0)
    verb = "would stage" if a.dry_run else "staged"
    for f in stage:
        print(f"{verb}: {f}")
    for f in fly_stage:
        print(f"{verb} (in flight): {f}")
    for f in drop:
        print(f"{'would remove' if a.dry_run else 'removed'} from the index (run finished): {f}")
    if not a.dry_run:
        untrack = ["rm", "--cached", "-q", "--ignore-unmatch", "--"]
        for cmd, files in ((["add", "--"], stage + fly_stage), (untrack, drop)):
            if not files:
                continue
            cp = subprocess.run(["git", "-C", str(a.results), *cmd, *[str(f.resolve()) for f in files]],
                                capture_output=True, text=True)
            if cp.returncode != 0:
                print(f"error: git {cmd[0]} failed: {cp.stderr.strip()}", file=sys.stderr)
                return 2
    print(f"{len(runs)} finished runs, {len(stage)} files "
          f"{'to stage' if a.dry_run else 'staged'}, {len(other)} left out; {len(flying)} runs in flight, "
          f"{len(fly_stage)} of their files {'to stage' if a.dry_run else 'staged'} (largest compact state "
          f"{largest / MB:.2f} MB); {len(drop)} compact states "
          f"of finished runs {'to remove' if a.dry_run else 'removed'} from the index")
    return 0


if __name__ == "__main__":
    sys.exit(main())
