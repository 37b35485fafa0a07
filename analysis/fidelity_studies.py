"""The profile fidelity studies: what each compares, and the rule that picks the study's profile.

The definitions (:data:`STUDIES`), the pure rule over their comparison table
(:func:`choose_profile`, with its text) and the one rendering of that table
(:func:`comparison_lines`) live below the study and the report: the study runs and
tabulates them (:mod:`analysis.study.fidelity` writes ``fidelity.csv`` and ``fidelity.md``),
the report reads ``fidelity.csv`` and states the same verdict and tables from it
(:mod:`analysis.report.speed`, :mod:`analysis.report.differences`). Imports only the
contract and :mod:`analysis.mdtable`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from analysis import contract
from analysis.mdtable import fmt, md_table, num

__all__ = ["Study", "STUDIES", "TOLERANCE_DEG", "MIN_PAIRS", "REDUCED", "PROFILE_HEAP", "SPRING", "FUNNEL_EMPTY", "modulus", "choose_profile", "paired_text",
           "decision_text", "comparison_lines", "RUN_COLUMNS", "COUNT_COLUMNS", "run_rows"]


REDUCED = contract.REDUCED_HEAP
# The profile comparison's heap: the reduced one with the outlet 12 mm above the chassis, not 10.
# Under EDEM's torque the high point's heap reached a 10 mm outlet (heap 9.8 mm on average,
# up to 10.8 mm, at `fast`): the funnel then stood on the apex, the reading was the outlet's
# (atan(10/10) = 45 deg, up to 47 deg) and grains left in the outlet held runs to max_time_s.
# At 12 mm (a cap of atan(1.2) = 50 deg) the heap stands free; outlet_height.md in the study's
# folder compares the two (benchmarks/outlet_height.py).
PROFILE_HEAP = REDUCED | {"outlet_height": 0.012}
PLA_PER_QUINOA = 2350.0 / 390.0  # Table 1
# The relative-rotation spring of the fixed model: every contact capped in every step.
SPRING = {"rolling_model": 0, "rolling_fix_period": 1}
# The rest rule these studies ran under: the funnel empty (funnel_left_fraction came after them).
FUNNEL_EMPTY = {"funnel_left_fraction": 0.0}
TOLERANCE_DEG = 1.0  # the rule: the default profile's mean paired difference to `paper`, at most
MIN_PAIRS = 24  # seed pairs per group and point before the rule decides (the old model's comparison had 24)


@dataclass(frozen=True)
class Study:
    """Groups of runs that differ in one setting; ``reference`` is the paper-side group."""

    doc: str
    groups: dict[str, dict[str, Any]]
    reference: str
    points: tuple[str, ...]
    seeds: int
    base: dict[str, Any] = field(default_factory=dict)
    profile: str | None = "fast"  # None: the study's default, ``params.DEFAULT_PROFILE``
    # Groups of committed runs made under an earlier model: tabulated beside the others, never run
    # (their settings are not this code's, so the driver would set them aside and run them again).
    kept: tuple[str, ...] = ()


def modulus(e_quinoa: float) -> dict[str, float]:
    """Both moduli [Pa] for a quinoa modulus, PLA at Table 1's ratio."""
    return {"young_quinoa": e_quinoa, "young_pla": round(e_quinoa * PLA_PER_QUINOA, -3)}


STUDIES: dict[str, Study] = {
    # Group names are profile names (choose_profile picks one); the settings over `fast` are that profile's moduli.
    "profile": Study("`fast` and `mid` against `paper` (reduced heap), paired by seed",
                     {"fast": {}, "mid": {k: contract.PROFILES["mid"][k] for k in ("young_quinoa", "young_pla")},
                      "paper": modulus(390e6)}, "paper", ("low", "high"), 25, base=PROFILE_HEAP),
    # The fixed model (quinoa-quinoa rolling capped at zero normal force, 0.25 T_R) against
    # the choices it could make instead; the reference is the study's model.
    # Its rolling settings are spelled out: the study's model has since become EDEM's (rolling_model 2).
    "fixed_model": Study("the fixed model against its alternatives (reduced heap, `fast`): 0.20 T_R, "
                         "EDEM's own-rotation rolling, the per-contact arm, the rolling pass every 2nd step",
                         {"every_step": SPRING, "dt0.20": SPRING | {"timestep_fraction": 0.20},
                          "own_rotation": {"rolling_model": 2, "rolling_fix_period": 1},
                          "contact_arm": {"rolling_model": 1, "rolling_fix_period": 1},
                          "every_2": SPRING | {"rolling_fix_period": 2}},
                         "every_step", ("low", "high"), 8, base=REDUCED | FUNNEL_EMPTY),
    # The study's rolling (EDEM's torque, rolling_model 2): its pass every 2nd step with twice
    # the torque against every step, and 0.20 against the paper's 0.25 T_R.
    "edem_rolling": Study("EDEM's rolling torque (the study's model) every 2nd step against every step, and "
                          "0.20 T_R against 0.25 (reduced heap, `fast`)",
                          {"every_step": {"rolling_fix_period": 1}, "every_2": {},
                           "dt0.20": {"timestep_fraction": 0.20}},
                          "every_step", ("low", "high"), 8, base=REDUCED | FUNNEL_EMPTY),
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
    # The proof runs of the final model, paired by seed with the two full-size runs of the
    # model before the quinoa-quinoa fix (`mid`, 0.20 T_R, rest at 1e-4, the capped spring).
    "calibrated": Study("the final model at full size at the paper's calibrated point under the study's default "
                        "profile, paired by seed with the old model's runs: the run cost and run-to-run spread "
                        "the full study is planned from",
                        {"old_model": {}, "default": {}}, "old_model", ("paper",), 2, profile=None,
                        kept=("old_model",)),
    "full_heap": Study("feed stopped when the heap is full (full size)",
                       {"fed6000": {"full_heap_ratio": 0.0, "n_grains": 6000}, "full_stop": {}},
                       "fed6000", ("high",), 2),
    "feed_rate": Study("feed rate (full size)",
                       {"rate2000": {"generation_rate": 2000.0}, "rate3000": {}},
                       "rate2000", ("middle",), 2),
}


