"""The full-heap rule of the repose test (feeding stops once the heap no longer grows).

Unit test of the rule's bookkeeping alone: a stand-in clock and counts replace the
simulation (the rule reads nothing else), so no YADE is needed.  Its effect on the
angle is measured on real runs by ``benchmarks/fidelity.py`` (study ``full_heap``).
"""
from __future__ import annotations

from types import SimpleNamespace

import pytest

from analysis.contract import params as P, yade_module
from tests.yaderun import MIDDLE

repose = yade_module("repose")

DT = 0.005  # housekeeping period [s]


def judge(rate: float, heap_growth: float, t_end: float, ratio: float = 0.05,
          window: float = 0.2, n_grains: int = 7000, start: float = 0.1, monolayer: int = 641) -> dict:
    """Feed ``rate`` grains/s; of those arriving, a fraction ``heap_growth(t)`` stays."""
    run = object.__new__(repose.Repose)
    run.O = SimpleNamespace(time=0.0)
    run.p = P.resolve(dict(MIDDLE, generation_rate=rate, full_heap_ratio=ratio,
                           full_heap_window_s=window, n_grains=n_grains))
    run.state = {"generated": 0, "feed_cap": None, "heap_full_at_s": None, "growth": []}
    run.monolayer = monolayer
    run.log = lambda msg: None
    arrived = on = 0.0
    t = 0.0
    while t < t_end:
        t += DT
        run.O.time = t
        if run.state["generated"] < run.feed_cap():
            run.state["generated"] = min(run.feed_cap(), int(rate * t))
        if t > start:  # the stream reaches the outlet after ``start``
            arrived += rate * DT
            on += heap_growth(t) * rate * DT
        run.judge_heap_full(int(arrived), int(on))
    return run.state


def test_feeding_stops_soon_after_the_heap_stops_growing() -> None:
    st = judge(3000.0, lambda t: 0.8 if t < 1.0 else 0.0, 2.0)
    assert st["feed_cap"] is not None
    # judged over a 0.2 s window: 5 % of it still growing puts the stop near 1.19 s
    assert 1.15 < st["heap_full_at_s"] < 1.21
    assert st["feed_cap"] == pytest.approx(3000 * st["heap_full_at_s"], abs=2)


def test_a_growing_heap_is_fed_to_the_end() -> None:
    st = judge(3000.0, lambda t: 0.1, 2.5)  # a slowly growing heap: 10 % of arrivals stay
    assert st["feed_cap"] is None and st["generated"] == 7000


def test_the_first_grains_in_the_funnel_are_not_a_full_heap() -> None:
    # nothing reaches the chassis for 0.5 s: no growth, but no stream either
    st = judge(3000.0, lambda t: 0.8, 0.5, start=10.0)
    assert st["feed_cap"] is None


def test_ratio_zero_feeds_every_grain() -> None:
    st = judge(3000.0, lambda t: 0.0, 3.0, ratio=0.0)
    assert st["feed_cap"] is None and st["generated"] == 7000


def test_a_bare_chassis_that_everything_bounces_off_is_not_a_full_heap() -> None:
    # 2 % of the arrivals stay: 3000 * 1.9 * 0.02 = 114 grains, fewer than a monolayer
    st = judge(3000.0, lambda t: 0.02, 2.0)
    assert st["feed_cap"] is None
