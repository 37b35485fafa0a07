"""A stand-in for the per-run command in tests: THE SIMULATOR IS REPLACED HERE.

This is not a DEM simulation. It has the CLI and the output contract of
``yade_scripts/repose.py`` (same validation through ``params.resolve``, same exit
statuses, ``params.json``, ``result.json`` with every contract key and the parameter
echo, ``heap.csv``, ``heap.vtk``, ``trace.csv``, ``yade.log``, a checkpoint while it
runs), but its repose angle is a known function of the parameters plus seeded noise,
so that tests of the driver and of the study chain know the right answer::

    python tests/fake_repose.py PARAMS.json OUTDIR

Planted model, in coded units x = (X - centre)/half-range of ``doe_tables/factors.csv``:
``angle = 30 + 5 x_E + 4 x_G - 2.5 x_D + 1.0 x_E x_G + e`` degrees, e ~ N(0, 0.2^2) drawn
from the run's seed. Significant: E (mu_s_qq, +), G (mu_r_qq, +), D (restitution_qp, -).

Environment (optional; tests set them):

``FAKE_REPOSE_LOG``
    File to which each invocation appends ``<run folder name> <event> omp=<OMP_NUM_THREADS> ppid=<parent pid>``;
    events:
    ``start`` (a new run), ``resume`` (from its checkpoint), ``skip`` (already complete).
``FAKE_REPOSE_SLEEP``
    Seconds to spend "simulating", after the checkpoint is written (kill tests).
``FAKE_REPOSE_FAIL``
    ``name=mode,...`` for run folders named ``name``: ``blowup`` (status failed,
    ``blow_up_nonfinite_energy``, exit 3), ``crash`` (a traceback, exit 1), ``abort``
    (SIGABRT, like a C++ error in YADE), ``hang`` (sleeps until killed).
"""
from __future__ import annotations

import csv
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from analysis.contract import params as P
from analysis.layout import CHECKPOINT, PARAMS_JSON, RESULT_JSON
from analysis.paths import FACTORS_CSV

NOISE_SD = 0.2  # deg
PLANTED = {"intercept": 30.0, "E": 5.0, "G": 4.0, "D": -2.5, "E:G": 1.0}


def coding() -> dict[str, tuple[str, float, float]]:
    """Symbol -> (parameter, centre, half-range) from ``doe_tables/factors.csv``."""
    with open(FACTORS_CSV, newline="") as fh:
        return {r["symbol"]: (r["name"], (float(r["low"]) + float(r["high"])) / 2,
                              (float(r["high"]) - float(r["low"])) / 2) for r in csv.DictReader(fh)}


def planted_angle(p: dict[str, float]) -> float:
    """The noise-free angle [deg] at parameters ``p`` (keyed by parameter name)."""
    x = {s: (p[name] - c) / h for s, (name, c, h) in coding().items()}
    return (PLANTED["intercept"] + PLANTED["E"] * x["E"] + PLANTED["G"] * x["G"] + PLANTED["D"] * x["D"]
            + PLANTED["E:G"] * x["E"] * x["G"])


def _write_json(path: Path, obj: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(obj, indent=2) + "\n")
    os.replace(tmp, path)


def _event(outdir: Path, what: str) -> None:
    log = os.environ.get("FAKE_REPOSE_LOG")
    if log:
        with open(log, "a") as fh:
            fh.write(f"{outdir.name} {what} omp={os.environ.get('OMP_NUM_THREADS')} ppid={os.getppid()}\n")


def _failure_mode(outdir: Path) -> str | None:
    for item in os.environ.get("FAKE_REPOSE_FAIL", "").split(","):
        name, _, mode = item.partition("=")
        if name.strip() == outdir.name:
            return mode.strip()
    return None


