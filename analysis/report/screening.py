"""Section 1: the Plackett-Burman screening (the paper's Tables 3 and 4)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from analysis.contract import PAPER
from analysis.report.files import figures_md, run_table
from analysis.report.markdown import md_table, stage_not_run

__all__ = ["pb_section"]


def pb_section(s: dict, factors: pd.DataFrame, results: Path) -> list[str]:
    resp, scr = s["responses"], s["analysis"]
    if resp is None or scr is None:
        return [stage_not_run("pb", results)]
    coded = [c for c in resp.columns if c in factors.index or c in ("J", "K", "L")]
    lines = ["Design and responses (analogue of Table 3; coded levels, −1/+1 = the factors table's low/high, "
             "J–L dummies):", "", md_table(run_table(resp, ["run_id", *coded, "seed"])), ""]
    eff = pd.DataFrame(scr["effects"]).T
    tab = pd.DataFrame({
        "factor": eff.index, "parameter": [factors.at[x, "name"] for x in eff.index],
        "effect [°]": eff["effect"].astype(float), "sum of squares": eff["sum_sq"].astype(float),
        "contribution [%]": eff["contribution_pct"].astype(float), "p": eff["p_value"].astype(float),
        "rank": eff["rank"].astype(int),
        "paper effect [°]": [PAPER["effect"].get(x) for x in eff.index],
        "paper contribution [%]": [PAPER["contribution_pct"].get(x) for x in eff.index],
    }).sort_values("rank")
    c = scr["curvature"]
    lines += [f"Effects (analogue of Table 4; error from the dummies {', '.join(scr['dummy_columns'])} and "
              f"pure error, {scr['error']['df']} df; {scr['significance_basis']}):", "", md_table(tab), "",
              f"Significant at α = {scr['alpha']:g}: {', '.join(scr['significant']) or 'none'} "
              f"(Lenth's method: {', '.join(scr['lenth']['significant']) or 'none'}; paper: "
              f"{', '.join(PAPER['significant'])}).", ""]
    if c["n_centre"]:
        lines += [f"Curvature: centre {c['centre_mean']:.3f}° vs factorial mean {c['factorial_mean']:.3f}°, "
                  f"p = {c['p_value']:.3g}.", ""]
    return lines + figures_md(s, results)
