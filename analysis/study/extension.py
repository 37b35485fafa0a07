"""Inputs of the extended model, derived from the measurements through the virtual bench tests.

``python -m analysis model-error derive [--spheres N] [--results DIR] [--measured M.csv]
[--profile NAME] [--workers K]`` runs the bench tests of ``yade_scripts/bench_tests.py``
on a grain of N member spheres at two or three input levels of each coefficient,
fits the coefficient the model shows when measured the lab's way against its input
(a straight line), and inverts it at the measured value: the input that makes the
model's bench test give what the lab measured.  Writes
``DIR/model_error/extension.json`` (``settings``, ``factors``, ``source``,
``derived_profile``, ``derivation``), the file that ``model-error run extended`` reads.
The measured repose angle is not used: it stays the held-out datum on which the gain
is judged.

Per coefficient (the reasons are in ``yade_scripts/BENCH_TESTS.md``):

* rolling friction, quinoa-PLA: the inclined-plane rolling test on PLA (grain on its
  rim, random spin), inverted at the measured value;
* rolling friction, quinoa-quinoa: the same flat-surface relation, inverted at the
  measured value -- the glued-grain plate of the model is a layer of pockets that no
  rolling coefficient frees a grain from, so it cannot be inverted; the rolling arm is
  the member radius in both pairs (``quinoa.Model``), so the rim's share transfers;
* restitution: the drop test on the *direct* collisions only, as the paper analysed
  its films ("the grains that experienced a direct collision were analysed"): quinoa-PLA
  inverted at the measured value; on the glued-grain plate the model has almost no direct
  collision, so quinoa-quinoa keeps the measured value (flagged ``inverted: false``);
* static friction: the measured values as they are -- the sliding test on PLA returns
  its input, and glued-plate sliding is pocket geometry (no inversion possible);
* Poisson's ratios: Table 2's middle levels (not measured).

A relation with fewer than two levels holding enough onsets (rolling: 2, direct drops:
3) is not inverted: the input keeps its measured value and the derivation says why.
Each inverted input carries ``input_se`` (the mean standard error of the bench means
over the slope: the spread that seed noise alone puts on it) and ``extrapolated``
(outside the levels run).  An input outside the extension's bounds (restitution
0.01-0.99, rolling friction 0-1, inside what ``params.py`` allows) is clamped and
flagged ``clamped``.

Bench runs are files ``DIR/model_error/derive/n<N>/<name>.json`` (bench_tests.py's JSON)
beside the ``inputs.json`` they were run with; a finished file whose inputs match is
reused, so a killed derivation resumes, and a changed input runs again.
"""
from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from analysis import contract
from analysis.errors import InputError
from analysis.fileio import atomic_write
from analysis.measured import load_measured, lookup
from analysis.paths import YADE_PYTHON, YADE_SCRIPTS
from analysis.study import driver
from analysis.study.config import BenchConfig, DeriveConfig
from analysis.study.model_error import measured_factors


BENCH_SCRIPT = YADE_SCRIPTS / "bench_tests.py"
# The extension's bounds for inverted inputs (inside params.py's (0, 1] and [0, inf)).
BOUNDS = {"restitution": (0.01, 0.99), "rolling": (0.0, 1.0)}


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
    kind: str          # key of BOUNDS
    statistic: str     # key of bench_tests.py's JSON: "model", or "model_direct_only" (drops)
    min_n: int         # onsets a level needs to count
    note: str


# The drop relations are run from the measured restitution (the committed doe_tables/measured.csv) up.
_MEASURED = contract.measured_coefficients()
INVERSIONS = (
    Inversion("mu_r_qp", "rolling", "qp", "rolling_friction", "quinoa-PLA", (0.03, 0.10, 0.19), "rolling",
              "model", 2, "inclined-plane rolling on PLA, grain on its rim, random spin"),
    Inversion("mu_r_qq", "rolling", "qp", "rolling_friction", "quinoa-quinoa", (0.03, 0.10, 0.19), "rolling",
              "model", 2,
              "the flat-surface rolling relation (as on PLA) inverted at the quinoa-quinoa measurement: "
              "the model's glued-grain plate is a layer of pockets that no rolling coefficient frees a grain from"),
    Inversion("restitution_qp", "drop", "qp", "restitution", "quinoa-PLA", (_MEASURED["restitution_qp"], 0.65), "restitution",
              "model_direct_only", 3, "drop on PLA, e = sqrt(h/H), direct collisions only (the paper's protocol)"),
    Inversion("restitution_qq", "drop", "qq", "restitution", "quinoa-quinoa", (_MEASURED["restitution_qq"], 0.65), "restitution",
              "model_direct_only", 3,
              "drop on a glued-grain plate, e = sqrt(h/H), direct collisions only (the paper's protocol)"),
)
REPEATS = {"rolling": 4, "drop": 10}

