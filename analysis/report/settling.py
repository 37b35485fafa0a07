"""Subsection "Settling": would a looser stop have changed the angle? From the runs' ``trace.csv``.

A run stops when the kinetic energy stays under ``ke_threshold`` (1e-4 m g L per grain in these runs,
1e-3 since the choice of results/rest_threshold)
for ``rest_window_s``; after the funnel empties, the settling down to it takes a good
part of a run's wall time (the table says how much). Each ``trace.csv`` logs the three readings at every row once
feeding has stopped, so the angle a run would have given had it stopped at the first
row with the kinetic energy under a looser threshold can be read off, and set against
its final angle and the wall time it would have saved. Whether the angle still
moves then decides whether a looser stop could save that time.
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis.layout import RESULT_JSON, TRACE_CSV
from analysis.report.files import load_file
from analysis.report.markdown import md_table

__all__ = ["SETTLING_FOLDERS", "STOPS", "settling_table", "settling_section"]

# Study folders whose runs have the apex reading in their traces (profile_check_old_model: the model
# before the quinoa-quinoa fix).
SETTLING_FOLDERS: tuple[str, ...] = ("profile_check/profile", "profile_check_old_model/profile",
                                     "calibrated_point/calibrated")
STOPS: tuple[float, ...] = (1e-2, 3e-3, 1e-3, 3e-4)  # looser stops tried [kinetic energy / (N m g L)]


def _run(folder: Path) -> tuple[pd.DataFrame, dict] | None:
    """The trace and result of a finished run that stopped at rest, ``None`` otherwise."""
    r, t = load_file(folder / RESULT_JSON), load_file(folder / TRACE_CSV)
    if r is None or t is None or "angle_height_deg" not in t:
        return None
    if r.get("status") != "ok" or r.get("stop_reason") != "rest" or r.get("angle_height_deg") is None:
        return None
    return t[t["angle_height_deg"].notna()], r


def settling_table(groups: dict[str, list[Path]], stops: tuple[float, ...] = STOPS) -> pd.DataFrame:
    """Per group of run folders and looser stop: what stopping there would have changed.

    Parameters
    ----------
    groups
        ``{label: [run folder, ...]}``; runs not finished at rest are left out.
    stops
        Kinetic-energy thresholds [1, per grain in m g L] to try.

    Returns
    -------
    pandas.DataFrame
        One row per group and stop: ``group``, ``stop`` (the threshold), ``runs`` (runs
        whose trace falls under it after feeding stopped), ``apex_max_abs_deg`` and
        ``apex_mean_deg`` (the apex angle at the first such trace row minus the run's
        final one [deg]), ``top5_max_abs_deg`` (the same for the median-of-five reading),
        ``wall_saved_median`` and ``wall_saved_min`` (fraction of the run's wall time
        after that row).
    """
    out = []
    for label, folders in groups.items():
        runs = [x for x in map(_run, folders) if x is not None]
        for stop in stops:
            d_apex, d_top5, saved = [], [], []
            for trace, r in runs:
                hit = trace[trace["ke_norm"] < stop]
                if hit.empty:
                    continue
                row = hit.iloc[0]
                d_apex.append(row["angle_height_deg"] - r["angle_height_deg"])
                d_top5.append(row["angle_top5_deg"] - r["angle_top5_deg"])
                saved.append(1.0 - row["wall_s"] / r["wall_time_s"])
            if d_apex:
                a, s = pd.Series(d_apex), pd.Series(saved)
                out.append({"group": label, "stop": stop, "runs": len(a), "apex_max_abs_deg": a.abs().max(),
                            "apex_mean_deg": a.mean(), "top5_max_abs_deg": pd.Series(d_top5).abs().max(),
                            "wall_saved_median": s.median(), "wall_saved_min": s.min()})
    return pd.DataFrame(out)


def settling_section(results: Path) -> list[str]:
    """The settling table over the run folders of :data:`SETTLING_FOLDERS` under ``results``.

    Parameters
    ----------
    results
        The results folder.

    Returns
    -------
    list of str
        Markdown lines; one line saying so when no run has a settling trace yet.
    """
    groups = {f"{sub}/{g.name}": sorted(p for p in g.iterdir() if p.is_dir())
              for sub in SETTLING_FOLDERS if (results / sub).is_dir()
              for g in sorted((results / sub).iterdir()) if g.is_dir()}
    table = settling_table(groups)
    if table.empty:
        return ["Settling: no finished run with the readings in its trace yet."]
    tab = pd.DataFrame({
        "runs of": [f"`{g}`" for g in table["group"]], "stop at KE <": [f"{s:g}" for s in table["stop"]],
        "runs": table["runs"], "apex: max abs change [°]": [f"{v:.2f}" for v in table["apex_max_abs_deg"]],
        "apex: mean change [°]": [f"{v:+.2f}" for v in table["apex_mean_deg"]],
        "top-5: max abs change [°]": [f"{v:.2f}" for v in table["top5_max_abs_deg"]],
        "wall saved, median (min)": [f"{m:.0%} ({n:.0%})" for m, n in
                                     zip(table["wall_saved_median"], table["wall_saved_min"])]})
    return ["Settling (`trace.csv` of each run, `analysis/report/settling.py`): had a run stopped at the first "
            "trace row (every 0.02 s) after feeding with its kinetic energy under a looser threshold than the "
            "one it stops at (`ke_threshold`: 1e-4 in `profile_check_old_model` and the first "
            "`calibrated_point` runs, 1e-3 since; a stop at or below a run's own falls in its last rest "
            "window or never), its reading would have changed by the amounts below, against the wall time "
            "saved. A looser stop is safe only where the largest change is small beside the seed-to-seed "
            "spread.",
            "", md_table(tab)]
