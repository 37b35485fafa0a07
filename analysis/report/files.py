"""The study's files as the report reads them: each stage's responses, stage.json, decisions and analysis."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Sequence

import pandas as pd

from analysis.contract import RESPONSE
from analysis.layout import DECISIONS_JSON, FIGURES, RESPONSES, STAGE_ANALYSIS, STAGE_JSON, STAGES, stage_dir

__all__ = ["load_file", "load_study", "run_table", "figures_md"]


def load_file(path: Path) -> Any:
    """JSON or CSV of a stage, ``None`` if that stage has not written it."""
    if not path.is_file():
        return None
    return pd.read_csv(path) if path.suffix == ".csv" else json.loads(path.read_text(encoding="utf-8"))


def load_study(results: Path) -> dict[str, dict[str, Any]]:
    """Every stage's files: responses, stage.json, decisions and its analysis JSON."""
    out = {}
    for st in STAGES:
        d = stage_dir(results, st)
        out[st] = {"dir": d, "responses": load_file(d / RESPONSES), "stage": load_file(d / STAGE_JSON),
                   "decisions": load_file(d / DECISIONS_JSON) or {}, "analysis": load_file(d / STAGE_ANALYSIS[st]),
                   "figures": sorted((d / FIGURES).glob("*.png"))}
    return out


def run_table(resp: pd.DataFrame, columns: Sequence[str]) -> pd.DataFrame:
    """The design columns, the angle readings the runs have (apex, top five, flanks), status and wall time."""
    cols = [c for c in columns if c in resp.columns]
    angles = [c for c in (RESPONSE, "angle_top5_deg", "angle_profile_deg") if c in resp.columns]
    out = resp[cols + angles + ["status", "wall_time_s"]].copy()
    return out.rename(columns={RESPONSE: "angle Eq.1 [°]", "angle_top5_deg": "angle top-5 [°]",
                               "angle_profile_deg": "angle profile [°]", "wall_time_s": "wall time [s]"})


def figures_md(study_stage: dict, results: Path) -> list[str]:
    return [f"![{p.stem}]({p.relative_to(results).as_posix()})" for p in study_stage["figures"]]
