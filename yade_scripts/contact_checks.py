"""Small scenes that check the study's contact model against theory.

Usage (module form of yade; prints one JSON object)::

    /usr/bin/python3 yade_scripts/contact_checks.py drop   [--body sphere|clump] [--target pla|quinoa] [--e E] [--height H]
    /usr/bin/python3 yade_scripts/contact_checks.py tilt   --angle-deg B [--mu M]
    /usr/bin/python3 yade_scripts/contact_checks.py roll   [--mu-r MR] [--v0 V]
    /usr/bin/python3 yade_scripts/contact_checks.py spin   [--body sphere|clump] [--mu-r MR] [--omega W]
    /usr/bin/python3 yade_scripts/contact_checks.py impact [--body sphere|clump] [--target pla|quinoa|grain] [--mu-r MR] [--v V] [--omega W] [--mu-r-qq G]
    /usr/bin/python3 yade_scripts/contact_checks.py slope  --ratio X [--mu-r MR]
    /usr/bin/python3 yade_scripts/contact_checks.py first  [--mu-r-qq A] [--mu-r-qp B]
    /usr/bin/python3 yade_scripts/contact_checks.py pairs

Every scene is built with ``quinoa.Model`` -- the materials, Ip2/Law2 functors,
clump mass fix and rolling pass of the repose test -- at the moduli and time-step
fraction of ``--profile`` (default ``paper``), the other factors at Table 2's middle
levels unless overridden.  ``--rolling-model N`` and ``--fix-period K`` (before the
check's name) run the rolling checks with another ``rolling_model`` or
``rolling_fix_period`` than the study's (the spring models 0 and 1 with a pass every
step unless told).  The rolling checks set the sliding friction to 0 where the
rolling torque is to be seen alone; their theory uses each contact's own arm for EDEM's
torque (measured in the scene and reported as ``contact_arm_m``), the grain's mean arm
for the spring (``arm_m``: the arm the theory used).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import params as P  # noqa: E402
import quinoa as Q  # noqa: E402
from yade import Vector3  # noqa: E402
from yade.wrapper import PyRunner  # noqa: E402

O = Q.O


def model(profile: str = "paper", **overrides: float) -> Q.Model:
    """A fresh scene and the study's model at ``profile``, middle levels, ``overrides``."""
    O.reset()
    p = P.resolve(dict(P.TABLE2_MIDDLE, profile=profile, **overrides))
    m = Q.Model(p)
    O.dt = m.dt
    return m


def big_plane(m: Q.Model, z: float = 0.0, half: float = 0.05) -> int:
    """One large PLA triangle in the plane z (a single facet: no seams under the grain)."""
    return Q.facet([(-half, -half, z), (3 * half, -half, z), (-half, 3 * half, z)], m.pla)


def _engines(m: Q.Model, facets: list[int], extra: list | None = None):
    """Install the study's engines (``extra`` after the integrator), the rolling pass knowing the PLA ``facets``.

    Returns the integrator (``NewtonIntegrator``), whose gravity some scenes tilt.
    """
    ids = frozenset(facets)
    globals()["fix"] = lambda: m.fix_rolling(ids)
    O.engines = m.engines(extra or [], fix_command="fix()")
    return [e for e in O.engines if e.label == "newton"][0]


