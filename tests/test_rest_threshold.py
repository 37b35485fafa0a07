"""The rest threshold (``analysis.stats.rest``, ``benchmarks/rest_threshold.py``; docs/model.md "Generation and stop").

Synthetic traces where the answer is known by construction: rows every 0.02 s as a run
logs them, a kinetic energy that falls by a known factor per row, readings planted off
their final value until a known row. Then the committed result files against the
committed traces, and ``params.py`` against the committed choice.
"""
from __future__ import annotations

import io
import numpy as np
import pandas as pd
import pytest

from analysis import contract
from analysis.errors import InputError
from analysis.paths import ROOT
from analysis.stats import rest
from benchmarks import rest_threshold as B

DT = 0.02          # a trace row every 4 checks of 0.005 s
WINDOW = 0.05      # rest_window_s: the stop is the third counting row after the window starts
FEED_STOP = 5      # rows 0..4 feeding (no readings), funnel empties at row 8
FUNNEL_EMPTY = 8
APEX_F, TOP5_F, FLANK_F = 28.0, 27.5, 25.0


def trace(n: int = 50, ke: np.ndarray | None = None, apex_off_until: int = -1, flank_off_until: int = -1,
          apex_off: float = 1.0, flank_off: float = 1.0) -> pd.DataFrame:
    """A run's trace: ke_norm = 10**(-i/10) at row i unless given; readings off until the rows given."""
    n = n if ke is None else len(ke)
    i = np.arange(n)
    ke = 10.0 ** (-i / 10) if ke is None else ke
    fed = i >= FEED_STOP
    apex = np.where(i <= apex_off_until, APEX_F + apex_off, APEX_F)
    flank = np.where(i <= flank_off_until, FLANK_F - flank_off, FLANK_F)
    return pd.DataFrame({
        "t_s": np.round(i * DT + 0.00032, 5), "step": i * 5000, "wall_s": 100.0 * i,
        "generated": np.where(fed, 5000, 1000 * i), "alive": 4000, "in_funnel": np.where(i < FUNNEL_EMPTY, 50, 0),
        "removed": 0, "ke_norm": ke,
        "angle_height_deg": np.where(fed, apex, np.nan), "angle_top5_deg": np.where(fed, TOP5_F, np.nan),
        "angle_profile_deg": np.where(fed, flank, np.nan)})


def first_below(thr: float) -> int:
    """The first row with 10**(-i/10) < thr (and the funnel empty, as it is by then)."""
    return int(np.floor(-10 * np.log10(thr) + 1e-9)) + 1


CANDIDATES = (3e-3, 2e-3, 1e-3, 5e-4, 3e-4, 2e-4, 1e-4)


def test_stop_row_window_and_wall_saved_by_construction() -> None:
    tr = trace()
    r0 = first_below(1e-3)  # ke at row 30 is 1e-3, not below: row 31
    assert r0 == 31 and tr["ke_norm"][r0] < 1e-3 <= tr["ke_norm"][r0 - 1]
    s = rest.rest_stop(tr, 1e-3, WINDOW)
    assert s["stopped"] and s["stop_at"] == "trace"
    assert s["rest_since_s"] == pytest.approx(tr["t_s"][r0])
    assert s["stop_t_s"] == pytest.approx(tr["t_s"][r0 + 3])  # 0.06 s >= 0.05 s: third row on
    assert s["stop_wall_s"] == 100.0 * (r0 + 3)
    assert s["wall_saved_s"] == pytest.approx(100.0 * (len(tr) - 1 - (r0 + 3)))
    assert s["wall_saved_frac"] == pytest.approx(s["wall_saved_s"] / (100.0 * (len(tr) - 1)))
    assert s["angle_height_deg_dev"] == 0 and s["angle_profile_deg_final"] == FLANK_F


def test_the_planted_drift_decides_the_threshold() -> None:
    """Readings off until two rows after ke first falls below 5e-4: 5e-4 is the largest that passes."""
    r5 = first_below(5e-4)  # row 34; its stop row r5 + 3 and the row before, r5 + 2, must be on
    assert first_below(1e-3) + 3 <= r5 + 1  # 1e-3's stop row is still off
    tr = trace(apex_off_until=r5 + 1, flank_off_until=r5 + 1)
    ch = rest.choose_threshold({"a": tr}, CANDIDATES, WINDOW)
    assert ch.threshold == 5e-4
    summ = ch.summary.set_index("threshold")
    assert not summ.loc[[3e-3, 2e-3, 1e-3], "all_meet"].any()
    assert summ.loc[[5e-4, 3e-4, 2e-4, 1e-4], "all_meet"].all()
    # the same with the drift in the flank only, and with two traces: the worse one decides
    late = trace(flank_off_until=first_below(2e-4) + 1)
    ch2 = rest.choose_threshold({"a": tr, "b": late}, CANDIDATES, WINDOW)
    assert ch2.threshold == 2e-4
    assert set(ch2.table["trace"]) == {"a", "b"} and len(ch2.table) == 2 * len(CANDIDATES)


