"""The `fast` profile against the `paper` profile: medians of finished runs and their ratio.

Usage::

    .venv/bin/python benchmarks/bench_profiles.py --fast DIR [DIR ...] --paper RUN_DIR [--json]
    .venv/bin/python benchmarks/bench_profiles.py --run 3 --paper-span 0.3 --out results/benchmark

Tabulates every finished run (``result.json`` with status ok) found under the
``--fast`` folders and the ``--paper`` run folder: wall time [s], steps per second,
simulated time [s], grains fed and on the chassis, peak memory [MB] and the angle
(Eq. 1) [deg], as medians per profile and as the paper/fast ratio.  Runs are compared
only at the same parameter point (the factors A-H); the script refuses a mix.

A ``--paper`` run that has not finished (a full run goes on for hours through its
checkpoints) is projected: its wall-clock cost relative to the fast runs over the
latest simulated span both covered (from its ``yade.log``), applied to what the fast
runs needed from there to rest.  The grains' history is the same physics in both, so
the fast runs are the template of the remaining work; the projection says so.

``--run K`` makes the runs first, in this session: K `fast` runs (seeds 1..K) through
the study driver in ``OUT/fast`` and a `paper` run shortened to ``--paper-span``
simulated seconds in ``OUT/paper`` (then projected as above).
"""
from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

from analysis import contract
from analysis.paths import REPOSE_SCRIPT, YADE_PYTHON

FACTOR_KEYS = contract.FACTOR_NAMES
# The paper's calibrated point (Table 2 middle levels elsewhere): where results/paper_full runs.
PAPER_POINT = contract.PAPER_OPTIMUM
LOG_LINE = re.compile(r"t = (?P<t>[0-9.]+) s\s+step (?P<step>\d+)\s+wall (?P<wall>[0-9.]+) s")
FIGURES = ("wall_time_s", "steps_per_s", "simulated_time_s", "grains_generated", "grains_on_chassis",
           "peak_memory_mb", "angle_height_deg")


def finished_runs(folder: Path) -> list[dict[str, Any]]:
    """Every ``result.json`` with status ok at or below ``folder`` (superseded runs skipped)."""
    found = [folder / "result.json"] if (folder / "result.json").exists() else []
    found += sorted(p for p in folder.rglob("*/result.json") if "_superseded" not in p.parts)
    out = []
    for path in found:
        res = json.loads(path.read_text())
        if res.get("status") == "ok":
            res["folder"] = str(path.parent)
            res["steps_per_s"] = res["steps"] / res["wall_time_s"]
            out.append(res)
    return out


def log_progress(folder: Path) -> list[tuple[float, float]]:
    """(simulated time [s], wall time [s]) from the progress lines of a run's ``yade.log``."""
    path = folder / "yade.log"
    if not path.exists():
        return []
    rows = [(float(m["t"]), float(m["wall"])) for m in map(LOG_LINE.search, path.read_text().splitlines()) if m]
    # a resumed run logs again from its checkpoint: keep the last entry per simulated time
    return sorted({t: w for t, w in rows}.items())


def trace_wall(res: dict[str, Any]) -> list[tuple[float, float]]:
    """(simulated time, wall time) of a finished run from its ``trace.csv``."""
    lines = (Path(res["folder"]) / "trace.csv").read_text().splitlines()
    head = lines[0].split(",")
    i, j = head.index("t_s"), head.index("wall_s")
    return [(float(r.split(",")[i]), float(r.split(",")[j])) for r in lines[1:]]


def _wall_at(track: list[tuple[float, float]], t: float) -> float:
    """Wall time at simulated time ``t`` by linear interpolation of a track."""
    for (t0, w0), (t1, w1) in zip(track, track[1:]):
        if t0 <= t <= t1:
            return w0 + (w1 - w0) * (t - t0) / (t1 - t0) if t1 > t0 else w0
    raise ValueError(f"simulated time {t} s is outside the track")