def drop(body: str, target: str, e: float, height: float, mass_fix: bool = True) -> dict:
    """Drop a sphere or a clump (one member lowest, under its centre of mass) from ``height``.

    The clump is turned so that its member at +x points down: the contact
    normal passes through the centre of mass and the impact spins nothing.
    Restitution is measured as the lab does, e = sqrt(h/H) from the first
    rebound apex, and from the velocities just before and after contact.
    """
    key = "restitution_qp" if target == "pla" else "restitution_qq"
    m = model(**{key: e})
    facets: list[int] = []
    if target == "pla":
        facets.append(big_plane(m))
        floor = 0.0
    else:
        tid = O.bodies.append(Q.utils.sphere((0, 0, -m.r_member), m.r_member, material=m.quinoa, fixed=True))
        floor = O.bodies[tid].state.pos[2] + m.r_member
    if body == "sphere":
        bid = O.bodies.append(Q.utils.sphere((0, 0, floor + m.r_member + height), m.r_member,
                                             material=m.quinoa))
        lowest = m.r_member
    else:
        # -90 deg about y turns the member at -x straight down. Created in place:
        # moving a clump after creation leaves its members behind for one step.
        s = math.sqrt(0.5)
        lowest = m.p["grain_length"] / 2.0
        bid = m.add_grain((0.0, 0.0, floor + lowest + height), (s, 0.0, -s, 0.0), mass_fix=mass_fix)
    rec = {"v_free": None, "v_in": None, "v_out": None, "apex": None, "contact": False}
    members = [bid] if body == "sphere" else list(O.bodies[bid].shape.members.keys())

    def watch() -> None:
        st = O.bodies[bid].state
        touching = any(i.isReal for k in members for i in O.bodies[k].intrs())
        if not touching and not rec["contact"]:
            rec["v_free"] = -st.vel[2]  # last speed before the contact
        if touching and not rec["contact"]:
            rec["contact"], rec["v_in"] = True, rec["v_free"]
        elif not touching and rec["contact"] and rec["v_out"] is None:
            rec["v_out"] = st.vel[2]
        if rec["v_out"] is not None and st.vel[2] <= 0.0:
            rec["apex"] = st.pos[2] - floor - lowest
            O.pause()

    globals()["watch"] = watch
    _engines(m, facets, [PyRunner(iterPeriod=1, command="watch()")])
    O.run(int(1.0 / O.dt), True)
    e_h = math.sqrt(rec["apex"] / height) if rec["apex"] is not None and rec["apex"] > 0 else None
    e_v = rec["v_out"] / rec["v_in"] if rec["v_out"] is not None else None
    return {"check": "drop", "body": body, "target": target, "e_input": e, "height_m": height,
            "mass_fix": mass_fix,
            "e_height": e_h, "e_velocity": e_v, "v_in": rec["v_in"], "v_out": rec["v_out"]}


def tilt(angle_deg: float, mu: float, duration: float = 0.2) -> dict:
    """A grain lying flat on a PLA plane tilted by ``angle_deg``: does it slide?

    The plane stays horizontal and gravity is tilted instead (the same
    mechanics).  The grain first settles under normal gravity.
    """
    m = model(mu_s_qp=mu)
    facets = [big_plane(m)]
    bid = m.add_grain((0.0, 0.0, m.p["grain_thickness"] / 2.0 + 1e-6), (1.0, 0.0, 0.0, 0.0))
    newton = _engines(m, facets)
    O.run(int(0.05 / O.dt), True)
    start = Vector3(O.bodies[bid].state.pos)
    b = math.radians(angle_deg)
    newton.gravity = Vector3(Q.GRAVITY * math.sin(b), 0.0, -Q.GRAVITY * math.cos(b))
    O.run(int(duration / O.dt), True)
    d = O.bodies[bid].state.pos - start
    g_s = Q.GRAVITY * (math.sin(b) - mu * math.cos(b))
    return {"check": "tilt", "angle_deg": angle_deg, "mu": mu, "critical_deg": math.degrees(math.atan(mu)),
            "displacement_m": d[0], "duration_s": duration,
            "free_slide_m": 0.5 * max(g_s, 0.0) * duration ** 2}


def roll(mu_r: float, v0: float, profile: str = "paper", **settings: float) -> dict:
    """A quinoa sphere launched rolling (omega = v0/r) on PLA; distance to stop vs. theory.

    With a constant resisting moment mu_r R F_n (R the model's arm: R_arm for the spring,
    the contact's r for EDEM's torque) the kinetic energy (7/10) m v0^2 is spent over a
    rotation s / r: s = 7 v0^2 r / (10 mu_r g R).
    """
    m = model(profile, **settings, mu_r_qp=mu_r)
    facets = [big_plane(m, half=0.2)]
    r = m.r_member
    bid = O.bodies.append(Q.utils.sphere((0, 0, r), r, material=m.quinoa))
    _engines(m, facets)
    O.run(int(0.02 / O.dt), True)  # settle on the plane
    st = O.bodies[bid].state
    x0 = st.pos[0]
    st.vel = Vector3(v0, 0, 0)
    st.angVel = Vector3(0, v0 / r, 0)
    arm = _theory_arm(m, r)  # a sphere's contact point lies r from its centre (overlap ~1e-4 r)
    theory = 7.0 * v0 ** 2 * r / (10.0 * mu_r * Q.GRAVITY * arm)
    t_stop = 1.4 * v0 * r / (mu_r * Q.GRAVITY * arm)
    chunk = max(1, int(0.01 / O.dt))
    while O.time < 3.0 * t_stop + 0.05:
        O.run(chunk, True)
        if abs(st.vel[0]) < 1e-4 * v0:
            break
    return {"check": "roll", "mu_r": mu_r, "v0": v0, "distance_m": st.pos[0] - x0,
            "theory_m": theory, "final_speed": st.vel[0], "arm_m": arm}


