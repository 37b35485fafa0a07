"""Time one repose run (real YADE) and print its figures; project a full run from a shortened one.

Usage::

    .venv/bin/python benchmarks/bench_repose.py --profile paper --span 0.4 --out results/benchmark/paper_short

``--span S`` stops the run after S seconds of simulated time (``max_time_s``); the
run then ends with ``stop_reason = max_time`` and the figures are those of the
span.  For a shortened run the script projects the wall time of a full run:

* full simulated time T = n_grains / generation_rate + T_after, with T_after the
  time from the last grain generated to rest (``--after``, default 1.0 s: the
  fall from the funnel top, about 0.15 s, plus settling; the `tiny` runs came to
  rest 0.2-0.4 s after the last grain);
* cost per grain-step k (wall seconds per step per grain alive), measured over
  the last half of the span from ``trace.csv``;
* low: the grains alive stay at the span's final count; high: they keep growing
  at the span's last net rate until generation ends.  Projected wall time =
  k * sum over the remaining steps of the grains alive, plus the span's wall time.

Prints one JSON object (``--json``) or a table.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from analysis import contract
from analysis.paths import REPOSE_SCRIPT, YADE_PYTHON

MIDDLE = contract.middle_levels()  # Table 2's middle levels


def parse_set(items: list[str]) -> dict:
    """``key=value`` overrides; values parsed as JSON numbers where possible."""
    out = {}
    for item in items:
        key, _, value = item.partition("=")
        try:
            out[key] = json.loads(value)
        except json.JSONDecodeError:
            out[key] = value
    return out


def read_trace(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def project(res: dict, trace: list[dict], after: float) -> dict:
    """Projected wall time of the full run from a shortened one (see module docstring)."""
    p = res["params"]
    dt = res["time_step_s"]
    t_full = p["n_grains"] / p["generation_rate"] + after
    steps_full = t_full / dt
    tail = trace[len(trace) // 2:]
    if len(tail) < 2:
        return {}
    grain_steps = sum(0.5 * (a["alive"] + b["alive"]) * (b["step"] - a["step"]) for a, b in zip(tail, tail[1:]))
    k = (tail[-1]["wall_s"] - tail[0]["wall_s"]) / grain_steps
    growth = (tail[-1]["alive"] - tail[0]["alive"]) / (tail[-1]["t_s"] - tail[0]["t_s"])
    t0, n0 = res["simulated_time_s"], tail[-1]["alive"]
    t_gen_end = p["n_grains"] / p["generation_rate"]
    remaining = max(t_full - t0, 0.0)
    low = k * n0 * remaining / dt
    # high: linear growth until generation ends, constant after.
    t_grow = max(min(t_gen_end, t_full) - t0, 0.0)
    n_end = n0 + growth * t_grow
    high = k * (0.5 * (n0 + n_end) * t_grow + n_end * (remaining - t_grow)) / dt
    return {"full_simulated_time_s": t_full, "full_steps": steps_full,
            "cost_per_grain_step_us": k * 1e6, "alive_end_of_span": n0,
            "alive_growth_per_s": growth,
            "projected_wall_h_low": (res["wall_time_s"] + low) / 3600.0,
            "projected_wall_h_high": (res["wall_time_s"] + high) / 3600.0}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--profile", default="paper")
    ap.add_argument("--span", type=float, default=None, help="simulated seconds to run (shortened run)")
    ap.add_argument("--after", type=float, default=1.0, help="assumed time from last grain to rest [s]")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a parameter (repeatable); factors default to Table 2's middle levels")
    ap.add_argument("--out", type=Path, required=True, help="run folder")
    ap.add_argument("--timing", action="store_true", help="per-engine times (O.timingEnabled)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    params = dict(MIDDLE, profile=a.profile, **parse_set(a.set))
    if a.span is not None:
        params["max_time_s"] = a.span
    a.out.mkdir(parents=True, exist_ok=True)
    pfile = a.out.parent / f"{a.out.name}.params.json"
    pfile.write_text(json.dumps(params, indent=1))
    t = time.time()
    env = dict(os.environ, OMP_NUM_THREADS="1", QUINOA_TIMING="1" if a.timing else "0")
    cp = subprocess.run([str(YADE_PYTHON), str(REPOSE_SCRIPT), str(pfile), str(a.out)],
                        capture_output=True, text=True, env=env)
    wall_total = time.time() - t
    if not (a.out / "result.json").exists():
        print(cp.stderr[-2000:], file=sys.stderr)
        return 1
    res = json.loads((a.out / "result.json").read_text())
    fig = {k: res[k] for k in ("profile", "status", "stop_reason", "wall_time_s", "simulated_time_s", "steps",
                               "time_step_s", "grains_generated", "grains_on_chassis", "grains_removed",
                               "peak_memory_mb", "angle_height_deg", "angle_profile_deg")}
    fig["steps_per_s"] = res["steps"] / res["wall_time_s"]
    fig["process_wall_s"] = wall_total
    if "engine_times_s" in res:
        fig["engine_share_pct"] = {k: 100.0 * v / res["wall_time_s"] for k, v in res["engine_times_s"].items()}
    if res["stop_reason"] == "max_time":
        fig["projection"] = project(res, read_trace(a.out / "trace.csv"), a.after)
    if a.json:
        print(json.dumps(fig, indent=1))
    else:
        for k, v in fig.items():
            if isinstance(v, dict):
                for kk, vv in v.items():
                    print(f"  {kk:28s} {vv:.4g}")
            else:
                print(f"{k:30s} {v:.6g}" if isinstance(v, float) else f"{k:30s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