# The paper's bench tests: (test, pair) -> measured.csv (quantity, pair), and the statistic
# that measures them the lab's way.
BENCH = {("sliding", "qp"): ("static_friction", "quinoa-PLA"), ("sliding", "qq"): ("static_friction", "quinoa-quinoa"),
         ("rolling", "qp"): ("rolling_friction", "quinoa-PLA"), ("rolling", "qq"): ("rolling_friction", "quinoa-quinoa"),
         ("drop", "qp"): ("restitution", "quinoa-PLA"), ("drop", "qq"): ("restitution", "quinoa-quinoa")}
LAB_STATISTIC = {"sliding": "model", "rolling": "model", "drop": "model_direct_only"}
INPUT_OF = {"sliding": "mu_s", "rolling": "mu_r", "drop": "restitution"}
CHECK_REPEATS = {"sliding": 5, "rolling": 8, "drop": 10}


def varied(inv: Inversion) -> str:
    """The input the bench runs of an inversion vary (rolling: the tested pair's own)."""
    return inv.input_name if inv.test == "drop" else f"mu_r_{inv.pair}"


def jobs(inversions: tuple[Inversion, ...] = INVERSIONS) -> list[Job]:
    """The bench runs the inversions need, each once (both rolling inputs share one relation)."""
    out: dict[str, Job] = {}
    for inv in inversions:
        for v in inv.levels:
            name = f"{inv.test}_{inv.pair}_{varied(inv)}_{v:g}"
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

    Raises
    ------
    InputError
        Fewer than two distinct levels, or a line flat within round-off.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(np.unique(x)) < 2:
        raise InputError("a bench relation needs at least two distinct input levels")
    b, a = np.polyfit(x, y, 1)
    if abs(b) < 1e-9:  # flat within round-off
        raise InputError("the bench coefficient does not change with its input: it cannot be inverted")
    return {"intercept": float(a), "slope": float(b), "input": float((target - a) / b)}


