"""The committed ``results/report.md`` is the one its committed results give.

The report includes files written by hand (``results/model_error/cause.md``,
``bench.md``) and tables from each stage's outputs; editing one of them without
``python -m analysis stage report --results results`` leaves a report that says something
else (it happened once: cause.md had 2 + 2 runs, the report still 2 + 1). Only the
line's time stamp may differ. Pure Python, no simulation.
"""
from __future__ import annotations

import difflib
import re

from analysis.paths import RESULTS
from analysis.report import build_report

STAMP = re.compile(r"on \d{4}-\d\d-\d\d \d\d:\d\d UTC")


def test_committed_report_is_regenerated() -> None:
    committed = STAMP.sub("on DATE", (RESULTS / "report.md").read_text(encoding="utf-8"))
    rebuilt = STAMP.sub("on DATE", build_report(RESULTS))
    diff = "".join(difflib.unified_diff(committed.splitlines(True), rebuilt.splitlines(True),
                                        "results/report.md", "rebuilt", n=1))
    assert not diff, "results/report.md is stale; run `python -m analysis stage report --results results`:\n" + diff[:3000]
