"""Inputs of the extended model, derived from the measurements through the virtual bench tests.

``python -m analysis model-error derive [--spheres N] [--results DIR] [--measured M.csv]
[--profile NAME] [--workers K]`` runs the bench tests of ``yade_scripts/bench_tests.py``
on a grain of N member spheres at two or three input levels of each coefficient,
fits the coefficient the model shows when measured the lab's way against its input
(a straight line), and inverts it at the measured value: the input that makes the
model's bench test give what the lab measured.  Writes
``DIR/model_error/extension.json`` (``settings``, ``factors``, ``source``,
``derivation``), the file that ``model-error run extended`` reads.  The measured
repose angle is not used: it stays the held-out datum on which the gain is judged.

Per coefficient (the reasons are in ``yade_scripts/BENCH_TESTS.md``):

* rolling friction, quinoa-PLA: the inclined-plane rolling test on PLA (grain on its
  rim, random spin), inverted at the measured 0.124;
* rolling friction, quinoa-quinoa: the same flat-surface relation, inverted at the
  measured 0.141 -- the glued-grain plate of the model is a layer of pockets that no
  rolling coefficient frees a grain from, so it cannot be inverted; the rolling arm is
  the member radius in both pairs (``quinoa.Model``), so the rim's share transfers;
* restitution, both pairs: the drop test, e = sqrt(h/H) over random orientations,
  inverted at the measured 0.455 and 0.347;
* static friction: the measured values as they are -- the sliding test on PLA returns
  its input, and glued-plate sliding is pocket geometry (no inversion possible);
* Poisson's ratios: Table 2's middle levels (not measured).

Bench runs are files ``DIR/model_error/derive/n<N>/<name>.json`` (bench_tests.py's JSON);
a finished file whose inputs match is reused, so a killed derivation resumes.  An
inverted input outside what ``params.py`` allows is clamped to the nearest allowed
value and flagged ``clamped``.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from analysis.errors import InputError
from analysis.measured import load_measured, lookup
from analysis.paths import YADE_PYTHON, YADE_SCRIPTS

BENCH_SCRIPT = YADE_SCRIPTS / "bench_tests.py"
# Allowed input ranges of yade_scripts/params.py for the inverted coefficients.
ALLOWED = {"restitution": (0.01, 0.99), "rolling": (0.0, 1.0)}


@dataclass(frozen=True)
class Job:
    """One bench test at one input level."""

    name: str
    test: str          # sliding | rolling | drop
    pair: str          # qq | qp
    input_name: str | None  # the params.py key that is varied (None: the inputs as given)
    value: float
    repeats: int


@dataclass(frozen=True)
class Inversion:
    """Which bench relation sets which input, at which measured value."""

    input_name: str
    test: str
    pair: str
    quantity: str      # measured.csv quantity
    measured_pair: str  # measured.csv pair
    levels: tuple[float, ...]
    kind: str          # key of ALLOWED
    note: str


INVERSIONS = (
    Inversion("mu_r_qp", "rolling", "qp", "rolling_friction", "quinoa-PLA", (0.03, 0.10, 0.19), "rolling",
              "inclined-plane rolling on PLA, grain on its rim, random spin"),
    Inversion("mu_r_qq", "rolling", "qp", "rolling_friction", "quinoa-quinoa", (0.03, 0.10, 0.19), "rolling",
              "the flat-surface rolling relation (as on PLA) inverted at the quinoa-quinoa measurement: "
              "the model's glued-grain plate is a layer of pockets that no rolling coefficient frees a grain from"),
    Inversion("restitution_qp", "drop", "qp", "restitution", "quinoa-PLA", (0.455, 0.65), "restitution",
              "drop on PLA, e = sqrt(h/H), random orientations"),
    Inversion("restitution_qq", "drop", "qq", "restitution", "quinoa-quinoa", (0.347, 0.65), "restitution",
              "drop on a glued-grain plate, e = sqrt(h/H), random orientations"),
)
REPEATS = {"rolling": 4, "drop": 10}


def varied(inv: Inversion) -> str:
    """The input the bench runs of an inversion vary (rolling: the tested pair's own)."""
    return inv.input_name if inv.test == "drop" else f"mu_r_{inv.pair}"


def jobs(inversions: tuple[Inversion, ...] = INVERSIONS) -> list[Job]:
    """The bench runs the inversions need (shared relations are run once)."""
    out: dict[str, Job] = {}
    for inv in inversions:
        for v in inv.levels:
            name = f"{inv.test}_{inv.pair}_{varied(inv)}_{v:.3f}"
            out.setdefault(name, Job(name, inv.test, inv.pair, varied(inv), v, REPEATS[inv.test]))
    return list(out.values())


def fit_inverse(x: np.ndarray, y: np.ndarray, target: float) -> dict[str, float]:
    """Straight line y = a + b x through the bench points, solved for y = target.

    Parameters
    ----------
    x, y
        Input levels and the model's mean coefficient at each (at least two distinct x).
    target
        The measured coefficient.

    Returns
    -------
    dict
        ``intercept``, ``slope`` and ``input`` (the x at which the line gives ``target``).
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(np.unique(x)) < 2:
        raise InputError("a bench relation needs at least two distinct input levels")
    b, a = np.polyfit(x, y, 1)
    if abs(b) < 1e-9:  # flat within round-off
        raise InputError("the bench coefficient does not change with its input: it cannot be inverted")
    return {"intercept": float(a), "slope": float(b), "input": float((target - a) / b)}


def _job_file(folder: Path, job: Job) -> Path:
    return folder / f"{job.name}.json"


def _matches(path: Path, job: Job, spheres: int, profile: str, inputs: dict[str, float] | None = None) -> bool:
    """A finished bench file made with this job's inputs (and every one of ``inputs``)."""
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return False
    p = d.get("params", {})
    wanted = dict(inputs or {})
    if job.input_name:
        wanted[job.input_name] = job.value
    return (d.get("test") == job.test and d.get("pair") == job.pair and d.get("repeats") == job.repeats
            and p.get("grain_spheres") == spheres and p.get("profile") == profile
            and all(abs(float(p.get(k, float("nan"))) - float(v)) < 1e-12 for k, v in wanted.items()))


def run_job(job: Job, folder: Path, inputs: dict[str, float], spheres: int, profile: str) -> Path:
    """Run one bench test unless its finished file exists; written atomically.

    ``inputs`` (the eight coefficients) go to ``folder/inputs.json``; the job's own
    input, if any, is set last.
    """
    out = _job_file(folder, job)
    if out.exists() and _matches(out, job, spheres, profile, inputs):
        return out
    inputs_file = folder / "inputs.json"
    text = json.dumps(dict(inputs, profile=profile), indent=1, sort_keys=True)
    if not inputs_file.exists() or inputs_file.read_text(encoding="utf-8") != text:
        inputs_file.write_text(text, encoding="utf-8")
    cmd = [str(YADE_PYTHON), str(BENCH_SCRIPT), job.test, "--pair", job.pair, "--repeats", str(job.repeats),
           "--params", str(inputs_file), "--profile", profile, "--set", f"grain_spheres={spheres}"]
    if job.input_name:
        cmd += ["--set", f"{job.input_name}={job.value}"]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cp = subprocess.run(cmd, capture_output=True, text=True, env=env)
    lines = [s for s in cp.stdout.splitlines() if s.startswith("{")]
    if cp.returncode != 0 or not lines:
        raise RuntimeError(f"bench run {job.name} failed (exit {cp.returncode}): {cp.stderr[-1500:]}")
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(lines[-1] + "\n", encoding="utf-8")
    os.replace(tmp, out)
    return out


def derive(results: Path, measured_csv: Path, spheres: int, profile: str, workers: int,
           base_factors: dict[str, float]) -> dict[str, Any]:
    """Run (or reuse) the bench tests, invert them, and return the extension object.

    Parameters
    ----------
    results
        The study folder; bench files go to ``results/model_error/derive/n<spheres>/``.
    measured_csv
        Measured data (``doe_tables/measured.csv`` format).
    spheres
        Member spheres of the extended grain (``grain_spheres``).
    profile
        Profile of the bench runs (moduli, time step).
    workers
        Bench runs at a time.
    base_factors
        The eight inputs before inversion: measured coefficients, middle Poisson's ratios.

    Returns
    -------
    dict
        ``settings``, ``factors``, ``source`` and ``derivation`` (per inverted input: the
        bench points, the fitted line, the raw and the used input, ``clamped``).
    """
    folder = results / "model_error" / "derive" / f"n{spheres}"
    folder.mkdir(parents=True, exist_ok=True)
    todo = jobs()
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        files = dict(zip([j.name for j in todo],
                         pool.map(lambda j: run_job(j, folder, base_factors, spheres, profile), todo)))
    means = {name: json.loads(f.read_text(encoding="utf-8"))["model"] for name, f in files.items()}
    measured = load_measured(measured_csv)
    factors = dict(base_factors)
    derivation = []
    for inv in INVERSIONS:
        # a level at which no repeat showed the motion (mean None) carries no point
        pts = [(j.value, means[j.name]) for j in todo
               if j.test == inv.test and j.pair == inv.pair and j.value in inv.levels
               and j.input_name == varied(inv) and means[j.name]["mean"] is not None]
        target = lookup(measured, inv.quantity, inv.measured_pair)
        fit = fit_inverse(np.array([p[0] for p in pts]), np.array([p[1]["mean"] for p in pts]), target)
        lo, hi = ALLOWED[inv.kind]
        used = float(min(max(fit["input"], lo), hi))
        factors[inv.input_name] = used
        derivation.append({"input": inv.input_name, "bench": inv.note, "measured": target,
                           "points": [{"input": x, "model_mean": m["mean"], "model_sd": m["sd"], "n": m["n"]}
                                      for x, m in pts],
                           "intercept": fit["intercept"], "slope": fit["slope"],
                           "input_raw": fit["input"], "input_used": used,
                           "clamped": used != fit["input"]})
    source = (f"{spheres}-sphere rim; rolling friction and restitution inverted from the virtual bench tests "
              f"({profile} profile) at the measured values, static friction as measured, Poisson's ratios "
              "at Table 2's middle (python -m analysis model-error derive)")
    return {"settings": {"grain_spheres": spheres}, "factors": factors, "source": source,
            "derivation": derivation}


# The paper's bench tests: (test, pair) -> measured.csv (quantity, pair).
BENCH = {("sliding", "qp"): ("static_friction", "quinoa-PLA"), ("sliding", "qq"): ("static_friction", "quinoa-quinoa"),
         ("rolling", "qp"): ("rolling_friction", "quinoa-PLA"), ("rolling", "qq"): ("rolling_friction", "quinoa-quinoa"),
         ("drop", "qp"): ("restitution", "quinoa-PLA"), ("drop", "qq"): ("restitution", "quinoa-quinoa")}
INPUT_OF = {"sliding": "mu_s", "rolling": "mu_r", "drop": "restitution"}
CHECK_REPEATS = {"sliding": 5, "rolling": 8, "drop": 10}


def bench_check(results: Path, measured_csv: Path, profile: str, workers: int,
                variants: dict[str, tuple[int, dict[str, float]]]) -> dict[str, Any]:
    """Every bench test on every variant's grain and inputs, beside the measurement.

    Parameters
    ----------
    results
        The study folder; runs go to ``results/model_error/bench/<variant>/``.
    measured_csv
        Measured data.
    profile
        Profile of the bench runs.
    workers
        Bench runs at a time.
    variants
        Name -> (member spheres, the eight inputs).

    Returns
    -------
    dict
        ``rows``: per test and pair the lab's value (``lab``) and, per variant
        (``variants``), the input, the model's mean, sd and n measured the lab's way, and
        its error against the lab's value.
    """
    measured = load_measured(measured_csv)
    todo = []
    for name, (spheres, inputs) in variants.items():
        folder = results / "model_error" / "bench" / name
        folder.mkdir(parents=True, exist_ok=True)
        for test, pair in BENCH:
            todo.append((Job(f"{test}_{pair}", test, pair, None, float("nan"), CHECK_REPEATS[test]),
                         folder, inputs, spheres))
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        files = list(pool.map(lambda t: run_job(t[0], t[1], t[2], t[3], profile), todo))
    rows = []
    for test, pair in BENCH:
        quantity, mpair = BENCH[(test, pair)]
        row: dict[str, Any] = {"test": test, "pair": pair, "lab": lookup(measured, quantity, mpair), "variants": {}}
        for (job, _, inputs, spheres), f in zip(todo, files):
            if (job.test, job.pair) != (test, pair):
                continue
            name = f.parent.name
            model = json.loads(f.read_text(encoding="utf-8"))["model"]
            row["variants"][name] = {"spheres": spheres, "input": inputs[f"{INPUT_OF[test]}_{pair}"],
                                     "mean": model["mean"], "sd": model["sd"], "n": model["n"],
                                     "error": None if model["mean"] is None else model["mean"] - row["lab"]}
        rows.append(row)
    return {"profile": profile, "variants": list(variants), "rows": rows}


def bench_markdown(check: dict[str, Any]) -> str:
    """The bench check as a Markdown table (``model_error/bench.md``)."""
    names = check["variants"]
    head = "| test | pair | lab | " + " | ".join(
        f"{n}: input | {n}: model, lab's way (sd, n) | {n}: error" for n in names) + " |"
    lines = [f"Virtual bench tests on each variant's grain and inputs, measured the lab's way "
             f"(`python -m analysis model-error bench`, {check['profile']} profile; files under "
             f"`model_error/bench/`). Lab: the paper's measurement; error = model minus lab.", "", head,
             "|" + "---|" * (3 + 3 * len(names))]
    for r in check["rows"]:
        cells = [r["test"], r["pair"], f"{r['lab']:.3f}"]
        for n in names:
            v = r["variants"][n]
            if v["mean"] is None:
                cells += [f"{v['input']:.3f}", "no onset of this motion", "-"]
            else:
                sd = "-" if v["sd"] is None else f"{v['sd']:.3f}"  # one onset: no spread
                cells += [f"{v['input']:.3f}", f"{v['mean']:.3f} ({sd}, {v['n']})", f"{v['error']:+.3f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _check_workers(workers: int) -> None:
    if workers < 1:
        raise InputError(f"--workers: {workers}; need at least 1")


def check_main(args: argparse.Namespace, base_factors: dict[str, float]) -> int:
    """``model-error bench``: the bench tests before and after the extension, ``model_error/bench.md``."""
    _check_workers(args.workers)
    path = args.results / "model_error" / "extension.json"
    variants: dict[str, tuple[int, dict[str, float]]] = {"measured": (6, base_factors)}
    if path.exists():
        ext = json.loads(path.read_text(encoding="utf-8"))
        variants["extended"] = (int(ext["settings"].get("grain_spheres", 6)), dict(ext["factors"]))
    check = bench_check(args.results, args.measured, args.profile, args.workers, variants)
    folder = args.results / "model_error"
    for name, text in (("bench.json", json.dumps(check, indent=1) + "\n"), ("bench.md", bench_markdown(check))):
        tmp = folder / f"{name}.tmp"
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, folder / name)
    print(bench_markdown(check))
    return 0


def main(args: argparse.Namespace, base_factors: dict[str, float]) -> int:
    """``model-error derive``: write ``model_error/extension.json``."""
    if not 6 <= args.spheres <= 64 or args.spheres % 2:
        raise InputError(f"--spheres: {args.spheres}; allowed: even integers in [6, 64]")
    _check_workers(args.workers)
    ext = derive(args.results, args.measured, args.spheres, args.profile, args.workers, base_factors)
    path = args.results / "model_error" / "extension.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(ext, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, path)
    for d in ext["derivation"]:
        flag = " (clamped)" if d["clamped"] else ""
        print(f"{d['input']:15s} measured {d['measured']:.3f} -> input {d['input_used']:.4f}{flag}; "
              f"bench line {d['intercept']:.3f} + {d['slope']:.3f} x")
    print(f"wrote {path}", file=sys.stderr)
    return 0
