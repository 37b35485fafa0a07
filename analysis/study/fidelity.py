"""Fidelity of the `fast` profile: every saving against the setting it replaces, on real runs.

Usage::

    .venv/bin/python benchmarks/fidelity.py [--study NAME ...] [--workers N] [--out DIR]

Each study changes one setting of the `fast` profile back towards the paper's and
runs the same parameter points with the same seeds (paired: a difference between
groups is not seed noise of one of them):

* ``profile`` (issue 18, the rolling model of EDEM's standard rolling friction): the
  `fast` profile against the `paper` profile, paired by seed, at the design's low and
  high points on the reduced heap, 25 seeds (``--seeds`` to change): the comparison
  that sets ``params.DEFAULT_PROFILE``.  Write it to its own folder
  (``--study profile --out results/profile_check``): the other studies' committed runs
  belong to the rolling model before issue 18.
* ``modulus``: Young's modulus 390 (the paper's) / 100 / 20 / 5 / 2 MPa for quinoa, PLA
  at 6.03 times it as in Table 1, at the paper's 0.20 T_R, on a *reduced heap* (``params.REDUCED_HEAP``: 20 mm chassis
  10 mm under the outlet, 600 grains; the heap holds ~200 grains instead of ~3,000) --
  full-size heaps at 390 MPa cost hours each.
* ``timestep``: 0.20 (the paper's) against 0.35 and 0.50 of the Rayleigh time step, at
  the fast modulus, reduced heap.
* ``paper_point``: the `fast` profile at the paper's calibrated point, four seeds: the
  spread that the complete `paper`-profile run (``results/paper_full``) must fall within.
* ``full_heap``: feeding stopped when the heap is full against 6,000 grains fed, full size.
* ``feed_rate``: 2,000 against 3,000 grains/s, full size.

Points: E, F, G (static friction quinoa-quinoa and quinoa-PLA, rolling friction
quinoa-quinoa) all at their low, middle or high Table-2 level, the others at middle:
the low, middle and high angles of the design; ``paper``: the paper's optimum.

The runs go through the study driver (``analysis.study.driver``): ``DIR/<study>/<group>/``
are driver folders, so a killed run resumes and a finished one is never repeated.
Writes ``DIR/fidelity_runs.csv`` (one row per run) and ``DIR/fidelity.csv`` /
``DIR/fidelity.md``: per study, point and group the mean and standard deviation of
the angle over seeds, and the paired difference to the study's reference group with
its 95 % confidence interval (t distribution over the seed pairs).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from analysis import contract
from analysis.fileio import atomic_write
from analysis.stats import designs
from analysis.study import driver


REDUCED = contract.REDUCED_HEAP
# E, F, G [1] of each point; the paper's calibrated point is that of results/paper_full.
POINTS = {"low": (0.24, 0.32, 0.05), "middle": (0.47, 0.49, 0.12), "high": (0.70, 0.66, 0.19),
          "paper": (0.26, 0.38, 0.08)}
PLA_PER_QUINOA = 2350.0 / 390.0  # Table 1


@dataclass(frozen=True)
class Study:
    """Groups of runs that differ in one setting; ``reference`` is the paper-side group."""

    doc: str
    groups: dict[str, dict[str, Any]]
    reference: str
    points: tuple[str, ...]
    seeds: int
    base: dict[str, Any] = field(default_factory=dict)


def modulus(e_quinoa: float) -> dict[str, float]:
    """Both moduli [Pa] for a quinoa modulus, PLA at Table 1's ratio."""
    return {"young_quinoa": e_quinoa, "young_pla": round(e_quinoa * PLA_PER_QUINOA, -3)}


STUDIES: dict[str, Study] = {
    "profile": Study("`fast` against `paper` (reduced heap), paired by seed",
                     {"fast": {}, "paper": modulus(390e6)}, "paper", ("low", "high"), 25, base=REDUCED),
    "modulus": Study("Young's modulus (reduced heap, 0.20 T_R)",
                     {f"E{int(e / 1e6)}MPa": modulus(e) for e in (2e6, 5e6, 20e6, 100e6, 390e6)},
                     "E390MPa", ("low", "high"), 4,
                     base=REDUCED | {"timestep_fraction": 0.20}),
    "timestep": Study("time step (reduced heap, fast modulus)",
                      {"dt0.20": {"timestep_fraction": 0.20}, "dt0.35": {"timestep_fraction": 0.35},
                       "dt0.50": {"timestep_fraction": 0.50}},
                      "dt0.20", ("low", "high"), 6, base=REDUCED),
    "paper_point": Study("seed-to-seed spread at the paper's calibrated point (full size), beside "
                         "the full `paper`-profile run of results/paper_full",
                         {"fast": {}}, "fast", ("paper",), 4),
    "full_heap": Study("feed stopped when the heap is full (full size)",
                       {"fed6000": {"full_heap_ratio": 0.0, "n_grains": 6000}, "full_stop": {}},
                       "fed6000", ("high",), 2),
    "feed_rate": Study("feed rate (full size)",
                       {"rate2000": {"generation_rate": 2000.0}, "rate3000": {}},
                       "rate2000", ("middle",), 2),
}


