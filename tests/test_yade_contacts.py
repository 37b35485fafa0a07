"""Contact checks against theory, with the very functors, materials and fixes of the study.

Real YADE runs (Debian's yade 2023.02a) at the paper's moduli (E = 390 / 2350 MPa)
and time step (0.20 T_R); each scene is one or two bodies and takes seconds.
"""
from __future__ import annotations

import json
import math
import subprocess

import pytest

from analysis import contract
from analysis.paths import YADE_PYTHON
from tests.yaderun import check

pytestmark = pytest.mark.yade


@pytest.mark.parametrize("body", ["sphere", "clump"])
@pytest.mark.parametrize("e", [0.32, 0.455, 0.68])  # Table 2 range of D and the measured 0.455
def test_drop_on_pla_rebounds_with_input_restitution(body: str, e: float) -> None:
    res = check("drop", "--body", body, "--target", "pla", "--e", str(e))
    # Measured the lab's way, e = sqrt(h/H) from the rebound apex.
    assert res["e_height"] == pytest.approx(e, rel=0.03), res
    assert res["e_velocity"] == pytest.approx(res["e_height"], rel=0.01)


@pytest.mark.parametrize("e", [0.22, 0.347, 0.54])  # Table 2 range of C and the measured 0.347
def test_clump_on_quinoa_rebounds_with_quinoa_restitution(e: float) -> None:
    res = check("drop", "--body", "clump", "--target", "quinoa", "--e", str(e))
    assert res["e_height"] == pytest.approx(e, rel=0.03), res


def test_clump_without_mass_fix_bounces_more() -> None:
    """The trap the mass fix removes: Mindlin damping with the member's own mass."""
    fixed = check("drop", "--body", "clump", "--target", "pla", "--e", "0.5")
    raw = check("drop", "--body", "clump", "--target", "pla", "--e", "0.5", "--no-mass-fix")
    assert raw["e_height"] > 1.1 * fixed["e_height"], (raw, fixed)


@pytest.mark.parametrize("mu", [0.38, 0.545])
def test_grain_on_tilted_pla_holds_below_and_slides_above_atan_mu(mu: float) -> None:
    crit = math.degrees(math.atan(mu))
    below = check("tilt", "--angle-deg", str(crit - 1.0), "--mu", str(mu))
    above = check("tilt", "--angle-deg", str(crit + 1.0), "--mu", str(mu))
    assert abs(below["displacement_m"]) < 1e-6  # holds: less than a micrometre in 0.2 s
    # Slides as a Coulomb block: s = g (sin b - mu cos b) t^2 / 2.
    assert above["displacement_m"] == pytest.approx(above["free_slide_m"], rel=0.1)
    assert above["displacement_m"] > 1e-4


@pytest.mark.parametrize("mu_r,v0", [(0.05, 0.1), (0.124, 0.1), (0.19, 0.15)])
def test_rolling_sphere_stops_at_theoretical_distance(mu_r: float, v0: float) -> None:
    res = check("roll", "--mu-r", str(mu_r), "--v0", str(v0))
    assert res["distance_m"] == pytest.approx(7 * v0 ** 2 / (10 * mu_r * 9.81), rel=0.05)
    assert abs(res["final_speed"]) < 1e-3 * v0


def test_each_pair_gets_its_own_coefficients() -> None:
    res = check("pairs")
    inp, r = res["input"], res["r_member"]
    assert res["qq"] and res["qp"], "the scene must hold both kinds of contact"
    for c in res["qq"]:
        assert c["tan_friction"] == pytest.approx(inp["mu_s_qq"])
        assert c["max_bend"] == pytest.approx(inp["mu_r_qq"] * r)
    for c in res["qp"]:
        assert c["tan_friction"] == pytest.approx(inp["mu_s_qp"])
        assert c["max_bend"] == pytest.approx(inp["mu_r_qp"] * r)
    # Restitution 0.3 vs 0.6: more damping in quinoa-quinoa contacts.
    assert res["qq"][0]["betan"] > 1.5 * res["qp"][0]["betan"]


