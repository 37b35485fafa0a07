"""The compact state of a repose run: what a run needs to continue on another machine.

YADE's own checkpoint (``O.save``, 8-9.5 MB at the full-size end state) is the fast path
on one machine; this file (``state.npz``, numpy, float64, 1.4 MB at the full-size end
state: results/compact_state/sizes.json) is what git holds while a run is in flight
(docs/development.md, "Results hygiene").
:func:`save` writes it from a live :class:`repose.Repose`; :func:`restore` rebuilds the
scene from it.  On one machine a run restored from it continues bit for bit as one
loaded from the YADE checkpoint saved at the same instant (tests/test_yade_compact.py).

What it holds, and why (YADE 2023.02a; shared/YADE_NOTES.md, "Restoring a scene from a
compact state"):

- every grain alive: its clump id, its creation pose (position and orientation it was
  built with: a clump's mass, inertia and members' relative positions come from a grid
  aligned with the world axes at creation, and ``Clump.members`` is read-only), and its
  position, orientation, velocity, angular velocity and angular momentum;
- every real contact: the two ids, ``geom.normal`` (the previous step's normal:
  ``ScGeom.rotate`` turns the shear and the moment by old x new), ``phys.shearElastic``,
  ``phys.momentBend``, and the rolling cap ``maxBendPl`` and stiffness ``kr`` (the rolling
  pass sets its own on quinoa-PLA contacts).  Nothing else of Mindlin's law carries over
  a step and shapes a force: ``penetrationDepth``, ``contactPoint``, ``shearInc``, the
  stiffnesses and the viscous forces are recomputed; ``usElastic`` and ``usTotal`` serve
  only the energy sums; ``momentTwist`` stays 0 with ``ktwist = 0``;
- the run's Python state (``Repose.state``, JSON: counters, generator's random state,
  rest window, trace, provenance, fingerprint), the parameters, ``O.iter``, ``O.time``,
  ``O.dt``, the PyRunners' counters (``iterLast``, ``virtLast``, ``nDone``: a new PyRunner
  has ``iterLast = 0`` and would fire in the first step) and the number of body slots, so
  that erased grains' ids come back as holes and new grains get the same ids.

Imports yade (through ``quinoa``), numpy and the standard library.
"""
from __future__ import annotations

import io
import json
import os
from pathlib import Path

import numpy as np

FORMAT = 1  # of the file; repose.STATE names it in a run folder
# Arrays of a compact state file (besides the ``meta`` JSON): name -> columns.
GRAIN_ARRAYS = ("grain_id", "grain_pose", "grain_pos", "grain_ori", "grain_vel", "grain_angvel", "grain_angmom")
CONTACT_ARRAYS = ("contact_ids", "contact_normal", "contact_shear", "contact_moment", "contact_cap", "contact_kr")
ENGINE_ARRAYS = ("engine_index", "engine_counters")
COLUMNS = {"grain_id": (), "grain_pose": (7,), "grain_pos": (3,), "grain_ori": (4,), "grain_vel": (3,),
           "grain_angvel": (3,), "grain_angmom": (3,), "contact_ids": (2,), "contact_normal": (3,),
           "contact_shear": (3,), "contact_moment": (3,), "contact_cap": (), "contact_kr": (),
           "engine_index": (), "engine_counters": (3,)}


class CompactStateError(RuntimeError):
    """A compact state that cannot be read or does not fit this run; the message names the file."""


def _vec(v) -> list[float]:
    return [float(v[0]), float(v[1]), float(v[2])]


def _quat(q) -> list[float]:
    """A minieigen Quaternion as (w, x, y, z): it indexes (x, y, z, w)."""
    return [float(q[3]), float(q[0]), float(q[1]), float(q[2])]


def _text(obj) -> np.ndarray:
    return np.frombuffer(json.dumps(obj).encode("utf-8"), dtype=np.uint8)