def project_paper(paper: list[tuple[float, float]], fast: list[dict[str, Any]]) -> dict[str, Any]:
    """Projected wall time of an unfinished paper run (see the module docstring)."""
    t_end = paper[-1][0]
    t_start = paper[len(paper) * 2 // 3][0] if len(paper) >= 3 else paper[0][0]
    if t_end <= t_start:
        raise ValueError("the paper run has too short a log to project from")
    estimates, ratios = [], []
    for res in fast:
        track = trace_wall(res)
        if track[-1][0] < t_end:
            continue
        ratio = (_wall_at(paper, t_end) - _wall_at(paper, t_start)) / (_wall_at(track, t_end) - _wall_at(track, t_start))
        remaining = res["wall_time_s"] - _wall_at(track, t_end)
        ratios.append(ratio)
        estimates.append(paper[-1][1] + ratio * remaining)
    if not estimates:
        raise ValueError("no fast run reaches the simulated time of the paper run's log")
    return {"projected": True, "simulated_time_done_s": t_end, "wall_time_done_s": paper[-1][1],
            "cost_ratio_over_span": statistics.median(ratios), "span_s": [t_start, t_end],
            "wall_time_s": statistics.median(estimates), "wall_time_range_s": [min(estimates), max(estimates)]}


def same_point(runs: list[dict[str, Any]]) -> dict[str, float]:
    """The runs' common factors A-H; ``ValueError`` when they differ."""
    points = {tuple(r["params"][k] for k in FACTOR_KEYS) for r in runs}
    if len(points) != 1:
        raise ValueError(f"the runs are at {len(points)} parameter points; compare runs at one point")
    return dict(zip(FACTOR_KEYS, points.pop()))


def compare(fast: list[dict[str, Any]], paper_folder: Path) -> dict[str, Any]:
    """Medians per profile and the paper/fast ratios."""
    if not fast:
        raise ValueError("no finished fast runs")
    point = same_point(fast)
    out: dict[str, Any] = {"point": point, "fast": {"n": len(fast)}, "paper": {}}
    for key in FIGURES:
        vals = [r[key] for r in fast]
        out["fast"][key] = statistics.median(vals)
        out["fast"][key + "_range"] = [min(vals), max(vals)]
    done = finished_runs(paper_folder)
    if done:
        if same_point(done) != point:
            raise ValueError("the paper run is at another parameter point than the fast runs")
        out["paper"] = {key: statistics.median([r[key] for r in done]) for key in FIGURES}
        out["paper"]["n"] = len(done)
    else:
        echo = json.loads((paper_folder / "params.json").read_text())["params"]
        if {k: echo[k] for k in FACTOR_KEYS} != point:
            raise ValueError("the paper run is at another parameter point than the fast runs")
        out["paper"] = project_paper(log_progress(paper_folder), fast)
    out["ratio_paper_over_fast"] = {"wall_time": out["paper"]["wall_time_s"] / out["fast"]["wall_time_s"]}
    if "steps_per_s" in out["paper"]:
        out["ratio_paper_over_fast"]["steps_per_s"] = out["paper"]["steps_per_s"] / out["fast"]["steps_per_s"]
    return out


def run_both(k: int, span: float, out: Path) -> tuple[list[Path], Path]:
    """K fast runs (driver) and one shortened paper run at the paper point, in this session."""
    from analysis.study import driver
    from analysis.stats import designs
    
    factors = contract.factors()
    table = designs.verification(factors, {"E": 0.26, "F": 0.38, "G": 0.08}, n_repeats=k, base_seed=1)
    (out / "fast").mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "fast" / "design.csv", index=False)
    driver.run_design(out / "fast" / "design.csv", out / "fast", driver.RunOptions(profile="fast", workers=1))
    pfile = out / "paper.input.json"
    pfile.write_text(json.dumps(dict(PAPER_POINT, profile="paper", seed=1, max_time_s=span)))
    subprocess.run([str(YADE_PYTHON), str(REPOSE_SCRIPT), str(pfile), str(out / "paper")], check=False,
                   capture_output=True)
    return [out / "fast"], out / "paper"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--fast", type=Path, nargs="+", help="folders holding finished fast runs")
    ap.add_argument("--paper", type=Path, help="the paper run's folder (finished or in progress)")
    ap.add_argument("--run", type=int, metavar="K", help="make K fast runs and a shortened paper run first")
    ap.add_argument("--paper-span", type=float, default=0.3, help="simulated seconds of the paper run with --run")
    ap.add_argument("--out", type=Path, help="folder of the runs made with --run")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    if a.run:
        if a.out is None:
            ap.error("--run needs --out")
        a.fast, a.paper = run_both(a.run, a.paper_span, a.out)
    if not a.fast or a.paper is None:
        ap.error("give --fast and --paper, or --run K --out DIR")
    try:
        fast = [r for folder in a.fast for r in finished_runs(folder) if r["profile"] == "fast"]
        result = compare(fast, a.paper)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if a.json:
        print(json.dumps(result, indent=1))
        return 0
    print(f"point: {result['point']}")
    print(f"{'figure':22s} {'fast (median)':>16s} {'paper':>16s}")
    for key in FIGURES:
        pv = result["paper"].get(key)
        print(f"{key:22s} {result['fast'][key]:16.4g} {pv if pv is None else format(pv, '16.4g')}")
    if result["paper"].get("projected"):
        print(f"paper wall time projected from {result['paper']['simulated_time_done_s']:.2f} s simulated "
              f"(cost ratio {result['paper']['cost_ratio_over_span']:.2f} over "
              f"{result['paper']['span_s'][0]:.2f}-{result['paper']['span_s'][1]:.2f} s)")
    for key, v in result["ratio_paper_over_fast"].items():
        print(f"ratio paper/fast {key}: {v:.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
