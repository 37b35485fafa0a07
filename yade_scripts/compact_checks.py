"""Checks of the compact run state (yade_scripts/compact.py) on a real scene; Debian's python3.

    /usr/bin/python3 yade_scripts/compact_checks.py compare PARAMS.json OUTDIR MID_S STEPS [OFF_FACET_WITHIN]
    /usr/bin/python3 yade_scripts/compact_checks.py pair PARAMS.json OUTDIR RUN_FOLDER STEPS
    /usr/bin/python3 yade_scripts/compact_checks.py size PARAMS.json OUTDIR [HEAP_CSV [SETTLE_STEPS]]

``compare``: builds the run of PARAMS with ``repose.Repose``, runs it to ``MID_S`` of
simulated time (mid-flow) -- with OFF_FACET_WITHIN, on by up to that many steps to the
first whose state holds a real contact of a sphere that has left its facet
(:func:`off_facet`) -- and saves YADE's checkpoint and the compact state at that
instant (``Repose.checkpoint``); then three continuations of 0.01 s each, in turn: the
uninterrupted run, the run loaded from the checkpoint, the run restored from the compact
state. Every grain's position, orientation, velocity and angular velocity is recorded at
every step; the last stdout line is JSON: the first step at which the compact resume
differs from the checkpoint resume (``null`` if never within the 0.01 s), the largest
difference after ``STEPS`` steps, and each continuation's kinetic energy
(``utils.kineticEnergy()``) 0.01 s after the save.

``pair``: copies a live run's YADE checkpoint and compact state of one instant from
RUN_FOLDER (PARAMS: its ``input.json``) and resumes each for STEPS steps; the last stdout
line is JSON with the first step at which they differ (``null``: never), whether their
interactions after the first step are the same in the same order, the contacts made
virtual (``compact._left_its_facet``) and the state's size.

``size``: runs the run of PARAMS to its stop (its end state), writes OUTDIR/state.npz and
prints its size with the compressed bytes of the grain arrays, the contact arrays and the
rest (``compact.sizes``), per grain and per contact.  With ``HEAP_CSV`` (a finished run's
``heap.csv``, e.g. a full-size one, and PARAMS that run's ``params.json``) the heap is rebuilt
from it instead (grains at rest at
their final poses) and measured the same way after SETTLE_STEPS steps (default 10): a grain
rebuilt from its final pose instead of its creation pose has its members microns from the
original's, which pushes the heap apart within 100 steps (2.5 contacts a grain after 1 step,
3.0 after 10, 0.6 after 100 on paper_s1's 3,764 grains), so it is measured with the contacts
it had at rest.
"""
from __future__ import annotations

import json
import shutil
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import repose as R  # noqa: E402


def new_run(p: dict, out: Path):
    import __main__

    run = R.Repose(p, out, R.Log(out / "yade.log"))
    __main__.run = run  # PyRunner commands are evaluated in __main__
    run.t_wall, run.t_cpu = time.time(), time.process_time()
    return run


def snapshot(run):
    """(ids, array n x 13) of every grain alive: pos, ori (x, y, z, w), vel, angVel."""
    import numpy as np

    O = run.O
    ids = sorted(c for c in run.state["grains"] if O.bodies[c] is not None)
    rows = []
    for c in ids:
        s = O.bodies[c].state
        rows.append([*s.pos, *(s.ori[k] for k in range(4)), *s.vel, *s.angVel])
    return ids, np.array(rows)


def follow(run, steps: int) -> tuple[list, float, list]:
    """Snapshots after each of ``steps`` steps, the kinetic energy at the end, and every
    interaction after the first step as ``(id1, id2, real)`` in the container's order (the
    order in which the forces on a grain are summed)."""
    out, first = [], []
    for k in range(steps):
        run.O.step()  # O.run(1, True) polls: 40 ms a call
        out.append(snapshot(run))
        if k == 0:
            first = [(i.id1, i.id2, i.isReal) for i in run.O.interactions.all(False)]
    return out, float(run.Q.utils.kineticEnergy()), first