def arrays(run) -> dict[str, np.ndarray]:
    """The compact state of the live scene of ``run`` (a ``repose.Repose``) as named arrays."""
    from yade.wrapper import PyRunner

    O = run.O
    state = dict(run.state)
    poses = state.pop("poses", None) or {}
    ids = sorted(c for c in state["grains"] if O.bodies[c] is not None)
    g = {k: [] for k in GRAIN_ARRAYS}
    missing = 0
    for cid in ids:
        st = O.bodies[cid].state
        pose = poses.get(str(cid))
        if pose is None:  # a grain of a run begun before creation poses were recorded
            pose, missing = _vec(st.pos) + _quat(st.ori), missing + 1
        g["grain_id"].append(cid)
        g["grain_pose"].append(pose)
        g["grain_pos"].append(_vec(st.pos))
        g["grain_ori"].append(_quat(st.ori))
        g["grain_vel"].append(_vec(st.vel))
        g["grain_angvel"].append(_vec(st.angVel))
        g["grain_angmom"].append(_vec(st.angMom))
    c = {k: [] for k in CONTACT_ARRAYS}
    for i in O.interactions:  # real contacts only
        ph = i.phys
        c["contact_ids"].append((i.id1, i.id2))
        c["contact_normal"].append(_vec(i.geom.normal))
        c["contact_shear"].append(_vec(ph.shearElastic))
        c["contact_moment"].append(_vec(ph.momentBend))
        c["contact_cap"].append(float(ph.maxBendPl))
        c["contact_kr"].append(float(ph.kr))
    e = {"engine_index": [], "engine_counters": []}
    labels = []
    for k, eng in enumerate(O.engines):
        if isinstance(eng, PyRunner):
            e["engine_index"].append(k)
            e["engine_counters"].append((float(eng.iterLast), float(eng.virtLast), float(eng.nDone)))
            labels.append(eng.label or eng.command)
    meta = {"format": FORMAT, "iter": int(O.iter), "time": float(O.time), "dt": float(O.dt),
            "n_bodies": len(O.bodies), "n_facets": len(run.facets), "engine_labels": labels,
            "poses_missing": missing, "params": run.p, "state": state}
    out = {"meta": _text(meta)}
    for name, rows in {**g, **c, **e}.items():
        dtype = np.int64 if name in ("grain_id", "contact_ids", "engine_index") else np.float64
        out[name] = np.array(rows, dtype=dtype).reshape((-1,) + COLUMNS[name])
    return out


