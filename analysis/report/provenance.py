"""Section "Provenance": the commits the study's runs came from.

From the ``provenance`` of every run's ``result.json`` (``{"commit": ..., "dirty": ...}``,
written by ``yade_scripts/repose.py``); runs made before it was recorded count as
"not recorded". Each stage's ``stage.json`` records the commit that ran the stage.
"""
from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pandas as pd

from analysis.layout import CALIBRATE, FIDELITY, MODEL_ERROR, RESULT_JSON, SPEED, STAGES, SUPERSEDED
from analysis.report.markdown import md_table, shown_path

__all__ = ["NOT_RECORDED", "REPORTED_FOLDERS", "run_commits", "provenance_section"]

NOT_RECORDED = "not recorded"
# The folders under results/ whose runs the report shows: the chain's stages and the side studies.
REPORTED_FOLDERS: tuple[str, ...] = (*STAGES, CALIBRATE, FIDELITY, SPEED, MODEL_ERROR)


def _label(prov: object) -> str:
    """``<commit>`` or ``<commit> (uncommitted changes)``; :data:`NOT_RECORDED` without provenance."""
    if not isinstance(prov, dict) or not prov.get("commit"):
        return NOT_RECORDED
    commit = str(prov["commit"])
    return commit + (" (uncommitted changes)" if prov.get("dirty") is True else "")


def run_commits(results: Path) -> pd.DataFrame:
    """Runs per folder and commit, from every ``result.json`` under ``results``.

    Parameters
    ----------
    results
        The results folder.

    Returns
    -------
    pandas.DataFrame
        ``folder`` (the run folder's parent, relative to ``results``), ``commit`` (see
        :func:`_label`) and ``runs``, sorted by folder; only the folders of
        :data:`REPORTED_FOLDERS`, superseded runs left out.
    """
    counts: Counter[tuple[str, str]] = Counter()
    for path in sorted(Path(results).rglob(RESULT_JSON)):
        rel = path.relative_to(results)
        if rel.parts[0] not in REPORTED_FOLDERS or SUPERSEDED in rel.parts:
            continue
        try:
            prov = json.loads(path.read_text(encoding="utf-8")).get("provenance")
        except (OSError, ValueError, AttributeError):
            prov = None  # an unreadable result is the driver's business, not the report's
        counts[(str(rel.parent.parent) if len(rel.parts) > 2 else str(rel.parent), _label(prov))] += 1
    rows = [{"folder": f, "commit": c, "runs": n} for (f, c), n in sorted(counts.items())]
    return pd.DataFrame(rows, columns=["folder", "commit", "runs"])


def provenance_section(results: Path) -> list[str]:
    """The commits of the runs under ``results``, per folder, as Markdown lines."""
    table = run_commits(results)
    if table.empty:
        return [f"No run under `{shown_path(results)}` yet."]
    commits = sorted({c.split(" ")[0] for c in table["commit"] if c != NOT_RECORDED})
    unrecorded = int(table.loc[table["commit"] == NOT_RECORDED, "runs"].sum())
    lead = (f"Commits of the {int(table['runs'].sum())} runs this report shows, from each run's `result.json` "
            f"(`provenance`): {len(commits)} recorded commit(s)"
            + (f"; {unrecorded} runs were made before the commit was recorded (\"not recorded\")" if unrecorded else "")
            + ". A stage's `stage.json` names the commit that ran the stage.")
    return [lead, "", md_table(table)]
