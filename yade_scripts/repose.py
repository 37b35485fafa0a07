"""Funnel-injection angle-of-repose test of quinoa grains: one run.

Usage (module form of yade: opens no network port)::

    /usr/bin/python3 yade_scripts/repose.py PARAMS.json OUTDIR [--allow-model-change]

PARAMS.json gives the eight Table-2 factors and optionally a ``profile`` and
overrides of its settings (``yade_scripts/params.py`` lists every key with unit
and range).  OUTDIR receives ``params.json`` (the resolved inputs with units),
``result.json``, ``heap.csv``, ``heap.vtk``, ``trace.csv`` and ``yade.log``.  A checkpoint
(YADE's, ``checkpoint.yade.gz``, never committed) and the compact state beside it
(``state.npz``, ``compact.py``: what git holds of an in-flight run) are saved every
``checkpoint_interval_s`` of simulated time; started again on the same OUTDIR the run
resumes from the checkpoint if present, else from the compact state (``yade.log`` says
which); without either it starts again from t = 0, and ``yade.log`` first names what an
earlier attempt there had reached.  An unreadable checkpoint or compact state is an
error (exit 2, the file named and kept).  A finished run removes both and is never
overwritten.

One run, one model: every segment records the fingerprint of what shapes the physics
(``runfiles.physics_fingerprint``: the code of ``runfiles.PHYSICS_FILES``, the resolved
parameters, the YADE version); a resume under another one is refused (exit 2) unless
``--allow-model-change`` is given, and then the run is marked ``model_changed``.

Exit status: 0 done (or already done), 2 bad input (or a resume under another model
fingerprint), 3 simulation failed (``result.json`` says why), 4 OUTDIR holds a different
finished run, 1 crash.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import resource
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import params as P  # noqa: E402  (pure Python: validation before yade loads)
import reference as REF  # noqa: E402  (the measured grain size)
from runfiles import (PHYSICS_FILES, atomic_write_json, atomic_write_text, exit_now,  # noqa: E402
                      machine, physics_fingerprint, provenance)

# The paper's grain size [m], read at start so that a missing table cannot fail a finished run.
MEASURED_SIZE_M = tuple(REF.measured(k) * 1e-3 for k in ("grain_length", "grain_width", "grain_thickness"))
CHECKPOINT = "checkpoint.yade.gz"
# The compact run state (yade_scripts/compact.py), written beside the checkpoint: what git holds
# of an in-flight run, what git keeps of it; resume takes the checkpoint if present, else this.
STATE = "state.npz"
# trace.csv: progress every 4 checks (0.02 s simulated): time [s], step, wall time [s],
# grains generated, alive (not removed), in the funnel (above the outlet), removed,
# kinetic energy per grain / (m g L) [1]; once feeding has stopped also the three angle
# readings [deg] of the heap as it settles (heapmeasure.READINGS; empty before).
TRACE_COLUMNS = ("t_s", "step", "wall_s", "generated", "alive", "in_funnel", "removed", "ke_norm",
                 "angle_height_deg", "angle_top5_deg", "angle_profile_deg")
# A grain may give the apex when it touches something and moves slower than this [m/s]: a
# grain in flight or bouncing off the apex does not (a heap at the rest threshold moves at mm/s).
REST_SPEED = 0.05


class ResumeError(RuntimeError):
    """A checkpoint or compact state that cannot be resumed from; the message names the file."""


# A progress line of yade.log (Repose.housekeeping): "t = 1.200 s  step 305520  wall 9297 s ..."
PROGRESS = re.compile(r"\bt = ([0-9.]+) s  step (\d+)  wall (\d+) s")


def last_progress(log_path: Path) -> str | None:
    """``"t = ... s, step ..., wall ... s"`` of the last progress line in ``log_path``; None without one.

    Read when a run folder has no checkpoint: an earlier attempt's progress there is lost
    (the checkpoint was removed, or never came with the folder to this machine), and the
    log says so before the run starts again from t = 0.
    """
    try:
        text = log_path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None
    hits = PROGRESS.findall(text)
    if not hits:
        return None
    t, step, wall = hits[-1]
    return f"t = {t} s, step {step}, wall {wall} s"


def load_params(path: Path) -> dict:
    """Read and validate a parameter file; raise ``P.ParamError`` with the key at fault."""
    return P.resolve(P.read_file(path))


def params_echo(p: dict) -> dict:
    """The resolved inputs with their units (``params.json``)."""
    return {"params": p, "units": {k: P.UNITS[k] for k in p}}


class Log:
    """Progress lines to stdout and OUTDIR/yade.log."""

    def __init__(self, path: Path) -> None:
        self.fh = open(path, "a", encoding="utf-8")

    def __call__(self, msg: str) -> None:
        line = f"[{time.strftime('%H:%M:%S')}] {msg}"
        print(line, flush=True)
        self.fh.write(line + "\n")
        self.fh.flush()


class Repose:
    """The scene, its stages (generate, clean up, stop, checkpoint) and the measurement.

    Stages run as PyRunners calling methods of the module-level object ``run``,
    so a checkpoint loaded later finds them again.
    """

    def __init__(self, p: dict, outdir: Path, log: Log) -> None:
        import numpy as np
        import quinoa as Q

        self.np, self.Q, self.O = np, Q, Q.O
        self.p, self.outdir, self.log = p, outdir, log
        R = p["chassis_diameter"] / 2.0
        self.R = R
        self.r_out, self.z_outlet, self.r_top, self.z_top = Q.funnel_cone(p)
        # grains of a monolayer on the chassis (each covering length x width)
        self.monolayer = int(math.pi * R * R / (p["grain_length"] * p["grain_width"]))
        # What shapes this process's physics; main() compares it with a resumed run's.
        self.fingerprint = physics_fingerprint(p, Q.YADE_VERSION)
        self.model_changed = False  # set by main() when resumed under --allow-model-change
        # feed_cap: grains fed once the heap was judged full (None while it grows);
        # growth: (t, left the funnel, on the chassis) over the last full_heap_window_s.
        self.state = {"generated": 0, "removed": 0, "rest_since": None,
                      "feed_cap": None, "heap_full_at_s": None, "growth": [],
                      "stop_reason": None, "wall_time_s": 0.0, "cpu_time_s": 0.0, "fix_cpu_s": 0.0, "segments": 0,
                      "checks": 0, "trace": [], "rng": None, "grains": [], "provenance": []}

    # -- set-up ------------------------------------------------------------------------
    def build(self, grains: bool = True) -> None:
        """A new scene: materials, chassis disc, funnel, engines; the first grains unless ``grains``
        is False (``compact.restore`` builds the same scene, then its saved grains)."""
        from yade.wrapper import PyRunner

        Q, O, p = self.Q, self.O, self.p
        O.reset()
        self.model = Q.Model(p)
        self.facets = [Q.disc_facet(self.R, 0.0, self.model.pla)]
        self.facets += Q.funnel_facets(p, self.model.pla)
        self.facet_bodies = [O.bodies[i] for i in self.facets]
        O.dt = self.model.dt
        steps = lambda seconds: max(1, int(round(seconds / O.dt)))  # noqa: E731
        O.engines = self.model.engines([
            PyRunner(iterPeriod=steps(0.005), command="run.generate()", label="generator"),
            PyRunner(iterPeriod=steps(0.005), command="run.housekeeping()", label="housekeeper"),
            PyRunner(iterPeriod=steps(p["checkpoint_interval_s"]), command="run.checkpoint()",
                     label="checkpointer"),
        ], fix_command="run.fix_contacts()")
        self.rng = self.np.random.default_rng(p["seed"])
        self.state["fingerprint"] = self.fingerprint
        if grains:
            self.generate()

    def resume(self, path: Path) -> None:
        """Load the checkpoint and the Python-side state saved inside it."""
        from yade.wrapper import Facet

        Q, O = self.Q, self.O
        try:
            O.load(str(path))
            self.state = json.loads(O.tags["run_state"])
        except Exception as exc:  # truncated or foreign file: YADE raises RuntimeError, the tag KeyError
            raise ResumeError(f"{path}: not a readable YADE checkpoint of this script "
                              f"({type(exc).__name__}: {str(exc)[:200]})") from None
        self.model = Q.Model(self.p, existing=True)
        self.facet_bodies = [b for b in O.bodies if isinstance(b.shape, Facet)]
        self.facets = [b.id for b in self.facet_bodies]
        self.rng = self.np.random.default_rng()
        self.rng.bit_generator.state = self.state["rng"]
        self.log(f"resumed from {path.name} at t = {O.time:.4f} s, step {O.iter}, "
                 f"{self.state['generated']} grains generated")

    def restore(self, path: Path) -> dict:
        """Rebuild the scene from the compact state (``compact.restore``; its header returned)."""
        import compact

        try:
            meta = compact.restore(path, self)
        except compact.CompactStateError as exc:
            raise ResumeError(str(exc)) from None
        O = self.O
        notes = f"; {meta['poses_missing']} grains without their creation pose" if meta["poses_missing"] else ""
        if meta["contacts_virtual"]:  # compact._left_its_facet: the law would reset them at the next step
            notes += f"; {meta['contacts_virtual']} contacts of grains that had left a facet made virtual"
        self.log(f"resumed from the compact state {path.name} at t = {O.time:.4f} s, step {O.iter}, "
                 f"{self.state['generated']} grains generated ({len(self.state['grains'])} alive, "
                 f"{O.interactions.countReal()} contacts){notes}")
        return meta

    # -- stages (PyRunners) ------------------------------------------------------------
    def generate(self) -> None:
        """Add the grains due by now (rate x time) above the funnel, without overlaps."""
        np, O, p = self.np, self.O, self.p
        due = min(self.feed_cap(), int(p["generation_rate"] * O.time) + 1)
        todo = due - self.state["generated"]
        if todo <= 0:
            return
        rb = self.model.bounding_radius
        z0 = self.z_top + rb + 0.5e-3
        height = 6.0 * rb
        rz = self.r_top - rb - 0.5e-3
        near = [O.bodies[c].state.pos for c in self.state["grains"][-400:] if O.bodies[c] is not None]
        taken = [np.array(v) for v in near if v[2] > z0 - 2.5 * rb]
        quats = self.Q.random_quaternions(self.rng, todo)
        for k in range(todo):
            for _ in range(30):
                u = self.rng.random(3)
                rr, th = rz * math.sqrt(u[0]), 2.0 * math.pi * u[1]
                cand = np.array([rr * math.cos(th), rr * math.sin(th), z0 + height * u[2]])
                if all(((cand - t) ** 2).sum() > (2.05 * rb) ** 2 for t in taken):
                    break
            else:
                break  # zone full: the rest waits for the next call
            taken.append(cand)
            cid = self.model.add_grain(tuple(cand), tuple(quats[k]))
            # The creation pose (x, y, z, qw, qx, qy, qz): a clump's mass and inertia depend on it,
            # and compact.restore rebuilds the grain from it.
            self.state.setdefault("poses", {})[str(cid)] = [float(v) for v in (*cand, *quats[k])]
            self.state["grains"].append(cid)
            self.state["generated"] += 1

    def feed_cap(self) -> int:
        """Grains to feed in all: ``n_grains``, or fewer once the heap is full."""
        cap = self.state.get("feed_cap")
        return self.p["n_grains"] if cap is None else cap

    def judge_heap_full(self, left_funnel: int, on_chassis: int) -> None:
        """Stop feeding when the heap no longer grows: what arrives falls off the rim.

        Over the last ``full_heap_window_s`` the grains on the chassis (in flight
        below the outlet included) must have grown by less than ``full_heap_ratio``
        of the grains that left the funnel, with the stream flowing at a quarter
        of the generation rate at least so that a pause is not mistaken for it, and
        with at least a monolayer's worth of grains on the chassis (where everything
        bounces off a bare disc there is no heap to be full).
        """
        O, p, st = self.O, self.p, self.state
        if p["full_heap_ratio"] <= 0.0 or st.get("feed_cap") is not None:
            return
        growth = st.setdefault("growth", [])
        growth.append((O.time, left_funnel, on_chassis))
        window = p["full_heap_window_s"]
        while len(growth) > 2 and growth[1][0] <= O.time - window:
            growth.pop(0)
        t0, left0, on0 = growth[0]
        if O.time - t0 < window or st["generated"] >= p["n_grains"] or on_chassis < self.monolayer:
            return
        arrived = left_funnel - left0
        if arrived >= 0.25 * p["generation_rate"] * window and on_chassis - on0 < p["full_heap_ratio"] * arrived:
            st["feed_cap"], st["heap_full_at_s"] = st["generated"], O.time
            self.log(f"heap full at t = {O.time:.3f} s: {on_chassis - on0} of {arrived} grains stayed "
                     f"over {window} s; feeding stops at {st['generated']} grains")

    def fix_contacts(self) -> None:
        """Every contact's rolling cap (``Model.fix_rolling``), its CPU time counted."""
        t = time.process_time()
        if getattr(self, "facet_ids", None) is None:  # once per scene, built or restored
            self.facet_ids = frozenset(self.facets)
        self.model.fix_rolling(self.facet_ids)
        if "fix_cpu_s" in self.state:
            self.state["fix_cpu_s"] += time.process_time() - t

    def housekeeping(self) -> None:
        """Remove grains past the chassis rim, detect blow-up, rest and the time limit."""
        O, p = self.O, self.p
        alive, in_funnel = [], 0
        for cid in self.state["grains"]:
            b = O.bodies[cid]
            if b is None:
                continue
            x, y, z = b.state.pos
            if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
                return self.stop("blow_up_nonfinite_position")
            if math.hypot(x, y) > self.R or z < -0.01:
                O.bodies.erase(cid, True)
                self.state.get("poses", {}).pop(str(cid), None)
                self.state["removed"] += 1
                continue
            alive.append(cid)
            in_funnel += z > self.z_outlet
        self.state["grains"] = alive
        ke = self.Q.utils.kineticEnergy()
        if not math.isfinite(ke):
            return self.stop("blow_up_nonfinite_energy")
        scale = max(len(alive), 1) * self.model.grain_mass * self.Q.GRAVITY * p["grain_length"]
        ke_norm = ke / scale
        self.judge_heap_full(self.state["generated"] - in_funnel, len(alive) - in_funnel)
        # Grains resting on the funnel wall do not hold the heap's rest (their kinetic energy counts).
        done_feeding = (self.state["generated"] >= self.feed_cap()
                        and in_funnel <= p["funnel_left_fraction"] * self.state["generated"])
        if done_feeding and ke_norm < p["ke_threshold"]:
            if self.state["rest_since"] is None:
                self.state["rest_since"] = O.time
            elif O.time - self.state["rest_since"] >= p["rest_window_s"]:
                return self.stop("rest")
        else:
            self.state["rest_since"] = None
        if O.time >= p["max_time_s"]:
            return self.stop("max_time")
        self.state["checks"] += 1
        if self.state["checks"] % 4 == 0:
            wall = self.state["wall_time_s"] + time.time() - self.t_wall
            readings = ["", "", ""]
            if self.state["generated"] >= self.feed_cap():
                ang = self.measure()
                readings = [round(ang[k], 4) for k in ("angle_height_deg", "angle_top5_deg", "angle_profile_deg")]
            self.state["trace"].append([round(O.time, 5), O.iter, round(wall, 2), self.state["generated"],
                                        len(alive), in_funnel, self.state["removed"], ke_norm] + readings)
        if self.state["checks"] % 20 == 0:
            wall = self.state["wall_time_s"] + time.time() - self.t_wall
            self.log(f"t = {O.time:.3f} s  step {O.iter}  wall {wall:.0f} s  generated "
                     f"{self.state['generated']}  below outlet {len(alive) - in_funnel}  in funnel "
                     f"{in_funnel}  removed {self.state['removed']}  KE/(N m g L) = {ke_norm:.2e}")

    def stop(self, reason: str) -> None:
        self.state["stop_reason"] = reason
        self.O.pause()

    def checkpoint(self) -> None:
        """Save the scene with the Python state inside, atomically; then the compact state beside it."""
        import compact

        O = self.O
        self.state["rng"] = self.rng.bit_generator.state
        self.lap()
        O.tags["run_state"] = json.dumps(self.state)
        tmp = self.outdir / f".tmp.{os.getpid()}.{CHECKPOINT}"
        O.save(str(tmp))
        os.replace(tmp, self.outdir / CHECKPOINT)
        compact.save(self.outdir / STATE, self)

    # -- run and measure ---------------------------------------------------------------
    def run(self) -> None:
        self.t_wall, self.t_cpu = time.time(), time.process_time()
        self.state["segments"] += 1
        self.state.setdefault("provenance", []).append({**provenance(Path(__file__).resolve().parents[1]),
                                                        "machine": machine(), "fingerprint": self.fingerprint,
                                                        "model_changed": self.model_changed})
        # Profiling on request only (benchmarks): per-engine times cost a little.
        self.O.timingEnabled = os.environ.get("QUINOA_TIMING") == "1"
        self.O.run(-1, True)
        self.lap()

    def lap(self) -> None:
        """Add the wall and CPU time since the last lap to the run's totals."""
        now, cpu = time.time(), time.process_time()
        self.state["wall_time_s"] += now - self.t_wall
        if "cpu_time_s" in self.state:  # absent in a checkpoint saved before it was counted
            self.state["cpu_time_s"] += cpu - self.t_cpu
        self.t_wall, self.t_cpu = now, cpu

    def engine_times(self) -> dict:
        """Seconds spent per engine in this segment (``O.timingEnabled``)."""
        out: dict = {}
        for i, e in enumerate(self.O.engines):
            name = e.label or f"{i}:{e.__class__.__name__}"
            if isinstance(e, self.Q.PyRunner):
                name = f"PyRunner {e.command}"
            out[name] = e.execTime / 1e9
        return out

    def grains_arrays(self):
        """Centres (n, 3) [m], orientations (n, 4: w, x, y, z) and speeds (n,) [m/s] of the grains alive."""
        np, O = self.np, self.O
        pos, quat, speed = [], [], []
        for cid in self.state["grains"]:
            b = O.bodies[cid]
            if b is None:
                continue
            pos.append(tuple(b.state.pos))
            speed.append(b.state.vel.norm())
            q = b.state.ori
            axis, angle = q.toAxisAngle()
            s = math.sin(angle / 2.0)
            quat.append((math.cos(angle / 2.0), axis[0] * s, axis[1] * s, axis[2] * s))
        return np.array(pos).reshape(-1, 3), np.array(quat).reshape(-1, 4), np.array(speed)

    def touching(self, cid: int) -> bool:
        """True when a member of clump ``cid`` has a real contact."""
        O = self.O
        return any(i.isReal for m in O.bodies[cid].shape.members.keys() for i in O.bodies[m].intrs())

    def measure(self) -> dict:
        """The three angle readings of the grains below the outlet now (``heapmeasure.heap_angles``)."""
        import heapmeasure as H

        np, p = self.np, self.p
        pos, quat, speed = self.grains_arrays()
        if not len(pos):
            return H.heap_angles(np.zeros(0), np.zeros(0), np.zeros(0), p["chassis_diameter"], p["grain_length"])
        offsets = np.array([m[0] for m in self.model.template])
        radii = np.array([m[1] for m in self.model.template])
        on = pos[:, 2] < self.z_outlet
        top = H.grain_tops(pos, quat, offsets, radii)
        ids = [c for c in self.state["grains"] if self.O.bodies[c] is not None]
        # Contacts are looked up only where the apex can be: slow grains near the axis.
        zone = np.hypot(pos[:, 0], pos[:, 1]) < max(0.1 * p["chassis_diameter"] / 2.0, 1.5 * p["grain_length"])
        resting = (speed < REST_SPEED) & zone
        resting[resting] = [self.touching(ids[k]) for k in np.flatnonzero(resting)]
        return H.heap_angles(pos[on, 0], pos[on, 1], top[on], p["chassis_diameter"], p["grain_length"],
                             resting=resting[on])

    def finish(self) -> dict:
        """Measure the heap, write heap.csv, heap.vtk and result.json."""
        import heapmeasure as H
        from runfiles import write_heap_csv, write_vtk_spheres

        np, p = self.np, self.p
        pos, quat, _ = self.grains_arrays()
        offsets = np.array([m[0] for m in self.model.template])
        radii = np.array([m[1] for m in self.model.template])
        on = pos[:, 2] < self.z_outlet if len(pos) else np.zeros(0, bool)
        top = H.grain_tops(pos, quat, offsets, radii) if len(pos) else np.zeros(0)
        ang = self.measure()
        write_heap_csv(self.outdir / "heap.csv", pos, quat, top)
        atomic_write_text(self.outdir / "trace.csv", "\n".join(
            [",".join(TRACE_COLUMNS)] + [",".join(map(str, r)) for r in self.state["trace"]]) + "\n")
        centres = H.member_positions(pos, quat, offsets) if len(pos) else np.zeros((0, 3))
        write_vtk_spheres(self.outdir / "heap.vtk", centres, np.tile(radii, len(pos)),
                          np.repeat(np.arange(len(pos)), len(radii)))
        reason = self.state["stop_reason"]
        ok = reason == "rest" and int(on.sum()) > 0 and math.isfinite(ang["angle_height_deg"])
        ext = self.Q.template_extents(self.model.template)
        size_err = [abs(a - b) / b * 100.0 for a, b in zip(ext, MEASURED_SIZE_M)]
        result = {
            "status": "ok" if ok else "failed",
            "stop_reason": reason,
            "profile": p["profile"],  # as requested; what the physics was: the next two
            "profile_effective": P.effective_profile(p),
            "profile_overrides": P.profile_overrides(p),
            "angle_height_deg": ang["angle_height_deg"],
            "angle_profile_deg": ang["angle_profile_deg"],
            "angle_top5_deg": ang["angle_top5_deg"],
            "heap_height_mm": ang["heap_height_mm"],
            "heap_height_top5_mm": ang["heap_height_top5_mm"],
            "angle_definitions": H.READINGS,
            "grains_generated": self.state["generated"],
            "heap_full_at_s": self.state.get("heap_full_at_s"),
            "grains_on_chassis": int(on.sum()),
            "grains_in_funnel": int(len(pos) - on.sum()),
            "grains_removed": self.state["removed"],
            "simulated_time_s": self.O.time,
            "steps": self.O.iter,
            "time_step_s": self.O.dt,
            "rayleigh_time_step_s": self.model.dt_rayleigh,
            "wall_time_s": self.state["wall_time_s"],
            # The run's CPU time and the part of it in the quinoa-PLA pass (docs/speed.md).
            "cpu_time_s": self.state.get("cpu_time_s"),
            "rolling_fix_cpu_s": self.state.get("fix_cpu_s"),
            "run_segments": self.state["segments"],
            "peak_memory_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "seed": p["seed"],
            "yade_version": self.Q.YADE_VERSION,
            "grain_mass_kg": self.model.grain_mass,
            "grain_extents_mm": [e * 1e3 for e in ext],
            "grain_size_error_pct": {"length": size_err[0], "width": size_err[1],
                                     "thickness": size_err[2], "mean": sum(size_err) / 3.0},
            "funnel": {"outlet_z_m": self.z_outlet, "top_z_m": self.z_top,
                       "top_diameter_m": p["funnel_top_diameter"],
                       "half_angle_deg": p["funnel_half_angle_deg"]},
            "profile_fit_r2": ang["profile_fit_r2"],
            "surface_profile": ang["surface_profile"],
            "rolling": {"stiffness_n_m_per_rad": self.model.kr, "arm_m": self.model.arm,
                        "cap_qq_m": self.model.cap_qq, "cap_qp_m": self.model.cap_qp},
            "provenance": {**self.state["provenance"][-1], "segments": self.state["provenance"]},
            "fingerprint": self.fingerprint,
            # True when some segment ran under another model than the run began with.
            "model_changed": any(s.get("model_changed", False) for s in self.state["provenance"]),
            "params": p,
        }
        if self.O.timingEnabled:
            result["engine_times_s"] = self.engine_times()
        atomic_write_json(self.outdir / "result.json", result)
        for name in (CHECKPOINT, STATE):  # a finished run keeps neither (git drops state.npz with it)
            f = self.outdir / name
            if ok and f.exists():
                f.unlink()
        return result


