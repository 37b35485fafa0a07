"""The virtual bench tests (``yade_scripts/bench_tests.py``): drops and restitution.

Real YADE runs on the ``tiny`` profile, as in ``tests/test_bench_tests.py`` (which says why).
"""
from __future__ import annotations

from typing import Callable

import pytest

pytestmark = pytest.mark.yade


@pytest.mark.parametrize("e", [0.455, 0.68])
def test_sphere_like_drop_rebounds_with_input_restitution(bench, e: float) -> None:
    """One member straight below the centre of mass: the impact spins nothing."""
    res = bench("drop", "--pair", "qp", "--repeats", "1", "--orientation", "pointdown", restitution_qp=e)
    d = res["detail"][0]
    # sqrt(h/H), the lab's way.  4 %: at the paper's 0.25 T_R the step itself takes 3.2 % off
    # e = 0.455 here (`tiny`; 1.0 % at 0.20 T_R; measured by hand with bench_tests.py drop
    # --orientation pointdown: 0.4406 against 0.4504).
    assert d["e"] == pytest.approx(e, rel=0.04)
    assert d["e_velocity"] == pytest.approx(d["e"], rel=0.01)
    assert d["direct"] and d["rotational_energy_fraction_after"] < 1e-3
    assert d["H_m"] == 0.02 and d["h_m"] == pytest.approx(e * e * 0.02, rel=0.08)  # h = e^2 H: twice e's 4 %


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
