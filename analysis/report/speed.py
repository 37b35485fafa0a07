"""Section "Speed": the fidelity studies of the fast profile and its figures against the paper profile's."""
from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from analysis import contract
from analysis.fidelity_studies import choose_profile, comparison_lines, decision_text
from analysis.layout import FIDELITY, FIDELITY_CSV, PROFILE_CHECK, PROFILES_JSON, SPEED
from analysis.report.markdown import fmt, interval, md_table, not_run, num, shown_path, sig
from analysis.report.settling import settling_section

__all__ = ["PROFILE_FIGURES", "PROFILE_RATIOS", "fidelity_section", "profiles_section",
           "study_profile_section", "speed_section"]


# bench_profiles.py's figures: label of each (its FIGURES, in its order); others are shown by key.
PROFILE_FIGURES: dict[str, str] = {
    "wall_time_s": "wall time [s]", "steps_per_s": "steps per second", "simulated_time_s": "simulated time [s]",
    "grains_generated": "grains fed", "grains_on_chassis": "grains on the chassis",
    "peak_memory_mb": "peak memory [MB]", "angle_height_deg": "angle Eq. 1 [°]",
}


# ratio_paper_over_fast key -> figure it is the ratio of
PROFILE_RATIOS: dict[str, str] = {"wall_time": "wall_time_s", "steps_per_s": "steps_per_s"}


def fidelity_section(results: Path) -> list[str]:
    """Tables of ``<results>/fidelity/fidelity.csv``: per study, point and group, and its largest difference.

    Parameters
    ----------
    results
        The results folder.

    Returns
    -------
    list of str
        Markdown lines; a "not run yet" line when the file is missing.
    """
    path = results / FIDELITY / FIDELITY_CSV
    if not path.is_file():
        return [not_run(f".venv/bin/python benchmarks/fidelity.py --out {shown_path(results / 'fidelity')}",
                        "Fidelity of the `fast` profile: ")]
    table = pd.read_csv(path)
    if table.empty:
        return ["Fidelity of the `fast` profile: `fidelity/fidelity.csv` holds no finished run."]
    lines = ["Fidelity of the `fast` profile (`fidelity/fidelity.csv`, `benchmarks/fidelity.py`): each study sets "
             "one saving of the `fast` profile back towards the paper's setting and runs the same points with the "
             "same seeds. Angle: Eq. (1) [°], mean and sd over the seeds; difference: the group minus the study's "
             "reference group, paired by seed, with the half width of its 95 % confidence interval.", ""]
    for study, sub in table.groupby("study", sort=False):
        lines += [*comparison_lines(str(study), sub, "###"), ""]
    return lines[:-1]


def study_profile_section(results: Path) -> list[str]:
    """Which profile the study runs: ``<results>/profile_check/fidelity.csv`` and the rule's verdict.

    Parameters
    ----------
    results
        The results folder.

    Returns
    -------
    list of str
        Markdown lines: the paired differences to `paper` per profile and point, the verdict
        of :func:`analysis.fidelity_studies.choose_profile`, and ``DEFAULT_PROFILE`` beside it;
        a "not run yet" line when the file is missing.
    """
    path = results / PROFILE_CHECK / FIDELITY_CSV
    command = (".venv/bin/python benchmarks/fidelity.py --study profile --out "
               f"{shown_path(results / 'profile_check')} --workers 2")
    if not path.is_file():
        return [not_run(command, "Study profile (`fast` and `mid` against `paper`, by the profile rule of "
                                 'docs/model.md "Profiles"): ')]
    table = pd.read_csv(path)
    table = table[table["study"] == "profile"]
    rows = pd.DataFrame({
        "point": table["point"], "group": table["group"], "runs": table["n"].astype(int),
        "pairs": [fmt(v, ".0f") for v in table.get("pairs", pd.Series(float("nan"), index=table.index))],
        "apex angle mean [°]": [fmt(v, ".2f") for v in table["angle_mean_deg"]],
        "sd [°]": [fmt(v, ".2f") for v in table["angle_sd_deg"]],
        "difference to `paper` [°]": [fmt(v, "+.2f") for v in table["diff_deg"]],
        "95 % CI ± [°]": [fmt(v, ".2f") for v in table["diff_ci95_deg"]],
        "wall median [s]": [fmt(v, ".0f") for v in table["wall_median_s"]]})
    for key, label in (("diff_top5", "top-5"), ("diff_profile", "flank")):  # the other two readings
        if f"{key}_deg" in table:
            rows[f"{label} difference [°]"] = [
                "–" if num(d) is None else f"{d:+.2f}" + ("" if num(h) is None else f" ± {h:.2f}")
                for d, h in zip(table[f"{key}_deg"], table[f"{key}_ci95_deg"])]
    choice = choose_profile(table)
    default = contract.DEFAULT_PROFILE
    if choice["complete"]:
        agree = (f"`DEFAULT_PROFILE` is `{default}`" + (", as the rule says." if default == choice["profile"]
                 else f": **not** the rule's `{choice['profile']}`."))
    else:
        agree = f"`DEFAULT_PROFILE` stays `{default}` until the comparison is decisive."
    return [f"Study profile (`profile_check/fidelity.csv`, `{command}`): the same seeds in every profile at the "
            "design's low and high points, reduced heap; apex angle (Eq. 1), and the paired differences "
            "of the other two readings with their 95 % half widths.", "", md_table(rows), "",
            decision_text(table) + " " + agree]


