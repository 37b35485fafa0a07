"""The virtual bench tests (``yade_scripts/bench_tests.py``): rolling over the clump's rim.

Real YADE runs on the ``tiny`` profile, as in ``tests/test_bench_tests.py`` (which says why).
"""
from __future__ import annotations

import math

import pytest

pytestmark = pytest.mark.yade


# The low end and the middle of Table 2's range for H.  At 0.19 the cap (mu_r R_arm = 0.15 mm with the
# grain's mean arm R_arm) can hold the grain on one member, so the rim pose of two contacts is not reached.
@pytest.mark.parametrize("mu_r", [0.03, 0.11])
def test_grain_on_its_rim_rolls_over_its_polygon_against_the_rolling_cap(bench, mu_r: float) -> None:
    res = bench("rolling", "--pair", "qp", "--repeats", "1", mu_r_qp=mu_r)
    d = res["detail"][0]
    assert res["orientation"] == "edge" and d["rest_pose"] == "edge" and d["rest_contacts"] == 2
    assert d["motion"] == "roll" and d["roll_ratio"] > 0.8
    # Statics of tipping over the downhill member against its rolling cap mu_r R_arm |Fn|:
    # m g sin(b) h = m g cos(b) (span/2 + mu_r R_arm)  ->  tan(b) = (span/2 + mu_r R_arm) / h.
    theory = (d["rest_span_x_m"] / 2.0 + mu_r * res["rolling_arm_m"]) / d["rest_height_m"]
    assert d["tan_onset"] == pytest.approx(theory, rel=0.04)
    assert d["tan_onset"] < res["params"]["mu_s_qp"]  # it rolled before it could slide
    assert res["model"]["mean"] == d["tan_onset"]


def test_raising_input_rolling_friction_raises_rolling_onset(bench) -> None:
    lo = bench("rolling", "--pair", "qp", "--repeats", "1", mu_r_qp=0.03)["detail"][0]["tan_onset"]
    hi = bench("rolling", "--pair", "qp", "--repeats", "1", mu_r_qp=0.11)["detail"][0]["tan_onset"]
    assert hi - lo > 0.5 * (0.11 - 0.03)


def rim_centres(p: dict, n: int) -> list[tuple[float, float]]:
    """Member centres (x, y) of an n-sphere grain in its mid-plane, from the documented rule.

    Radius r = T/2 on an ellipse a = L/2 - r, b = (W/2 - r) / sin(360 (n//4)/n deg), member k
    at 360 k/n degrees (yade_scripts/quinoa.py, ``grain_template``).
    """
    r = p["grain_thickness"] / 2.0
    a = p["grain_length"] / 2.0 - r
    b = (p["grain_width"] / 2.0 - r) / math.sin(2.0 * math.pi * (n // 4) / n)
    return [(a * math.cos(2 * math.pi * k / n), b * math.sin(2 * math.pi * k / n)) for k in range(n)]


def rim_tip_slope(p: dict, n: int, back: int, down: int) -> float:
    """tan(beta) at which an edge-on grain on members ``back`` and ``down`` tips over ``down`` at mu_r = 0.

    Rigid-body statics of a roll about the thickness axis: the plate touches both spheres, so
    the line of their centres C_b C_d is parallel to it at height r; the centre of mass G (the
    ring's centre) stands h = r + dist(G, line) above the plate and d = C_d . u (u the unit
    vector from C_b to C_d) behind the downhill contact.  Without a rolling cap the grain tips
    once the weight's moment about that contact changes sign: tan(beta) = d / h.  For a regular
    ring of radius rho: d = rho sin(pi/n), h = r + rho cos(pi/n).
    """
    r = p["grain_thickness"] / 2.0
    (xb, yb), (xd, yd) = rim_centres(p, n)[back], rim_centres(p, n)[down]
    length = math.hypot(xd - xb, yd - yb)
    ux, uy = (xd - xb) / length, (yd - yb) / length
    return (xd * ux + yd * uy) / (r + abs(xb * uy - yb * ux))


@pytest.mark.parametrize("n,edge", [(6, 1), (24, 6)])  # the edge beside the broad side's middle (90 deg)
def test_rim_shape_alone_sets_the_rolling_onset_at_zero_rolling_friction(bench, n: int, edge: int) -> None:
    """The dedicated simulation of the model-error study: no rolling moment (mu_r = 0), the grain kept in its
    ring's plane (``--planar``: it rolls about its thickness axis only and cannot fall over sideways) and
    released level on the edge of members ``edge`` and ``edge + 1``: its onset is the polygon's alone."""
    res = bench("rolling", "--pair", "qp", "--repeats", "1", "--planar", "--rest-edge", str(edge),
                "--set", f"grain_spheres={n}", mu_r_qp=0.0)
    d = res["detail"][0]
    assert res["params"]["grain_spheres"] == n and res["options"]["planar"] and res["input"]["value"] == 0.0
    assert d["rest_pose"] == "edge" and d["motion"] == "roll"
    assert d["rest_members"] == [edge, edge + 1] and d["rest_member_down"] == edge + 1  # it landed there
    # ... and was still there when the tilt began.  A finer rim barely damps its rocking: released
    # with a random spin, a 24-sphere grain rolled on through the 0.5 s settling (kinetic energy
    # 1.7e-2 m g L) and 'tipped' at 0 deg.  Residual motion E = KE / (m g L) lowers the onset by
    # about sqrt(2 E L / h) rad (the barrier left is h dbeta^2 / 2): 3 % of the n = 24 onset at E = 1e-6.
    assert d["rest_ke_norm"] < 1e-6  # measured 2e-12 (n = 6), 8e-8 (n = 24, not below REST_KE in 0.5 s)
    theory = rim_tip_slope(res["params"], n, edge, edge + 1)  # n = 6: (L - T) sin 30 deg / W = 0.2059
    # Measured: 0.2054 (n = 6), 0.0679 vs 0.0678 (n = 24); 8 edges of n = 6, 12, 24 within 2.3 %.
    assert d["tan_onset"] == pytest.approx(theory, rel=0.03)
