"""Small scenes that check the study's contact model against theory.

Usage (module form of yade; prints one JSON object)::

    /usr/bin/python3 yade_scripts/contact_checks.py drop   [--body sphere|clump] [--target pla|quinoa] [--e E] [--height H]
    /usr/bin/python3 yade_scripts/contact_checks.py tilt   --angle-deg B [--mu M]
    /usr/bin/python3 yade_scripts/contact_checks.py roll   [--mu-r MR] [--v0 V]
    /usr/bin/python3 yade_scripts/contact_checks.py pairs

Every scene is built with ``quinoa.Model`` -- the materials, Ip2/Law2 functors,
clump mass fix and quinoa-PLA rolling correction of the repose test -- at the
paper's moduli and time-step fraction, the other factors at Table 2's middle
levels unless overridden.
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


def model(**overrides: float) -> Q.Model:
    """A fresh scene and the study's model at the paper profile, middle levels, ``overrides``."""
    O.reset()
    p = P.resolve(dict(P.TABLE2_MIDDLE, profile="paper", **overrides))
    m = Q.Model(p)
    O.dt = m.dt
    return m


def big_plane(m: Q.Model, z: float = 0.0, half: float = 0.05) -> int:
    """One large PLA triangle in the plane z (a single facet: no seams under the grain)."""
    return Q.facet([(-half, -half, z), (3 * half, -half, z), (-half, 3 * half, z)], m.pla)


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

    O.engines = m.engines([PyRunner(iterPeriod=1, command="watch()"),
                           PyRunner(iterPeriod=m.p["rolling_fix_period"], command="fix()")])
    globals()["watch"] = watch
    globals()["fix"] = lambda: m.fix_pla_contacts(facets)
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
    O.engines = m.engines([PyRunner(iterPeriod=m.p["rolling_fix_period"], command="fix()")])
    globals()["fix"] = lambda: m.fix_pla_contacts(facets)
    newton = [e for e in O.engines if e.label == "newton"][0]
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


def roll(mu_r: float, v0: float) -> dict:
    """A quinoa sphere launched rolling (omega = v0/r) on PLA; distance to stop vs. theory.

    With a constant resisting moment mu_r r F_n the kinetic energy
    (7/10) m v0^2 is spent over s = 7 v0^2 / (10 mu_r g).
    """
    m = model(mu_r_qp=mu_r)
    facets = [big_plane(m, half=0.2)]
    r = m.r_member
    bid = O.bodies.append(Q.utils.sphere((0, 0, r), r, material=m.quinoa))
    O.engines = m.engines([PyRunner(iterPeriod=m.p["rolling_fix_period"], command="fix()")])
    globals()["fix"] = lambda: m.fix_pla_contacts(facets)
    O.run(int(0.02 / O.dt), True)  # settle on the plane
    st = O.bodies[bid].state
    x0 = st.pos[0]
    st.vel = Vector3(v0, 0, 0)
    st.angVel = Vector3(0, v0 / r, 0)
    theory = 7.0 * v0 ** 2 / (10.0 * mu_r * Q.GRAVITY)
    t_stop = 1.4 * v0 / (mu_r * Q.GRAVITY)
    chunk = max(1, int(0.01 / O.dt))
    while O.time < 3.0 * t_stop + 0.05:
        O.run(chunk, True)
        if abs(st.vel[0]) < 1e-4 * v0:
            break
    return {"check": "roll", "mu_r": mu_r, "v0": v0, "distance_m": st.pos[0] - x0,
            "theory_m": theory, "final_speed": st.vel[0]}


def pairs() -> dict:
    """Two grains touching each other and the PLA floor: the physics of each contact kind."""
    m = model(restitution_qq=0.3, restitution_qp=0.6, mu_s_qq=0.3, mu_s_qp=0.6,
              mu_r_qq=0.05, mu_r_qp=0.15)
    facets = [big_plane(m)]
    t = m.p["grain_thickness"]
    m.add_grain((0.0, 0.0, t / 2.0 - 1e-5), (1.0, 0.0, 0.0, 0.0))
    m.add_grain((0.0, 0.0, 1.5 * t - 3e-5), (1.0, 0.0, 0.0, 0.0))
    O.engines = m.engines()
    O.run(1, True)
    m.fix_pla_contacts(facets)
    out: dict = {"check": "pairs", "qq": [], "qp": []}
    for i in O.interactions:
        if not i.isReal:
            continue
        kind = "qp" if i.id1 in facets or i.id2 in facets else "qq"
        out[kind].append({"tan_friction": i.phys.tangensOfFrictionAngle, "max_bend": i.phys.maxBendPl,
                          "betan": i.phys.betan, "kr": i.phys.kr})
    out["r_member"] = m.r_member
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
    sub.add_parser("pairs", help="contact physics of quinoa-quinoa vs quinoa-PLA contacts")
    a = ap.parse_args(argv)
    if a.check == "drop":
        res = drop(a.body, a.target, a.e, a.height, mass_fix=not a.no_mass_fix)
    elif a.check == "tilt":
        res = tilt(a.angle_deg, a.mu)
    elif a.check == "roll":
        res = roll(a.mu_r, a.v0)
    else:
        res = pairs()
    print(json.dumps(res))
    return 0


if __name__ == "__main__":
    from runfiles import exit_now

    exit_now(main())