def test_the_row_before_the_stop_is_judged_too() -> None:
    """Off at the row before the stop only: 'stop' passes it, 'bracket' (the default) does not."""
    r = first_below(1e-3)
    tr = trace(flank_off_until=r + 2)
    assert rest.rest_stop(tr, 1e-3, WINDOW)["angle_profile_deg_dev"] == 0
    assert rest.choose_threshold({"a": tr}, [1e-3], WINDOW, judge="stop").threshold == 1e-3
    assert rest.choose_threshold({"a": tr}, [1e-3], WINDOW).threshold is None


@pytest.mark.parametrize("off, passes", [(0.04, True), (0.06, False)])
def test_apex_tolerance(off: float, passes: bool) -> None:
    tr = trace(apex_off_until=len(trace()) - 2, apex_off=off)  # off at every row but the last
    final = {"angle_height_deg": APEX_F, "angle_top5_deg": TOP5_F, "angle_profile_deg": FLANK_F}
    ch = rest.choose_threshold({"a": tr}, [1e-3], WINDOW, finals={"a": final})
    assert (ch.threshold == 1e-3) is passes


def test_flank_tolerance_is_separate() -> None:
    tr = trace(flank_off_until=len(trace()) - 2, flank_off=0.25)
    assert rest.choose_threshold({"a": tr}, [1e-3], WINDOW).threshold == 1e-3
    assert rest.choose_threshold({"a": tr}, [1e-3], WINDOW, flank_tol=0.2).threshold is None


def test_a_trace_that_never_settles_gives_no_threshold() -> None:
    tr = trace(ke=np.full(40, 1e-2))
    s = rest.rest_stop(tr, 3e-3, WINDOW)
    assert not s["stopped"] and s["stop_at"] == "none" and np.isnan(s["angle_height_deg_dev"])
    ch = rest.choose_threshold({"settles": trace(), "never": tr}, CANDIDATES, WINDOW)
    assert ch.threshold is None
    assert not ch.summary["all_meet"].any()
    assert (ch.summary["traces_meeting"] == 1).all()


def test_no_rest_while_feeding_or_the_funnel_holds_grains() -> None:
    low = np.full(40, 1e-6)
    tr = trace(ke=low)
    s = rest.rest_stop(tr, 1e-3, WINDOW)
    assert s["rest_since_s"] == pytest.approx(tr["t_s"][FUNNEL_EMPTY])  # not before the funnel is empty
    busy = tr.assign(in_funnel=1)
    assert not rest.rest_stop(busy, 1e-3, WINDOW)["stopped"]
    rising = tr.assign(generated=np.arange(40) * 10)  # never done feeding
    assert not rest.rest_stop(rising, 1e-3, WINDOW)["stopped"]


def test_grains_lodged_in_the_funnel_hold_rest_only_above_the_allowed_fraction() -> None:
    """The run's funnel_left_fraction: 50 of 5,000 grains (1 %) left resting in the funnel do
    not hold the heap's rest; 51 are a jam and do; 0 is the rule before the setting."""
    tr = trace(ke=np.full(40, 1e-6))
    lodged = tr.assign(in_funnel=50)
    assert not rest.rest_stop(lodged, 1e-3, WINDOW)["stopped"]
    s = rest.rest_stop(lodged, 1e-3, WINDOW, funnel_left=0.01)
    fed = tr.index[tr["generated"] >= 5000][0]
    assert s["stopped"] and s["rest_since_s"] == pytest.approx(tr["t_s"][fed])  # at the end of feeding
    assert not rest.rest_stop(lodged.assign(in_funnel=51), 1e-3, WINDOW, funnel_left=0.01)["stopped"]
    with pytest.raises(InputError, match="`funnel_left` 1.5: must be in"):
        rest.settling(tr, 1.5)


def test_a_dip_shorter_than_the_window_does_not_stop() -> None:
    ke = np.full(40, 1e-2)
    ke[12:14] = 1e-5          # two rows: 0.02 s < 0.05 s
    ke[20:] = 1e-5
    s = rest.rest_stop(trace(ke=ke), 1e-3, WINDOW)
    assert s["rest_since_s"] == pytest.approx(20 * DT + 0.00032) and s["stop_t_s"] == pytest.approx(23 * DT + 0.00032)