def heap(angle: float, p: dict, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, dict]:
    """Grain centres on a cone of ``angle`` (Eq. 1 heap), their tops, and the surface profile."""
    radius = p["chassis_diameter"] / 2
    height = radius * math.tan(math.radians(angle))
    n = 300
    r = radius * np.sqrt(rng.random(n))
    th = 2 * math.pi * rng.random(n)
    top = height * (1 - r / radius)
    pos = np.column_stack([r * np.cos(th), r * np.sin(th), np.maximum(top - p["grain_thickness"] / 2, 0)])
    rc = np.arange(0.5, 20.5) / 20 * radius
    profile = {"r_mm": (rc * 1e3).round(4).tolist(), "h_mm": (height * (1 - rc / radius) * 1e3).round(4).tolist()}
    return pos, top, profile


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: fake_repose.py PARAMS.json OUTDIR", file=sys.stderr)
        return 2
    src, outdir = Path(argv[0]), Path(argv[1])
    try:
        p = P.resolve(json.loads(src.read_text()))
    except (OSError, json.JSONDecodeError, P.ParamError) as exc:
        print(f"error: {src}: {exc}", file=sys.stderr)
        return 2
    outdir.mkdir(parents=True, exist_ok=True)
    result_path, ckpt, echo = outdir / RESULT_JSON, outdir / CHECKPOINT, outdir / PARAMS_JSON
    if result_path.exists():
        old = json.loads(result_path.read_text())
        if old.get("params") == p and old.get("status") == "ok":
            _event(outdir, "skip")
            print(f"{outdir}: already complete")
            return 0
        if old.get("params") != p:
            print(f"error: {outdir} holds a finished run with other parameters; refusing", file=sys.stderr)
            return 4
        result_path.unlink()
    if ckpt.exists() and echo.exists() and json.loads(echo.read_text())["params"] != p:
        print(f"error: {outdir} holds a checkpoint of other parameters", file=sys.stderr)
        return 4
    resumed = ckpt.exists()
    _event(outdir, "resume" if resumed else "start")
    _write_json(echo, {"params": p, "units": {k: P.UNITS[k] for k in p}})
    if not resumed:
        _write_json(ckpt, {"fake_checkpoint_of": p})
    with open(outdir / "yade.log", "a") as log:
        log.write(("resumed from checkpoint" if resumed else "new run (fake_repose: not a simulation)") + "\n")
    mode = _failure_mode(outdir)
    if mode == "crash":
        raise RuntimeError("planted crash of fake_repose")
    if mode == "abort":
        os.abort()
    if mode == "hang":
        time.sleep(3600)
    time.sleep(float(os.environ.get("FAKE_REPOSE_SLEEP", "0")))

    rng = np.random.default_rng(p["seed"])
    angle = planted_angle(p) + NOISE_SD * rng.standard_normal()
    pos, top, profile = heap(angle, p, rng)
    lines = ["grain,x_m,y_m,z_m,qw,qx,qy,qz,top_z_m"]
    lines += [f"{i},{x:.7e},{y:.7e},{z:.7e},1,0,0,0,{t:.7e}" for i, ((x, y, z), t) in enumerate(zip(pos, top))]
    (outdir / "heap.csv").write_text("\n".join(lines) + "\n")
    (outdir / "heap.vtk").write_text("# vtk DataFile Version 3.0\nfake heap\nASCII\nDATASET POLYDATA\n"
                                     "POINTS 0 double\n")
    (outdir / "trace.csv").write_text("t_s,step,wall_s,generated,alive,in_funnel,removed,ke_norm\n")
    failed = mode == "blowup"
    result = {
        "status": "failed" if failed else "ok",
        "stop_reason": "blow_up_nonfinite_energy" if failed else "rest",
        "profile": p["profile"],
        "angle_height_deg": None if failed else angle,
        "angle_profile_deg": None if failed else angle,
        "heap_height_mm": None if failed else p["chassis_diameter"] / 2 * math.tan(math.radians(angle)) * 1e3,
        "grains_generated": p["n_grains"],
        "grains_on_chassis": len(pos),
        "grains_removed": p["n_grains"] - len(pos),
        "simulated_time_s": 1.0,
        "steps": 1000,
        "time_step_s": 1e-3,
        "wall_time_s": 0.01 + float(os.environ.get("FAKE_REPOSE_SLEEP", "0")),
        "cpu_time_s": 0.01,
        "rolling_fix_cpu_s": 0.0,
        "peak_memory_mb": 1.0,
        "seed": p["seed"],
        "yade_version": "fake_repose (not a simulation)",
        "surface_profile": profile,
        "params": p,
    }
    _write_json(result_path, result)
    ckpt.unlink()
    return 3 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
