"""Section "Where this study differs from the paper"."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from analysis import contract
from analysis.contract import PAPER
from analysis.fidelity_studies import STUDIES, TOLERANCE_DEG, choose_profile, paired_text, run_rows
from analysis.layout import CALIBRATED_POINT, FIDELITY_CSV, FIDELITY_RUNS_CSV, PROFILE_CHECK, RESULT_JSON
from analysis.report.verify import calibrated_table

__all__ = ["run_params", "eff_symbols", "profile_bias", "calibrated_point_angle", "differences"]


def run_params(study: dict) -> dict | None:
    """The resolved parameters of the first finished screening run (profile settings)."""
    resp = study["pb"]["responses"]
    if resp is None:
        return None
    for _, row in resp.iterrows():
        path = study["pb"]["dir"] / str(row["run_id"]) / RESULT_JSON
        if path.is_file():
            return json.loads(path.read_text(encoding="utf-8"))
    return None


def eff_symbols(scr: dict) -> list[str]:
    """The screened factors that also are in the paper's Table 4."""
    return [x for x in scr["effects"] if x in PAPER["effect"]]


def profile_bias(results: Path, profile: str) -> str | None:
    """The measured bias of ``profile`` against `paper` (``profile_check/fidelity.csv``) as a sentence.

    ``None`` when ``profile`` is `paper` or the comparison has no pair for it.
    """
    path = results / PROFILE_CHECK / FIDELITY_CSV
    if profile == "paper" or not path.is_file():
        return None
    choice = choose_profile(pd.read_csv(path))
    diffs = choice["differences"].get(profile)
    if not diffs:
        return None
    parts = [f"{paired_text(d, ci)} at the design's {p} point" for p, (d, ci) in diffs.items()]
    within = all(abs(d) <= TOLERANCE_DEG for d, _ in diffs.values())
    # The interval's far end, where a mean within the rule's tolerance leaves it: the bias not ruled out.
    reach = max((d - ci if d < 0 else d + ci for d, ci in diffs.values() if np.isfinite(ci)), key=abs, default=0.0)
    if not within:
        verdict = "Angles, and the calibrated values that hit the target, carry that bias."
    elif abs(reach) > TOLERANCE_DEG:
        verdict = (f"The means are within ±1°; the intervals reach {reach:+.2f}°, a bias the angles, and the "
                   "calibrated values that hit the target, may carry.")
    else:
        verdict = "That is within ±1°, intervals included."
    return (f"**Profile bias**: the `{profile}` profile's apex angle differs from the paper's moduli by "
            + "; ".join(parts) + " (paired seeds, reduced heap, 95 % intervals, `profile_check/fidelity.md`"
            + ("" if choice["complete"] else "; not decisive yet") + "). " + verdict)


def calibrated_point_angle(results: Path) -> str | None:
    """Mean apex angle of the committed full-size runs at the paper's calibrated point, as a phrase.

    The final model's runs; until one has finished, those of the model before the quinoa-quinoa
    fix (the ``calibrated`` study's kept groups), said to be the old model's.
    """
    path = results / CALIBRATED_POINT / FIDELITY_RUNS_CSV
    if not path.is_file():
        return None
    table = pd.read_csv(path)
    kept = table["group"].isin(STUDIES["calibrated"].kept)
    runs, old = run_rows(table[~kept], "calibrated"), False
    if runs.empty:
        runs, old = run_rows(table[kept], "calibrated"), True
    if runs.empty:
        return None
    profiles = ", ".join(f"`{p}`" for p in sorted(set(runs["profile"])))
    model = ", the model before the quinoa–quinoa rolling fix" if old else ""
    return (f"at the paper's point {len(runs)} full-size YADE heaps ({profiles}{model}, `calibrated_point/`) "
            f"measured {runs['angle_height_deg'].mean():.2f}° against the paper's "
            f"{np.mean(PAPER['verification']):.2f}°")