def check_model(run: Repose, outdir: Path, allow: bool) -> int | None:
    """2 (the error printed) when a resumed run was begun under another fingerprint; None to go on.

    With ``allow`` (``--allow-model-change``) it goes on, marked: this segment's provenance
    entry and result.json carry ``model_changed``, and the state takes the new fingerprint
    (later segments under this model resume without the flag).
    """
    recorded, current = run.state.get("fingerprint"), run.fingerprint
    if recorded == current:
        return None
    was = recorded or "none (begun before fingerprints were recorded)"
    if allow:
        run.log(f"model changed: fingerprint {was} recorded, {current} now; continuing under "
                "--allow-model-change, the run is marked model_changed")
        run.model_changed = True
        run.state["fingerprint"] = current
        return None
    last = (run.state.get("provenance") or [{}])[-1]
    at = f"commit {last.get('commit', '?')}" + (" with uncommitted changes" if last.get("dirty") is True else "")
    run.log(f"resume refused: fingerprint {was} recorded, {current} now")
    print(f"error: {outdir}: the run was begun under model fingerprint {was} (last segment at {at}); "
          f"here the physics code (yade_scripts/ {', '.join(PHYSICS_FILES)}), the resolved parameters or "
          f"YADE {run.Q.YADE_VERSION} give {current}.\n"
          "To go on: restore the code the run ran under, or start it again in a new folder, or pass "
          "--allow-model-change to continue under this model (the run is then marked model_changed).\n"
          f"error: refusing to resume {outdir} under another model (fingerprint {was} recorded, {current} now)",
          file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog="Keys, units and ranges: yade_scripts/params.py")
    ap.add_argument("params", type=Path, help="parameter file (JSON object)")
    ap.add_argument("outdir", type=Path, help="run folder to write (or resume)")
    ap.add_argument("--allow-model-change", action="store_true",
                    help="resume a run begun under another model fingerprint (physics code, parameters "
                         "or YADE version); the run is marked model_changed")
    args = ap.parse_args(argv)
    try:
        p = load_params(args.params)
    except P.ParamError as exc:
        print(f"error: {args.params}: {exc}", file=sys.stderr)
        return 2
    outdir = args.outdir
    outdir.mkdir(parents=True, exist_ok=True)
    result_path = outdir / "result.json"
    if result_path.exists():
        try:
            old = json.loads(result_path.read_text())
        except json.JSONDecodeError:
            old = {}
        if P.same_run(old.get("params"), p) and old.get("status") == "ok":
            print(f"{outdir}: already complete (angle {old['angle_height_deg']:.2f} deg)")
            return 0
        if not P.same_run(old.get("params"), p):
            print(f"error: {outdir} holds a finished run with other parameters; "
                  "refusing to overwrite it (use another folder)", file=sys.stderr)
            return 4
        result_path.unlink()  # the same parameters, failed before: run again
    ckpt, compact_state = outdir / CHECKPOINT, outdir / STATE
    # What a resume starts from: the YADE checkpoint if present, else the compact state.
    saved = ckpt if ckpt.exists() else compact_state if compact_state.exists() else None
    echo_path = outdir / "params.json"
    if saved is not None and echo_path.exists() and not P.same_run(json.loads(echo_path.read_text()).get("params"), p):
        print(f"error: {outdir} holds a checkpoint ({saved.name}) of other parameters; use another folder",
              file=sys.stderr)
        return 4
    atomic_write_json(echo_path, params_echo(p))
    lost = None if saved is not None else last_progress(outdir / "yade.log")
    log = Log(outdir / "yade.log")
    import __main__

    run = Repose(p, outdir, log)
    __main__.run = run  # PyRunner commands are evaluated in __main__
    if saved is not None:
        try:
            run.resume(saved) if saved == ckpt else run.restore(saved)
        except ResumeError as exc:  # nothing is deleted: the file stays for a look
            hint = (f" (move it aside to resume from {STATE})" if saved == ckpt and compact_state.exists()
                    else " (move it aside to start again from t = 0)")
            log(f"resume failed: {exc}{hint}")
            print(f"error: {exc}{hint}", file=sys.stderr)
            return 2
        refused = check_model(run, outdir, args.allow_model_change)
        if refused is not None:
            return refused
    else:
        if lost:
            log(f"no checkpoint: the earlier attempt's progress (last logged: {lost}) is lost; "
                "starting again from t = 0")
        run.build()
        log(f"new run: profile {p['profile']}, {p['n_grains']} grains, dt = {run.O.dt:.3e} s "
            f"({p['timestep_fraction']:.2f} T_R), funnel {run.z_outlet * 1e3:.0f}-{run.z_top * 1e3:.1f} mm")
    run.run()
    result = run.finish()
    log(f"stop: {result['stop_reason']}; angle (Eq. 1) {result['angle_height_deg']} deg, "
        f"profile {result['angle_profile_deg']} deg; {result['grains_on_chassis']} grains on the "
        f"chassis, {result['grains_removed']} removed; {result['wall_time_s']:.1f} s wall")
    return 0 if result["status"] == "ok" else 3


if __name__ == "__main__":
    exit_now(main())
