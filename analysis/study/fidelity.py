"""Fidelity of the `fast` profile: every saving against the setting it replaces, on real runs.

Usage::

    .venv/bin/python benchmarks/fidelity.py [--study NAME ...] [--workers N] [--seeds N] [--target-ci DEG] [--out DIR]

Each study changes one setting of the `fast` profile back towards the paper's and
runs the same parameter points with the same seeds (paired: a difference between
groups is not seed noise of one of them):

* ``profile``: the
  `fast` and `mid` profiles against the `paper` profile, paired by seed, at the design's low and
  high points on the reduced heap, 25 seeds (``--seeds`` to change; the rule wants 24
  pairs a point): the comparison that sets ``params.DEFAULT_PROFILE``.  Written to its own folder
  (``--study profile --out results/profile_check``): the other studies'
  committed runs belong to older rolling models.
* ``fixed_model``: the fixed model (every contact's rolling cap in every step,
  0.25 T_R, rest at 1e-3) against 0.20 T_R, EDEM's own-rotation rolling (``rolling_model``
  2), the per-contact arm (1) and the rolling pass every second step, paired by seed at the
  low and high points on the reduced heap, `fast` (``--study fixed_model --out
  results/fixed_model``).
* ``edem_rolling``: the study's rolling (EDEM's torque) with its pass every second
  step against every step, and 0.20 against 0.25 T_R, paired at the low and high points on
  the reduced heap, `fast` (``--study edem_rolling --out results/edem_rolling``).
* ``modulus``: Young's modulus 390 (the paper's) / 100 / 20 / 5 / 2 MPa for quinoa, PLA
  at 6.03 times it as in Table 1, at the paper's 0.20 T_R, on a *reduced heap* (``params.REDUCED_HEAP``: 20 mm chassis
  10 mm under the outlet, 600 grains; the heap holds ~200 grains instead of ~3,000) --
  full-size heaps at 390 MPa cost hours each.
* ``timestep``: 0.20 (the paper's) against 0.35 and 0.50 of the Rayleigh time step, at
  the fast modulus, reduced heap.
* ``paper_point``: the `fast` profile at the paper's calibrated point, four seeds: the
  spread that the complete `paper`-profile run (``results/paper_full``) must fall within.
* ``calibrated``: two seeds at full size at the paper's calibrated point
  under ``params.DEFAULT_PROFILE`` (``--study calibrated --out results/calibrated_point``):
  each run's three readings, wall and CPU time, steps and peak memory (:func:`run_rows`),
  two at a time on two cores.  Its group ``old_model`` holds the same seeds' runs of the
  model before the quinoa-quinoa fix (kept, never run again): the paired difference is
  what the fix, the 0.25 T_R step and the rest threshold changed at full size.
* ``full_heap``: feeding stopped when the heap is full against 6,000 grains fed, full size.
* ``feed_rate``: 2,000 against 3,000 grains/s, full size.

Points: E, F, G (static friction quinoa-quinoa and quinoa-PLA, rolling friction
quinoa-quinoa) all at their low, middle or high Table-2 level, the others at middle:
the low, middle and high angles of the design; ``paper``: the paper's optimum.

The studies (:data:`~analysis.fidelity_studies.STUDIES`) and the rule that picks the
profile are :mod:`analysis.fidelity_studies`' (the report reads them too); this module runs
and tabulates them. The runs go through the study driver (``analysis.study.driver``): ``DIR/<study>/<group>/``
are driver folders, so a killed run resumes and a finished one is never repeated.
Writes ``DIR/fidelity_runs.csv`` (one row per run) and ``DIR/fidelity.csv`` /
``DIR/fidelity.md``: per study, point and group the mean and standard deviation of
the angle over seeds, and the paired difference to the study's reference group with
its 95 % confidence interval (t distribution over the seed pairs).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from analysis import contract, provenance
# choose_profile: the rule, read here by name too
from analysis.fidelity_studies import (COUNT_COLUMNS, RUN_COLUMNS, STUDIES, choose_profile, comparison_lines,
                                       decision_text, run_rows)
from analysis.fileio import atomic_write
from analysis.layout import (DESIGN_CSV, FIDELITY_CSV, FIDELITY_MD, FIDELITY_RUNS_CSV, RESPONSES, RESULT_JSON,
                             YADE_LOG)
from analysis.stats import designs
from analysis.study import driver

# E, F, G [1] of each point; the paper's calibrated point is that of results/paper_full.
POINTS = {"low": (0.24, 0.32, 0.05), "middle": (0.47, 0.49, 0.12), "high": (0.70, 0.66, 0.19),
          "paper": (0.26, 0.38, 0.08)}
MIN_SEEDS = 10  # seed pairs before a sequential study first looks at its intervals
SEED_STEP = 2   # seed pairs added per look: 4 runs keep two workers busy


def point_table(points: tuple[str, ...], seeds: int) -> pd.DataFrame:
    """Design rows: each point ``seeds`` times, the same seeds at every point and group.

    Ordered in blocks of :data:`SEED_STEP` seeds (seeds 1-2, 3-4, ...), point by point
    within a block (low_s1, low_s2, high_s1, high_s2, low_s3, ...): a study stopped
    part-way has pairs at every point, and two workers run runs of like cost side by side,
    so neither waits idle for the other's longer run at the end of a look.  A run's
    parameters depend only on its ``run_id``, not on ``seeds``.
    """
    factors = contract.factors()
    parts = []
    for name in points:
        point = dict(zip("EFG", POINTS[name]))
        t = designs.verification(factors, point, n_repeats=seeds, base_seed=20241212)
        t["run_id"] = [f"{name}_s{i + 1}" for i in range(seeds)]
        t["_block"] = [i // SEED_STEP for i in range(seeds)]
        parts.append(t)
    out = pd.concat(parts, ignore_index=True)
    return out.sort_values("_block", kind="stable").drop(columns="_block").reset_index(drop=True)


def run_study(name: str, out: Path, workers: int | None, seeds: int | None = None,
              target_ci: float | None = None, min_seeds: int = MIN_SEEDS) -> int:
    """Run (or resume) every group of one study in ``out/<study>/<group>/``.

    Parameters
    ----------
    name
        Key of :data:`STUDIES`.
    out
        Folder of the studies (``out/<study>/<group>/`` are driver folders).
    workers
        Runs at a time (``None``: one per core).
    seeds
        Seeds per point (default the study's); with ``target_ci`` the most to run.
    target_ci
        Sequential sampling: run ``min_seeds`` seed pairs, then add
        :data:`SEED_STEP` at a time until every paired difference's 95 % half width is at
        most ``target_ci`` [deg] (:func:`enough`), or ``seeds`` are run.  ``None``: run
        ``seeds`` at once.
    min_seeds
        Seed pairs before the first look (a t interval from fewer pairs rests on a poor
        estimate of the spread, and an early lucky look would stop too soon).

    Returns
    -------
    int
        Seeds per point run (and finished or failed) when it stopped.
    """
    study = STUDIES[name]
    cap = seeds or study.seeds
    n = cap if target_ci is None else min(cap, min_seeds)
    while True:
        table = point_table(study.points, n)
        for group, settings in study.groups.items():
            if group in study.kept:
                continue
            folder = out / name / group
            if _finished(folder, table["run_id"]):
                continue  # never rewrite a group's design down to fewer rows than it holds
            folder.mkdir(parents=True, exist_ok=True)
            design = folder / DESIGN_CSV
            table.to_csv(design, index=False)
            options = driver.RunOptions(profile=study.profile or contract.DEFAULT_PROFILE, workers=workers,
                                        overrides={**study.base, **settings})
            result = driver.run_design(design, folder, options, label=f"{name}/{group}")
            print(driver.summary(result, f"{name}/{group}"), flush=True)
        if target_ci is None or n >= cap:
            return n
        runs = collect(out)
        runs = runs[(runs["study"] == name) & runs["run_id"].isin(table["run_id"])]
        if enough(compare(runs), name, target_ci):
            print(f"[{name}] every paired difference within +-{target_ci} deg (95 %) after {n} seeds "
                  f"per point: stopped", flush=True)
            return n
        n = min(cap, n + SEED_STEP)


def _finished(folder: Path, run_ids: pd.Series) -> bool:
    """True when every run of ``run_ids`` has a result in ``folder`` (the driver checks it on a run)."""
    return all((folder / rid / RESULT_JSON).exists() for rid in run_ids)


def enough(table: pd.DataFrame, study: str, target_ci: float) -> bool:
    """True when every non-reference group of ``study`` has, at every point, a paired
    difference whose 95 % half width is at most ``target_ci`` [deg] (``compare``'s table)."""
    sub = table[(table["study"] == study) & (table["group"] != STUDIES[study].reference)]
    points = set(STUDIES[study].points)
    return (not sub.empty and set(sub["point"]) == points
            and bool((sub["diff_ci95_deg"] <= target_ci).all()))


def collect(out: Path) -> pd.DataFrame:
    """Every group's ``responses.csv`` found under ``out``, tagged with study, group and point."""
    rows = []
    for name, study in STUDIES.items():
        for group in study.groups:
            f = out / name / group / RESPONSES
            if f.exists():
                r = pd.read_csv(f)
                r.insert(0, "group", group)
                r.insert(0, "study", name)
                r.insert(2, "point", [rid.rsplit("_s", 1)[0] for rid in r["run_id"]])
                rows.append(r)
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame()


def compare(runs: pd.DataFrame) -> pd.DataFrame:
    """Per study, point and group: mean and sd over seeds, paired difference to the reference.

    Columns: ``study``, ``point``, ``group``, ``n``, ``angle_mean_deg``, ``angle_sd_deg``
    [deg, Eq. 1], ``profile_mean_deg`` [deg, fitted flanks], ``wall_median_s`` [s],
    ``pairs`` (seeds finished in both the group and the reference),
    ``diff_deg`` (group minus reference, mean of the seed pairs), ``diff_ci95_deg``
    (half width of its 95 % interval; NaN with fewer than two pairs); the same for the
    other two readings: ``diff_top5_deg``, ``diff_top5_ci95_deg`` (median of the five
    highest tops), ``diff_profile_deg``, ``diff_profile_ci95_deg`` (flank fit).
    """
    ok = runs[runs["status"] == "ok"].copy()
    out = []
    for (study, point), sub in ok.groupby(["study", "point"], sort=False):
        ref = sub[sub["group"] == STUDIES[study].reference].set_index("run_id")
        for group, g in sub.groupby("group", sort=False):
            g = g.set_index("run_id")
            row = {"study": study, "point": point, "group": group, "n": len(g),
                   "angle_mean_deg": g["angle_height_deg"].mean(), "angle_sd_deg": g["angle_height_deg"].std(ddof=1),
                   "profile_mean_deg": g["angle_profile_deg"].mean(), "wall_median_s": g["wall_time_s"].median()}
            row["pairs"] = int((g["angle_height_deg"] - ref["angle_height_deg"]).notna().sum())
            for reading, key in (("angle_height_deg", "diff"), ("angle_top5_deg", "diff_top5"),
                                 ("angle_profile_deg", "diff_profile")):
                if reading in g and reading in ref:
                    row[f"{key}_deg"], row[f"{key}_ci95_deg"] = paired_difference(g[reading], ref[reading])
            out.append(row)
    return pd.DataFrame(out)


def paired_difference(a: pd.Series, ref: pd.Series) -> tuple[float, float]:
    """Mean of the seed-paired differences ``a - ref`` and its 95 % half width (t; NaN below 2 pairs)."""
    pairs = (a - ref).dropna()
    half = (stats.t.ppf(0.975, len(pairs) - 1) * pairs.std(ddof=1) / np.sqrt(len(pairs))
            if len(pairs) >= 2 else float("nan"))
    return (pairs.mean() if len(pairs) else float("nan")), half


def modulus_trend(runs: pd.DataFrame) -> dict[str, float] | None:
    """Least-squares slope of the angle on log10(E / 390 MPa), one intercept per point.

    Uses the plain ``E<n>MPa`` groups of the ``modulus`` study (every seed a replicate);
    ``None`` until two moduli have finished runs.  Keys: ``slope_deg_per_decade``,
    ``se``, ``p_value`` (t test of slope 0), ``resid_sd_deg``, ``n``.
    """
    import statsmodels.api as sm

    m = runs[(runs["study"] == "modulus") & (runs["status"] == "ok")
             & runs["group"].str.fullmatch(r"E\d+MPa")].copy()
    if m.empty or m["group"].nunique() < 2:
        return None
    log_e = np.log10(m["group"].str.extract(r"E(\d+)MPa")[0].astype(float) / 390.0)
    x = pd.get_dummies(m["point"], dtype=float)
    x["log10_E"] = log_e.to_numpy()
    fit = sm.OLS(m["angle_height_deg"].to_numpy(float), x).fit()
    return {"slope_deg_per_decade": float(fit.params["log10_E"]), "se": float(fit.bse["log10_E"]),
            "p_value": float(fit.pvalues["log10_E"]), "resid_sd_deg": float(np.sqrt(fit.scale)), "n": int(len(m))}


def _run_lines(rows: pd.DataFrame) -> list[str]:
    """``run_rows`` as Markdown, with the spread of each reading over each group's runs
    (groups are other models: their runs are never pooled)."""
    heads = [RUN_COLUMNS[c] for c in rows.columns]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for _, r in rows.iterrows():
        lines.append("| " + " | ".join(_cell(r[c], c in COUNT_COLUMNS) for c in rows.columns) + " |")
    lines.append("")
    for group, g in rows.groupby("group", sort=False):
        for c in ("angle_height_deg", "angle_top5_deg", "angle_profile_deg"):
            if c in g and g[c].notna().sum() >= 2:
                v = g[c].astype(float)
                lines.append(f"- {group}, {RUN_COLUMNS[c]}: mean {v.mean():.2f}, sd {v.std(ddof=1):.2f}, "
                             f"range {v.min():.2f}–{v.max():.2f} over {v.notna().sum()} runs")
    return lines + [""]


def pass_share(runs: pd.DataFrame, study: str) -> pd.DataFrame:
    """Share of each finished run's CPU time spent in the quinoa-PLA rolling pass, per point and group.

    Returns
    -------
    pandas.DataFrame
        Columns ``point``, ``group``, ``n`` (runs that logged the pass), ``median``, ``min``,
        ``max`` [1] of ``rolling_fix_cpu_s / cpu_time_s``; empty when no run logged it (runs
        made before the pass was timed).  A share s makes a run ``s / (1 - s)`` dearer than without the pass.
    """
    cols = ["point", "group", "n", "median", "min", "max"]
    if not {"rolling_fix_cpu_s", "cpu_time_s"} <= set(runs.columns):
        return pd.DataFrame(columns=cols)
    sub = runs[(runs["study"] == study) & (runs["status"] == "ok")].copy()
    sub["share"] = sub["rolling_fix_cpu_s"] / sub["cpu_time_s"]
    sub = sub[np.isfinite(sub["share"])]
    if sub.empty:
        return pd.DataFrame(columns=cols)
    g = sub.groupby(["point", "group"], sort=False)["share"]
    return g.agg(n="count", median="median", min="min", max="max").reset_index()[cols]


def _pass_lines(share: pd.DataFrame) -> list[str]:
    if share.empty:
        return []
    parts = [f"{r['group']} at the {r['point']} point {100 * r['median']:.0f} % "
             f"({100 * r['min']:.0f}–{100 * r['max']:.0f} %, {r['n']} runs)" for _, r in share.iterrows()]
    return ["Rolling pass (`rolling_fix_cpu_s` / `cpu_time_s` of each run, median and range; over every contact under "
            "EDEM's torque and the fixed spring, over quinoa–PLA contacts under the earlier springs): "
            + "; ".join(parts) + ".", ""]


COST_COLUMNS = {"wall_time_s": "wall", "cpu_time_s": "CPU", "steps": "steps"}


def cost_ratio(runs: pd.DataFrame, study: str) -> pd.DataFrame:
    """Each group's run cost over its reference's, paired by seed (``run_id``), per point.

    Returns
    -------
    pandas.DataFrame
        One row per point and non-reference group with a finished pair: ``point``, ``group``,
        ``pairs``, and for each cost c of ``wall_time_s`` [s], ``cpu_time_s`` [s], ``steps``
        the ratio group / reference over the pairs [1]: ``c_median``, ``c_min``, ``c_max``.
        Only comparable within one machine: the runs' processors are in their segments.
    """
    ok = runs[(runs["study"] == study) & (runs["status"] == "ok")]
    rows = []
    for point, sub in ok.groupby("point", sort=False):
        ref = sub[sub["group"] == STUDIES[study].reference].set_index("run_id")
        for group, g in sub[sub["group"] != STUDIES[study].reference].groupby("group", sort=False):
            g = g.set_index("run_id")
            paired = g.index.intersection(ref.index)
            if paired.empty:
                continue
            row: dict[str, Any] = {"point": point, "group": group, "pairs": len(paired)}
            for c in COST_COLUMNS:
                if c in g and c in ref:
                    r = (g.loc[paired, c].astype(float) / ref.loc[paired, c].astype(float)).dropna()
                    row |= {f"{c}_median": r.median(), f"{c}_min": r.min(), f"{c}_max": r.max()}
            rows.append(row)
    return pd.DataFrame(rows)


def _cost_lines(ratio: pd.DataFrame, reference: str) -> list[str]:
    if ratio.empty:
        return []
    parts = [f"{r['group']} at the {r['point']} point, {r['pairs']} pairs: "
             + ", ".join(f"{name} {r[c + '_median']:.2f} ({r[c + '_min']:.2f}–{r[c + '_max']:.2f})"
                         for c, name in COST_COLUMNS.items() if c + "_median" in r and pd.notna(r[c + "_median"]))
             for _, r in ratio.iterrows()]
    return [f"Cost against `{reference}`, paired by seed (group / reference per pair, median and range; "
            "comparable within one machine only, see the segments): " + "; ".join(parts) + ".", ""]


def _cell(v: Any, count: bool = False) -> str:
    if isinstance(v, (float, np.floating)):
        if not np.isfinite(v):
            return ""
        return f"{v:.0f}" if count or abs(v) >= 1e4 else f"{v:.2f}"
    return str(v)


def markdown(table: pd.DataFrame, trend: dict[str, float] | None = None,
             runs: pd.DataFrame | None = None) -> str:
    """``fidelity.md``: per study its table, as the report shows it, and that study's extras.

    Returns
    -------
    str
        Markdown: each study's :func:`~analysis.fidelity_studies.comparison_lines`, then the
        rolling pass's CPU share and the cost against the reference (with ``runs``), the
        calibrated point's runs and the modulus
        trend (with ``trend``).
    """
    lines = ["# Fidelity of the softened profiles", "",
             "Written by `benchmarks/fidelity.py` from the runs under this folder. Angle: Eq. (1) "
             "[deg]; difference: the group minus the study's reference, paired by seed, with the "
             "half width of its 95 % confidence interval.", ""]
    for study, sub in table.groupby("study", sort=False):
        lines += [*comparison_lines(str(study), sub, "##"), ""]
        if runs is not None:
            lines += _pass_lines(pass_share(runs, study))
            lines += _cost_lines(cost_ratio(runs, study), STUDIES[study].reference)
        if study == "calibrated" and runs is not None:
            lines += ["Each run:", "", *_run_lines(run_rows(runs, "calibrated"))]
        if study == "modulus" and trend is not None:
            lines += [f"Trend over the plain moduli ({trend['n']} runs, one intercept per point): the angle "
                      f"changes by {trend['slope_deg_per_decade']:+.2f} ± {trend['se']:.2f} deg per decade of E "
                      f"(p = {trend['p_value']:.3f}); residual sd {trend['resid_sd_deg']:.2f} deg.", ""]
    return "\n".join(lines)


def segment_lines(out: Path, runs: pd.DataFrame) -> list[str]:
    """Each finished run of more than one segment: its segments' commits and what changed between them.

    A run spans several stretches of work; one run, one model: ``yade_scripts/`` must not change
    under it.  Per run (``out/<study>/<group>/<run_id>/result.json``, ``provenance.segments``): the
    commit of each segment (``*``: with uncommitted code changes, which no file records), what each
    later segment resumed from (YADE's checkpoint or the compact state, from ``yade.log``), the
    files of ``yade_scripts/`` that differ between consecutive commits (``git diff``) and the
    processor of each segment (recorded since 2026-12-21).
    """
    lines = []
    for _, r in runs[runs["status"] == "ok"].iterrows():
        folder = out / r["study"] / r["group"] / r["run_id"]
        res = driver.read_json(folder / RESULT_JSON)
        segs = ((res or {}).get("provenance") or {}).get("segments") or []
        if len(segs) < 2:
            continue
        log = folder / YADE_LOG
        starts = provenance.segment_starts(log.read_text(encoding="utf-8", errors="replace")) if log.is_file() else []
        if len(starts) != len(segs):  # a log that does not match the record says nothing here
            starts = [""] * len(segs)
        commits = [s.get("commit", provenance.UNKNOWN) for s in segs]
        shown = " → ".join(f"{c[:7]}{'*' if s.get('dirty') is True else ''}"
                           + (f" ({how})" if how and i else "")
                           for i, (c, s, how) in enumerate(zip(commits, segs, starts)))
        changed: set[str] = set()
        unknown = False
        for a, b in zip(commits, commits[1:]):
            if a == b:
                continue
            files = provenance.changed_files(a, b, "yade_scripts")
            unknown |= files is None
            changed |= set(files or [])
        what = ("yade_scripts/ unknown (a commit is not in this repository)" if unknown else
                f"yade_scripts/ changed: {', '.join(sorted(changed))}" if changed else
                "yade_scripts/ the same at every commit")
        cpus = [(s.get("machine") or {}).get("cpu", "not recorded") for s in segs]
        where = ("processor not recorded" if set(cpus) == {"not recorded"} else
                 f"processor {cpus[0]} in every segment" if len(set(cpus)) == 1 else
                 "processors " + " → ".join(cpus))
        lines.append(f"- {r['run_id']} ({r['group']}): {len(segs)} segments, {shown}; {what}; {where}")
    if not lines:
        return []
    return ["Segments of each run resumed across stretches of work (the commit of each and, in brackets, what "
            "it resumed from; `*`: the tree had uncommitted changes, which no file records -- of the code only "
            "since 2026-12-21, of any file before, results included):", ""] + lines + [""]


def write_tables(out: Path) -> str | None:
    """Tabulate the finished runs under ``out``: ``fidelity_runs.csv``, ``fidelity.csv``, ``fidelity.md``.

    Parameters
    ----------
    out
        The fidelity folder (``results/fidelity``).

    Returns
    -------
    str or None
        The Markdown of ``fidelity.md``; ``None`` (nothing written) when no run has finished.
    """
    all_runs = collect(out)
    if all_runs.empty:
        return None
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / FIDELITY_RUNS_CSV, all_runs.to_csv(index=False))
    table = compare(all_runs)
    atomic_write(out / FIDELITY_CSV, table.to_csv(index=False))
    text = markdown(table, modulus_trend(all_runs), all_runs)
    segments = segment_lines(out, all_runs)
    if segments:
        text += "\n" + "\n".join(segments)
    if "profile" in set(table["study"]):
        text += "\n" + decision_text(table) + "\n"
    atomic_write(out / FIDELITY_MD, text)
    return text
