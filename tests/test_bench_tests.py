"""The virtual bench tests (``yade_scripts/bench_tests.py``) measure what they claim.

Real YADE runs (Debian's yade 2023.02a, module form) on the ``tiny`` profile's soft
moduli (E = 5 / 30 MPa, time step 7.9 us instead of 0.9 us) so that the whole file
takes about a minute: the mechanics checked here -- Coulomb sliding, tipping over
the clump's polygonal rim against the rolling cap, restitution -- do not depend on
the modulus (the paper-modulus runs in ``yade_scripts/BENCH_TESTS.md`` agree).
Each expectation comes from theory or from the inputs, never from an earlier run.
"""
from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path
from typing import Callable

import pytest

from analysis import contract
from analysis.paths import YADE_PYTHON
from tests.yaderun import run_script

pytestmark = pytest.mark.yade

# The paper's measured coefficients, the script's default inputs (seed paper, "Determination
# of the friction coefficient" / "... restitution coefficient"), Poisson's ratios at Table 2's middle.
MEASURED_INPUTS = {"poisson_quinoa": 0.25, "poisson_pla": 0.36, "restitution_qq": 0.347,
                   "restitution_qp": 0.455, "mu_s_qq": 0.468, "mu_s_qp": 0.545, "mu_r_qq": 0.141,
                   "mu_r_qp": 0.124}


@pytest.fixture(scope="module")
def bench(tmp_path_factory) -> Callable[..., dict]:
    """Run ``bench_tests.py ARGS --profile tiny`` once per distinct call; parameter overrides as keywords."""
    folder = tmp_path_factory.mktemp("bench")
    cache: dict = {}

    def run(*args: str, **over: float) -> dict:
        key = (args, tuple(sorted(over.items())))
        if key not in cache:
            extra: list[str] = []
            if over:
                path = folder / f"p{len(cache)}.json"
                path.write_text(json.dumps({**MEASURED_INPUTS, **over}))
                extra = ["--params", str(path)]
            cp = run_script("bench_tests.py", *args, *extra, "--profile", "tiny", timeout=600)
            assert cp.returncode == 0, cp.stderr[-3000:]
            cache[key] = json.loads(cp.stdout.strip().splitlines()[-1])
        return cache[key]

    return run


def flat_slide(bench: Callable[..., dict], mu: float, rate: str = "2") -> dict:
    return bench("sliding", "--pair", "qp", "--repeats", "1", "--orientation", "flat",
                 "--rate-deg-s", rate, mu_s_qp=mu)


@pytest.mark.parametrize("mu", [0.40, 0.545, 0.65])
def test_flat_grain_on_pla_holds_then_slides_like_a_coulomb_block(bench, mu: float) -> None:
    res = flat_slide(bench, mu)
    d = res["detail"][0]
    assert res["input"] == {"name": "mu_s_qp", "value": mu}
    assert res["paper_measured"]["value"] == 0.545
    assert d["rest_pose"] == "flat" and d["rest_contacts"] == 6
    # Held: it had moved less than 1 % of its length when the slide began ...
    assert d["creep_before_onset_m"] < 0.01 * res["params"]["grain_length"]
    # ... at tan(beta) = mu (Coulomb), sliding without rolling.
    assert d["tan_onset"] == pytest.approx(mu, rel=0.02)
    assert d["motion"] == "slide" and d["roll_ratio"] < 0.05
    assert res["model"]["mean"] == d["tan_onset"] and res["model"]["n"] == 1


def test_raising_input_friction_raises_measured_onset(bench) -> None:
    onsets = [flat_slide(bench, mu)["detail"][0]["onset_deg"] for mu in (0.40, 0.545, 0.65)]
    assert onsets[0] < onsets[1] < onsets[2]
    assert onsets[2] - onsets[0] > 0.8 * (math.degrees(math.atan(0.65) - math.atan(0.40)))


def test_onset_is_quasi_static_halving_the_tilt_rate_changes_nothing(bench) -> None:
    full = flat_slide(bench, 0.545)["detail"][0]
    half = flat_slide(bench, 0.545, rate="1")["detail"][0]
    assert half["tan_onset"] == pytest.approx(full["tan_onset"], rel=0.005)
    # The pilot tilt (10x faster) overshoots more: a detectable rate effect the slow tilt removes.
    assert full["pilot_onset_deg"] >= full["onset_deg"]


def test_glued_grain_plate_responds_to_quinoa_quinoa_friction(bench) -> None:
    """Same seed, same plate and grain: only the quinoa-quinoa friction differs."""
    lo = bench("sliding", "--pair", "qq", "--repeats", "1", "--orientation", "flat", mu_s_qq=0.3)
    hi = bench("sliding", "--pair", "qq", "--repeats", "1", "--orientation", "flat", mu_s_qq=0.7)
    for res in (lo, hi):
        d = res["detail"][0]
        assert d["touched_backing"] is False  # rests on glued grains, never on the PLA below
        assert d["rest_contacts"] >= 1 and d["onset_deg"] is not None
        assert d["motion"] in {"slide", "roll", "mixed"}
    assert hi["detail"][0]["tan_onset"] > lo["detail"][0]["tan_onset"] + 0.2


# The low end and the middle of Table 2's range for H.  At 0.19 the cap (mu_r R_arm = 0.15 mm since
# issue 18's arm) can hold the grain on one member, so the rim pose of two contacts is not reached.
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


