"""Where one step of a repose run goes: YADE's per-engine timing on a copy of a run resumed from its checkpoint.

Usage (Debian's python3, module form of yade: no network port)::

    OMP_NUM_THREADS=1 /usr/bin/python3 yade_scripts/bench_step_engines.py RUN_FOLDER [--steps 1500]

RUN_FOLDER is a run folder holding ``input.json`` and ``checkpoint.yade.gz`` (a run in
flight or stopped).  The two files are copied to a temporary folder, the copy is resumed
with the run's own engines (the PyRunners of ``repose.py`` included; nothing is written
back to RUN_FOLDER), 50 steps are run to settle the collider, then ``--steps`` steps are
timed.  Prints the copy's progress lines, then one JSON object: simulated time, grains,
interactions (all and real), CPU and wall milliseconds per step, and each engine's share
of the timed wall time.
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import repose as R  # this script's folder, yade_scripts/, is on sys.path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_folder", type=Path)
    ap.add_argument("--steps", type=int, default=1500)
    a = ap.parse_args(argv)
    missing = [n for n in ("input.json", R.CHECKPOINT) if not (a.run_folder / n).is_file()]
    if missing:
        ap.error(f"run_folder {a.run_folder}: no {', '.join(missing)} (a run in flight or stopped holds both)")
    if a.steps < 1:
        ap.error(f"--steps must be at least 1, got {a.steps}")
    import __main__

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for name in ("input.json", R.CHECKPOINT):
            shutil.copy2(a.run_folder / name, out / name)
        p = R.load_params(out / "input.json")
        run = R.Repose(p, out, R.Log(out / "yade.log"))
        __main__.run = run  # the run's PyRunners call run.<stage>() in __main__
        run.resume(out / R.CHECKPOINT)
        O = run.O
        run.t_wall, run.t_cpu = time.time(), time.process_time()
        O.run(50, True)
        for e in O.engines:
            e.execTime = 0
        O.timingEnabled = True
        c0, w0 = time.process_time(), time.time()
        O.run(a.steps, True)
        cpu, wall = time.process_time() - c0, time.time() - w0
        engines = {(e.label or type(e).__name__): e.execTime * 1e-9 for e in O.engines}
        total = sum(engines.values())
        print(json.dumps({
            "run_folder": str(a.run_folder), "simulated_time_s": O.time, "steps": a.steps,
            "grains_generated": run.state["generated"], "bodies": len(O.bodies),
            "interactions": len(O.interactions), "real_interactions": O.interactions.countReal(),
            "cpu_ms_per_step": cpu / a.steps * 1e3, "wall_ms_per_step": wall / a.steps * 1e3,
            "engine_share_of_timed": {k: v / total for k, v in engines.items()},
            "engine_ms_per_step": {k: v / a.steps * 1e3 for k, v in engines.items()}}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