def first_difference(a: list, b: list) -> int | None:
    for k, ((ia, xa), (ib, xb)) in enumerate(zip(a, b)):
        if ia != ib or xa.shape != xb.shape or (xa != xb).any():
            return k + 1
    return None


def off_facet(run) -> int:
    """Real facet contacts whose sphere's centre is farther from the facet's plane than its radius.

    Such a sphere has left the facet (its penetration is negative whether it touches the
    face, an edge or a vertex); the law resets the contact at the next step.
    """
    from yade.wrapper import Facet, Sphere

    O = run.O
    n = 0
    for i in O.interactions:
        f, s = O.bodies[i.id1], O.bodies[i.id2]
        if isinstance(f.shape, Facet) and isinstance(s.shape, Sphere):
            normal = f.state.ori * f.shape.normal
            n += abs(normal.dot(s.state.pos - f.state.pos)) > s.shape.radius
    return n


def compare(p: dict, out: Path, mid_s: float, steps: int, off_facet_within: int = 0) -> dict:
    import numpy as np

    import compact

    run = new_run(p, out)
    run.build()
    O = run.O
    n_mid = int(round(mid_s / O.dt))
    O.run(n_mid, True)
    contacts_off_facet = off_facet(run)
    for _ in range(off_facet_within):  # on to the first step that saves a sphere just off its facet
        if contacts_off_facet:
            break
        O.step()
        contacts_off_facet = off_facet(run)
    if run.state["stop_reason"] is not None:
        raise SystemExit(f"the run stopped ({run.state['stop_reason']}) before {mid_s} s")
    if off_facet_within and not contacts_off_facet:
        raise SystemExit(f"no real contact had left its facet within {off_facet_within} steps of {mid_s} s")
    run.checkpoint()
    shutil.copy(out / R.CHECKPOINT, out / "saved.yade.gz")
    shutil.copy(out / R.STATE, out / "saved.npz")
    meta, data = compact.load(out / "saved.npz")
    window = int(round(0.01 / O.dt))
    saved_at = (O.iter, O.time, len(run.state["grains"]), O.interactions.countReal(), run.state["generated"])
    uninterrupted, ke_u, _ = follow(run, window)

    run = new_run(p, out)
    run.resume(out / "saved.yade.gz")
    from_checkpoint, ke_c, order_c = follow(run, window)

    run = new_run(p, out)
    virtual = run.restore(out / "saved.npz")["contacts_virtual"]
    restored_at = (O.iter, O.time, len(run.state["grains"]), O.interactions.countReal() + virtual,
                   run.state["generated"])
    from_compact, ke_s, order_s = follow(run, window)

    (ia, xa), (ib, xb) = from_checkpoint[steps - 1], from_compact[steps - 1]
    return {"step_saved": saved_at[0], "t_saved_s": saved_at[1], "grains": saved_at[2], "contacts": saved_at[3],
            "generated": saved_at[4], "restored_equal": list(saved_at) == list(restored_at),
            "contacts_off_facet": contacts_off_facet, "contacts_virtual": virtual,
            "same_interactions_after_first_step": order_c == order_s,
            "steps": steps, "window_steps": window, "size_bytes": (out / "saved.npz").stat().st_size,
            "first_difference_compact_vs_checkpoint": first_difference(from_checkpoint, from_compact),
            "first_difference_checkpoint_vs_uninterrupted": first_difference(uninterrupted, from_checkpoint),
            "same_grains_at_steps": ia == ib,
            "max_abs_difference_at_steps": float(np.abs(xa - xb).max()) if ia == ib else None,
            "ke_uninterrupted_j": ke_u, "ke_checkpoint_j": ke_c, "ke_compact_j": ke_s,
            "grains_at_window": [len(from_checkpoint[-1][0]), len(from_compact[-1][0]), len(uninterrupted[-1][0])],
            "poses_missing": meta["poses_missing"]}


