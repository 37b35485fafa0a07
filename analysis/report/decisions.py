"""Section "Decisions": every automatic decision of the chain, its reason and its override."""
from __future__ import annotations

import pandas as pd

from analysis.report.markdown import fmt_value, md_table
from analysis.layout import STAGES

__all__ = ["decisions_section"]


def decisions_section(study: dict) -> list[str]:
    rows = []
    for st in STAGES:
        for name, d in study[st]["decisions"].items():
            rows.append({"stage": st, "decision": name.replace("_", " "), "value": fmt_value(d["value"]),
                         "how": "automatic" if d["automatic"] else "given", "why": d["reason"],
                         "to override": f"`{d['override']}`"})
    if not rows:
        return ["No decision taken yet."]
    return ["Every choice the chain made, with its reason; each can be overridden with the flag shown "
            "(`run_all.sh --help`).", "", md_table(pd.DataFrame(rows))]