def differences(study: dict, factors: pd.DataFrame, results: Path) -> list[str]:
    """Plain statements of where this study's results differ from the paper's and what it means."""
    out = []
    res = run_params(study)
    # The profile the physics was (result.json's profile_effective; older runs: the one asked for).
    profile = contract.DEFAULT_PROFILE if res is None else (res.get("profile_effective") or res["params"]["profile"])
    bias = profile_bias(results, profile)
    if bias is not None:
        out.append(bias)
    point = calibrated_point_angle(results)
    cal = calibrated_table(study, factors)
    if point is not None and cal is None:  # else the calibrated values' sentence carries it
        opt = PAPER["optimum"]
        out.append(f"**The paper's calibrated point in YADE**: {point} ({', '.join(opt)} = "
                   f"{', '.join(f'{v:g}' for v in opt.values())}, the others at Table 2's middle levels).")
    if res is not None:
        p = res["params"]
        if "fake" in str(res.get("yade_version", "")):
            out.append("**These results come from a FAKE per-run command (a test stand-in), not from YADE: "
                       "they say nothing about quinoa.**")
        if profile != "paper":
            out.append(f"The runs used the `{profile}` profile ({p['n_grains']} grains, "
                       f"{p['chassis_diameter'] * 1e3:g} mm chassis {p['outlet_height'] * 1e3:g} mm under the outlet, "
                       f"E = {p['young_quinoa'] / 1e6:g} MPa, time step {p['timestep_fraction']:g} T_R), not the "
                       "paper's conditions (7,000 grains, 50 mm chassis 50 mm under the outlet, E = 390 MPa): "
                       "angles and calibrated values are not comparable with the paper's in absolute terms.")
    scr = study["pb"]["analysis"]
    sig = study["pb"]["decisions"].get("significant")
    if scr is not None and sig is not None:
        ours, paper = set(sig["value"]), set(PAPER["significant"])
        if ours == paper:
            out.append(f"The screening kept the paper's factors {', '.join(sorted(ours))}.")
        else:
            eff = scr["effects"]
            out.append(f"The screening kept {', '.join(sorted(ours))}, the paper {', '.join(sorted(paper))}: "
                       + "; ".join(f"{x} ({factors.at[x, 'name']}) is {'kept' if x in ours else 'not kept'} here "
                                   f"(p = {eff[x]['p_value']:.3g}, effect {eff[x]['effect']:+.3g}°)"
                                   for x in sorted(ours ^ paper))
                       + ". Later stages therefore vary other parameters than the paper's.")
        flipped = [x for x in eff_symbols(scr) if np.sign(scr["effects"][x]["effect"]) != np.sign(PAPER["effect"][x])
                   and (x in ours or x in paper)]
        if flipped:
            out.append("Effects of opposite sign to the paper's Table 4: " + ", ".join(
                f"{x} ({scr['effects'][x]['effect']:+.3g}° here, {PAPER['effect'][x]:+.3g}° in the paper)"
                for x in flipped) + ".")
    r = study["bbd"]["analysis"]
    if r is not None and set(r["factors"]) == set(PAPER["significant"]):
        ours_t, paper_t = set(r["reduced"]["terms"]), set(PAPER["reduced_terms"])
        if ours_t != paper_t:
            out.append(f"The reduced model's terms differ from Table 8's: here {', '.join(sorted(ours_t))}; "
                       f"missing {', '.join(sorted(paper_t - ours_t)) or 'none'}, extra "
                       f"{', '.join(sorted(ours_t - paper_t)) or 'none'}.")
    if cal is not None:
        parts, below, above = [], [], []
        for _, row in cal[cal["how"] == "calibrated"].iterrows():
            paper = row["paper"]
            txt = f"{row['factor']} ({row['parameter']}) {row['this study']:.3g} vs the paper's {paper:g}"
            if row["measured"] is not None:
                txt += f" and the measured {row['measured']:g}"
                (below if row["this study"] < row["measured"] else above).append(row["factor"])
            parts.append(txt)
        out.append("Calibrated values: " + "; ".join(parts) + ".")
        if above:
            out.append(f"Unlike the paper's calibrated friction coefficients, the calibrated {', '.join(above)} "
                       "lie above the measured coefficients.")
        if below:
            out.append(f"As in the paper, the calibrated {', '.join(below)} lie below the measured coefficients: "
                       "calibrated values are effective parameters of this model (six-sphere grains, EDEM's "
                       "rolling torque applied by a pass every second step, Hertz–Mindlin without EDEM's "
                       "damping formula) that make the simulated heap match the measured angle; they are not "
                       "material properties, and they do not transfer between codes"
                       + (f" ({point})." if point is not None else "."))
    v = study["verify"]["analysis"]
    if v is not None:
        verdict = ("differs significantly from" if v["significant"] else "does not differ significantly from")
        out.append(f"Verification: mean relative error {v['mean_relative_error_pct']:.2f} % (paper "
                   f"{PAPER['mean_relative_error_pct']} %); the mean angle {verdict} the measured one "
                   f"(p = {v['t_test_p']:.3g}; the paper: not significant)."
                   + (" The repeats miss the target by more than their own scatter explains: either the "
                      "reduced model is off at this point or so few repeats underestimate the run-to-run "
                      "scatter; more repeats (stage verify --repeats) would tell which."
                      if v["significant"] else ""))
    return out or ["Nothing to compare yet."]
