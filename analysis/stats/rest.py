"""The rest threshold, read back from a run's settling trace (``trace.csv``).

A repose run stops at rest (``yade_scripts/repose.py``, ``Repose.housekeeping``) once
feeding has stopped, the funnel is empty but for at most ``funnel_left_fraction`` of the
grains fed (grains lodged on its wall), and the kinetic energy per grain,
``ke_norm`` = KE / (N m g L), has stayed below ``ke_threshold`` for ``rest_window_s``.
Its ``trace.csv`` logs ``ke_norm`` and, once feeding has stopped, the three angle
readings every 0.02 s of simulated time. :func:`rest_stop` replays the stop rule on such a
trace for another threshold: when the run would have stopped, what it would have read
then, and the wall time that saves against the run's real end. :func:`choose_threshold`
takes the largest of a list of candidates that keeps the apex reading (Eq. 1) and the
flank fit within their tolerances of the final readings on every trace given.

The replay sees only the trace's rows (every 4th rest check of the run, 0.02 s apart):
the window starts at the first row of a run of rows below the threshold and the stop is
the first row at least ``window_s`` later (with 0.02 s rows and a 0.05 s window, the
third row after it). A run checks every 0.005 s: its window may have started up to
0.015 s before the first row below the threshold, so (barring an excursion above it
between two rows, which the trace cannot show) its real stop lies between the replay's
stop row and the row before. :func:`choose_threshold` therefore judges, by default, the
worse of the two rows (``judge="bracket"``).

Pure: DataFrames in, DataFrames out; no file is read or written here
(``benchmarks/rest_threshold.py`` is the command).
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis.errors import InputError

__all__ = ["READINGS", "APEX", "FLANK", "settling", "rest_stop", "choose_threshold", "ThresholdChoice"]

APEX = "angle_height_deg"      # Eq. 1 with the apex
FLANK = "angle_profile_deg"    # the straight-line fit of the free surface
READINGS = (APEX, "angle_top5_deg", FLANK)
_NEEDED = ("t_s", "wall_s", "generated", "in_funnel", "ke_norm")
_EPS_S = 1e-6  # the trace's times are rounded to 1e-5 s


def _check(trace: pd.DataFrame) -> None:
    missing = [c for c in _NEEDED if c not in trace.columns]
    if missing:
        raise InputError(f"a trace needs the columns {', '.join(_NEEDED)}; missing: {', '.join(missing)}")
    if len(trace) == 0:
        raise InputError("an empty trace has no rest to find")


def settling(trace: pd.DataFrame, funnel_left: float = 0.0) -> pd.Series:
    """Rows where the run's rest rule may count: feeding stopped and the funnel empty.

    Feeding has stopped where the readings are logged (the run logs them once the
    generated count reached its cap) -- when the trace has reading columns -- and the
    generated count no longer rises (it equals its largest later value); the funnel counts
    as empty where ``in_funnel <= funnel_left * generated``.

    Parameters
    ----------
    trace
        A run's ``trace.csv`` as a DataFrame (``yade_scripts/repose.py`` TRACE_COLUMNS).
    funnel_left
        The run's ``funnel_left_fraction`` [1], in [0, 1] (0: the rule before it, the
        funnel empty).

    Returns
    -------
    pandas.Series
        Boolean, aligned with ``trace``.
    """
    _check(trace)
    if not 0.0 <= funnel_left <= 1.0:
        raise InputError(f"`funnel_left` {funnel_left}: must be in [0, 1]")
    gen = trace["generated"].to_numpy(dtype=float)
    later_max = np.maximum.accumulate(gen[::-1])[::-1]
    ok = (gen >= later_max) & (trace["in_funnel"].to_numpy(dtype=float) <= funnel_left * gen)
    present = [c for c in READINGS if c in trace.columns]
    if present:
        ok &= trace[present].notna().all(axis=1).to_numpy()
    return pd.Series(ok, index=trace.index, name="settling")


def _finals(trace: pd.DataFrame, final: Mapping[str, float] | None) -> dict[str, float]:
    """The reference readings: ``final`` where given, else the trace's last row with readings."""
    out = {c: float("nan") for c in READINGS}
    present = [c for c in READINGS if c in trace.columns]
    if present:
        full = trace.dropna(subset=present)
        if len(full):
            out |= {c: float(full[c].iloc[-1]) for c in present}
    for k, v in (final or {}).items():
        if k in READINGS and v is not None:
            out[k] = float(v)
    return out