def profiles_section(results: Path) -> list[str]:
    """The fast profile's figures against the paper profile's, from ``<results>/speed/profiles.json``.

    Parameters
    ----------
    results
        The results folder.

    Returns
    -------
    list of str
        Markdown lines: the table (median of the fast runs with their range, the paper
        figure, the ratio paper/fast) and whether the paper's wall time is a projection;
        a "not run yet" line when the file is missing.
    """
    path = results / SPEED / PROFILES_JSON
    if not path.is_file():
        r = shown_path(results)
        return [not_run(f".venv/bin/python benchmarks/bench_profiles.py --fast {r}/fidelity/paper_point/fast "
                        f"--paper {r}/paper_full/run --json > {r}/speed/profiles.json",
                        "Cost per run, `fast` against `paper` profile: ")]
    p = json.loads(path.read_text(encoding="utf-8"))
    fast, paper = p.get("fast", {}), p.get("paper", {})
    ratios = {PROFILE_RATIOS.get(k, k): v for k, v in p.get("ratio_paper_over_fast", {}).items()}
    keys = [k for k in PROFILE_FIGURES if k in fast] + [
        k for k in fast if k not in PROFILE_FIGURES and k != "n" and not k.endswith("_range")]
    rows = []
    for k in keys:
        rng = fast.get(k + "_range")
        pv = sig(paper.get(k))
        if pv is not None and k == "wall_time_s" and paper.get("projected"):
            pv += " (projected)"
        rows.append({"figure": PROFILE_FIGURES.get(k, k), "fast (median)": sig(fast.get(k)),
                     "fast range": None if not isinstance(rng, list) or len(rng) != 2 else
                     f"{sig(rng[0])}–{sig(rng[1])}",
                     "paper": pv, "paper / fast": fmt(ratios.get(k), ".3g")})
    point = ", ".join(f"{k} = {v:g}" for k, v in p.get("point", {}).items())
    lines = [f"Cost per run, `fast` against `paper` profile (`speed/profiles.json`, "
             f"`benchmarks/bench_profiles.py`), at {point or 'one parameter point'}: {fast.get('n', '?')} fast "
             f"run(s), medians; the paper profile's "
             + ("run not finished (see below)." if paper.get("projected")
                else f"{paper.get('n', '?')} finished run(s)."),
             "", md_table(pd.DataFrame(rows)), ""]
    wall = num(ratios.get("wall_time_s"))
    if wall is not None:
        txt = f"A paper-profile run costs {wall:.3g} times the wall time of a fast one"
        wp, wf = num(paper.get("wall_time_s")), num(fast.get("wall_time_s"))
        if wp is not None and wf is not None:
            txt += f" ({sig(wp)} s = {wp / 3600:.3g} h against {sig(wf)} s)"
        lines.append(txt + ".")
    if paper.get("projected"):
        txt = "The paper profile's wall time is a **projection**, not a measurement: its run"
        done, wdone = num(paper.get("simulated_time_done_s")), num(paper.get("wall_time_done_s"))
        if done is not None and wdone is not None:
            txt += f" had simulated {done:.3g} s in {sig(wdone)} s ({wdone / 3600:.3g} h) of wall time"
        ratio, span = num(paper.get("cost_ratio_over_span")), paper.get("span_s")
        if ratio is not None:
            txt += (f"; over {interval(span, '.2f', ' s')} of simulated time it cost {ratio:.3g} times the fast "
                    "runs, and that ratio is applied to what the fast runs needed from there to rest")
        rng = paper.get("wall_time_range_s")
        if isinstance(rng, list) and len(rng) == 2 and num(rng[0]) is not None and num(rng[1]) is not None:
            txt += (f" (range over the fast runs {sig(rng[0])}–{sig(rng[1])} s, "
                    f"{rng[0] / 3600:.3g}–{rng[1] / 3600:.3g} h)")
        lines.append(txt + ".")
    return lines


def speed_section(results: Path) -> list[str]:
    """Section "Speed": the study's profile, settling, the fidelity tables and the cost per run.

    See :func:`study_profile_section`, :func:`analysis.report.settling.settling_section`,
    :func:`fidelity_section` and :func:`profiles_section`.

    Parameters
    ----------
    results
        The results folder.

    Returns
    -------
    list of str
        Markdown lines.
    """
    return [*study_profile_section(results), "", *settling_section(results), "", *fidelity_section(results), "",
            *profiles_section(results)]
