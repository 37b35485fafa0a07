"""Contact checks against theory, with the very functors, materials and fixes of the study.

Real YADE runs (Debian's yade 2023.02a) at the paper's moduli (E = 390 / 2350 MPa) and
time step (0.25 T_R, the paper's repose model), the rolling checks at `fast`'s and `mid`'s
too, for the study's rolling (EDEM's torque) and the earlier spring; each scene is one or two
bodies and takes seconds.
"""
from __future__ import annotations

import math

import pytest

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


# The rolling checks run the study's model, EDEM's standard rolling friction (rolling_model 2: a
# constant torque mu_r F_n R_i against each grain's own spin, R_i from the contact point to its
# centre of mass, applied every 2nd step with twice the torque), and the earlier spring (0: a spring
# on the relative rotation capped at mu_r R_arm F_n, R_arm = 0.788 mm the grain's mean arm), kept as
# an option.  EDEM's theory uses the arm each check measures at its contacts (contact_arm_m), held
# here to the grain's geometry by hand: a sphere r = 0.55 mm, a clump met at its rim L/2 = 0.90 mm.
SPHERE_ARM, RIM_ARM = 0.55e-3, 0.90e-3
MODELS = [2, 0]
# The study's model at every profile, the spring at `mid` only (an option now, its checks kept short).
MODEL_PROFILES = [(2, "fast"), (2, "mid"), (2, "paper"), (0, "mid")]


@pytest.mark.parametrize("model,mu_r,v0", [(2, 0.05, 0.1), (2, 0.124, 0.1), (2, 0.19, 0.15), (0, 0.124, 0.1)])
def test_rolling_sphere_stops_at_theoretical_distance(model: int, mu_r: float, v0: float) -> None:
    # Energy (7/10) m v0^2 spent by the moment mu_r R m g over the rotation s / r.
    res = check("roll", "--mu-r", str(mu_r), "--v0", str(v0), rolling_model=model)
    assert res["arm_m"] == pytest.approx(SPHERE_ARM if model == 2 else 0.788e-3, rel=0.01)
    theory = 7 * v0 ** 2 * 0.55e-3 / (10 * mu_r * 9.81 * res["arm_m"])
    assert res["distance_m"] == pytest.approx(theory, rel=0.05)
    assert abs(res["final_speed"]) < 1e-3 * v0


def test_rolling_arm_is_the_mean_distance_from_the_centre_of_mass_to_the_surface() -> None:
    # Hand computation for the paper's grain: members of radius r = 0.55 mm on a ring of
    # radius ~0.35 mm (a = 0.9 - 0.55, b = (0.85 - 0.55) / sin 60).  A point of the outer
    # surface lies between the face (sqrt(0.35^2 + 0.55^2) = 0.65 mm) and the rim
    # (0.35 + 0.55 = 0.90 mm) from the centre: the area-weighted mean lies inside.
    res = check("pairs")
    assert 0.65e-3 < res["arm"] < 0.90e-3
    assert res["arm"] == pytest.approx(0.788e-3, rel=0.01)  # the spring's arm


@pytest.mark.parametrize("model,profile", MODEL_PROFILES)
@pytest.mark.parametrize("body,omega", [("sphere", 20.0), ("clump", 5.0)])
def test_spin_decays_at_the_constant_torque_rate(model: int, profile: str, body: str, omega: float) -> None:
    # Sliding friction 0: the only torque about the horizontal axis is the rolling moment,
    # constant mu_r R F_n (EDEM's from the start, the spring's once it has yielded):
    # d(omega)/dt = mu_r R F_n / I.  The clump stands on one member and turns by
    # ~omega^2 / (2 a) = 5 mrad, so the lever of its weight stays below 1 % of the rolling
    # moment; the check's bound is 5 %.
    res = check("spin", "--body", body, "--omega", str(omega), profile=profile, rolling_model=model)
    assert res["points"] >= 20, res
    assert res["deceleration"] == pytest.approx(res["theory_deceleration"], rel=0.05), res
    assert res["normal_force_n"] == pytest.approx(res["weight_n"], rel=0.01)  # pressed by its weight
    if model == 2:
        assert res["contact_arm_m"] == pytest.approx(SPHERE_ARM if body == "sphere" else RIM_ARM, rel=0.01), res
    else:
        # The yield rotation the spring states (mu_r R_arm F_n / k_r) is passed within the first
        # step or two: the measured turn before the cap is at most that plus two steps' turn.
        assert res["theory_yield_rotation_rad"] < 2e-3
        assert res["yield_rotation_rad"] <= res["theory_yield_rotation_rad"] + 2 * omega * res["dt"] + 1e-9, res