def point_table(points: tuple[str, ...], seeds: int) -> pd.DataFrame:
    """Design rows: each point ``seeds`` times, the same seeds at every point and group.

    Ordered by seed, the points interleaved (low_s1, high_s1, low_s2, ...), so that a
    study stopped part-way has pairs at every point.
    """
    factors = contract.factors()
    parts = []
    for name in points:
        point = dict(zip("EFG", POINTS[name]))
        t = designs.verification(factors, point, n_repeats=seeds, base_seed=20241212)
        t["run_id"] = [f"{name}_s{i + 1}" for i in range(seeds)]
        t["_order"] = range(seeds)
        parts.append(t)
    out = pd.concat(parts, ignore_index=True)
    return out.sort_values("_order", kind="stable").drop(columns="_order").reset_index(drop=True)


def run_study(name: str, out: Path, workers: int | None, seeds: int | None = None) -> None:
    """Run (or resume) every group of one study in ``out/<study>/<group>/`` (``seeds`` per point)."""
    study = STUDIES[name]
    table = point_table(study.points, seeds or study.seeds)
    for group, settings in study.groups.items():
        folder = out / name / group
        folder.mkdir(parents=True, exist_ok=True)
        design = folder / "design.csv"
        table.to_csv(design, index=False)
        options = driver.RunOptions(profile="fast", workers=workers,
                                    overrides={**study.base, **settings})
        result = driver.run_design(design, folder, options, label=f"{name}/{group}")
        print(driver.summary(result, f"{name}/{group}"), flush=True)


def collect(out: Path) -> pd.DataFrame:
    """Every group's ``responses.csv`` found under ``out``, tagged with study, group and point."""
    rows = []
    for name, study in STUDIES.items():
        for group in study.groups:
            f = out / name / group / driver.RESPONSES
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
    ``diff_deg`` (group minus reference, mean of the seed pairs), ``diff_ci95_deg``
    (half width of its 95 % interval; NaN with fewer than two pairs).
    """
    ok = runs[runs["status"] == "ok"].copy()
    ok["seed_key"] = ok["run_id"]
    out = []
    for (study, point), sub in ok.groupby(["study", "point"], sort=False):
        ref = sub[sub["group"] == STUDIES[study].reference].set_index("seed_key")["angle_height_deg"]
        for group, g in sub.groupby("group", sort=False):
            a = g.set_index("seed_key")["angle_height_deg"]
            pairs = (a - ref).dropna()
            half = (stats.t.ppf(0.975, len(pairs) - 1) * pairs.std(ddof=1) / np.sqrt(len(pairs))
                    if len(pairs) >= 2 else float("nan"))
            out.append({"study": study, "point": point, "group": group, "n": len(g),
                        "angle_mean_deg": a.mean(), "angle_sd_deg": a.std(ddof=1),
                        "profile_mean_deg": g["angle_profile_deg"].mean(),
                        "wall_median_s": g["wall_time_s"].median(),
                        "diff_deg": pairs.mean() if len(pairs) else float("nan"),
                        "diff_ci95_deg": half})
    return pd.DataFrame(out)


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


def markdown(table: pd.DataFrame, trend: dict[str, float] | None = None) -> str:
    """The comparison as a Markdown table per study."""
    lines = ["# Fidelity of the `fast` profile", "",
             "Written by `benchmarks/fidelity.py` from the runs under this folder. Angle: Eq. (1) "
             "[deg]; difference: the group minus the study's reference, paired by seed, with the "
             "half width of its 95 % confidence interval.", ""]
    for study, sub in table.groupby("study", sort=False):
        lines += [f"## {study}: {STUDIES[study].doc}", "",
                  "| point | group | n | angle mean | sd | profile angle | diff to "
                  f"{STUDIES[study].reference} | 95 % CI | wall median [s] |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for _, r in sub.iterrows():
            lines.append(f"| {r.point} | {r.group} | {r.n} | {r.angle_mean_deg:.2f} | {r.angle_sd_deg:.2f} | "
                         f"{r.profile_mean_deg:.2f} | {r.diff_deg:+.2f} | ±{r.diff_ci95_deg:.2f} | "
                         f"{r.wall_median_s:.0f} |")
        lines.append("")
        if study == "modulus" and trend is not None:
            lines += [f"Trend over the plain moduli ({trend['n']} runs, one intercept per point): the angle "
                      f"changes by {trend['slope_deg_per_decade']:+.2f} ± {trend['se']:.2f} deg per decade of E "
                      f"(p = {trend['p_value']:.3f}); residual sd {trend['resid_sd_deg']:.2f} deg.", ""]
    return "\n".join(lines)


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
    atomic_write(out / "fidelity_runs.csv", all_runs.to_csv(index=False))
    table = compare(all_runs)
    atomic_write(out / "fidelity.csv", table.to_csv(index=False))
    text = markdown(table, modulus_trend(all_runs))
    atomic_write(out / "fidelity.md", text)
    return text