def _at_or_above(threshold: float, run_threshold: float | None) -> bool:
    """``threshold`` is at or above the one the run stopped at (a relative 1e-9 for float noise)."""
    return run_threshold is not None and threshold >= run_threshold * (1 - 1e-9)


def rest_stop(trace: pd.DataFrame, threshold: float, window_s: float, *,
              final: Mapping[str, float] | None = None, final_t_s: float | None = None,
              final_wall_s: float | None = None, run_threshold: float | None = None,
              funnel_left: float = 0.0) -> pd.Series:
    """When a run would have stopped at rest under ``threshold``, and its readings then.

    The run's rule replayed on the trace's rows: a row counts when :func:`settling` holds
    and ``ke_norm < threshold``; the window starts at the first counting row after a row
    that does not count; the stop is the first counting row with
    ``t_s - window start >= window_s``.

    Parameters
    ----------
    trace
        A run's ``trace.csv`` (columns ``t_s`` [s], ``wall_s`` [s], ``generated``,
        ``in_funnel``, ``ke_norm`` [1] and, optionally, the readings of :data:`READINGS`
        [deg]), rows in time order.
    threshold
        The rest threshold on ``ke_norm`` to replay [1], > 0.
    window_s
        How long ``ke_norm`` must stay below it [s], >= 0 (the run's ``rest_window_s``).
    final
        The run's final readings [deg] by name (its ``result.json``); by default the
        trace's last row with readings.
    final_t_s, final_wall_s
        Simulated and wall time of the run's end [s] (``result.json``'s
        ``simulated_time_s`` and ``wall_time_s``); by default the trace's last row.
    run_threshold
        The threshold the run itself stopped at, if it stopped at rest. A threshold at or
        above it whose stop the trace's rows do not show (the run ended within the window,
        between two rows) stops at the run's end: ``stop_at`` is ``"run end"``.
    funnel_left
        The run's ``funnel_left_fraction`` (:func:`settling`).

    Returns
    -------
    pandas.Series
        ``threshold`` [1], ``window_s`` [s];
        ``stopped`` (bool: a stop was found), ``stop_at`` (``"trace"``, ``"run end"`` or
        ``"none"``: the trace never meets the rule -- the run would not have stopped within it);
        ``rest_since_s`` [s] (start of the window that completes), ``stop_t_s`` [s],
        ``stop_wall_s`` [s], ``ke_norm_stop`` [1];
        ``final_t_s`` [s], ``final_wall_s`` [s];
        ``wall_saved_s`` [s] = final_wall_s - stop_wall_s, ``wall_saved_frac`` [1] (of
        final_wall_s), ``sim_saved_s`` [s] = final_t_s - stop_t_s;
        for each reading R of :data:`READINGS`: ``R_stop`` [deg] (the reading at the
        stop), ``R_final`` [deg], ``R_dev`` [deg] = R_stop - R_final, ``R_dev_prev``
        [deg], the same at the row before the stop (the real run's stop lies between the
        two), and ``R_maxdev_after`` [deg], the largest |R - R_final| over the trace's
        rows from the stop on (the reading does not wander back out later). NaN where
        unknown (no stop, or a trace without that reading); 0 for a ``"run end"`` stop.
    """
    _check(trace)
    if not threshold > 0:
        raise InputError(f"`threshold` {threshold}: must be > 0")
    if not window_s >= 0:
        raise InputError(f"`window_s` {window_s}: must be >= 0")
    t = trace["t_s"].to_numpy(dtype=float)
    ke = trace["ke_norm"].to_numpy(dtype=float)
    counts = settling(trace, funnel_left).to_numpy() & (ke < threshold)
    fin = _finals(trace, final)
    fin_t = float(t[-1]) if final_t_s is None else float(final_t_s)
    fin_wall = float(trace["wall_s"].iloc[-1]) if final_wall_s is None else float(final_wall_s)

    stop, since = None, None
    for i, c in enumerate(counts):
        if not c:
            since = None
            continue
        if since is None:
            since = t[i]
        if t[i] - since >= window_s - _EPS_S:
            stop = i
            break

    out: dict[str, object] = {"threshold": float(threshold), "window_s": float(window_s),
                              "final_t_s": fin_t, "final_wall_s": fin_wall}
    if stop is not None:
        row = trace.iloc[stop]
        out |= {"stopped": True, "stop_at": "trace", "rest_since_s": float(since), "stop_t_s": float(t[stop]),
                "stop_wall_s": float(row["wall_s"]), "ke_norm_stop": float(ke[stop])}
        after = trace.iloc[stop:]
        for c in READINGS:
            have = c in trace.columns
            now = float(row[c]) if have else float("nan")
            prev = float(trace[c].iloc[stop - 1]) if have and stop > 0 else float("nan")
            dev = abs(after[c].to_numpy(dtype=float) - fin[c]) if have else np.array([np.nan])
            out |= {f"{c}_stop": now, f"{c}_final": fin[c], f"{c}_dev": now - fin[c], f"{c}_dev_prev": prev - fin[c],
                    f"{c}_maxdev_after": float(np.nanmax(dev)) if np.isfinite(dev).any() else float("nan")}
    elif _at_or_above(threshold, run_threshold):
        out |= {"stopped": True, "stop_at": "run end", "rest_since_s": float("nan"), "stop_t_s": fin_t,
                "stop_wall_s": fin_wall, "ke_norm_stop": float("nan")}
        for c in READINGS:
            out |= {f"{c}_stop": fin[c], f"{c}_final": fin[c], f"{c}_dev": fin[c] - fin[c],
                    f"{c}_dev_prev": fin[c] - fin[c], f"{c}_maxdev_after": fin[c] - fin[c]}
    else:
        out |= {"stopped": False, "stop_at": "none", "rest_since_s": float("nan"), "stop_t_s": float("nan"),
                "stop_wall_s": float("nan"), "ke_norm_stop": float("nan")}
        for c in READINGS:
            out |= {f"{c}_stop": float("nan"), f"{c}_final": fin[c], f"{c}_dev": float("nan"),
                    f"{c}_dev_prev": float("nan"), f"{c}_maxdev_after": float("nan")}
    out["wall_saved_s"] = fin_wall - float(out["stop_wall_s"])
    out["wall_saved_frac"] = float(out["wall_saved_s"]) / fin_wall if fin_wall > 0 else float("nan")
    out["sim_saved_s"] = fin_t - float(out["stop_t_s"])
    return pd.Series(out)