def _body(m: Q.Model, body: str, z_floor: float, lift: float = 0.0) -> tuple[int, float, float]:
    """A sphere, or a clump standing on one member (ring axis along x), above ``z_floor``.

    Returns the body id, the distance from its centre to its lowest point [m] and its
    moment of inertia about the world x axis [kg m^2].
    """
    if body == "sphere":
        r = m.r_member
        bid = O.bodies.append(Q.utils.sphere((0.0, 0.0, z_floor + r + lift), r, material=m.quinoa))
        return bid, r, O.bodies[bid].state.inertia[0]
    s = math.sqrt(0.5)  # -90 deg about y: the member at -x points down, the ring axis along x
    low = m.p["grain_length"] / 2.0
    bid = m.add_grain((0.0, 0.0, z_floor + low + lift), (s, 0.0, -s, 0.0))
    return bid, low, O.bodies[bid].state.inertia[2]  # body z (ring axis) is world x


def _set_spin(st, omega: Vector3) -> None:
    """Give a body the world angular velocity ``omega``; a clump (aspherical) is integrated from
    its angular momentum, so that is set too (setting angVel alone is overwritten)."""
    local = st.ori.conjugate() * omega
    st.angMom = st.ori * Vector3(st.inertia[0] * local[0], st.inertia[1] * local[1], st.inertia[2] * local[2])
    st.angVel = omega


def _each_step(hook, max_steps: int) -> None:
    """Run up to ``max_steps`` steps calling ``hook()`` after each; it returns True to stop.

    A PyRunner at the end of the engines (one ``O.run`` in all: ``O.run(1)`` per step costs
    more than the step of these one-body scenes).
    """
    def call() -> None:
        if hook():
            O.pause()

    globals()["_step_hook"] = call
    O.engines = O.engines + [PyRunner(iterPeriod=1, initRun=True, command="_step_hook()")]
    O.run(max_steps, True)
    O.engines = O.engines[:-1]


def _contacts(bid: int) -> list:
    b = O.bodies[bid]
    ids = list(b.shape.members.keys()) if b.isClump else [bid]
    return [i for k in ids for i in O.bodies[k].intrs() if i.isReal]


def _theory_arm(m: Q.Model, contact_arm: float) -> float:
    """The arm of the rolling torque in theory [m]: the grain's mean arm R_arm for the spring
    (``rolling_model`` 0), the contact's own R_i for 1 and 2 (EDEM's: contact point to centre
    of mass, measured in the scene as the checks go, so that the tests can hold it to the
    grain's geometry by hand)."""
    return m.arm if m.p["rolling_model"] == 0 else contact_arm


def _arm_sums(cs: list, centre) -> tuple[float, float]:
    """``(sum F_n, sum F_n R_i)`` over contacts ``cs`` of one body whose centre of mass is ``centre``."""
    f = fr = 0.0
    for i in cs:
        fn = i.phys.normalForce.norm()
        f += fn
        fr += fn * (i.geom.contactPoint - centre).norm()
    return f, fr