def choose_profile(table: pd.DataFrame, tolerance: float = TOLERANCE_DEG,
                   min_pairs: int = MIN_PAIRS) -> dict[str, Any]:
    """The study's default profile by the rule below, from :func:`compare`'s table.

    Rule: of the ``profile`` study's groups (named after profiles), the cheapest (least
    median wall time summed over the points) whose mean paired difference to `paper` lies
    within +-``tolerance`` [deg] at every point; if none but `paper` does, `fast` all the
    same, its bias stated beside it (the full study at `paper` costs days per run).

    Parameters
    ----------
    table
        :func:`compare`'s table.
    tolerance
        [deg] for the mean difference (and the half width an interval is called narrow at).
    min_pairs
        Seed pairs every group needs at every point before the verdict is final.

    Returns
    -------
    dict
        ``profile`` (the choice), ``within`` (True when the choice passed the rule),
        ``complete`` (the verdict is final: every group has ``min_pairs`` pairs at every
        point), ``narrow`` (every paired interval's half width at most ``tolerance``), ``differences``
        (``{group: {point: [diff, ci95]}}`` [deg], points with at least one seed pair;
        ci95 NaN with one).
    """
    study = STUDIES["profile"]
    sub = table[table["study"] == "profile"]
    others = sub[sub["group"] != study.reference]
    others = others[np.isfinite(others["diff_deg"].astype(float))]  # points without pairs yet
    diffs = {g: {r.point: [float(r.diff_deg), float(r.diff_ci95_deg)] for r in t.itertuples()}
             for g, t in others.groupby("group", sort=False)}
    cost = others.groupby("group")["wall_median_s"].sum().sort_values()
    passing = [g for g in cost.index
               if set(diffs[g]) == set(study.points)
               and all(abs(d) <= tolerance for d, _ in diffs[g].values())]
    choice = passing[0] if passing else "fast"
    every_point = bool(diffs) and all(set(d) == set(study.points) for d in diffs.values())
    narrow = every_point and all(ci <= tolerance for d in diffs.values() for _, ci in d.values())
    pairs = others["pairs"] if "pairs" in others else pd.Series(0, index=others.index)
    complete = every_point and bool((pairs >= min_pairs).all())
    return {"profile": choice, "within": bool(passing), "complete": complete, "narrow": narrow,
            "differences": diffs}


def paired_text(diff: float, ci95: float) -> str:
    """A paired difference and its 95 % half width [deg] as text ("-0.71 ± 1.11°"; one pair: no ±)."""
    return f"{diff:+.2f}" + (f" ± {ci95:.2f}°" if np.isfinite(ci95) else "° (one pair)")


def decision_text(table: pd.DataFrame) -> str:
    """One paragraph: the profile :func:`choose_profile` picks, why, and how sure the comparison is."""
    c = choose_profile(table)
    if not c["differences"]:
        return "No paired difference to `paper` yet: no profile chosen."
    parts = [f"{paired_text(d, ci)} at the {p} point" for p, (d, ci) in c["differences"].get(c["profile"], {}).items()]
    head = ('Study profile by the profile rule (docs/model.md "Profiles"): ' + f"**`{c['profile']}`**, "
            + ("its mean paired difference to `paper` within ±1° at every point" if c["within"] else
               "though no profile but `paper` is within ±1° at every point: its bias must be stated")
            + (f" ({'; '.join(parts)}; 95 % intervals)." if parts else "."))
    if not c["complete"]:
        head += (f" **Not decisive yet**: a group has fewer than {MIN_PAIRS} seed pairs at a point "
                 f"(the comparison runs {STUDIES['profile'].seeds} seeds a point; `--seeds` more if failed "
                 "runs leave it short).")
    elif not c["narrow"]:
        head += " An interval is wider than ±1°: the bias it allows is stated beside the mean."
    return head


