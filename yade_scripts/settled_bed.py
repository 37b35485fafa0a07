"""The settled bed of ``benchmarks/bench_settled_bed.py`` on the YADE side: build, settle, time.

Usage (Debian's python3, module form of yade: no network port; the driver calls it)::

    OMP_NUM_THREADS=1 /usr/bin/python3 yade_scripts/settled_bed.py yade|template --out OUT.json \
        --case-json '{"grains": 300, ...}' [--cache DIR | --no-cache] [--no-timing]

``yade`` builds the bed with the study's own model, settles and times it
(:func:`yade_worker`); ``template`` writes the grain template and mass
(:func:`template_worker`), which the driver hands to LIGGGHTS.  The case and its geometry
(:class:`Case`, :func:`geometry`, ...) are pure Python: the driver, in the venv, loads
this file through ``analysis.contract.yade_module`` to write the LIGGGHTS input of the
same bed; yade, numpy, ``params`` and ``quinoa`` are imported only inside the workers.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

CACHE_VERSION = 1  # part of the cache key: bump when the settled bed changes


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
    import params  # by name: this script's folder, yade_scripts/, is on sys.path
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
    import params  # by name: this script's folder, yade_scripts/, is on sys.path
    import quinoa as Q

    p = params.resolve(study_params(case, params.TABLE2_MIDDLE))
    template = Q.grain_template(p["grain_length"], p["grain_width"], p["grain_thickness"])
    mass = Q.template_volume(template) * p["density_quinoa"]
    out.write_text(json.dumps({"template": [[list(c), r] for c, r in template], "grain_mass": mass}))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run one worker; see the module docstring."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("worker", choices=["yade", "template"])
    ap.add_argument("--out", type=Path, required=True, help="the worker's JSON figures")
    ap.add_argument("--case-json", required=True, help="the Case's fields as JSON")
    ap.add_argument("--cache", type=Path, default=None, help="folder of cached settled beds")
    ap.add_argument("--no-cache", action="store_true", help="settle anew and cache nothing")
    ap.add_argument("--no-timing", action="store_true", help="skip the per-engine split run")
    a = ap.parse_args(argv)
    case = Case(**json.loads(a.case_json))
    if a.worker == "template":
        return template_worker(case, a.out)
    return yade_worker(case, None if a.no_cache else a.cache, not a.no_timing, a.out)


if __name__ == "__main__":
    sys.exit(main())