def spin(body: str, mu_r: float, omega0: float, profile: str = "paper", **settings: float) -> dict:
    """A sphere or clump resting on PLA by its weight, spun about a horizontal axis.

    Sliding friction 0: the only torque about the axis is the rolling moment (and,
    for the clump, the small lever of its weight as the lowest member turns).  Once
    the spring has yielded (moment at the cap; EDEM's torque from the start) the spin
    falls at the constant rate mu_r R F_n / I (R: :func:`_theory_arm`); fitted by least
    squares on omega(t) from the yield to 20 % of the spin left.
    """
    m = model(profile, **settings, mu_s_qp=0.0, mu_r_qp=mu_r)
    facets = [big_plane(m)]
    bid, _, inertia = _body(m, body, 0.0)
    _engines(m, facets)
    O.run(int(0.02 / O.dt), True)  # settle: F_n = m g
    st = O.bodies[bid].state
    _set_spin(st, Vector3(omega0, 0.0, 0.0))
    t, w, fn, fr, moment, ori0 = [], [], [], [], [], Q.yade.Quaternion(st.ori)
    yield_rot = None
    t0 = O.time
    spring = m.p["rolling_model"] != 2  # EDEM's torque has no spring to yield: in force from the start

    def record() -> bool:
        nonlocal yield_rot
        cs = _contacts(bid)
        f, f_arm = _arm_sums(cs, st.pos)
        mb = sum(i.phys.momentBend.norm() for i in cs) if spring else m.cap_qp * f
        t.append(O.time - t0), w.append(st.angVel[0]), fn.append(f), fr.append(f_arm), moment.append(mb)
        if yield_rot is None and mb >= 0.999 * m.cap_qp * f:
            yield_rot = (st.ori * ori0.conjugate()).toAxisAngle()[1]
        return st.angVel[0] <= 0.0

    _each_step(record, int(1.0 / O.dt))
    import numpy as np

    t, w, fn = np.array(t), np.array(w), np.array(fn)
    k0 = int(np.argmax(np.array(moment) >= 0.999 * m.cap_qp * fn))
    sel = (np.arange(len(w)) >= k0) & (w >= 0.2 * omega0)
    slope = float(np.polyfit(t[sel], w[sel], 1)[0]) if sel.sum() >= 3 else float("nan")
    contact_arm = float(np.array(fr)[sel].sum() / fn[sel].sum()) if sel.any() else float("nan")
    arm = _theory_arm(m, contact_arm)
    theory = mu_r * arm * float(fn[sel].mean()) / inertia if sel.any() else float("nan")
    return {"check": "spin", "body": body, "profile": profile, "mu_r": mu_r, "omega0": omega0,
            "deceleration": -slope, "theory_deceleration": theory, "points": int(sel.sum()),
            "yield_rotation_rad": yield_rot, "theory_yield_rotation_rad": m.cap_qp * float(fn[0]) / m.kr,
            "normal_force_n": float(fn[sel].mean()) if sel.any() else None, "weight_n": st.mass * Q.GRAVITY,
            "arm_m": arm, "contact_arm_m": contact_arm, "k_r": m.kr, "dt": O.dt}


