"""Markdown tables and number formats, shared by the report and the study's own Markdown files."""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["md_table", "num", "fmt"]


def md_table(df: pd.DataFrame, digits: int = 4) -> str:
    """A GitHub markdown table; numbers to ``digits`` significant digits, missing values as –."""
    def cell(v: Any) -> str:
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return "–"
        if isinstance(v, (float, np.floating)):
            return f"{v:.{digits}g}"
        return str(v).replace("|", "\\|")

    head = "| " + " | ".join(map(str, df.columns)) + " |"
    rule = "|" + "|".join("---" for _ in df.columns) + "|"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, rule, *body])


def num(v: Any) -> float | None:
    """``v`` as a finite float, ``None`` if it is missing, NaN or not a number."""
    if isinstance(v, bool) or v is None:
        return None
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def fmt(v: Any, spec: str) -> str | None:
    """``v`` formatted with ``spec`` (e.g. ``".2f"``), ``None`` (shown as –) if it is not a finite number."""
    x = num(v)
    return None if x is None else format(x, spec)
