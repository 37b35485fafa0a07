"""Cost per step of one heap state under collider and funnel-facet variants (real YADE).

Usage::

    .venv/bin/python benchmarks/bench_collider.py [--state-time 0.6] [--steps 400] [--repeats 3]
        [--work DIR] [--checkpoint FILE] [--variants a,b,...] [--json]

Makes (once, in ``--work``) a heap state: a `fast`-profile run at the paper's
calibrated point stopped at ``--state-time`` simulated seconds, and keeps its
checkpoint (or takes ``--checkpoint``, e.g. the full heap of a finished run's last
checkpoint).  Then, for each variant, loads that state, sets the collider and the
funnel's facets, runs 50 steps to settle the collider, and times ``--steps`` steps;
``--repeats`` rounds, the variants interleaved in one process (load from other work
falls on all alike), median reported.  The physics is the same in every variant
(contacts are found exactly whatever the boxes): only the candidate pairs and the
collider's runs differ.

Variants: ``yade_default`` (targetInterv 100, verletDist 0.25 r, the funnel as one band
of long facets: the set-up before the speed work), ``study`` (targetInterv -1,
verletDist 0.1 r, four bands: what ``quinoa.Model`` and ``repose.py`` use), and the
two changes one at a time.  Prints wall and CPU ms per step, steps between
collider runs and candidate interactions (real ones in brackets).
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from analysis import contract
from analysis.paths import REPOSE_SCRIPT, YADE_PYTHON

VARIANTS = {  # name: (targetInterv, verletDist / member radius, funnel bands)
    "yade_default": (100, 0.25, 1),
    "collider_only": (-1, 0.10, 1),
    "bands_only": (100, 0.25, 4),
    "study": (-1, 0.10, 4),
    "adaptive_0.1r": (100, 0.10, 4),
    "adaptive_0.15r": (100, 0.15, 4),
    "verlet_0.05r": (-1, 0.05, 4),
    "verlet_0.2r": (-1, 0.20, 4),
    "verlet_0.3r": (-1, 0.30, 4),
    "verlet_0.5r": (-1, 0.50, 4),
}
PAPER_POINT = contract.PAPER_OPTIMUM

# Runs under YADE's python: argv = checkpoint, steps, repeats, variants as JSON.
# Variants interleave (A B C A B C ...) in one process, so that load from other work on
# the machine falls on all of them alike.
WORKER = r"""
import sys, time, math, json
import quinoa as Q  # yade_scripts/ is on PYTHONPATH (contract.yade_env)
from yade import O
from yade.wrapper import InsertionSortCollider, Facet
import __main__

class NoStages:  # the run's PyRunners call run.*: the physics alone is timed
    def __getattr__(self, name):
        return lambda *a: None

__main__.run = NoStages()
variants = json.loads(sys.argv[4])
steps, repeats = int(sys.argv[2]), int(sys.argv[3])
out = {name: [] for name in variants}
for _ in range(repeats):
    for name, (interv, verlet, bands) in variants.items():
        O.load(sys.argv[1])
        col = [e for e in O.engines if isinstance(e, InsertionSortCollider)][0]
        r = min(b.shape.radius for b in O.bodies if b.shape is not None and hasattr(b.shape, "radius"))
        col.targetInterv, col.verletDist = interv, verlet * r
        funnel = [b for b in O.bodies if isinstance(b.shape, Facet)
                  and min(b.state.pos[2] + v[2] for v in b.shape.vertices) > 1e-6]
        pts = [(math.hypot(b.state.pos[0] + v[0], b.state.pos[1] + v[1]), b.state.pos[2] + v[2])
               for b in funnel for v in b.shape.vertices]
        material = funnel[0].material
        for b in funnel:
            O.bodies.erase(b.id)
        z0, z1 = min(z for _, z in pts), max(z for _, z in pts)
        r0 = min(rr for rr, z in pts if abs(z - z0) < 1e-9)
        r1 = max(rr for rr, z in pts if abs(z - z1) < 1e-9)
        Q.cone_facets(r0, z0, r1, z1, 48, material, bands)
        O.run(50, True)
        n0 = col.numAction
        t, c = time.time(), time.process_time()
        O.run(steps, True)
        wall, cpu = time.time() - t, time.process_time() - c
        out[name].append([wall / steps * 1e3, steps / max(col.numAction - n0, 1),
                          len(O.interactions), O.interactions.countReal(), cpu / steps * 1e3])