def impact(body: str, mu_r: float, v: float, omega0: float, profile: str = "paper",
           angle_deg: float = 45.0, target: str = "pla", **settings: float) -> dict:
    """An oblique impact on a plane at speed ``v`` [m/s], ``angle_deg`` from the normal, spin ``omega0``.

    Sliding friction 0 and no gravity, so the spin changes only by the rolling moment
    and, for the clump, by the lever of the normal force as its lowest member turns
    away from under the centre (measured in the same impact with mu_r = 0 and
    subtracted).  A constant torque mu_r R F_n opposing the spin from the first
    instant takes mu_r R J_n / I off it, J_n the normal impulse, as long as the
    spin does not reach 0 (R: :func:`_theory_arm`, the contact's arm averaged over the
    bounce, F_n-weighted).  ``target="quinoa"``: the plane is of quinoa (a sphere-facet
    contact: YADE's geometry gives it 1.5 times a grain-on-grain cap, so it is no test of
    the quinoa-quinoa rolling).  ``target="grain"``: the plane is replaced by a fixed clump
    standing on one member, the moving clump's lowest member above its highest, so the two
    grains meet head-on (centres of mass on the contact normal): the quinoa-quinoa contact of
    a heap.  ``settings``: other inputs of the model (e.g. ``mu_r_qq``, ``rolling_fix_period``).
    """
    out = {"check": "impact", "body": body, "target": target, "profile": profile, "mu_r": mu_r, "v": v,
           "omega0": omega0}
    for name, mr in (("geometry", 0.0), ("rolling", mu_r)):
        key = "qp" if target == "pla" else "qq"
        m = model(profile, **{**settings, f"mu_s_{key}": 0.0, f"mu_r_{key}": mr})
        facets = []
        if target == "grain":
            low = m.p["grain_length"] / 2.0
            s = math.sqrt(0.5)  # as _body's clump: the member at +x points up, the ring axis along x
            O.bodies[m.add_grain((0.0, 0.0, -low), (s, 0.0, -s, 0.0))].dynamic = False
        else:
            plane = big_plane(m, half=0.2)
            if target == "quinoa":
                O.bodies[plane].material = O.materials[m.quinoa]
            else:
                facets = [plane]
        bid, _, inertia = _body(m, body, 0.0, lift=1e-5)
        newton = _engines(m, facets)
        newton.gravity = Vector3(0.0, 0.0, 0.0)  # the impact alone: no weight before or after
        st = O.bodies[bid].state
        a = math.radians(angle_deg)
        st.vel = Vector3(0.0, v * math.sin(a), -v * math.cos(a))
        _set_spin(st, Vector3(omega0, 0.0, 0.0))
        v_in = st.vel[2]
        seen = {"touched": False, "steps": 0, "f": 0.0, "f_arm": 0.0}

        def record() -> bool:
            cs = _contacts(bid)
            c = bool(cs)
            f, f_arm = _arm_sums(cs, st.pos)
            seen["f"] += f
            seen["f_arm"] += f_arm
            seen["steps"] += c
            seen["touched"] |= c
            return seen["touched"] and not c

        _each_step(record, int(0.1 / O.dt))
        steps = seen["steps"]
        out[f"spin_loss_{name}"] = omega0 - st.angVel[0]
        out["normal_impulse"] = st.mass * (st.vel[2] - v_in)
        out["contact_arm_m"] = seen["f_arm"] / seen["f"] if seen["f"] > 0 else float("nan")
        arm = _theory_arm(m, out["contact_arm_m"])
        out["contact_steps"], out["restitution"], out["k_r"], out["arm_m"] = steps, -st.vel[2] / v_in, m.kr, arm
        out["predicted_spin_loss"] = min(mu_r * arm * out["normal_impulse"] / inertia, omega0)
    out["spin_loss"] = out["spin_loss_rolling"] - out["spin_loss_geometry"]
    out["ratio"] = out["spin_loss"] / out["predicted_spin_loss"]
    return out


def slope(ratio: float, mu_r: float, duration: float = 0.3, profile: str = "paper", **settings: float) -> dict:
    """A sphere at rest on PLA under gravity tilted to ``ratio`` times its rolling angle.

    Rolling starts where the weight's moment about the contact, m g sin(b) r, exceeds
    the cap mu_r R m g cos(b): tan(b_c) = mu_r R / r (R: :func:`_theory_arm`, r for a
    sphere's own arm).  Sliding friction is the
    quinoa-PLA one (0.49 at the middle level, far above tan(b_c)): the sphere rolls or
    stays.  Returns the distance travelled over ``duration`` [s] after tilting.
    """
    m = model(profile, **settings, mu_r_qp=mu_r)
    facets = [big_plane(m, half=0.2)]
    r = m.r_member
    bid = O.bodies.append(Q.utils.sphere((0, 0, r), r, material=m.quinoa))
    newton = _engines(m, facets)
    O.run(int(0.02 / O.dt), True)
    st = O.bodies[bid].state
    x0 = st.pos[0]
    arm = _theory_arm(m, r)
    b = math.atan(ratio * mu_r * arm / r)
    newton.gravity = Vector3(Q.GRAVITY * math.sin(b), 0.0, -Q.GRAVITY * math.cos(b))
    half = int(duration / 2 / O.dt)
    O.run(half, True)
    x_half = st.pos[0]
    O.run(half, True)
    # Rolling with the net moment m g r (sin b - (mu_r R_arm / r) cos b) about the contact:
    # a = (5/7) g (sin b - (mu_r R_arm / r) cos b).
    acc = 5.0 / 7.0 * Q.GRAVITY * (math.sin(b) - mu_r * arm / r * math.cos(b))
    return {"check": "slope", "ratio": ratio, "angle_deg": math.degrees(b), "duration_s": duration,
            "displacement_m": st.pos[0] - x0, "second_half_m": st.pos[0] - x_half,
            "theory_m": 0.5 * max(acc, 0.0) * duration ** 2, "arm_m": arm, "dt": O.dt}