def yade_json(code: str):
    """Run ``code`` under YADE's python (yade_scripts/ on its module path) and return its last line's JSON."""
    cp = subprocess.run([str(YADE_PYTHON), "-c", code], capture_output=True, text=True, timeout=300,
                        env=contract.yade_env())
    assert cp.returncode == 0, cp.stderr[-2000:]
    return json.loads(cp.stdout.strip().splitlines()[-1])


@pytest.mark.yade
def test_rolling_springs_from_other_moduli_equal_those_of_the_stiff_grains() -> None:
    # kr = 2.25 k_n (mu_r R*)^2 with k_n of the rolling moduli: a 2 MPa grain given the
    # 390 MPa rolling moduli has the 390 MPa grain's springs, and its own are softer
    # by (E*_2 / E*_390)^(2/3) (Hertz k_n at a fixed load).
    code = (
        "import json; import params as P, quinoa as Q\n"
        "m = dict(P.TABLE2_MIDDLE)\n"
        "k = lambda **o: (lambda M: (M.kr_qq, M.kr_qp))(Q.Model(P.resolve(dict(m, **o))))\n"
        "print(json.dumps([k(), k(young_quinoa=2e6, young_pla=12e6),\n"
        "                  k(young_quinoa=2e6, young_pla=12e6, rolling_young_quinoa=390e6, rolling_young_pla=2350e6)]))\n")
    stiff, soft, soft_kr = yade_json(code)
    assert soft_kr == pytest.approx(stiff, rel=1e-12)
    assert soft[0] / stiff[0] == pytest.approx((2e6 / 390e6) ** (2.0 / 3.0), rel=1e-9)


def test_pla_contact_without_rolling_friction_keeps_no_moment_of_its_first_steps() -> None:
    # A sphere rolling on PLA from its contact's first step: until the first fix (every
    # rolling_fix_period steps) the contact has the quinoa-quinoa spring and cap and stores
    # mu_r_qq 1.5 r |Fn|.  At mu_r_qp = 0 the fix must clear it: YADE applies no cap of 0 and
    # k_r = 0 freezes the moment, a constant torque (without the reset: -15 % of v0 in 10 ms).
    code = (
        "import json; import params as P, quinoa as Q\n"
        "from yade import Vector3\n"
        "from yade.wrapper import PyRunner\n"
        "m = Q.Model(P.resolve(dict(P.TABLE2_MIDDLE, profile='paper', mu_r_qp=0.0)))\n"
        "O, r, v0 = Q.O, m.r_member, 0.1\n"
        "O.dt = m.dt\n"
        "plate = Q.facet([(-0.05, -0.05, 0.0), (0.15, -0.05, 0.0), (-0.05, 0.15, 0.0)], m.pla)\n"
        "st = O.bodies[O.bodies.append(Q.utils.sphere((0.0, 0.0, r - 1e-8), r, material=m.quinoa))].state\n"
        "st.vel, st.angVel = Vector3(v0, 0.0, 0.0), Vector3(0.0, v0 / r, 0.0)\n"
        "fix = lambda: m.fix_pla_contacts([plate])\n"
        "O.engines = m.engines([PyRunner(iterPeriod=m.p['rolling_fix_period'], command='fix()')])\n"
        "arm = lambda: [i.phys.momentBend.norm() / (i.phys.normalForce.norm() * r) for i in O.interactions if i.isReal]\n"
        "O.run(m.p['rolling_fix_period'] - 1, True)\n"
        "before = arm()\n"
        "O.run(int(0.01 / O.dt), True)\n"
        "print(json.dumps({'before': before, 'after': arm(), 'speed': st.vel[0] / v0, 'mu_r_qq': m.p['mu_r_qq']}))\n")
    res = yade_json(code)
    assert res["before"] == pytest.approx([1.5 * res["mu_r_qq"]])  # stored, at the quinoa-quinoa cap
    assert res["after"] == [0.0]
    assert res["speed"] == pytest.approx(1.0, abs=1e-3)  # rolls on freely