def pair(p: dict, out: Path, run_folder: Path, steps: int) -> dict:
    """A live run's checkpoint and compact state (copied to ``out``), each resumed ``steps`` steps."""
    import compact

    for _ in range(20):  # Repose.checkpoint writes the two one after the other: copy a matching pair
        shutil.copy(run_folder / R.CHECKPOINT, out / "saved.yade.gz")
        shutil.copy(run_folder / R.STATE, out / "saved.npz")
        meta, _ = compact.load(out / "saved.npz")
        run = new_run(p, out)
        run.resume(out / "saved.yade.gz")
        if run.O.time == meta["time"]:
            break
        time.sleep(30)
    else:
        raise SystemExit(f"{run_folder}: no checkpoint and compact state of the same instant")
    t_saved, contacts = run.O.time, run.O.interactions.countReal()
    from_checkpoint, _, order_c = follow(run, steps)
    run = new_run(p, out)
    virtual = run.restore(out / "saved.npz")["contacts_virtual"]
    from_compact, _, order_s = follow(run, steps)
    return {"t_saved_s": t_saved, "grains": len(from_compact[0][0]), "contacts": contacts,
            "contacts_virtual": virtual, "size_bytes": (out / "saved.npz").stat().st_size, "steps": steps,
            "same_interactions_after_first_step": order_c == order_s,
            "first_difference_compact_vs_checkpoint": first_difference(from_checkpoint, from_compact)}


def size(p: dict, out: Path, heap_csv: Path | None, settle: int = 10) -> dict:
    import compact

    run = new_run(p, out)
    if heap_csv is None:
        run.build()
        run.O.run(-1, True)
        what = f"end state ({run.state['stop_reason']} at t = {run.O.time:.3f} s)"
    else:
        run.build(grains=False)
        rows = [list(map(float, r.split(",")[1:8])) for r in heap_csv.read_text().splitlines()[1:]]
        for r in rows:
            cid = run.model.add_grain(tuple(r[:3]), tuple(r[3:7]))
            run.state.setdefault("poses", {})[str(cid)] = r[:7]
            run.state["grains"].append(cid)
        run.state["generated"] = len(rows)
        for engine in run.O.engines:  # no feeding, no removal, no checkpoints: the heap only
            if isinstance(engine, run.Q.PyRunner) and engine.label != "rolling_fix":
                engine.dead = True
        run.O.run(settle, True)
        what = f"{len(rows)} grains of {heap_csv} let settle {settle} steps"
    run.state["rng"] = run.rng.bit_generator.state
    nbytes = compact.save(out / R.STATE, run)
    _, data = compact.load(out / R.STATE)
    parts = compact.sizes(data)
    n, m = len(data["grain_id"]), len(data["contact_ids"])
    return {"what": what, "file_bytes": nbytes, "grains": n, "contacts": m, "parts_bytes": parts,
            "bytes_per_grain": parts["grains"] / max(n, 1), "bytes_per_contact": parts["contacts"] / max(m, 1),
            "contacts_per_grain": m / max(n, 1)}


def main(argv: list[str]) -> int:
    mode, params, out = argv[0], Path(argv[1]), Path(argv[2])
    raw = R.P.read_file(params)
    if isinstance(raw.get("params"), dict) and "units" in raw:  # a run folder's params.json echo
        raw = raw["params"]
    p = R.P.resolve(raw)
    out.mkdir(parents=True, exist_ok=True)
    if mode == "compare":
        within = int(argv[5]) if len(argv) > 5 else 0
        if within < 0:
            print(f"error: OFF_FACET_WITHIN is {within}; allowed: an integer >= 0", file=sys.stderr)
            return 2
        res = compare(p, out, float(argv[3]), int(argv[4]), within)
    elif mode == "pair":
        folder = Path(argv[3])
        for name in (R.CHECKPOINT, R.STATE):
            if not (folder / name).is_file():
                print(f"error: RUN_FOLDER {folder} has no {name}: not a live run on this machine", file=sys.stderr)
                return 2
        res = pair(p, out, folder, int(argv[4]))
    elif mode == "size":
        res = size(p, out, Path(argv[3]) if len(argv) > 3 else None, *map(int, argv[4:5]))
    else:
        raise SystemExit(f"unknown mode {mode!r}")
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    R.exit_now(main(sys.argv[1:]))
