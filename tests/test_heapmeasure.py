"""The repose-angle measurement on synthetic heaps of known angle (numpy only)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from analysis.contract import yade_module

H = yade_module("heapmeasure")

D, L = 0.05, 1.8e-3


def cone(angle_deg: float, rng: np.random.Generator, n: int = 4000) -> tuple[np.ndarray, ...]:
    """Grains filling a cone of the given angle on the chassis; tops on the surface layer."""
    R = D / 2
    r = R * np.sqrt(rng.random(n))
    th = 2 * np.pi * rng.random(n)
    surface = (R - r) * math.tan(math.radians(angle_deg))
    top = surface - rng.random(n) * 3 * L  # grains below the surface too
    top = np.clip(top, 0.5e-3, None)
    return r * np.cos(th), r * np.sin(th), top


@pytest.mark.parametrize("angle", [15.0, 28.14, 40.0])
def test_angles_of_a_known_cone(angle: float) -> None:
    x, y, top = cone(angle, np.random.default_rng(3))
    out = H.heap_angles(x, y, top, D, L)
    # Eq. (1): l is the apex height of the cone, (D/2) tan(angle); the apex search disc
    # lies a little below it, so allow the slope over the search radius.
    assert out["angle_height_deg"] == pytest.approx(angle, abs=1.5)
    assert out["angle_profile_deg"] == pytest.approx(angle, abs=1.0)
    assert out["profile_fit_r2"] > 0.98


def test_apex_is_the_highest_resting_grain_top_over_the_axis() -> None:
    # Eq. 1's l is read at the apex as on a repose tester: the highest grain top in the axis
    # zone, max(0.1 R, 1.5 L) = 2.7 mm here.  Hand-built heap: tops known exactly.
    x = np.array([0.0, 1.0e-3, -2.0e-3, 2.6e-3, 5.0e-3])
    y = np.zeros(5)
    top = np.array([8.0e-3, 9.0e-3, 7.0e-3, 6.0e-3, 12.0e-3])  # the 12 mm grain lies outside the zone
    out = H.heap_angles(x, y, top, D, L)
    assert out["heap_height_mm"] == pytest.approx(9.0)
    assert out["angle_height_deg"] == pytest.approx(math.degrees(math.atan(2 * 9.0e-3 / D)))
    # the second reading: median of the five highest tops in the zone (four here: 6, 7, 8, 9)
    assert out["heap_height_top5_mm"] == pytest.approx(7.5)
    assert out["angle_top5_deg"] == pytest.approx(math.degrees(math.atan(2 * 7.5e-3 / D)))
    # a grain in flight (not resting) above the apex does not count
    resting = np.array([True, False, True, True, True])
    flying = H.heap_angles(x, y, top, D, L, resting=resting)
    assert flying["heap_height_mm"] == pytest.approx(8.0)
    assert flying["heap_height_top5_mm"] == pytest.approx(7.5)  # the median reading takes all


def test_apex_reads_above_the_median_of_the_top_five() -> None:
    x, y, top = cone(28.14, np.random.default_rng(5))
    out = H.heap_angles(x, y, top, D, L)
    assert out["heap_height_mm"] >= out["heap_height_top5_mm"]
    assert out["angle_height_deg"] >= out["angle_top5_deg"]
    assert set(H.READINGS) == {"angle_height_deg", "angle_top5_deg", "angle_profile_deg"}


def test_single_perched_grain_does_not_decide_the_median_reading() -> None:
    x, y, top = cone(28.14, np.random.default_rng(5))
    base = H.heap_angles(x, y, top, D, L)
    x2, y2 = np.append(x, 0.0), np.append(y, 0.0)
    top2 = np.append(top, top.max() + 5 * L)  # one grain far above the apex
    moved = H.heap_angles(x2, y2, top2, D, L)
    assert abs(moved["heap_height_top5_mm"] - base["heap_height_top5_mm"]) < 0.2 * L * 1e3
    assert moved["heap_height_mm"] == pytest.approx(top2.max() * 1e3)  # the apex reading takes it
    assert moved["angle_profile_deg"] == pytest.approx(base["angle_profile_deg"], abs=0.2)


def test_flat_layer_has_no_angle() -> None:
    rng = np.random.default_rng(1)
    x, y, _ = cone(20.0, rng)
    out = H.heap_angles(x, y, np.full_like(x, 1.1e-3), D, L)
    assert out["angle_profile_deg"] == pytest.approx(0.0, abs=0.5)


def test_quaternion_rotation_matches_axis_angle() -> None:
    # 90 degrees about z takes x to y.
    q = np.array([[math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)]])
    v = np.array([[1.0, 0, 0]])
    assert np.allclose(H.quat_rotate(q, v)[0, 0], [0, 1, 0])


def test_profile_has_no_dip_at_the_axis() -> None:
    """Small central bins get fewer sectors, so they are not mostly empty cells."""
    x, y, top = cone(28.14, np.random.default_rng(11))
    r = np.hypot(x, y)
    rc, h = H.surface_profile(r, np.arctan2(y, x), top, D / 2, L)
    assert h[0] >= h[1] - 0.5 * L and h[0] > 0.8 * top.max()