def first(mu_r_qq: float, mu_r_qp: float, profile: str = "paper") -> dict:
    """A sphere rolling onto PLA: is the spring's quinoa-PLA cap in force in the contact's first step?

    A check of Mindlin's spring (``rolling_model`` 0, run so whatever the profile's; EDEM's
    torque has no cap to borrow: the impact checks cover its first steps).  The sphere is dropped spinning onto the plate so that its contact is created while
    it rolls; every step of the contact records the moment the law left and the cap it
    should have: the largest ratio moment / (mu_r_qp R_arm F_n) over the contact's life.
    """
    m = model(profile, mu_r_qq=mu_r_qq, mu_r_qp=mu_r_qp, mu_s_qp=0.0, rolling_model=0, rolling_fix_period=1)
    facets = [big_plane(m)]
    r = m.r_member
    bid = O.bodies.append(Q.utils.sphere((0, 0, r + 2e-6), r, material=m.quinoa))
    st = O.bodies[bid].state
    st.vel, st.angVel = Vector3(0.0, 0.0, -0.05), Vector3(0.0, 200.0, 0.0)
    _engines(m, facets)
    ratios, caps, w_before = [], [], st.angVel[1]

    def record() -> bool:
        for i in _contacts(bid):
            limit = m.cap_qp * i.phys.normalForce.norm()
            ratios.append(i.phys.momentBend.norm() / limit if limit > 0 else i.phys.momentBend.norm())
            caps.append(i.phys.maxBendPl)
        return len(ratios) >= 200

    _each_step(record, int(0.005 / O.dt))
    return {"check": "first", "mu_r_qq": mu_r_qq, "mu_r_qp": mu_r_qp, "steps": len(ratios),
            "first_ratio": ratios[0] if ratios else None, "max_ratio": max(ratios) if ratios else None,
            "caps": sorted(set(caps)), "cap_qp": m.cap_qp, "spin_change": w_before - st.angVel[1]}