def save(path: Path, run) -> int:
    """Write the compact state of ``run`` to ``path`` atomically (temp file + rename); its size [B]."""
    path = Path(path)
    data = arrays(run)
    tmp = path.with_name(f".tmp.{os.getpid()}.{path.name}")
    with open(tmp, "wb") as fh:
        np.savez_compressed(fh, **data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path.stat().st_size


def load(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """``(meta, arrays)`` of a compact state file; :class:`CompactStateError` naming it if unreadable."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
        meta = json.loads(data.pop("meta").tobytes().decode("utf-8"))
        missing = [k for k in GRAIN_ARRAYS + CONTACT_ARRAYS + ENGINE_ARRAYS if k not in data]
        if missing:
            raise ValueError(f"no array {missing[0]!r}")
        if meta.get("format") != FORMAT:
            raise ValueError(f"format {meta.get('format')!r}, this code reads {FORMAT}")
        n, m = len(data["grain_id"]), len(data["contact_ids"])
        for k in GRAIN_ARRAYS:
            if len(data[k]) != n:
                raise ValueError(f"{k} has {len(data[k])} rows for {n} grains")
        for k in CONTACT_ARRAYS:
            if len(data[k]) != m:
                raise ValueError(f"{k} has {len(data[k])} rows for {m} contacts")
        for key in ("iter", "time", "dt", "n_bodies", "n_facets", "engine_labels", "params", "state"):
            if key not in meta:
                raise ValueError(f"no {key!r} in its header")
    except CompactStateError:
        raise
    except Exception as exc:  # truncated zip, bad JSON, wrong layout: all say the file is unusable
        raise CompactStateError(f"{path}: not a readable compact state ({type(exc).__name__}: {exc})") from None
    return meta, data


def restore(path: Path, run) -> dict:
    """Rebuild the scene of ``run`` (a fresh ``repose.Repose``) from the compact state at ``path``.

    The scene is built as ``Repose.build`` does (materials, facets, engines, in that
    order: the same ids), without grains; ``O.iter`` and ``O.time`` (no setters) come from
    stepping the engine-less scene ``iter`` times at the run's ``dt``; every grain is
    rebuilt from its creation pose in id order, with placeholders for the ids of erased
    grains, then set to its saved state with its members moved as ``Clump::moveMembers``
    does; the engines go back in with their PyRunner counters; every real contact is made
    again with ``utils.createInteraction``, in the saved order, and given its saved state;
    one whose sphere has left its facet since is made virtual, without geometry or physics
    (:func:`_left_its_facet`: the law resets it at the next step without a force).

    Returns the header (``meta``) with ``contacts_virtual``, the number made virtual; raises
    :class:`CompactStateError` naming the file when the state does not fit this run
    (parameters, time step, ids).
    """
    import yade
    from yade import utils
    from yade.wrapper import PyRunner

    path = Path(path)
    meta, a = load(path)

    def bad(msg: str) -> CompactStateError:
        return CompactStateError(f"{path}: {msg}")

    import params as P
    if not P.same_run(meta["params"], run.p):
        raise bad("holds a run of other parameters")
    run.build(grains=False)
    O = run.O
    if O.dt != meta["dt"]:
        raise bad(f"time step {meta['dt']!r} s, this run's is {O.dt!r} s")
    if len(run.facets) != meta["n_facets"] or len(O.bodies) != meta["n_facets"]:
        raise bad(f"{meta['n_facets']} facets, this scene has {len(run.facets)}")
    engines = list(O.engines)
    O.engines = []
    if meta["iter"] > 0:
        O.run(int(meta["iter"]), True)
    if O.iter != meta["iter"] or O.time != meta["time"]:
        raise bad(f"stepping to step {meta['iter']} gave t = {O.time!r} s, not {meta['time']!r} s")

    V, Q = yade.Vector3, yade.Quaternion
    n_members = len(run.model.template)
    holes: list[int] = []

    def fill(upto: int) -> None:  # placeholders for erased ids below ``upto``
        while len(O.bodies) < upto:
            holes.append(O.bodies.append(utils.sphere((0.0, 0.0, -1.0), 1e-4, material=run.model.quinoa)))

    for k, cid in enumerate(a["grain_id"].tolist()):
        fill(cid - n_members)
        pose = a["grain_pose"][k].tolist()
        got = run.model.add_grain(tuple(pose[:3]), tuple(pose[3:]))
        if got != cid:
            raise bad(f"grain {cid} rebuilt as body {got}")
    if len(O.bodies) > meta["n_bodies"]:
        raise bad(f"{len(O.bodies)} bodies rebuilt, the state had {meta['n_bodies']}")
    fill(meta["n_bodies"])
    for h in holes:
        O.bodies.erase(h)
    for k, cid in enumerate(a["grain_id"].tolist()):
        b = O.bodies[cid]
        st = b.state
        w, x, y, z = a["grain_ori"][k].tolist()
        st.pos, st.ori = V(*a["grain_pos"][k].tolist()), Q(w, x, y, z)
        st.vel, st.angVel = V(*a["grain_vel"][k].tolist()), V(*a["grain_angvel"][k].tolist())
        st.angMom = V(*a["grain_angmom"][k].tolist())
        for mid, (rel_pos, rel_ori) in b.shape.members.items():  # Clump::moveMembers
            ms = O.bodies[mid].state
            ms.pos = st.pos + st.ori * rel_pos
            ms.ori = st.ori * rel_ori
            ms.vel = st.vel + st.angVel.cross(ms.pos - st.pos)
            ms.angVel = st.angVel

    O.engines = engines
    runners = [(k, e) for k, e in enumerate(O.engines) if isinstance(e, PyRunner)]
    if [k for k, _ in runners] != a["engine_index"].tolist() or \
            [e.label or e.command for _, e in runners] != meta["engine_labels"]:
        raise bad(f"PyRunners {meta['engine_labels']}, this run has {[e.label or e.command for _, e in runners]}")
    for (_, e), (it, virt, done) in zip(runners, a["engine_counters"].tolist()):
        e.iterLast, e.virtLast, e.nDone = int(it), virt, int(done)

    virtual = 0
    for k, (id1, id2) in enumerate(a["contact_ids"].tolist()):
        try:
            i = utils.createInteraction(id1, id2)
        except Exception as exc:
            if _left_its_facet(O, id1, id2):
                utils.createInteraction(id1, id2, True)  # virtualI: its place in the order kept
                virtual += 1
                continue
            raise bad(f"contact {id1}-{id2} cannot be made again ({exc})") from None
        i.geom.normal = V(*a["contact_normal"][k].tolist())
        ph = i.phys
        ph.shearElastic = V(*a["contact_shear"][k].tolist())
        ph.momentBend = V(*a["contact_moment"][k].tolist())
        ph.maxBendPl, ph.kr = float(a["contact_cap"][k]), float(a["contact_kr"][k])

    state = meta["state"]
    state["poses"] = {str(c): p for c, p in zip(a["grain_id"].tolist(), a["grain_pose"].tolist())}
    run.state = state
    run.rng = run.np.random.default_rng()
    run.rng.bit_generator.state = state["rng"]
    meta["contacts_virtual"] = virtual
    return meta


def _left_its_facet(O, id1: int, id2: int) -> bool:
    """Whether a saved contact that YADE will not make again is a sphere that has left its facet.

    The state is saved after ``NewtonIntegrator`` has moved the grains, so a real contact
    may be one whose sphere has just left a facet (3e-11 to 4e-8 m off the chassis in the
    full-size proof runs at t = 0.70 s).  Forced or not, ``Ig2_Facet_Sphere_ScGeom::go``
    makes no new facet contact at ``penetrationDepth <= 0``; the uninterrupted run
    recomputes the old one's geometry at the next step, finds ``penetrationDepth < 0``,
    and ``Law2_ScGeom_MindlinPhys_Mindlin`` has it reset, with no force (``neverErase`` is
    off), to a virtual interaction that stays at its place in the container (YADE
    2023.02a, pkg/dem/Ig2_Facet_Sphere_ScGeom.cpp and HertzMindlin.cpp).  A virtual
    interaction made at once in its place gives the same next step; made later by the
    collider at the end of the container, it would change the order in which that grain's
    forces are summed once it touches again (seen at full size: a difference of 3e-20
    after 33 steps).  Any other refusal is an error.
    """
    from yade.wrapper import Facet, Sphere

    b1, b2 = O.bodies[id1], O.bodies[id2]
    if b1 is None or b2 is None:
        return False
    return {type(b1.shape), type(b2.shape)} == {Facet, Sphere}


def sizes(data: dict[str, np.ndarray]) -> dict[str, int]:
    """Compressed bytes of the grain arrays, the contact arrays and the rest, each alone."""
    def packed(names) -> int:
        buf = io.BytesIO()
        np.savez_compressed(buf, **{k: data[k] for k in names})
        return len(buf.getvalue())
    rest = [k for k in data if k not in GRAIN_ARRAYS + CONTACT_ARRAYS]
    return {"grains": packed(GRAIN_ARRAYS), "contacts": packed(CONTACT_ARRAYS), "rest": packed(rest)}