print("RESULT " + json.dumps(out), flush=True)
"""


def make_state(work: Path, t_state: float) -> Path:
    """The checkpoint of a fast run stopped at ``t_state`` s (made once)."""
    ckpt = work / "state" / "checkpoint.yade.gz"
    if ckpt.exists():
        return ckpt
    pfile = work / "state.json"
    pfile.write_text(json.dumps(dict(PAPER_POINT, profile="fast", seed=101, max_time_s=t_state,
                                     checkpoint_interval_s=t_state / 2.0)))
    subprocess.run([str(YADE_PYTHON), str(REPOSE_SCRIPT), str(pfile), str(work / "state")],
                   check=False, capture_output=True)
    if not ckpt.exists():
        raise SystemExit(f"no checkpoint made in {work / 'state'} (see its yade.log)")
    return ckpt


def time_variants(ckpt: Path, steps: int, repeats: int,
                  variants: dict[str, tuple[int, float, int]]) -> dict[str, list[list[float]]]:
    """Per variant: [wall ms per step, steps per collider run, candidate pairs, real, CPU ms per step] per repeat."""
    cp = subprocess.run([str(YADE_PYTHON), "-c", WORKER, str(ckpt), str(steps), str(repeats),
                         json.dumps(variants)], capture_output=True, text=True,
                        env=contract.yade_env(threads=1))  # one thread: CPU time = the step's cost
    line = [s for s in cp.stdout.splitlines() if s.startswith("RESULT ")]
    if not line:
        raise SystemExit(f"timing failed: {cp.stderr[-2000:]}")
    return json.loads(line[0][len("RESULT "):])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--state-time", type=float, default=0.9, help="simulated time of the heap state [s]")
    ap.add_argument("--steps", type=int, default=400, help="steps timed per repeat")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "quinoa_bench_collider",
                    help="folder of the heap state (default %(default)s)")
    ap.add_argument("--checkpoint", type=Path, default=None,
                    help="time this repose checkpoint instead of making a state (e.g. a full heap of a finished "
                         "run's folder); --state-time is then ignored")
    ap.add_argument("--variants", default=",".join(VARIANTS),
                    help="comma list of variants to time (default all; yade_default is always included)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    names = ["yade_default"] + [v.strip() for v in a.variants.split(",") if v.strip() and v.strip() != "yade_default"]
    unknown = [v for v in names if v not in VARIANTS]
    if unknown:
        ap.error(f"--variants: unknown {', '.join(unknown)}; allowed: {', '.join(VARIANTS)}")
    variants = {v: VARIANTS[v] for v in names}
    if a.checkpoint is not None:
        if not a.checkpoint.is_file():
            ap.error(f"--checkpoint: {a.checkpoint} is not a file")
        ckpt, state = a.checkpoint, str(a.checkpoint)
    else:
        a.work.mkdir(parents=True, exist_ok=True)
        ckpt, state = make_state(a.work, a.state_time), f"fast profile, paper point, t = {a.state_time} s"
    timed = time_variants(ckpt, a.steps, a.repeats, variants)
    out = {}
    for name, variant in variants.items():
        runs = timed[name]
        out[name] = {"targetInterv": variant[0], "verlet_over_r": variant[1], "funnel_bands": variant[2],
                     "ms_per_step_median": statistics.median(r[0] for r in runs),
                     "ms_per_step_all": [r[0] for r in runs],
                     "cpu_ms_per_step_median": statistics.median(r[4] for r in runs),
                     "steps_per_collider_run": statistics.median(r[1] for r in runs),
                     "interactions": runs[-1][2], "real": runs[-1][3]}
    base = out["yade_default"]["ms_per_step_median"]
    base_cpu = out["yade_default"]["cpu_ms_per_step_median"]
    for v in out.values():
        v["speed_up_vs_yade_default"] = base / v["ms_per_step_median"]
        v["cpu_speed_up_vs_yade_default"] = base_cpu / v["cpu_ms_per_step_median"]
    if a.json:
        print(json.dumps({"state": state, "steps": a.steps, "variants": out}, indent=1))
        return 0
    print(f"heap state: {state}; {a.steps} steps x {a.repeats}")
    for name, v in out.items():
        print(f"{name:14s} {v['ms_per_step_median']:7.2f} ms/step ({v['cpu_ms_per_step_median']:.2f} CPU)  "
              f"x{v['speed_up_vs_yade_default']:.2f} (CPU x{v['cpu_speed_up_vs_yade_default']:.2f})  "
              f"collider every {v['steps_per_collider_run']:.1f} steps  "
              f"{v['interactions']} candidate pairs ({v['real']} real)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