_JUDGED = {"stop": ("_dev",), "bracket": ("_dev", "_dev_prev"), "after": ("_dev_prev", "_maxdev_after")}


def _judged(r: pd.Series, reading: str, judge: str) -> float:
    """The |deviation| [deg] of one reading that ``judge`` names (NaN when none is known)."""
    vals = [abs(float(r[reading + k])) for k in _JUDGED[judge]]
    vals = [v for v in vals if np.isfinite(v)]
    return max(vals) if vals else float("nan")


@dataclass(frozen=True)
class ThresholdChoice:
    """What :func:`choose_threshold` found.

    Attributes
    ----------
    threshold
        The largest candidate meeting the tolerances on every trace [1]; ``None`` if none does.
    table
        One row per (trace, candidate): ``trace`` (its name), the columns of
        :func:`rest_stop`, ``apex_judged_deg`` and ``flank_judged_deg`` (the |deviation|
        judged, [deg], see ``judge``), ``judged`` (bool: False for a candidate below the
        threshold the run stopped at, which its trace ended before it could show) and
        ``meets`` (bool: judged, stopped, apex_judged <= apex_tol and flank_judged <=
        flank_tol). Candidates in decreasing order.
    summary
        One row per candidate: ``threshold`` [1], ``traces_judged``, ``traces_meeting``,
        ``all_meet`` (bool: at least one trace judged it, and every judged trace meets it),
        ``max_apex_judged_deg``, ``max_flank_judged_deg`` [deg] (over the traces),
        ``min_wall_saved_frac``, ``max_wall_saved_frac`` [1].
    apex_tol, flank_tol
        The tolerances used [deg].
    judge
        Which deviation was judged (see :func:`choose_threshold`).
    """

    threshold: float | None
    table: pd.DataFrame
    summary: pd.DataFrame
    apex_tol: float
    flank_tol: float
    judge: str


