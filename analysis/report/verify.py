"""Section 4: the calibrated parameters beside the paper's and the measured ones, and the verification."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from analysis.contract import MEASURED_OF, PAPER
from analysis.measured import load_measured, lookup
from analysis.report.files import figures_md, run_table
from analysis.report.markdown import md_table, stage_not_run

__all__ = ["calibrated_table", "verify_section"]


def calibrated_table(study: dict, factors: pd.DataFrame) -> pd.DataFrame | None:
    """Each factor: this study's value, the paper's, the measured coefficient."""
    opt = study["bbd"]["decisions"].get("optimum")
    if opt is None:
        return None
    measured = load_measured()
    rows = []
    for sym, row in factors.iterrows():
        ours = opt["value"].get(sym)
        paper = PAPER["optimum"].get(sym, PAPER["middle"].get(sym))
        q = MEASURED_OF.get(sym)
        rows.append({"factor": sym, "parameter": row["name"],
                     "this study": ours if ours is not None else float(row["centre"]),
                     "how": "calibrated" if ours is not None else "middle level",
                     "paper": paper, "paper how": "calibrated" if sym in PAPER["optimum"] else "middle level",
                     "measured": lookup(measured, *q) if q else None})
    return pd.DataFrame(rows)


def verify_section(s: dict, study: dict, factors: pd.DataFrame, results: Path) -> list[str]:
    lines = []
    cal = calibrated_table(study, factors)
    if cal is not None:
        lines += ["Calibrated parameters beside the paper's and the measured coefficients "
                  "(`doe_tables/measured.csv`: inclined plane and drop tests):", "", md_table(cal), ""]
    resp, v = s["responses"], s["analysis"]
    if resp is None or v is None:
        return lines + [stage_not_run("verify", results, "Verification: not run yet")]
    tab = run_table(resp, ["run_id", "seed"])
    tab.insert(2, "relative error [%]", v["relative_errors_pct"])
    paper_mean = float(np.mean(PAPER["verification"]))
    lines += ["Verification runs at that point (distinct seeds):", "", md_table(tab), "",
              f"Mean {v['mean']:.3f}° (sd {v['std']:.3g}°) against the measured {v['measured']:g}°; mean relative "
              f"error {v['mean_relative_error_pct']:.2f} % (s.e. {v['error_of_mean_pct']:.2f}); error of the mean "
              f"{v['relative_error_of_mean_pct']:.2f} %; one-sample t-test t = {v['t']:.3g}, {v['df']} df, "
              f"p = {v['t_test_p']:.3g} ({'' if v['significant'] else 'not '}significantly different"
              f" at α = {v['alpha']:g}). The model predicted {v['predicted']:.3f}° (prediction interval "
              f"{v['prediction_interval'][0]:.2f}–{v['prediction_interval'][1]:.2f}°).", "",
              f"Paper: {', '.join(map(str, PAPER['verification']))}°, mean {paper_mean:.2f}°, average error "
              f"{PAPER['mean_relative_error_pct']} %, not significantly different (P > 0.05).", ""]
    return lines + figures_md(s, results)
