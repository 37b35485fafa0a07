"""Time a settled bed of six-sphere quinoa clumps in YADE and, if installed, in LIGGGHTS.

Usage::

    nice -n 19 .venv/bin/python benchmarks/bench_settled_bed.py --grains 300 --steps 500 --repeats 3
    .venv/bin/python benchmarks/bench_settled_bed.py   # the planned case: 3,000 grains, 2,000 steps

The planned case (docs/speed.md "YADE against LIGGGHTS, per step"): a bed of clumps at
rest in a 50 mm cylinder, E = 20 MPa (quinoa) / 120 MPa (PLA), Hertz-Mindlin with rolling
resistance, dt = 3.93 us (which is 0.20 T_R at 20 MPa), one thread per code.

YADE (``yade_scripts/settled_bed.py``, run in Debian's python3, module form: no network
port) builds the bed with the study's own model: ``quinoa.Model(p)`` with
``p = params.resolve(profile "paper", young_quinoa 20e6, young_pla 120e6, Table-2
middle factors)``, so the collider, contact functors, clump mass fix and the
``PyRunner`` that gives new quinoa-PLA contacts their rolling cap (every
``rolling_fix_period`` steps, right after the interaction loop) are those of a repose run.  Walls: ``quinoa.disc_facet`` (floor) and
``quinoa.cone_facets`` with equal radii (the cylinder, 48 segments, bands of about
2 mm).  Grains are placed with random orientations on a loose square lattice (spacing
just over the grain's bounding diameter), fall and settle with Newton damping 0.4
at ``--settle-dt-factor`` x ``--dt`` (default 2: 0.40 T_R at 20 MPa; only the bed's
state depends on it, the warm-up and timed runs use ``--dt``) until the kinetic energy
per grain is below ``--settle-ke`` x m g L (the study's rest criterion) at two checks
1,000 steps apart, at most ``--settle-max`` simulated seconds; every 5,000 steps, if the energy did not halve and the grains have landed,
all velocities are set to zero (Newton damping acts on forces: grains wobbling on
their rim like Euler's disk, seen in a sparse 300-grain layer, keep their energy).
The clumps' final state is cached (``--cache``) and a later call rebuilds the bed
from it in-process (``O.timingEnabled`` reports zeros on a scene loaded with
``O.load``) and relaxes it for up to 0.05 s.  Then damping 0, dt = ``--dt``,
``--warmup`` steps, and ``--repeats`` timed runs of ``--steps`` steps (wall clock and
process CPU time around ``O.run``); one more run with ``O.timingEnabled`` gives the
per-engine split (not in the medians).

LIGGGHTS (only if an executable is found: ``--liggghts``, default ``liggghts`` on
PATH; Debian's package ``liggghts`` 3.8 -- a benchmark tool, never a project
dependency) gets an input written here: the same six spheres as a
``particletemplate/multisphere`` (``quinoa.grain_template``), ``fix multisphere``,
``pair_style gran model hertz tangential history rolling_friction cdt`` with the same
restitution, friction and rolling coefficients per type pair, the same cylinder as
STL meshes (``fix mesh/surface`` + ``wall/gran``; floor: a square of two triangles),
neighbour skin ``--skin`` x r (default 0.2 r: the pair margin of YADE's verletDist of
0.1 r on each box).  Clumps are inserted with ``insert/pack`` into the cylinder, settle
(no damping; the same settling time step) until the same kinetic-energy criterion
(``compute ke/multisphere``), then the same warm-up and repeats at ``--dt``; wall
steps/s from LIGGGHTS' "Loop time" lines, CPU time from ``/proc/<pid>/task/*/schedstat``
(ns; ``/proc/<pid>/stat`` ticks as a fall-back) read by a ``shell`` command before and
after each timed run.  Serial run (no mpirun), ``OMP_NUM_THREADS=1``.  The workers and
LIGGGHTS run in the work folder (``--workdir``, default a new temp folder), never in
the current directory.

Prints a table (or ``--json``) per code: grains, steps timed, median steps/s, wall per
step, the same on CPU time, and the YADE/LIGGGHTS per-step ratios (> 1: YADE is
slower).  Wall time is what a run costs; on a loaded machine (check ``uptime``)
only the CPU-time figures mean something, and even they are inflated by shared
caches and cores.  Writes
``results/bench_settled_bed/settled_bed_<grains>.json`` (``--out``) with the command
line, the machine (nproc, CPU model, load average before and after) and every repeat.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

from analysis import contract
from analysis.paths import RESULTS, ROOT, YADE_PYTHON, YADE_SCRIPTS

WORKER = YADE_SCRIPTS / "settled_bed.py"  # the YADE side, run in Debian's python3
DEFAULT_OUT = RESULTS / "bench_settled_bed"
DEFAULT_CACHE = Path(tempfile.gettempdir()) / "quinoa-bench-settled-bed"

# The case and its geometry, shared with the YADE side (pure Python there).
BED = contract.yade_module("settled_bed")
Case = BED.Case
study_params, geometry, lattice_points, median = BED.study_params, BED.geometry, BED.lattice_points, BED.median


# --------------------------------------------------------------------------------------
# YADE side (yade_scripts/settled_bed.py under /usr/bin/python3 with yade importable)
# --------------------------------------------------------------------------------------
def yade_template(case: Case, workdir: Path) -> dict[str, Any]:
    """The grain template and mass from ``quinoa.py`` (through Debian's python, which sees yade).

    Returns
    -------
    dict
        ``template`` (list of [[x, y, z], r]) and ``grain_mass`` [kg], or ``error``.
    """
    out = workdir / "template.json"
    cmd = [str(YADE_PYTHON), str(WORKER), "template", "--out", str(out), "--case-json", json.dumps(asdict(case))]
    cp = subprocess.run(cmd, capture_output=True, text=True, env=contract.yade_env(threads=1), cwd=workdir)
    if cp.returncode != 0 or not out.exists():
        return {"error": f"could not read quinoa.grain_template through {YADE_PYTHON}: "
                         f"{(cp.stdout + cp.stderr)[-800:]}"}
    return json.loads(out.read_text())


def run_yade(case: Case, cache: Path | None, timing: bool, workdir: Path) -> dict[str, Any]:
    """Run ``yade_scripts/settled_bed.py yade`` in Debian's python (module form), one thread.

    Parameters
    ----------
    case : Case
        The benchmark case.
    cache : Path or None
        Folder of cached settled beds.
    timing : bool
        Also measure the per-engine split.
    workdir : Path
        Folder for the worker's JSON and log.

    Returns
    -------
    dict
        The worker's figures, or ``{"code": "yade", "error": ...}``.
    """
    if not YADE_PYTHON.exists():
        return {"code": "yade", "error": f"{YADE_PYTHON} not found (Debian's yade is needed)"}
    out = workdir / "yade.json"
    cmd = [str(YADE_PYTHON), str(WORKER), "yade", "--out", str(out), "--case-json", json.dumps(asdict(case))]
    if cache is None:
        cmd.append("--no-cache")
    else:
        cmd += ["--cache", str(cache)]
    if not timing:
        cmd.append("--no-timing")
    env = contract.yade_env(threads=1)
    t = time.perf_counter()
    with open(workdir / "yade.log", "w") as log:
        cp = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=workdir)
    if cp.returncode != 0 or not out.exists():
        tail = (workdir / "yade.log").read_text(errors="replace")[-1500:]
        return {"code": "yade", "error": f"worker exited with {cp.returncode}: {tail}"}
    res = json.loads(out.read_text())
    res["process_wall_s"] = time.perf_counter() - t
    return res


# --------------------------------------------------------------------------------------
# LIGGGHTS side (any python; only the executable is needed)
# --------------------------------------------------------------------------------------
def write_stl(path: Path, name: str, triangles: list[tuple[tuple[float, float, float], ...]]) -> None:
    """Write an ASCII STL of ``triangles`` (three vertices each, metres)."""
    lines = [f"solid {name}"]
    for a, b, c in triangles:
        u = [b[i] - a[i] for i in range(3)]
        v = [c[i] - a[i] for i in range(3)]
        n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
        ln = math.sqrt(sum(x * x for x in n)) or 1.0
        lines.append(f" facet normal {n[0] / ln:.9e} {n[1] / ln:.9e} {n[2] / ln:.9e}")
        lines.append("  outer loop")
        lines += [f"   vertex {x:.9e} {y:.9e} {z:.9e}" for x, y, z in (a, b, c)]
        lines.append("  endloop")
        lines.append(" endfacet")
    lines.append(f"endsolid {name}")
    path.write_text("\n".join(lines) + "\n")


def cylinder_triangles(R: float, H: float, segments: int, rings: int) -> list[tuple[tuple[float, float, float], ...]]:
    """The side of a cylinder as ``quinoa.cone_facets`` builds it (same vertices and order)."""
    tris = []
    th = [2.0 * math.pi * k / segments for k in range(segments + 1)]
    for k in range(rings):
        za, zb = H * k / rings, H * (k + 1) / rings
        for t0, t1 in zip(th[:-1], th[1:]):
            b0, b1 = (R * math.cos(t0), R * math.sin(t0), za), (R * math.cos(t1), R * math.sin(t1), za)
            u0, u1 = (R * math.cos(t0), R * math.sin(t0), zb), (R * math.cos(t1), R * math.sin(t1), zb)
            tris += [(b0, b1, u1), (b0, u1, u0)]
    return tris


def next_prime(n: int) -> int:
    """The smallest prime >= ``n`` (LIGGGHTS wants prime seeds above 10,000)."""
    def prime(k: int) -> bool:
        return k > 1 and all(k % d for d in range(2, math.isqrt(k) + 1))
    while not prime(n):
        n += 1
    return n


def liggghts_input(case: Case, p: dict[str, Any], geo: dict[str, float],
                   template: list[tuple[tuple[float, float, float], float]], grain_mass: float) -> str:
    """The LIGGGHTS input script: build, insert, settle, warm up, then the timed runs.

    Parameters
    ----------
    case : Case
        The benchmark case.
    p : dict
        Resolved study parameters (materials, contact coefficients).
    geo : dict
        :func:`geometry` of the case.
    template : list
        ``quinoa.grain_template``: member centres [m] and radii [m].
    grain_mass : float
        Mass of one grain [kg] (for the kinetic-energy criterion).

    Returns
    -------
    str
        The input script; it prints ``BENCH_TIMED <k>`` before each timed run.
    """
    R, H = geo["R"], geo["wall_height"]
    r = min(m[1] for m in template)
    half = R + 2e-3
    scale = case.grains * grain_mass * 9.81 * p["grain_length"]
    chunk = 1000
    dt_settle = case.dt * case.settle_dt_factor
    max_chunks = max(1, math.ceil(case.settle_max_s / dt_settle / chunk))
    min_chunks = max(1, math.ceil(0.02 / dt_settle / chunk))
    e_qq, e_qp = p["restitution_qq"], p["restitution_qp"]
    f_qq, f_qp = p["mu_s_qq"], p["mu_s_qp"]
    r_qq, r_qp = p["mu_r_qq"], p["mu_r_qp"]
    model = "model hertz tangential history rolling_friction cdt"
    lines = f"""# settled bed of {case.grains} six-sphere quinoa clumps (benchmarks/bench_settled_bed.py)
atom_style sphere
atom_modify map array sort 0 0
boundary f f f
newton off
communicate single vel yes
processors 1 1 1
units si
region domain block {-half:.6e} {half:.6e} {-half:.6e} {half:.6e} -1.0e-3 {H + 1e-3:.6e} units box
create_box 2 domain
neighbor {case.skin * r:.6e} bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype {p['young_quinoa']:.6e} {p['young_pla']:.6e}
fix m2 all property/global poissonsRatio peratomtype {p['poisson_quinoa']} {p['poisson_pla']}
fix m3 all property/global coefficientRestitution peratomtypepair 2 {e_qq} {e_qp} {e_qp} {e_qp}
fix m4 all property/global coefficientFriction peratomtypepair 2 {f_qq} {f_qp} {f_qp} {f_qp}
fix m5 all property/global coefficientRollingFriction peratomtypepair 2 {r_qq} {r_qp} {r_qp} {r_qp}
pair_style gran {model}
pair_coeff * *
timestep {dt_settle:.6e}
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix floor all mesh/surface file floor.stl type 2
fix side all mesh/surface file side.stl type 2
fix walls all wall/gran {model} mesh n_meshes 2 meshes floor side
fix pts1 all particletemplate/multisphere 15485863 atom_type 1 density constant {p['density_quinoa']} nspheres {len(template)} ntry 1000000 spheres file template.txt scale 1.0 type 1
fix pdd1 all particledistribution/discrete 32452843 1 pts1 1.0
region ins cylinder z 0.0 0.0 {geo['ins_radius']:.6e} {geo['ins_bottom']:.6e} {geo['ins_top']:.6e} units box
fix ins all insert/pack seed {next_prime(49979687 + 1000 * case.seed)} distributiontemplate pdd1 maxattempt 500 insert_every once overlapcheck yes all_in yes orientation random vel constant 0. 0. 0. region ins particles_in_region {case.grains} ntry_mc 10000
fix integr all multisphere
compute kems all ke/multisphere
variable ken equal c_kems/{scale:.9e}
thermo_style custom step atoms c_kems v_ken
thermo {chunk}
thermo_modify lost ignore norm no
run 1
print "BENCH_INSERTED $(atoms)"
run {min_chunks * chunk}
variable below equal 0
variable n loop {max_chunks}
label settle
run {chunk}
if "${{ken}} < {case.settle_ke}" then "variable below equal $(v_below+1)" else "variable below equal 0"
if "${{below}} >= 2" then "jump SELF settled"
next n
jump SELF settle
label settled
print "BENCH_SETTLED below=${{below}} ken=${{ken}} step=$(step)"
timestep {case.dt:.6e}
thermo {10 * max(case.steps, case.warmup, 1)}
run {case.warmup}
"""
    for k in range(case.repeats):
        lines += (f'shell sh cpu.sh before {k}\nprint "BENCH_TIMED {k}"\nrun {case.steps}\n'
                  f'shell sh cpu.sh after {k}\n')
    lines += 'print "BENCH_END ken=${ken}"\n'
    return lines


LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs? for (\d+) steps with (\d+) atoms")
SECTION_RE = re.compile(r"^(Pair|Bond|Neigh|Comm|Outpt|Output|Modify|Other|Kspace)\s*(?:time \(%\) =|\|)\s*"
                        r"([0-9.eE+-]+)(?:\s*\(([0-9.eE+-]+)\))?(?:.*\|\s*([0-9.eE+-]+)\s*$)?")


# Appends "<label> <k> <utime+stime ticks> <on-CPU ns>" of the nearest ancestor called
# liggghts to cpu.txt (LIGGGHTS' "Loop time" is wall time; CPU time is robust to other
# jobs on the machine).  The ns are the sum of /proc/<pid>/task/*/schedstat (first
# field): the ticks of /proc/<pid>/stat are 10 ms, too coarse for short runs.
CPU_SH = """p=$$
while [ "$p" -gt 1 ]; do
  if [ "$(cat /proc/$p/comm)" = liggghts ]; then
    ns=$(cat /proc/$p/task/*/schedstat 2>/dev/null | awk '{s += $1} END {if (NR) printf "%.0f", s; else print "nan"}')
    echo "$1 $2 $(awk '{print $14 + $15}' /proc/$p/stat) $ns" >> cpu.txt; exit 0
  fi
  p=$(awk '{print $4}' /proc/$p/stat)
done
echo "$1 $2 nan nan" >> cpu.txt
"""


def read_cpu_ticks(path: Path, repeats: int) -> list[float] | None:
    """CPU seconds of each timed LIGGGHTS run from ``cpu.txt``.

    From the schedstat nanoseconds where every row has them, else from the clock ticks;
    None if unreadable or if a run took no measurable CPU time (a median of zero would
    divide by zero).
    """
    try:
        rows = [ln.split() for ln in path.read_text().splitlines() if ln.strip()]
        tick = os.sysconf("SC_CLK_TCK")
        ns_ok = all(len(r) >= 4 and math.isfinite(float(r[3])) for r in rows)
        col, unit = (3, 1e9) if ns_ok else (2, float(tick))
        val = {(r[0], int(r[1])): float(r[col]) for r in rows}
        out = [(val[("after", k)] - val[("before", k)]) / unit for k in range(repeats)]
    except (OSError, KeyError, ValueError, IndexError):
        return None
    return out if all(math.isfinite(x) and x > 0 for x in out) else None


def parse_liggghts_log(text: str) -> dict[str, Any]:
    """Timed runs and their time split from a LIGGGHTS log.

    Parameters
    ----------
    text : str
        The screen/log output of the input of :func:`liggghts_input`.

    Returns
    -------
    dict
        ``timed``: list of (wall s, steps, atoms) of the runs after each
        ``BENCH_TIMED`` marker; ``split_pct``: the last run's section shares [%];
        ``settled`` line and ``inserted`` atoms.
    """
    timed: list[tuple[float, int, int]] = []
    split: dict[str, float] = {}
    pending = False
    inserted, settled, end = None, None, None
    for line in text.splitlines():
        if line.startswith("BENCH_TIMED"):
            pending = True
            split = {}
        elif line.startswith("BENCH_INSERTED"):
            inserted = int(float(line.split()[1]))
        elif line.startswith("BENCH_SETTLED"):
            settled = line
        elif line.startswith("BENCH_END"):
            end = line
        m = LOOP_RE.search(line)
        if m and pending:
            timed.append((float(m.group(1)), int(m.group(3)), int(m.group(4))))
            pending = False
            continue
        s = SECTION_RE.match(line.strip())
        if s and timed:
            pct = s.group(3) or s.group(5)
            if pct is not None:
                split[s.group(1)] = float(pct)
    return {"timed": timed, "split_pct": split, "inserted_atoms": inserted, "settled_line": settled,
            "end_line": end}


def run_liggghts(case: Case, exe: str | None, workdir: Path) -> dict[str, Any]:
    """Write the input, run LIGGGHTS serially, parse its timing.

    Parameters
    ----------
    case : Case
        The benchmark case.
    exe : str or None
        LIGGGHTS executable (``None``: not installed, skipped).
    workdir : Path
        Folder for the input, meshes, template and log.

    Returns
    -------
    dict
        Figures, or ``{"code": "liggghts", "skipped": reason}`` / ``{"error": ...}``.
    """
    if exe is None:
        return {"code": "liggghts", "skipped": "no LIGGGHTS executable found (e.g. Debian: apt-get install "
                                               "liggghts; a benchmark tool only, never a project dependency)"}
    params = contract.params
    p = params.resolve(study_params(case, params.TABLE2_MIDDLE))
    geo = geometry(case, p)
    tpl = yade_template(case, workdir)
    if "error" in tpl:
        return {"code": "liggghts", "error": tpl["error"]}
    template = [(tuple(c), r) for c, r in tpl["template"]]
    grain_mass = tpl["grain_mass"]
    lw = workdir / "liggghts"
    lw.mkdir(parents=True, exist_ok=True)
    (lw / "template.txt").write_text("\n".join(f"{c[0]:.9e} {c[1]:.9e} {c[2]:.9e} {r:.9e}"
                                               for c, r in template) + "\n")
    R, H = geo["R"], geo["wall_height"]
    s = R + 1e-3
    write_stl(lw / "floor.stl", "floor", [((-s, -s, 0.0), (s, -s, 0.0), (s, s, 0.0)),
                                          ((-s, -s, 0.0), (s, s, 0.0), (-s, s, 0.0))])
    write_stl(lw / "side.stl", "side", cylinder_triangles(R, H, 48, int(geo["rings"])))
    (lw / "in.bench").write_text(liggghts_input(case, p, geo, template, grain_mass))
    (lw / "cpu.sh").write_text(CPU_SH)
    (lw / "cpu.txt").unlink(missing_ok=True)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    t = time.perf_counter()
    # stdbuf: LIGGGHTS' output is block-buffered into a pipe and lost when it aborts on an error.
    pre = ["stdbuf", "-oL", "-eL"] if shutil.which("stdbuf") else []
    cp = subprocess.run([*pre, exe, "-in", "in.bench", "-log", "log.liggghts", "-echo", "none", "-nocite"],
                        cwd=lw, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t
    (lw / "screen.txt").write_text(cp.stdout + cp.stderr)
    if cp.returncode != 0:
        return {"code": "liggghts", "error": f"exit {cp.returncode}: {(cp.stdout + cp.stderr)[-1500:]}"}
    log = parse_liggghts_log(cp.stdout)
    timed = log["timed"]
    if len(timed) != case.repeats:
        return {"code": "liggghts", "error": f"found {len(timed)} timed runs in the log, expected {case.repeats}"}
    walls = [w for w, _, _ in timed]
    cpus = read_cpu_ticks(lw / "cpu.txt", case.repeats)
    atoms = timed[-1][2]
    version = next((ln for ln in cp.stdout.splitlines() if ln.startswith("LIGGGHTS")), "unknown")
    ke_end = float(log["end_line"].split("=")[1]) if log["end_line"] else None
    settled = log["settled_line"] or ""
    m = re.search(r"below=(\d+) ken=([0-9.eE+-]+)", settled)
    return {
        "code": "liggghts", "version": version.strip(), "executable": exe,
        "grains": atoms // len(template), "spheres": atoms, "dt_s": case.dt, "steps": case.steps,
        "repeats": case.repeats, "wall_s": walls, "steps_per_s": [case.steps / w for w in walls],
        "median_steps_per_s": case.steps / median(walls), "wall_per_step_ms": 1e3 * median(walls) / case.steps,
        "cpu_s": cpus, "median_cpu_steps_per_s": case.steps / median(cpus) if cpus else None,
        "cpu_per_step_ms": 1e3 * median(cpus) / case.steps if cpus else None,
        "split_pct": log["split_pct"], "inserted_atoms": log["inserted_atoms"],
        "settle": {"settled": bool(m and int(m.group(1)) >= 2), "ke_norm": float(m.group(2)) if m else None,
                   "line": settled},
        "ke_norm_end": ke_end, "skin_m": case.skin * min(r for _, r in template),
        "process_wall_s": wall, "workdir": str(lw),
    }


# --------------------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------------------
def machine() -> dict[str, Any]:
    """nproc, CPU model, load average, host and OS of this machine."""
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    nproc = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"nproc": nproc, "cpu_count": os.cpu_count(), "cpu_model": cpu, "host": platform.node(),
            "os": platform.platform(), "load_average": list(os.getloadavg()), "nice": os.nice(0)}


def git_commit() -> str | None:
    """HEAD of the repository, or None."""
    try:
        return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def table(report: dict[str, Any]) -> str:
    """The human-readable summary of a report."""
    rows = [f"{'code':10s} {'grains':>7s} {'steps':>6s} {'median steps/s':>15s} {'ms/step':>9s} "
            f"{'CPU steps/s':>12s} {'CPU ms/step':>12s}  notes"]
    for res in report["codes"]:
        if "median_steps_per_s" in res:
            note = "" if res.get("settle", {}).get("settled", True) else "NOT settled; "
            share = res.get("engine_share_pct") or res.get("split_pct") or {}
            top = ", ".join(f"{k} {v:.0f} %" for k, v in share.items() if not k.startswith("(") and v >= 1.0)
            cps = res.get("median_cpu_steps_per_s")
            cpu = f"{cps:12.1f} {res['cpu_per_step_ms']:12.3f}" if cps else f"{'-':>12s} {'-':>12s}"
            rows.append(f"{res['code']:10s} {res['grains']:7d} {res['steps']:6d} {res['median_steps_per_s']:15.1f} "
                        f"{res['wall_per_step_ms']:9.3f} {cpu}  {note}{top}")
        else:
            rows.append(f"{res['code']:10s} {'-':>7s} {'-':>6s} {'-':>15s} {'-':>9s} {'-':>12s} {'-':>12s}  "
                        f"{res.get('skipped') or res.get('error')}")
    if report.get("ratio_yade_over_liggghts_per_step") is not None:
        rows.append(f"YADE/LIGGGHTS wall per step: {report['ratio_yade_over_liggghts_per_step']:.2f}")
    if report.get("ratio_yade_over_liggghts_cpu_per_step") is not None:
        rows.append(f"YADE/LIGGGHTS CPU time per step: {report['ratio_yade_over_liggghts_cpu_per_step']:.2f}")
    m = report["machine"]
    rows.append(f"machine: {m['cpu_model']}, nproc {m['nproc']}, load {m['load_average'][0]:.2f} before / "
                f"{report['load_average_after'][0]:.2f} after")
    return "\n".join(rows)


def build_parser() -> argparse.ArgumentParser:
    """The command line."""
    d = Case()
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--grains", type=int, default=d.grains, help="clumps in the bed (default %(default)s)")
    ap.add_argument("--steps", type=int, default=d.steps, help="steps per timed run (default %(default)s)")
    ap.add_argument("--repeats", type=int, default=d.repeats, help="timed runs per code (default %(default)s)")
    ap.add_argument("--warmup", type=int, default=d.warmup, help="untimed steps first (default %(default)s)")
    ap.add_argument("--dt", type=float, default=d.dt, help="time step [s] (default %(default)s)")
    ap.add_argument("--diameter", type=float, default=d.diameter, help="cylinder diameter [m] (default %(default)s)")
    ap.add_argument("--young-quinoa", type=float, default=d.young_quinoa, help="[Pa] (default %(default)s)")
    ap.add_argument("--young-pla", type=float, default=d.young_pla, help="[Pa] (default %(default)s)")
    ap.add_argument("--seed", type=int, default=d.seed, help="orientations / insertion seed (default %(default)s)")
    ap.add_argument("--settle-ke", type=float, default=d.settle_ke,
                    help="settled when KE per grain < this x m g L (default %(default)s)")
    ap.add_argument("--settle-max", type=float, default=d.settle_max_s,
                    help="simulated seconds of settling at most (default %(default)s)")
    ap.add_argument("--settle-dt-factor", type=float, default=d.settle_dt_factor,
                    help="time step while settling / --dt (default %(default)s)")
    ap.add_argument("--skin", type=float, default=d.skin,
                    help="LIGGGHTS neighbour skin / member radius (default %(default)s)")
    ap.add_argument("--codes", default="yade,liggghts", help="comma list of yade, liggghts (default %(default)s)")
    ap.add_argument("--liggghts", default=None, help="LIGGGHTS executable (default: `liggghts` on PATH)")
    ap.add_argument("--cache", type=Path, default=DEFAULT_CACHE,
                    help="folder of cached settled YADE beds (default %(default)s)")
    ap.add_argument("--no-cache", action="store_true", help="settle anew and cache nothing")
    ap.add_argument("--no-timing", action="store_true", help="skip YADE's per-engine split run")
    ap.add_argument("--workdir", type=Path, default=None, help="scratch folder (default: a new temp folder)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT,
                    help="folder of the JSON report (default %(default)s); '-' writes none")
    ap.add_argument("--json", action="store_true", help="print the JSON report instead of the table")
    return ap


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; see the module docstring.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 1 if a code that was asked for failed, 2 on bad arguments.
    """
    ap = build_parser()
    a = ap.parse_args(argv)
    codes = [c.strip() for c in a.codes.split(",") if c.strip()]
    if not codes or set(codes) - {"yade", "liggghts"}:
        ap.error("--codes takes yade and/or liggghts")
    for name in ("grains", "steps", "repeats"):
        if getattr(a, name) < 1:
            ap.error(f"--{name} must be at least 1")
    case = Case(grains=a.grains, diameter=a.diameter, young_quinoa=a.young_quinoa, young_pla=a.young_pla,
                dt=a.dt, steps=a.steps, repeats=a.repeats, warmup=max(a.warmup, 0), seed=a.seed,
                settle_ke=a.settle_ke, settle_max_s=a.settle_max, settle_dt_factor=a.settle_dt_factor,
                skin=a.skin)
    if a.settle_dt_factor <= 0:
        ap.error("--settle-dt-factor must be positive")
    # Absolute paths: the workers and LIGGGHTS run in the work folder, never in the
    # caller's current directory (LIGGGHTS writes log files where it runs).
    workdir = (a.workdir or Path(tempfile.mkdtemp(prefix="bench_settled_bed_"))).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    cache = None if a.no_cache else a.cache.resolve()
    out_dir = None if str(a.out) == "-" else a.out.resolve()
    report: dict[str, Any] = {
        "benchmark": "settled bed (YADE against LIGGGHTS)", "command": [sys.executable, *sys.argv],
        "utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "git_commit": git_commit(),
        "machine": machine(), "case": asdict(case), "workdir": str(workdir), "codes": [],
    }
    for code in codes:
        print(f"[bench_settled_bed] {code}: {case.grains} grains, {case.repeats} x {case.steps} steps ...",
              file=sys.stderr, flush=True)
        if code == "yade":
            res = run_yade(case, cache, not a.no_timing, workdir)
        else:
            exe = shutil.which(a.liggghts or "liggghts")
            # absolute: LIGGGHTS runs in the work folder, where a relative path means nothing
            res = run_liggghts(case, os.path.abspath(exe) if exe else None, workdir)
            if a.liggghts and "skipped" in res:
                res["skipped"] = f"--liggghts {a.liggghts}: not found or not executable"

        if "skipped" in res:
            print(f"[bench_settled_bed] {code} skipped: {res['skipped']}", file=sys.stderr)
        elif "error" in res:
            print(f"[bench_settled_bed] {code} failed: {res['error']}", file=sys.stderr)
        report["codes"].append(res)
    by = {r["code"]: r for r in report["codes"] if "median_steps_per_s" in r}
    both = {"yade", "liggghts"} <= set(by)
    report["ratio_yade_over_liggghts_per_step"] = (by["yade"]["wall_per_step_ms"] / by["liggghts"]["wall_per_step_ms"]
                                                   if both else None)
    report["ratio_yade_over_liggghts_cpu_per_step"] = (
        by["yade"]["cpu_per_step_ms"] / by["liggghts"]["cpu_per_step_ms"]
        if both and by["yade"].get("cpu_per_step_ms") and by["liggghts"].get("cpu_per_step_ms") else None)
    report["load_average_after"] = list(os.getloadavg())
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        path = out_dir / f"settled_bed_{case.grains}.json"
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(report, indent=1))
        os.replace(tmp, path)
        report["written"] = str(path)
    print(json.dumps(report, indent=1) if a.json else table(report))
    failed = any("error" in r for r in report["codes"])
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