@pytest.mark.parametrize("model,profile", MODEL_PROFILES)
@pytest.mark.parametrize("body", ["sphere", "clump"])
def test_oblique_impact_on_pla_takes_the_constant_torque_spin(model: int, profile: str, body: str) -> None:
    # 1 m/s at 45 deg, 1000 rad/s, sliding friction 0: the spin lost must be mu_r R J_n / I
    # (constant torque from the first instant), J_n the measured impulse.  Tolerance 3 %: the
    # spring needs mu_r R_arm F_n / k_r of turn to reach the cap at each force (~1 % of the turn
    # during the contact), EDEM's torque is applied every 2nd step over a contact of 10-20 steps.
    res = check("impact", "--body", body, "--omega", "1000", profile=profile, rolling_model=model)
    assert res["predicted_spin_loss"] < 1000.0  # the prediction is not the trivial "spin stops"
    assert res["ratio"] == pytest.approx(1.0, abs=0.03), res
    assert res["contact_steps"] >= 10
    if model == 2:  # the bounce presses the contact point in by up to a few % of r
        assert res["contact_arm_m"] == pytest.approx(SPHERE_ARM if body == "sphere" else RIM_ARM, rel=0.04), res


@pytest.mark.parametrize("model,fix_period,profile", [(2, None, "fast"), (2, None, "mid"), (2, None, "paper"),
                                                      (2, 1, "mid"), (0, None, "mid")])
@pytest.mark.parametrize("v", [0.1, 0.3, 1.0])
def test_grain_on_grain_impact_takes_the_constant_torque_spin(model: int, fix_period: int | None, profile: str,
                                                              v: float) -> None:
    # A clump hits a fixed clump head-on at 45 deg, sliding friction 0, spin 1000 v rad/s (the
    # loss stays partial: ~290 v rad/s).  The spin lost must be mu_r R J_n / I.  EDEM's torque,
    # every 2nd step (the study's) and every step: the contact lasts 19-59 steps.  The spring, also
    # in the last steps of the bounce, where Mindlin clips the damped normal force to 0 and skips
    # its cap: Model.fix_rolling sets those moments to 0 (EDEM's torque there).  Tolerance 3 %.
    res = check("impact", "--body", "clump", "--target", "grain", "--v", str(v), "--omega", str(1000 * v),
                "--mu-r", "0.12", profile=profile, rolling_model=model, fix_period=fix_period)
    assert res["predicted_spin_loss"] < 0.5 * res["omega0"]
    assert res["ratio"] == pytest.approx(1.0, abs=0.03), res
    assert res["contact_steps"] >= 10
    if model == 2:
        assert res["contact_arm_m"] == pytest.approx(RIM_ARM, rel=0.04), res


def test_grain_on_grain_impact_without_the_pass_loses_too_much_spin() -> None:
    # The same check catches the defect it guards against: with no rolling pass (period
    # 10^6 steps: never within the impact) the spring's uncapped moment at zero normal force
    # takes 11 times the constant torque's spin loss (measured, `mid`, 0.1 m/s); a pass every
    # second step still 1.3-1.4 times (docs/model.md "Rolling"): the spring needs every step.
    res = check("impact", "--body", "clump", "--target", "grain", "--v", "0.1", "--omega", "100",
                "--mu-r", "0.12", profile="mid", rolling_model=0, fix_period=1000000)
    assert res["ratio"] > 2.0, res
    every_2 = check("impact", "--body", "clump", "--target", "grain", "--v", "0.1", "--omega", "100",
                    "--mu-r", "0.12", profile="mid", rolling_model=0, fix_period=2)
    assert every_2["ratio"] > 1.15, every_2


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("body", ["sphere", "clump"])
def test_oblique_impact_at_the_corner_where_a_new_contact_borrows_the_wrong_cap(model: int, body: str) -> None:
    # mu_r,qq = 0.19, mu_r,qp = 0.03 (Table 2's extremes): a new facet contact starts with
    # 1.5 x 0.19 from Ip2, 9.5 times its own cap.  The spring with its pass every step: the spin
    # loss is still the constant torque's (measured: sphere 1.00, clump 0.98; with a pass every
    # second step 3.1 and 2.1: docs/speed.md), at 2,000 rad/s, `fast`.  EDEM's torque takes each
    # contact's own coefficient from the first pass.
    res = check("impact", "--body", body, "--omega", "2000", "--mu-r", "0.03", "--mu-r-qq", "0.19",
                profile="fast", rolling_model=model)
    assert res["predicted_spin_loss"] < 2000.0
    assert res["ratio"] == pytest.approx(1.0, abs=0.03), res


