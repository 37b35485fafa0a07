"""Time a settled bed of six-sphere quinoa clumps in YADE and, if installed, in LIGGGHTS.

Usage::

    nice -n 19 python3 benchmarks/bench_settled_bed.py --grains 300 --steps 500 --repeats 3
    python3 benchmarks/bench_settled_bed.py            # the issue's case: 3,000 grains, 2,000 steps

The case of the speed issue: a bed of clumps at rest in a 50 mm cylinder, E = 20 MPa
(quinoa) / 120 MPa (PLA), Hertz-Mindlin with rolling resistance, dt = 3.93 us (which
is 0.20 T_R at 20 MPa), one thread per code.

YADE (run as ``/usr/bin/python3 THIS --worker yade``, module form: no network port)
builds the bed with the study's own model: ``quinoa.Model(p)`` with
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
slower).  Wall time is the issue's measure; on a loaded machine (check ``uptime``)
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
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
YADE_SCRIPTS = ROOT / "yade_scripts"
YADE_PYTHON = Path("/usr/bin/python3")
DEFAULT_OUT = ROOT / "results" / "bench_settled_bed"
DEFAULT_CACHE = Path(tempfile.gettempdir()) / "quinoa-bench-settled-bed"
CACHE_VERSION = 1


# --------------------------------------------------------------------------------------
# The case, shared by both codes (pure Python: runs under any interpreter)
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """The settled-bed case: what both codes build and time.

    Attributes
    ----------
    grains : int
        Clumps in the bed.
    diameter : float
        Cylinder diameter [m].
    young_quinoa, young_pla : float
        Young's moduli [Pa].
    dt : float
        Time step of the timed runs [s].
    steps : int
        Steps per timed run.
    repeats : int
        Timed runs (the median is reported).
    warmup : int
        Untimed steps at ``dt`` before the first timed run.
    seed : int
        Seed of orientations (YADE) and insertion (LIGGGHTS).
    settle_ke : float
        Settled when kinetic energy per grain < ``settle_ke`` * m g L.
    settle_max_s : float
        Give up settling after this simulated time [s] (the bed is then timed as it is
        and the JSON says ``settled: false``).
    settle_dt_factor : float
        Time step while settling, as a multiple of ``dt`` (2: 0.40 T_R at 20 MPa; only
        the warm-up and timed runs use ``dt``).  The study's own evidence (docs/speed.md,
        "Savings that could move the angle") is that 0.35 T_R already changed a heap and 0.50 T_R blew one
        apart, so 2 is the most this should be: a settling that blows up raises, one
        that does not reach the criterion is reported ``settled: false``; use 1 to
        settle at ``dt``.
    skin : float
        LIGGGHTS neighbour skin as a multiple of the member sphere radius.
    """

    grains: int = 3000
    diameter: float = 0.05
    young_quinoa: float = 20e6
    young_pla: float = 120e6
    dt: float = 3.93e-6
    steps: int = 2000
    repeats: int = 3
    warmup: int = 500
    seed: int = 1
    settle_ke: float = 1e-4
    settle_max_s: float = 0.3
    settle_dt_factor: float = 2.0
    skin: float = 0.2


def worker_env() -> dict[str, str]:
    """The environment of a worker: one thread, and ``yade_scripts/`` on its module path.

    The worker runs this file under Debian's python3 (where the analysis package is not
    installed) and imports ``params`` and ``quinoa`` by name, as the YADE scripts do.
    """
    return dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(YADE_SCRIPTS))


def study_params(case: Case, middle: dict[str, float]) -> dict[str, Any]:
    """The raw parameter mapping handed to ``params.resolve`` (profile ``paper``).

    Parameters
    ----------
    case : Case
        The benchmark case.
    middle : dict
        ``params.TABLE2_MIDDLE`` (the worker imports ``params`` by name, the venv side
        reaches it through ``analysis.contract``).

    Returns
    -------
    dict
        Table-2 middle factors, the two moduli, grain count, seed and chassis diameter.
    """
    return dict(middle, profile="paper", young_quinoa=case.young_quinoa,
                young_pla=case.young_pla, n_grains=case.grains, seed=case.seed,
                chassis_diameter=case.diameter)


def geometry(case: Case, p: dict[str, Any]) -> dict[str, float]:
    """Heights and radii of the lattice, insertion region and cylinder [m].

    Parameters
    ----------
    case : Case
        The benchmark case.
    p : dict
        Resolved parameters (grain sizes).

    Returns
    -------
    dict
        ``R`` cylinder radius, ``rb`` grain bounding radius, ``spacing`` lattice
        spacing, ``r_lattice`` radius of the lattice's disc, ``per_layer`` lattice
        points per layer, ``lattice_top`` top of the lattice, ``ins_radius`` /
        ``ins_bottom`` / ``ins_top`` the LIGGGHTS insertion cylinder (bounding spheres
        at a volume fraction of 0.2), ``wall_height``, ``rings`` bands of the side.
    """
    R = case.diameter / 2.0
    rb = p["grain_length"] / 2.0
    spacing = 2.0 * rb + 0.05e-3
    r_inscribed = R * math.cos(math.pi / 48)  # 48-segment polygon
    r_lattice = r_inscribed - rb - 0.1e-3
    n = int(r_lattice / spacing) + 1
    per_layer = min(sum(1 for i in range(-n, n + 1) for j in range(-n, n + 1)
                        if math.hypot(i * spacing + off, j * spacing + off) <= r_lattice)
                    for off in (0.0, 0.5 * spacing))
    layers = math.ceil(case.grains / per_layer)
    lattice_top = spacing / 2.0 + 0.2e-3 + layers * spacing
    ins_radius = r_inscribed - rb - 0.2e-3
    v_bound = case.grains * 4.0 / 3.0 * math.pi * rb ** 3
    ins_bottom = 0.5e-3
    ins_top = ins_bottom + max(v_bound / (0.2 * math.pi * ins_radius ** 2), 4.0 * rb)
    wall_height = max(lattice_top, ins_top) + 2e-3
    rings = max(1, math.ceil(wall_height / 2e-3))
    return {"R": R, "rb": rb, "spacing": spacing, "r_lattice": r_lattice, "per_layer": per_layer,
            "lattice_top": lattice_top, "ins_radius": ins_radius, "ins_bottom": ins_bottom,
            "ins_top": ins_top, "wall_height": wall_height, "rings": rings}


def lattice_points(case: Case, geo: dict[str, float]) -> list[tuple[float, float, float]]:
    """Centres of the first ``case.grains`` lattice points, layer by layer from the bottom [m].

    A square lattice of spacing ``geo["spacing"]`` inside the disc of radius
    ``geo["r_lattice"]``; odd layers are offset by half a spacing in x and y (body-centred),
    so no grain sits straight above another.
    """
    s, rl = geo["spacing"], geo["r_lattice"]
    n = int(rl / s) + 1
    layers = [[(i * s + off, j * s + off) for i in range(-n, n + 1) for j in range(-n, n + 1)
               if math.hypot(i * s + off, j * s + off) <= rl] for off in (0.0, 0.5 * s)]
    pts: list[tuple[float, float, float]] = []
    k = 0
    while len(pts) < case.grains:
        z = s / 2.0 + 0.2e-3 + k * s
        pts += [(x, y, z) for x, y in layers[k % 2]]
        k += 1
    return pts[:case.grains]


def median(xs: list[float]) -> float:
    """Median of a non-empty list."""
    return float(statistics.median(xs))


# --------------------------------------------------------------------------------------
# YADE side (runs under /usr/bin/python3 with yade importable)
# --------------------------------------------------------------------------------------
def yade_worker(case: Case, cache: Path | None, timing: bool, out: Path) -> int:
    """Build, settle and time the bed in YADE; write the figures to ``out`` (JSON).

    Parameters
    ----------
    case : Case
        The benchmark case.
    cache : Path or None
        Folder of cached settled beds (``None``: always settle anew, cache nothing).
    timing : bool
        Run one extra timed run with ``O.timingEnabled`` for the per-engine split.
    out : Path
        Where the JSON figures go.

    Returns
    -------
    int
        0.
    """
    import __main__
    import hashlib

    import numpy as np
    import params  # the worker runs with PYTHONPATH=yade_scripts (see worker_env)
    import quinoa as Q
    from yade import utils
    from yade.wrapper import PyRunner

    O = Q.O
    raw = study_params(case, params.TABLE2_MIDDLE)
    p = params.resolve(raw)
    geo = geometry(case, p)
    O.reset()
    model = Q.Model(p)
    facets = [Q.disc_facet(geo["R"], 0.0, model.pla)]
    facets += Q.cone_facets(geo["R"], 0.0, geo["R"], geo["wall_height"], 48, model.pla, rings=geo["rings"])
    facet_ids = frozenset(facets)
    __main__._bench_fix_pla = lambda: model.fix_rolling(facet_ids)
    O.engines = model.engines(fix_command="_bench_fix_pla()")
    newton = [e for e in O.engines if e.label == "newton"][0]
    O.dt = case.dt
    scale = case.grains * model.grain_mass * Q.GRAVITY * p["grain_length"]

    def ke_norm() -> float:
        return float(utils.kineticEnergy()) / scale

    key_src = json.dumps({"v": CACHE_VERSION, "p": p, "geo": geo, "dt": case.dt, "ke": case.settle_ke,
                          "max": case.settle_max_s, "dtf": case.settle_dt_factor, "yade": Q.YADE_VERSION},
                         sort_keys=True)
    key = hashlib.sha256(key_src.encode()).hexdigest()[:16]
    cache_file = cache / f"yade_bed_{case.grains}_{key}.npz" if cache is not None else None
    info: dict[str, Any] = {"cache_file": str(cache_file) if cache_file else None}
    rng = np.random.default_rng(case.seed)

    def top_movers(k: int = 3) -> str:
        """The ``k`` grains of highest translational speed: height, speed, spin, contacts."""
        rows = []
        for c in clumps:
            st = O.bodies[c].state
            rows.append((st.vel.norm(), st.angVel.norm(), st.pos[2], c))
        rows.sort(reverse=True)
        out = []
        for v, w, z, c in rows[:k]:
            n = sum(1 for m in O.bodies[c].shape.members.keys() for i in O.bodies[m].intrs() if i.isReal)
            out.append(f"#{c}: z {1e3 * z:.2f} mm, v {v:.3g} m/s, w {w:.3g} rad/s, {n} contacts")
        return "; ".join(out)

    def airborne() -> int:
        """Grains none of whose members touches anything."""
        return sum(1 for c in clumps if not any(i.isReal for m in O.bodies[c].shape.members.keys()
                                                 for i in O.bodies[m].intrs()))

    def settle(max_s: float, quench_every: int = 5) -> dict[str, Any]:
        """Run with Newton damping 0.4 until ke_norm < settle_ke at two checks in a row.

        Every ``quench_every`` chunks of 1,000 steps, if the energy did not halve over them
        and at most 1 % of the grains touch nothing, every grain's velocity is set to zero: Newton damping acts on forces, so a grain spinning about a contact
        normal (YADE's twisting stiffness is 0 here) or rolling freely keeps its energy.
        """
        newton.damping = 0.4
        O.dt = case.dt * case.settle_dt_factor
        chunk = 1000
        t0, w0, i0 = O.time, time.perf_counter(), O.iter
        below, chunks, quenches = 0, 0, 0
        ke = ke_norm()
        history = [ke]
        zero = Q.yade.Vector3(0.0, 0.0, 0.0)
        while O.time - t0 < max_s:
            O.run(chunk, True)
            chunks += 1
            ke = ke_norm()
            if not math.isfinite(ke):
                raise RuntimeError("settling blew up (non-finite kinetic energy)")
            below = below + 1 if ke < case.settle_ke else 0
            history.append(ke)
            print(f"settle: t = {O.time - t0:.4f} s, step {O.iter}, ke/(N m g L) = {ke:.3e}, "
                  f"{time.perf_counter() - w0:.1f} s wall", flush=True)
            if below >= 2 and O.time - t0 > 0.01:
                break
            # Quench only a landed, stalled bed: falling grains lose their energy by themselves.
            if (chunks % quench_every == 0 and below == 0 and ke > 0.5 * history[-1 - quench_every]
                    and airborne() <= 0.01 * len(clumps)):
                print(f"settle: quench (all velocities set to 0); fastest: {top_movers()}", flush=True)
                for c in clumps:
                    O.bodies[c].state.vel = zero
                    O.bodies[c].state.angVel = zero
                quenches += 1
        newton.damping = 0.0
        O.dt = case.dt
        return {"settled": below >= 2, "steps": O.iter - i0, "simulated_s": O.time - t0,
                "wall_s": time.perf_counter() - w0, "ke_norm": ke, "quenches": quenches,
                "fastest_after": top_movers()}

    w_build = time.perf_counter()
    clumps: list[int] = []
    if cache_file is not None and cache_file.exists():
        data = np.load(cache_file)
        for pos, q, v, w in zip(data["pos"], data["quat"], data["vel"], data["angvel"]):
            cid = model.add_grain(tuple(pos), tuple(q), vel=tuple(v))
            O.bodies[cid].state.angVel = Q.yade.Vector3(*w)
            clumps.append(cid)
        members = np.array([[O.bodies[m].state.pos for m in O.bodies[c].shape.members.keys()]
                            for c in clumps])
        info["restored_from_cache"] = True
        # Each restored member against the nearest cached member of its clump.
        dist = np.linalg.norm(members[:, :, None, :] - data["members"][:, None, :, :], axis=3)
        info["restore_max_member_error_m"] = float(dist.min(axis=2).max())
        info["build_wall_s"] = time.perf_counter() - w_build
        # Contacts come back with their overlaps but no shear history: relax briefly.
        info["settle"] = settle(0.05)
        info["settle"]["settled"] = info["settle"]["settled"] and bool(data["settled"])
    else:
        quats = Q.random_quaternions(rng, case.grains)
        inits = []
        for pos, q in zip(lattice_points(case, geo), quats):
            cid = model.add_grain(pos, tuple(q))
            clumps.append(cid)
            # The template orientation q0 and the clump's own initial (principal-axes) ori.
            q0 = Q.yade.Quaternion(*q)
            q0.normalize()
            inits.append((q0, Q.yade.Quaternion(O.bodies[cid].state.ori)))
        info["restored_from_cache"] = False
        info["build_wall_s"] = time.perf_counter() - w_build
        info["settle"] = settle(case.settle_max_s)
        if cache_file is not None:
            # The orientation to hand to add_grain: current ori x initial ori^-1 x template quat.
            quat, pos, vel, angvel, members = [], [], [], [], []
            for cid, (q0, o0) in zip(clumps, inits):
                st = O.bodies[cid].state
                qe = st.ori * o0.conjugate() * q0
                quat.append((qe[3], qe[0], qe[1], qe[2]))  # yade prints/indexes (x, y, z, w)
                pos.append(tuple(st.pos))
                vel.append(tuple(st.vel))
                angvel.append(tuple(st.angVel))
                members.append([tuple(O.bodies[m].state.pos) for m in O.bodies[cid].shape.members.keys()])
            cache.mkdir(parents=True, exist_ok=True)
            tmp = cache_file.with_suffix(".tmp.npz")
            np.savez(tmp, pos=np.array(pos), quat=np.array(quat), vel=np.array(vel),
                     angvel=np.array(angvel), members=np.array(members),
                     settled=np.array(info["settle"]["settled"]))
            os.replace(tmp, cache_file)

    # -- the timed runs: the study's settings, no damping -------------------------------
    O.dt = case.dt
    newton.damping = 0.0
    O.run(case.warmup, True)
    ke_start = ke_norm()
    walls, cpus = [], []
    for _ in range(case.repeats):
        t, c = time.perf_counter(), time.process_time()
        O.run(case.steps, True)
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    ke_end = ke_norm()
    split: dict[str, float] = {}
    if timing:
        O.timingEnabled = True
        before = [e.execTime for e in O.engines]
        t = time.perf_counter()
        O.run(case.steps, True)
        wall_t = time.perf_counter() - t
        O.timingEnabled = False
        for e, b in zip(O.engines, before):
            name = e.label or e.__class__.__name__
            split[name] = 100.0 * (e.execTime - b) / 1e9 / wall_t
        split["(wall of the timing run, s)"] = wall_t
    real = sum(1 for i in O.interactions if i.isReal)
    tops = [O.bodies[c].state.pos[2] for c in clumps]
    res = {
        "code": "yade", "version": Q.YADE_VERSION, "grains": len(clumps),
        "spheres": sum(len(O.bodies[c].shape.members) for c in clumps),
        "facets": len(facets), "dt_s": O.dt, "dt_over_rayleigh": O.dt / model.dt_rayleigh,
        "steps": case.steps, "repeats": case.repeats, "wall_s": walls,
        "steps_per_s": [case.steps / w for w in walls],
        "median_steps_per_s": case.steps / median(walls), "wall_per_step_ms": 1e3 * median(walls) / case.steps,
        "cpu_s": cpus, "median_cpu_steps_per_s": case.steps / median(cpus),
        "cpu_per_step_ms": 1e3 * median(cpus) / case.steps,
        "engine_share_pct": split, "real_interactions": real,
        "interactions_total": len(O.interactions),
        "bed_height_m": float(np.percentile(tops, 95)) + p["grain_length"] / 2.0,
        "ke_norm_start": ke_start, "ke_norm_end": ke_end, "threads": os.environ.get("OMP_NUM_THREADS"),
        "params": {k: p[k] for k in ("young_quinoa", "young_pla", "poisson_quinoa", "poisson_pla",
                                     "restitution_qq", "restitution_qp", "mu_s_qq", "mu_s_qp",
                                     "mu_r_qq", "mu_r_qp", "rolling_fix_period", "density_quinoa")},
        "collider": {"verletDist_m": O.engines[1].verletDist, "targetInterv": O.engines[1].targetInterv},
        **info,
    }
    out.write_text(json.dumps(res, indent=1))
    return 0


def template_worker(case: Case, out: Path) -> int:
    """Write ``quinoa.grain_template`` and the grain mass of the study's model to ``out`` (JSON)."""
    import params  # the worker runs with PYTHONPATH=yade_scripts (see worker_env)
    import quinoa as Q

    p = params.resolve(study_params(case, params.TABLE2_MIDDLE))
    template = Q.grain_template(p["grain_length"], p["grain_width"], p["grain_thickness"])
    mass = Q.template_volume(template) * p["density_quinoa"]
    out.write_text(json.dumps({"template": [[list(c), r] for c, r in template], "grain_mass": mass}))
    return 0


def yade_template(case: Case, workdir: Path) -> dict[str, Any]:
    """The grain template and mass from ``quinoa.py`` (through Debian's python, which sees yade).

    Returns
    -------
    dict
        ``template`` (list of [[x, y, z], r]) and ``grain_mass`` [kg], or ``error``.
    """
    out = workdir / "template.json"
    cmd = [str(YADE_PYTHON), str(Path(__file__).resolve()), "--worker", "template", "--worker-out", str(out),
           "--case-json", json.dumps(asdict(case))]
    cp = subprocess.run(cmd, capture_output=True, text=True, env=worker_env(), cwd=workdir)
    if cp.returncode != 0 or not out.exists():
        return {"error": f"could not read quinoa.grain_template through {YADE_PYTHON}: "
                         f"{(cp.stdout + cp.stderr)[-800:]}"}
    return json.loads(out.read_text())


def run_yade(case: Case, cache: Path | None, timing: bool, workdir: Path) -> dict[str, Any]:
    """Run :func:`yade_worker` in Debian's python (module form), one thread.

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
    cmd = [str(YADE_PYTHON), str(Path(__file__).resolve()), "--worker", "yade", "--worker-out", str(out),
           "--case-json", json.dumps(asdict(case))]
    if cache is None:
        cmd.append("--no-cache")
    else:
        cmd += ["--cache", str(cache)]
    if not timing:
        cmd.append("--no-timing")
    env = worker_env()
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
    from analysis.contract import params  # the venv side: analysis is installed there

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
    ap.add_argument("--worker", choices=["yade", "template"], help=argparse.SUPPRESS)
    ap.add_argument("--worker-out", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--case-json", help=argparse.SUPPRESS)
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
    if a.worker is not None:
        case = Case(**json.loads(a.case_json))
        if a.worker == "template":
            return template_worker(case, a.worker_out)
        return yade_worker(case, None if a.no_cache else a.cache, not a.no_timing, a.worker_out)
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
        "benchmark": "settled bed (issue 6)", "command": [sys.executable, *sys.argv],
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