def write_inputs(folder: Path, inputs: dict[str, float], profile: str) -> Path:
    """``folder/inputs.json`` (the eight coefficients and the profile), atomically; its path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "inputs.json"
    text = json.dumps(dict(inputs, profile=profile), indent=1, sort_keys=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        atomic_write(path, text)
    return path


def _matches(path: Path, job: Job, spheres: int, profile: str, inputs: dict[str, float]) -> bool:
    """A finished bench file made with this job's test, pair and repeats and the parameters it asks for.

    The parameters are compared by the one "same run?" check (:func:`analysis.contract.same_run`)
    with what ``bench_tests.py`` resolves from the job's command line: the inputs, the
    profile, the grain's member spheres and the varied input.
    """
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return False
    raw: dict[str, Any] = dict(inputs, profile=profile, grain_spheres=spheres)
    if job.input_name:
        raw[job.input_name] = job.value
    try:
        resolved = contract.resolve(raw)
    except contract.ParamError:
        return False  # the bench run itself will say why
    return (d.get("test") == job.test and d.get("pair") == job.pair and d.get("repeats") == job.repeats
            and contract.same_run(d.get("params"), resolved))


def run_job(job: Job, inputs_file: Path, spheres: int, profile: str, inputs: dict[str, float]) -> Path:
    """Run one bench test beside ``inputs_file`` unless its finished file is there.

    Parameters
    ----------
    job
        The test, pair, repeats and the input it sets last (if any).
    inputs_file
        ``inputs.json`` written by :func:`write_inputs`; the result goes beside it.
    spheres, profile
        Member spheres of the grain, profile of the run.
    inputs
        The coefficients in ``inputs_file`` (to recognise a finished file).

    Returns
    -------
    Path
        ``<name>.json``: bench_tests.py's JSON line, written atomically.

    Raises
    ------
    RuntimeError
        The bench run failed; its exit status and the end of its stderr are in the message.
    """
    out = inputs_file.parent / f"{job.name}.json"
    if out.exists() and _matches(out, job, spheres, profile, inputs):
        return out
    cmd = [str(YADE_PYTHON), str(BENCH_SCRIPT), job.test, "--pair", job.pair, "--repeats", str(job.repeats),
           "--params", str(inputs_file), "--profile", profile, "--set", f"grain_spheres={spheres}"]
    if job.input_name:
        cmd += ["--set", f"{job.input_name}={job.value}"]
    cp = driver.run_script(cmd, threads=1)
    lines = [s for s in cp.stdout.splitlines() if s.startswith("{")]
    if cp.returncode != 0 or not lines:
        raise RuntimeError(f"bench run {job.name} failed (exit {cp.returncode}): {cp.stderr[-1500:]}")
    atomic_write(out, lines[-1] + "\n")
    return out


def invert(inv: Inversion, results: dict[str, dict], todo: list[Job], target: float) -> dict[str, Any]:
    """One input from its bench relation, or its measured value when the relation is too thin.

    Parameters
    ----------
    inv
        The inversion.
    results
        bench_tests.py's JSON by job name.
    todo
        The jobs run.
    target
        The measured coefficient.

    Returns
    -------
    dict
        The derivation record: ``points`` (level, mean, sd, n of the statistic),
        ``levels_without_enough_onsets``, and either ``inverted: true`` with the line,
        ``input_raw``, ``input_se``, ``extrapolated``, ``clamped``, or ``inverted: false``
        with ``reason``; ``input_used`` in both cases.
    """
    mine = [j for j in todo if j.test == inv.test and j.pair == inv.pair and j.input_name == varied(inv)
            and j.value in inv.levels]
    stats = [(j.value, results[j.name][inv.statistic]) for j in mine]
    pts = [(x, m) for x, m in stats if m["mean"] is not None and m["n"] >= inv.min_n]
    rec: dict[str, Any] = {"input": inv.input_name, "bench": inv.note, "statistic": inv.statistic,
                           "measured": target,
                           "points": [{"input": x, "model_mean": m["mean"], "model_sd": m["sd"], "n": m["n"]}
                                      for x, m in stats],
                           "levels_without_enough_onsets": [x for x, m in stats if (x, m) not in pts]}
    if len(pts) < 2:
        return rec | {"inverted": False, "input_used": target,
                      "reason": f"only {len(pts)} of {len(stats)} levels had {inv.min_n} or more onsets "
                                f"({inv.statistic}): the measured value is used"}
    fit = fit_inverse(np.array([p[0] for p in pts]), np.array([p[1]["mean"] for p in pts]), target)
    se_means = [m["sd"] / math.sqrt(m["n"]) for _, m in pts if m["sd"] is not None]
    lo, hi = BOUNDS[inv.kind]
    used = float(min(max(fit["input"], lo), hi))
    return rec | {"inverted": True, "intercept": fit["intercept"], "slope": fit["slope"],
                  "input_raw": fit["input"], "input_used": used, "clamped": used != fit["input"],
                  "input_se": float(np.mean(se_means) / abs(fit["slope"])) if se_means else None,
                  "extrapolated": not min(p[0] for p in pts) <= fit["input"] <= max(p[0] for p in pts)}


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
        ``settings``, ``factors``, ``source``, ``derived_profile`` and ``derivation`` (one
        record per input of :data:`INVERSIONS`, see :func:`invert`).
    """
    inputs_file = write_inputs(results / "model_error" / "derive" / f"n{spheres}", base_factors, profile)
    todo = jobs()
    files = driver.map_runs(lambda j: run_job(j, inputs_file, spheres, profile, base_factors), todo, workers)
    out = {j.name: json.loads(f.read_text(encoding="utf-8")) for j, f in zip(todo, files)}
    measured = load_measured(measured_csv)
    factors = dict(base_factors)
    derivation = []
    for inv in INVERSIONS:
        rec = invert(inv, out, todo, lookup(measured, inv.quantity, inv.measured_pair))
        factors[inv.input_name] = rec["input_used"]
        derivation.append(rec)
    source = (f"{spheres}-sphere rim; rolling friction and restitution from the virtual bench tests "
              f"({profile} profile) inverted at the measured values where the model shows the lab's motion, "
              "static friction as measured, Poisson's ratios at Table 2's middle (python -m analysis "
              "model-error derive)")
    return {"settings": {"grain_spheres": spheres}, "factors": factors, "source": source,
            "derived_profile": profile, "derivation": derivation}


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
        (``variants``), the input, the model's mean, sd and n measured the lab's way
        (drops: direct collisions only, as the paper), the all-bounce mean of drops, and
        the error against the lab's value.
    """
    measured = load_measured(measured_csv)
    todo = []
    for name, (spheres, inputs) in variants.items():
        inputs_file = write_inputs(results / "model_error" / "bench" / name, inputs, profile)
        for test, pair in BENCH:
            todo.append((Job(f"{test}_{pair}", test, pair, None, math.nan, CHECK_REPEATS[test]),
                         inputs_file, inputs, spheres, name))
    files = driver.map_runs(lambda t: run_job(t[0], t[1], t[3], profile, t[2]), todo, workers)
    rows = []
    for test, pair in BENCH:
        quantity, mpair = BENCH[(test, pair)]
        row: dict[str, Any] = {"test": test, "pair": pair, "lab": lookup(measured, quantity, mpair), "variants": {}}
        for (job, _, inputs, spheres, name), f in zip(todo, files):
            if (job.test, job.pair) != (test, pair):
                continue
            d = json.loads(f.read_text(encoding="utf-8"))
            m = d[LAB_STATISTIC[test]]
            row["variants"][name] = {"spheres": spheres, "input": inputs[f"{INPUT_OF[test]}_{pair}"],
                                     "mean": m["mean"], "sd": m["sd"], "n": m["n"],
                                     "all_bounces_mean": d["model"]["mean"] if test == "drop" else None,
                                     "error": None if m["mean"] is None else m["mean"] - row["lab"]}
        rows.append(row)
    return {"profile": profile, "variants": list(variants), "rows": rows}


def bench_markdown(check: dict[str, Any]) -> str:
    """The bench check as a Markdown table (``model_error/bench.md``).

    Parameters
    ----------
    check
        The output of :func:`bench_check`.

    Returns
    -------
    str
        A lead-in sentence and one row per test and pair.
    """
    names = check["variants"]
    head = "| test | pair | lab | " + " | ".join(
        f"{n}: input | {n}: model, lab's way (sd, n) | {n}: error" for n in names) + " |"
    lines = [f"Virtual bench tests on each variant's grain and inputs, measured the lab's way "
             f"(`python -m analysis model-error bench`, {check['profile']} profile; files under "
             f"`model_error/bench/`; drops: direct collisions only, as the paper analysed them, with the "
             f"all-bounce mean in brackets). Lab: the paper's measurement; error = model minus lab.", "", head,
             "|" + "---|" * (3 + 3 * len(names))]
    for r in check["rows"]:
        cells = [r["test"], r["pair"], f"{r['lab']:.3f}"]
        for n in names:
            v = r["variants"][n]
            extra = "" if v["all_bounces_mean"] is None else f" [all {v['all_bounces_mean']:.3f}]"
            if v["mean"] is None:
                none = "no direct collision" if r["test"] == "drop" else "no onset of this motion"
                cells += [f"{v['input']:.3f}", none + extra, "-"]
            else:
                sd = "-" if v["sd"] is None else f"{v['sd']:.3f}"  # one onset: no spread
                cells += [f"{v['input']:.3f}", f"{v['mean']:.3f} ({sd}, {v['n']}){extra}", f"{v['error']:+.3f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def check_main(config: BenchConfig) -> int:
    """``model-error bench``: the bench tests of the measured and the extended model, ``bench.md``.

    The measured variant's eight inputs are :func:`analysis.study.model_error.measured_factors`
    of ``config.measured``; the extended one's are ``model_error/extension.json``, if there.

    Returns
    -------
    int
        Exit status 0.
    """
    path = config.results / "model_error" / "extension.json"
    variants: dict[str, tuple[int, dict[str, float]]] = {"measured": (6, measured_factors(config.measured))}
    if path.exists():
        ext = json.loads(path.read_text(encoding="utf-8"))
        variants["extended"] = (int(ext["settings"].get("grain_spheres", 6)), dict(ext["factors"]))
        if ext.get("derived_profile", config.profile) != config.profile:
            print(f"note: the extension was derived at the {ext['derived_profile']} profile, "
                  f"this check runs at {config.profile}", file=sys.stderr)
    else:
        print(f"note: {path} does not exist; only the measured variant is checked", file=sys.stderr)
    check = bench_check(config.results, config.measured, config.profile, config.workers, variants)
    folder = config.results / "model_error"
    text = bench_markdown(check)
    atomic_write(folder / "bench.json", json.dumps(check, indent=1) + "\n")
    atomic_write(folder / "bench.md", text)
    print(text)
    return 0


def main(config: DeriveConfig) -> int:
    """``model-error derive``: write ``model_error/extension.json``.

    The eight inputs before inversion are :func:`analysis.study.model_error.measured_factors`
    of ``config.measured``.

    Returns
    -------
    int
        Exit status 0.
    """
    ext = derive(config.results, config.measured, config.spheres, config.profile, config.workers,
                 measured_factors(config.measured))
    path = config.results / "model_error" / "extension.json"
    atomic_write(path, json.dumps(ext, indent=1) + "\n")
    for d in ext["derivation"]:
        if d["inverted"]:
            flag = " (clamped)" if d["clamped"] else " (extrapolated)" if d["extrapolated"] else ""
            se = "" if d["input_se"] is None else f" ± {d['input_se']:.3f}"
            print(f"{d['input']:15s} measured {d['measured']:.3f} -> input {d['input_used']:.4f}{se}{flag}; "
                  f"bench line {d['intercept']:.3f} + {d['slope']:.3f} x")
        else:
            print(f"{d['input']:15s} measured {d['measured']:.3f} kept: {d['reason']}")
    print(f"wrote {path}", file=sys.stderr)
    return 0
