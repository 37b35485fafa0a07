"""Section "Run costs": simulated and wall time of each stage's runs."""
from __future__ import annotations

import pandas as pd

from analysis.report.markdown import md_table
from analysis.layout import STAGES

__all__ = ["costs_section"]


def costs_section(study: dict) -> list[str]:
    rows = []
    for st in STAGES:
        resp = study[st]["responses"]
        if resp is None:
            continue
        w = pd.to_numeric(resp["wall_time_s"], errors="coerce")
        rows.append({"stage": st, "profile": (study[st]["stage"] or {}).get("profile"), "runs": len(resp),
                     "ok": int((resp["status"] == "ok").sum()), "failed": int((resp["status"] == "failed").sum()),
                     "total [h]": w.sum() / 3600, "mean per run [s]": w.mean(), "max [s]": w.max()})
    if not rows:
        return ["No runs yet."]
    df = pd.DataFrame(rows)
    total = df["total [h]"].sum()
    return ["Wall time of each run as measured by the run itself (`wall_time_s`; per run in the tables above):",
            "", md_table(df), "", f"Total: {int(df['runs'].sum())} runs, {total:.3g} h of single-core wall time."]