@pytest.mark.parametrize("model,profile", MODEL_PROFILES)
def test_sphere_on_a_slope_holds_below_its_rolling_angle_and_rolls_above(model: int, profile: str) -> None:
    # tan(b_c) = mu_r R / r (R = r for EDEM's torque on a sphere).  At 1.1 b_c it rolls as a body
    # with the net moment m g r (sin b - tan(b_c) cos b): s = a t^2 / 2,
    # a = (5/7) g (sin b - tan(b_c) cos b).
    below = check("slope", "--ratio", "0.9", profile=profile, rolling_model=model)
    above = check("slope", "--ratio", "1.1", profile=profile, rolling_model=model)
    assert above["displacement_m"] == pytest.approx(above["theory_m"], rel=0.05), above
    assert above["displacement_m"] > 1e-4
    if model == 2:
        # At 0.9 b_c EDEM's torque holds the sphere but for a creep at constant speed, the
        # torque's sign flipping with the spin in each pass: measured 1.6-1.8 g sin(b) dt every
        # step, 0.7-0.8 times that every 2nd step (2 um/s at `paper`); it vanishes with dt and
        # is no rolling: the second half's path is half the whole (no acceleration).
        g_dt = 9.81 * math.sin(math.radians(below["angle_deg"])) * below["dt"]
        assert abs(below["second_half_m"]) / (below["duration_s"] / 2) < 2.0 * g_dt, below
        assert below["second_half_m"] == pytest.approx(below["displacement_m"] / 2, rel=0.1), below
        assert abs(below["displacement_m"]) < 1e-2 * above["displacement_m"]  # measured at most 0.15 %
    else:
        # The cap holds the sphere: over 0.3 s it moves only while its contact takes the tilted
        # weight elastically (shear and rolling springs; measured 0.08 um at `fast`), bound
        # 1 um = r / 550, and not at all in the second half (no creep: bound 1 nm).
        assert abs(below["displacement_m"]) <= 1e-6, below
        assert abs(below["second_half_m"]) < 1e-9, below


@pytest.mark.parametrize("qq,qp", [(0.05, 0.19), (0.19, 0.05), (0.12, 0.0)])
def test_pla_rolling_cap_is_in_force_from_the_first_step(qq: float, qp: float) -> None:
    # The spring (the check runs rolling_model 0): a sphere dropped spinning onto PLA at 200 rad/s:
    # in every step of the contact, the first included, the moment the grain felt is the
    # quinoa-PLA cap mu_r_qp R_arm |F_n| -- at most, and reached: the spin turns the stiff spring
    # past the cap within a step.  The Ip2 gives a new facet contact 1.5 times the quinoa-quinoa
    # cap (0.39 of its own at qq 0.05 / qp 0.19); the pass after the interaction loop recomputes
    # that first step's moment with the right cap.
    res = check("first", "--mu-r-qq", str(qq), "--mu-r-qp", str(qp))
    assert res["steps"] >= 5
    assert res["first_ratio"] <= 1.0 + 1e-9 and res["max_ratio"] <= 1.0 + 1e-9, res
    if qp > 0.0:
        assert res["first_ratio"] == pytest.approx(1.0, abs=1e-9), res
    assert res["caps"] == [pytest.approx(res["cap_qp"])]
    if qp == 0.0:
        assert res["spin_change"] == pytest.approx(0.0, abs=1e-6)  # no rolling moment on PLA at all


@pytest.mark.parametrize("model", MODELS)
def test_each_pair_gets_its_own_coefficients(model: int) -> None:
    res = check("pairs", rolling_model=model)
    inp, arm = res["input"], res["arm"]
    assert res["rolling_model"] == model
    assert res["qq"] and res["qp"], "the scene must hold both kinds of contact"
    for kind in ("qq", "qp"):
        for c in res[kind]:
            assert c["tan_friction"] == pytest.approx(inp[f"mu_s_{kind}"])
            if model == 2:  # EDEM's torque: each grain of the contact, the pair's coefficient
                assert c["mu_r"] == [pytest.approx(inp[f"mu_r_{kind}"])] * (2 if kind == "qq" else 1), c
                assert c["kr"] == 0.0  # Mindlin's spring off
            else:
                assert c["max_bend"] == pytest.approx(inp[f"mu_r_{kind}"] * arm)
    if model != 2:  # one rolling stiffness for both pairs
        assert {c["kr"] for c in res["qq"] + res["qp"]} == {res["qq"][0]["kr"]}
