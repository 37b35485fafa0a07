"""Stage the small files of every finished run under a results folder for a commit.

    .venv/bin/python tools/add_finished_runs.py results/calibrated_point [--dry-run]

A run is finished when its folder holds ``result.json`` with status ``ok``. Of such a
folder it stages the files a finished run commits (:data:`RUN_FILES`), never a checkpoint
and never a file over :data:`MAX_BYTES` (the project's results rules: docs/development.md,
"Results hygiene"). Superseded folders and unfinished runs are left alone. Any other file
in a finished folder is named and left unstaged. Nothing is committed: ``git commit`` is
yours, with the regenerated tables beside it.

Exit status: 0 staged (or nothing to stage); 1 a file over the limit (nothing staged);
2 bad input.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from analysis.study.driver import SUPERSEDED

RUN_FILES = ("result.json", "heap.csv", "trace.csv", "yade.log", "driver.log", "input.json", "params.json")
MAX_BYTES = 5 * 1024 * 1024


def finished_runs(results: Path) -> list[Path]:
    """Run folders under ``results`` whose ``result.json`` says status ok, sorted; superseded ones left out."""
    out = []
    for path in sorted(results.rglob("result.json")):
        if SUPERSEDED in path.relative_to(results).parts:
            continue
        try:
            ok = json.loads(path.read_text(encoding="utf-8")).get("status") == "ok"
        except (OSError, ValueError, AttributeError):
            ok = False  # a half-written or foreign file: not a finished run
        if ok:
            out.append(path.parent)
    return out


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
    for f in other:
        print(f"left out (not a run file): {f}")
    if big:
        for f in big:
            print(f"error: {f} is {f.stat().st_size / 2**20:.1f} MB, over the {MAX_BYTES // 2**20} MB limit; "
                  "nothing staged", file=sys.stderr)
        return 1
    for f in stage:
        print(f"{'would stage' if a.dry_run else 'staged'}: {f}")
    if stage and not a.dry_run:
        cp = subprocess.run(["git", "-C", str(a.results), "add", "--", *[str(f.resolve()) for f in stage]],
                            capture_output=True, text=True)
        if cp.returncode != 0:
            print(f"error: git add failed: {cp.stderr.strip()}", file=sys.stderr)
            return 2
    print(f"{len(runs)} finished runs, {len(stage)} files "
          f"{'to stage' if a.dry_run else 'staged'}, {len(other)} left out")
    return 0


if __name__ == "__main__":
    sys.exit(main())