def pairs(**settings: float) -> dict:
    """Two grains touching each other and the PLA floor: the physics of each contact kind.

    Each contact's ``mu_r`` is the coefficient EDEM's torque gives it (``rolling_model`` 2:
    the lever the pass applies per newton of F_n, over the pass period and the contact's arm),
    ``max_bend`` the spring's cap (0 and 1).
    """
    m = model(restitution_qq=0.3, restitution_qp=0.6, mu_s_qq=0.3, mu_s_qp=0.6,
              mu_r_qq=0.05, mu_r_qp=0.15, **settings)
    facets = [big_plane(m)]
    t = m.p["grain_thickness"]
    m.add_grain((0.0, 0.0, t / 2.0 - 1e-5), (1.0, 0.0, 0.0, 0.0))
    m.add_grain((0.0, 0.0, 1.5 * t - 3e-5), (1.0, 0.0, 0.0, 0.0))
    _engines(m, facets)
    O.run(1, True)  # the contacts' first step, the rolling pass included
    out: dict = {"check": "pairs", "qq": [], "qp": []}
    for i in O.interactions:
        if not i.isReal:
            continue
        kind = "qp" if i.id1 in facets or i.id2 in facets else "qq"
        levers = m.levers(i, frozenset(facets))  # what the EDEM pass applies, per newton of F_n
        point, k = i.geom.contactPoint, m.p["rolling_fix_period"]
        mu_r = [a / (k * (point - O.bodies[g].state.pos).norm()) for g, a in levers]
        out[kind].append({"tan_friction": i.phys.tangensOfFrictionAngle, "max_bend": i.phys.maxBendPl,
                          "betan": i.phys.betan, "kr": i.phys.kr, "mu_r": mu_r})
    out["r_member"], out["arm"], out["rolling_model"] = m.r_member, m.arm, m.p["rolling_model"]
    out["input"] = {k: m.p[k] for k in P.FACTORS}
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="check", required=True)
    d = sub.add_parser("drop", help="restitution of a sphere or clump on PLA or quinoa")
    d.add_argument("--body", choices=["sphere", "clump"], default="sphere")
    d.add_argument("--target", choices=["pla", "quinoa"], default="pla")
    d.add_argument("--e", type=float, default=0.5, help="input restitution")
    d.add_argument("--height", type=float, default=0.01, help="drop height H [m]")
    d.add_argument("--no-mass-fix", action="store_true", help="leave YADE's clump member masses")
    t = sub.add_parser("tilt", help="grain on a tilted PLA plane")
    t.add_argument("--angle-deg", type=float, required=True)
    t.add_argument("--mu", type=float, default=0.5, help="static friction quinoa-PLA")
    r = sub.add_parser("roll", help="rolling sphere with rolling friction on PLA")
    r.add_argument("--mu-r", type=float, default=0.1)
    r.add_argument("--v0", type=float, default=0.1, help="initial speed [m/s]")
    for name, helptext in (("spin", "spin-down of a sphere or clump on PLA"),
                           ("impact", "spin after an oblique impact on PLA")):
        c = sub.add_parser(name, help=helptext)
        c.add_argument("--body", choices=["sphere", "clump"], default="sphere")
        c.add_argument("--mu-r", type=float, default=0.11)
        c.add_argument("--omega", type=float, default=20.0, help="initial spin [rad/s]")
        if name == "impact":
            c.add_argument("--v", type=float, default=1.0, help="impact speed [m/s]")
            c.add_argument("--target", choices=["pla", "quinoa", "grain"], default="pla",
                           help="a PLA plane, a quinoa plane (a facet), or a fixed grain met head-on")
            c.add_argument("--mu-r-qq", type=float, help="rolling friction quinoa-quinoa (default Table 2's middle)")
    sl = sub.add_parser("slope", help="sphere on a slope below / above its rolling angle")
    sl.add_argument("--ratio", type=float, required=True, help="tan(slope) / (mu_r R_arm / r)")
    sl.add_argument("--mu-r", type=float, default=0.11)
    fs = sub.add_parser("first", help="quinoa-PLA rolling cap in a new contact's first step")
    fs.add_argument("--mu-r-qq", type=float, default=0.05)
    fs.add_argument("--mu-r-qp", type=float, default=0.19)
    sub.add_parser("pairs", help="contact physics of quinoa-quinoa vs quinoa-PLA contacts")
    ap.add_argument("--profile", choices=sorted(P.PROFILES), default="paper",
                    help="moduli and time step of this profile (default paper)")
    ap.add_argument("--rolling-model", type=int, choices=[0, 1, 2],
                    help="params.py rolling_model of the rolling checks (roll, spin, impact, slope, pairs; "
                         "default: the study's)")
    ap.add_argument("--fix-period", type=int,
                    help="rolling_fix_period of the rolling checks: steps between rolling passes (default: the "
                         "study's for its model, 1 for the spring models)")
    a = ap.parse_args(argv)
    # The spring models (0, 1) are faithful with a pass every step only (docs/model.md "Rolling").
    model_settings = {} if a.rolling_model is None else \
        {"rolling_model": a.rolling_model} | ({"rolling_fix_period": 1} if a.rolling_model != 2 else {})
    if a.fix_period is not None:
        model_settings["rolling_fix_period"] = a.fix_period
    if a.check == "drop":
        res = drop(a.body, a.target, a.e, a.height, mass_fix=not a.no_mass_fix)
    elif a.check == "tilt":
        res = tilt(a.angle_deg, a.mu)
    elif a.check == "roll":
        res = roll(a.mu_r, a.v0, a.profile, **model_settings)
    elif a.check == "spin":
        res = spin(a.body, a.mu_r, a.omega, a.profile, **model_settings)
    elif a.check == "impact":
        extra = model_settings | ({"mu_r_qq": a.mu_r_qq} if a.mu_r_qq is not None else {})
        res = impact(a.body, a.mu_r, a.v, a.omega, a.profile, target=a.target, **extra)
    elif a.check == "slope":
        res = slope(a.ratio, a.mu_r, profile=a.profile, **model_settings)
    elif a.check == "first":
        res = first(a.mu_r_qq, a.mu_r_qp, a.profile)
    else:
        res = pairs(**model_settings)
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    from runfiles import exit_now

    exit_now(main())
