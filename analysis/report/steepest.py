"""Section 2: the steepest-ascent path (the paper's Table 5)."""
from __future__ import annotations

from pathlib import Path

from analysis.contract import PAPER
from analysis.report.files import figures_md, run_table
from analysis.report.markdown import md_table, stage_not_run

__all__ = ["steepest_section"]


def steepest_section(s: dict, results: Path) -> list[str]:
    resp, st = s["responses"], s["analysis"]
    if resp is None or st is None:
        return [stage_not_run("steepest", results)]
    tab = run_table(resp, ["run_id", "step", *st["parameters"]])
    rel = st["relative_error_pct"]
    tab.insert(len(st["parameters"]) + 3, "relative error [%]", [rel.get(str(k)) for k in resp["step"]])
    return ["Path and responses (analogue of Table 5; the other factors at their middle level):", "",
            md_table(tab), "", f"Best step: {st['best_step']} (paper: step {PAPER['best_step']}, "
            + ", ".join(f"{k} = {v}" for k, v in PAPER["best_step_point"].items()) + ").", "",
            *figures_md(s, results)]
