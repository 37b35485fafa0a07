"""The virtual bench tests (``yade_scripts/bench_tests.py``): sliding, the grain's shape, bad input.

Real YADE runs (Debian's yade 2023.02a, module form) on the ``tiny`` profile's soft
moduli (E = 5 / 30 MPa, time step 7.9 us instead of 0.9 us): the mechanics checked here do not
depend on the modulus (the paper-modulus runs in ``yade_scripts/BENCH_TESTS.md`` agree).
Each expectation comes from theory or from the inputs, never from an earlier run.  The bench
tests are split over three files (this one, ``test_bench_rolling.py``, ``test_bench_drops.py``)
so that the two test workers share them.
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
from tests.yaderun import MEASURED_INPUTS, run_script

pytestmark = pytest.mark.yade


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
    # ... at tan(beta) = mu (Coulomb), sliding without rolling.  EDEM's rolling torque (the study's)
    # flips with the grain's tiny spin in each pass and its jitter loads the contacts' damped shear
    # springs: the onset reads 2-4 % above mu here (measured 0.417, 0.562, 0.664 at 0.40, 0.545,
    # 0.65; the spring: 0.5457 at 0.545; docs/model.md "Rolling").  Tolerance 5 %.
    assert d["tan_onset"] == pytest.approx(mu, rel=0.05)
    assert d["motion"] == "slide" and d["roll_ratio"] < 0.05
    assert res["model"]["mean"] == d["tan_onset"] and res["model"]["n"] == 1


def test_raising_input_friction_raises_measured_onset(bench) -> None:
    onsets = [flat_slide(bench, mu)["detail"][0]["onset_deg"] for mu in (0.40, 0.545, 0.65)]
    assert onsets[0] < onsets[1] < onsets[2]
    assert onsets[2] - onsets[0] > 0.8 * (math.degrees(math.atan(0.65) - math.atan(0.40)))


def test_onset_is_quasi_static_halving_the_tilt_rate_changes_nothing(bench) -> None:
    full = flat_slide(bench, 0.545)["detail"][0]
    half = flat_slide(bench, 0.545, rate="1")["detail"][0]
    # Measured 0.5546 against 0.5623 (1.4 %, EDEM's torque's jitter; 0.5 % held under the spring).
    assert half["tan_onset"] == pytest.approx(full["tan_onset"], rel=0.02)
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