def comparison_lines(study: str, sub: pd.DataFrame, heading: str) -> list[str]:
    """One study's rows of :func:`analysis.study.fidelity.compare`'s table as Markdown.

    The one rendering of the comparison: ``fidelity.md`` (the study's) and the report's
    section "Speed" both show it.

    Parameters
    ----------
    study
        The study's name (a key of :data:`STUDIES`; another is shown by name only).
    sub
        Its rows of the comparison table (``fidelity.csv``).
    heading
        The Markdown heading mark of its title (``"##"``, ``"###"``).

    Returns
    -------
    list of str
        The title, the table (point, group, whether it is the reference, runs, seed pairs
        where counted, angle mean and sd, flank angle, the paired difference and its 95 %
        half width, the median wall time) and the sentence on its largest difference.
    """
    known = STUDIES.get(study)
    doc, reference = (known.doc, known.reference) if known else (None, None)
    tab = pd.DataFrame({
        "point": sub["point"], "group": sub["group"],
        "reference": ["yes" if g == reference else "" for g in sub["group"]],
        "runs": sub["n"].astype(int),
        "angle mean [°]": [fmt(v, ".2f") for v in sub["angle_mean_deg"]],
        "sd [°]": [fmt(v, ".2f") for v in sub["angle_sd_deg"]],
        "profile angle [°]": [fmt(v, ".2f") for v in sub["profile_mean_deg"]],
        "difference [°]": [fmt(v, "+.2f") for v in sub["diff_deg"]],
        "95 % CI ± [°]": [fmt(v, ".2f") for v in sub["diff_ci95_deg"]],
        "wall median [s]": [fmt(v, ".0f") for v in sub["wall_median_s"]],
    })
    if reference is None:
        tab = tab.drop(columns="reference")
    if "pairs" in sub:  # tables made before pairs were counted lack it
        tab.insert(tab.columns.get_loc("runs") + 1, "pairs", [fmt(v, ".0f") for v in sub["pairs"]])
    title = f"`{study}`: {doc}" if doc else f"`{study}`"
    lines = [f"{heading} {title}", "", md_table(tab), ""]
    if sub["group"].nunique() > 1:  # a study of one group (the calibrated point) has nothing to pair
        lines.append(_largest_difference(sub, reference))
    return lines


def _largest_difference(sub: pd.DataFrame, reference: str | None) -> str:
    """The sentence on a fidelity study's largest |difference| to its reference group."""
    ref = f"`{reference}`" if reference else "the reference group"
    others = sub if reference is None else sub[sub["group"] != reference]
    others = others[pd.to_numeric(others["diff_deg"], errors="coerce").notna()]
    if reference is None:
        others = others[others["diff_deg"].astype(float) != 0]
    if others.empty:
        return (f"No paired difference yet: {ref} has no finished runs at the same points and seeds as the "
                "other groups.")
    r = others.loc[others["diff_deg"].astype(float).abs().idxmax()]
    d, half = float(r["diff_deg"]), num(r["diff_ci95_deg"])
    txt = f"Largest |difference| to {ref}: {d:+.2f}° (`{r['group']}` at the {r['point']} point)"
    if half is None:
        return txt + "; no 95 % interval (fewer than two seed pairs)."
    contains = abs(d) <= half
    return (txt + f", 95 % CI {d - half:+.2f} to {d + half:+.2f}°: the interval "
            + ("contains 0 (not distinguishable from seed noise with these seeds)." if contains else
               "does not contain 0 (a real difference)."))


RUN_COLUMNS: dict[str, str] = {
    "run_id": "run", "group": "group", "profile": "profile", "angle_height_deg": "apex angle [deg]",
    "angle_top5_deg": "top-5 angle [deg]", "angle_profile_deg": "flank angle [deg]",
    "grains_on_chassis": "grains on chassis", "simulated_time_s": "simulated [s]", "steps": "steps",
    "wall_time_s": "wall [s]", "cpu_time_s": "CPU [s]", "rolling_fix_cpu_s": "rolling pass CPU [s]",
    "peak_memory_mb": "peak memory [MB]"}
# read back from CSV as floats, printed as counts
COUNT_COLUMNS = frozenset({"grains_on_chassis", "steps"})


def run_rows(runs: pd.DataFrame, study: str) -> pd.DataFrame:
    """One row per finished run of ``study``: :data:`RUN_COLUMNS` (units in the labels) that exist."""
    sub = runs[(runs["study"] == study) & (runs["status"] == "ok")].copy()
    if "profile_effective" in sub and "profile" in sub:
        # What the physics was (a `fast` run with `mid`'s moduli is `mid`); runs made
        # before result.json recorded it show the profile asked for.
        sub["profile"] = sub["profile_effective"].where(sub["profile_effective"].notna(), sub["profile"])
    return sub[[c for c in RUN_COLUMNS if c in sub.columns]].reset_index(drop=True)