def test_the_runs_own_threshold_stops_at_its_end() -> None:
    """A run that stopped at rest between its last row and the window's end: 'run end', deviation 0."""
    ke = np.full(40, 1e-2)
    ke[-2:] = 1e-5            # the trace ends within the window
    tr = trace(ke=ke)
    assert not rest.rest_stop(tr, 1e-4, WINDOW)["stopped"]
    s = rest.rest_stop(tr, 1e-4, WINDOW, run_threshold=1e-4, final_wall_s=4000.0)
    assert s["stop_at"] == "run end" and s["wall_saved_s"] == 0 and s["angle_profile_deg_dev"] == 0
    assert rest.rest_stop(tr, 5e-5, WINDOW, run_threshold=1e-4)["stop_at"] == "none"  # below: unknown


def test_a_run_stopped_at_its_own_threshold_does_not_judge_those_below() -> None:
    """A proof run stopped at 1e-3 (its trace ends in the window) beside one run on to the end:
    below 1e-3 only the second judges, so its planted drift decides; at and above 1e-3 both do."""
    r3, r5 = first_below(1e-3), first_below(5e-4)
    stopped = trace(n=r3 + 3)  # rows to the one before the 1e-3 stop: the run ended between rows
    full = trace(apex_off_until=r5 + 1)  # off until 5e-4's stop rows: 5e-4 passes, 1e-3 does not
    ch = rest.choose_threshold({"stopped": stopped, "full": full}, CANDIDATES, WINDOW,
                               run_thresholds={"stopped": 1e-3})
    summ = ch.summary.set_index("threshold")
    assert ch.threshold == 5e-4
    assert summ.loc[1e-3, "traces_judged"] == 2 and summ.loc[1e-3, "traces_meeting"] == 1
    assert (summ.loc[[5e-4, 3e-4, 2e-4, 1e-4], "traces_judged"] == 1).all()
    assert summ.loc[[5e-4, 3e-4, 2e-4, 1e-4], "all_meet"].all()
    below = ch.table[(ch.table["trace"] == "stopped") & (ch.table["threshold"] < 1e-3)]
    assert len(below) == 4 and not below["judged"].any() and (below["stop_at"] == "none").all()
    # without its threshold the same trace counts against every candidate it never reaches
    assert rest.choose_threshold({"stopped": stopped, "full": full}, CANDIDATES, WINDOW).threshold is None


def test_bad_input_is_refused() -> None:
    with pytest.raises(InputError, match="missing: ke_norm"):
        rest.rest_stop(trace().drop(columns="ke_norm"), 1e-3, WINDOW)
    with pytest.raises(InputError, match="> 0"):
        rest.rest_stop(trace(), 0.0, WINDOW)
    with pytest.raises(InputError, match="no angle_height_deg"):
        rest.choose_threshold({"a": trace().drop(columns="angle_height_deg")}, [1e-3], WINDOW)
    with pytest.raises(InputError, match="judge"):
        rest.choose_threshold({"a": trace()}, [1e-3], WINDOW, judge="median")


# --- the committed results ---------------------------------------------------------------

OUT = ROOT / "results" / "rest_threshold"


@pytest.fixture(scope="module")
def analysed() -> dict:
    return B.analyse()


def test_committed_table_agrees_with_the_committed_traces(analysed: dict) -> None:
    committed = pd.read_csv(OUT / "rest_threshold.csv")
    fresh = pd.read_csv(io.StringIO(B.csv_table(analysed).to_csv(index=False, float_format="%.10g")))
    pd.testing.assert_frame_equal(committed, fresh, check_exact=False, rtol=1e-9,
                                  obj=f"rest_threshold.csv (rerun `{B.COMMAND}`)")
    assert (OUT / "rest_threshold.md").read_text(encoding="utf-8") == B.render(analysed), f"rerun `{B.COMMAND}`"


def test_every_full_size_trace_with_readings_is_judged(analysed: dict) -> None:
    runs = [r for r in B.finished_runs(ROOT / "results") if B.is_full_size(r)]
    with_readings = {B._rel(r["folder"]) for r in runs if B.has_readings(B.load_trace(r))}
    assert {"results/calibrated_point/calibrated/old_model/paper_s1",
            "results/calibrated_point/calibrated/old_model/paper_s2"} <= with_readings
    assert set(analysed["table"]["run"]) == with_readings


def test_params_use_the_committed_choice(analysed: dict) -> None:
    chosen = analysed["choice"].threshold
    assert chosen is not None
    table = analysed["table"]
    at = table[table["threshold"] == chosen]
    assert at["meets"].all()
    assert (at["angle_height_deg_dev"].abs() <= B.APEX_TOL).all()
    assert (at["angle_profile_deg_dev"].abs() <= B.FLANK_TOL).all()
    looser = [c for c in B.CANDIDATES if c > chosen]
    assert all(not table[table["threshold"] == c]["meets"].all() for c in looser)
    for name in ("paper", "fast", "mid"):
        assert contract.PROFILES[name]["ke_threshold"] == chosen, f"params.py {name} ke_threshold"