def choose_threshold(traces: Mapping[str, pd.DataFrame], candidates: Sequence[float], window_s: float, *,
                     apex_tol: float = 0.05, flank_tol: float = 0.3,
                     finals: Mapping[str, Mapping[str, float]] | None = None,
                     ends: Mapping[str, tuple[float, float]] | None = None,
                     run_thresholds: Mapping[str, float] | None = None,
                     funnel_lefts: Mapping[str, float] | None = None,
                     judge: str = "bracket") -> ThresholdChoice:
    """The largest candidate threshold whose stop keeps apex and flank near their final values on every trace.

    Parameters
    ----------
    traces
        Name -> a run's trace (see :func:`rest_stop`); at least one, each with the apex
        and flank readings.
    candidates
        Thresholds on ``ke_norm`` to try [1].
    window_s
        The rest window [s].
    apex_tol, flank_tol
        Largest |reading at stop - final reading| allowed for the apex (Eq. 1) and the
        flank fit [deg].
    finals
        Name -> final readings [deg] (:func:`rest_stop`'s ``final``).
    ends
        Name -> (final_t_s, final_wall_s) [s] of the run's end.
    run_thresholds
        Name -> the threshold the run stopped at (:func:`rest_stop`'s ``run_threshold``).
    funnel_lefts
        Name -> the run's ``funnel_left_fraction`` (:func:`settling`; default 0).
    judge
        The deviation that must be within tolerance: ``"stop"``, |R_dev| (the stop row);
        ``"bracket"`` (default), the larger of |R_dev| and |R_dev_prev| (the real stop
        lies between the two rows); ``"after"``, the larger of |R_dev_prev| and
        R_maxdev_after (from the row before the stop to the trace's end).

    Returns
    -------
    ThresholdChoice
        The threshold (``None`` when no candidate meets the tolerances on every trace that
        judges it: e.g. a trace that never settles below any of them) with the per-trace
        table and the per-candidate summary. A run stopped at rest at threshold T cannot
        judge a candidate below T (its trace ends first): that trace is left out of that
        candidate's verdict, not counted against it.
    """
    if not traces:
        raise InputError("choose_threshold needs at least one trace")
    if not candidates:
        raise InputError("choose_threshold needs at least one candidate threshold")
    for name, tr in traces.items():
        if APEX not in tr.columns or FLANK not in tr.columns:
            raise InputError(f"trace {name}: no {APEX} / {FLANK} readings to judge a threshold by")
    if judge not in _JUDGED:
        raise InputError(f"`judge` {judge!r}: one of {', '.join(_JUDGED)}")
    finals, ends, run_thresholds, funnel_lefts = finals or {}, ends or {}, run_thresholds or {}, funnel_lefts or {}
    rows = []
    for thr in sorted(set(float(c) for c in candidates), reverse=True):
        for name, tr in traces.items():
            end = ends.get(name, (None, None))
            r = rest_stop(tr, thr, window_s, final=finals.get(name), final_t_s=end[0], final_wall_s=end[1],
                          run_threshold=run_thresholds.get(name), funnel_left=funnel_lefts.get(name, 0.0))
            apex, flank = _judged(r, APEX, judge), _judged(r, FLANK, judge)
            r["apex_judged_deg"], r["flank_judged_deg"] = apex, flank
            own = run_thresholds.get(name)
            r["judged"] = bool(r["stopped"] or own is None or _at_or_above(thr, own))
            r["meets"] = bool(r["judged"] and r["stopped"] and apex <= apex_tol + 1e-12
                              and flank <= flank_tol + 1e-12)
            r["trace"] = name
            rows.append(r)
    table = pd.DataFrame(rows)
    table = table[["trace"] + [c for c in table.columns if c != "trace"]].reset_index(drop=True)
    table["meets"], table["judged"] = table["meets"].astype(bool), table["judged"].astype(bool)

    def _abs_max(s: pd.Series) -> float:
        a = s.abs()
        return float("nan") if a.isna().all() else float(a.max())

    summary = pd.DataFrame([{
        "threshold": thr,
        "traces_judged": int(g["judged"].sum()),
        "traces_meeting": int(g["meets"].sum()),
        "all_meet": bool(g["judged"].any() and g.loc[g["judged"], "meets"].all()),
        "max_apex_judged_deg": _abs_max(g["apex_judged_deg"]),
        "max_flank_judged_deg": _abs_max(g["flank_judged_deg"]),
        "min_wall_saved_frac": float(g["wall_saved_frac"].min()),
        "max_wall_saved_frac": float(g["wall_saved_frac"].max()),
    } for thr, g in table.groupby("threshold", sort=False)])
    ok = summary.loc[summary["all_meet"], "threshold"]
    chosen = float(ok.max()) if len(ok) else None
    return ThresholdChoice(chosen, table, summary, float(apex_tol), float(flank_tol), judge)