def test_n_sphere_grain_keeps_the_grain_extents_and_six_is_the_papers() -> None:
    code = ("import json; import quinoa as Q\n"
            "out = {n: [Q.template_extents(Q.grain_template(1.8e-3, 1.7e-3, 1.1e-3, n)),"
            " Q.grain_template(1.8e-3, 1.7e-3, 1.1e-3, n)] for n in (6, 8, 12, 24, 64)}\n"
            "try:\n    Q.grain_template(1.8e-3, 1.7e-3, 1.1e-3, 7)\nexcept ValueError:\n    out['odd'] = 'refused'\n"
            "print(json.dumps(out))")
    cp = subprocess.run([str(YADE_PYTHON), "-c", code], capture_output=True, text=True, timeout=300,
                        env=contract.yade_env())
    assert cp.returncode == 0, cp.stderr[-2000:]
    out = json.loads(cp.stdout.strip().splitlines()[-1])
    assert out.pop("odd") == "refused"
    for n, (extents, members) in out.items():
        assert extents == pytest.approx([1.8e-3, 1.7e-3, 1.1e-3], rel=1e-12)
        assert len(members) == int(n) and all(m[1] == pytest.approx(0.55e-3, rel=1e-15) for m in members)
    # The paper's grain: 0, 60, ..., 300 deg on a = 0.35 mm, b = 0.30 mm / sin 60 deg.
    b = 0.30e-3 / math.sin(math.radians(60.0))
    for k, (c, _) in enumerate(out["6"][1]):
        t = math.radians(60.0 * k)
        assert c == pytest.approx([0.35e-3 * math.cos(t), b * math.sin(t), 0.0], abs=1e-15)


@pytest.mark.parametrize("e", [0.455, 0.68])
def test_sphere_like_drop_rebounds_with_input_restitution(bench, e: float) -> None:
    """One member straight below the centre of mass: the impact spins nothing."""
    res = bench("drop", "--pair", "qp", "--repeats", "1", "--orientation", "pointdown", restitution_qp=e)
    d = res["detail"][0]
    assert d["e"] == pytest.approx(e, rel=0.03)  # sqrt(h/H), the lab's way
    assert d["e_velocity"] == pytest.approx(d["e"], rel=0.01)
    assert d["direct"] and d["rotational_energy_fraction_after"] < 1e-3
    assert d["H_m"] == 0.02 and d["h_m"] == pytest.approx(e * e * 0.02, rel=0.06)


def random_drops(bench: Callable[..., dict], n: int) -> dict:
    return bench("drop", "--pair", "qp", "--repeats", str(n), "--seed", "3")


def test_random_orientation_drops_rebound_below_input_restitution(bench) -> None:
    res = random_drops(bench, 6)
    e_in = res["input"]["value"]
    m = res["model"]
    assert m["n"] == 6 and len(res["detail"]) == 6 and m["sd"] > 0
    assert len({tuple(d["quaternion_wxyz"]) for d in res["detail"]}) == 6  # a new orientation each
    # Off-centre impacts turn part of the vertical rebound into rotation and sideways motion.
    assert m["mean"] < 0.95 * e_in
    assert max(m["values"]) < 1.05 * e_in
    assert max(d["rotational_energy_fraction_after"] for d in res["detail"]) > 0.01


def test_repeat_i_is_the_same_whatever_the_number_of_repeats(bench) -> None:
    six, two = random_drops(bench, 6), random_drops(bench, 2)
    for a, b in zip(six["detail"][:2], two["detail"]):
        assert a["quaternion_wxyz"] == b["quaternion_wxyz"] and a["e"] == b["e"]


def test_drop_on_glued_grains_lands_on_grains(bench) -> None:
    res = bench("drop", "--pair", "qq", "--repeats", "3")
    assert res["input"]["name"] == "restitution_qq" and res["paper_measured"]["value"] == 0.347
    assert res["model"]["n"] == 3
    for d in res["detail"]:
        assert d["touched_backing"] is False
        assert 0.0 <= d["e"] < 1.05 * res["input"]["value"]


@pytest.mark.parametrize("args", [
    ["sliding", "--pair", "qp", "--repeats", "0"],
    ["drop", "--pair", "qp", "--height", "0"],
    ["rolling", "--pair", "qq", "--max-tilt-deg", "95"],
    ["sliding", "--pair", "qp", "--params", "/nonexistent/p.json"],
    ["rolling", "--pair", "qp", "--rest-edge", "6"],  # the six-sphere grain's members are 0..5
])
def test_bad_input_exits_2_with_a_message(args: list[str]) -> None:
    cp = run_script("bench_tests.py", *args, timeout=120)
    assert cp.returncode == 2 and "bad input" in cp.stderr


def test_odd_number_of_grain_spheres_is_refused_by_name() -> None:
    cp = run_script("bench_tests.py", "rolling", "--pair", "qp", "--set", "grain_spheres=7", timeout=120)
    assert cp.returncode == 2 and "grain_spheres" in cp.stderr and "even" in cp.stderr


def test_out_of_range_parameter_is_named(tmp_path: Path) -> None:
    path = tmp_path / "p.json"
    path.write_text(json.dumps({**MEASURED_INPUTS, "mu_s_qp": -0.1}))
    cp = run_script("bench_tests.py", "sliding", "--pair", "qp", "--params", str(path), timeout=120)
    assert cp.returncode == 2 and "mu_s_qp" in cp.stderr


def test_help_runs_alone() -> None:
    cp = run_script("bench_tests.py", "--help", timeout=120)
    assert cp.returncode == 0 and "sliding" in cp.stdout and "rolling" in cp.stdout and "drop" in cp.stdout
