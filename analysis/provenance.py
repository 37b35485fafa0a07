"""Which code made a file: the project's commit and whether the tree had uncommitted changes.

A stage's ``stage.json`` records it (``analysis.study.stages.common``); a run's
``result.json`` gets it from ``yade_scripts/repose.py`` (runs made before that lack it).
The "same run?" check (:func:`analysis.contract.same_run`) never looks at it: a new
commit does not make a finished run another run.
"""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from typing import Any

from analysis.paths import ROOT

__all__ = ["UNKNOWN", "provenance"]

UNKNOWN = "unknown"  # no git, or not a git work tree


def _git(*args: str, root: Path) -> str | None:
    """``git -C root ARGS`` stdout, or ``None`` when git is missing or fails."""
    if shutil.which("git") is None:
        return None
    try:
        cp = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    return cp.stdout if cp.returncode == 0 else None


def provenance(root: Path = ROOT) -> dict[str, Any]:
    """The commit of the project tree at ``root`` and whether it had uncommitted changes.

    Parameters
    ----------
    root
        The repository (default: this project).

    Returns
    -------
    dict
        ``commit``: ``git rev-parse HEAD`` (40 hex digits) or ``"unknown"``; ``dirty``:
        ``True`` when ``git status --porcelain`` lists anything, ``False`` when it lists
        nothing, ``"unknown"`` without git.
    """
    head = _git("rev-parse", "HEAD", root=root)
    if head is None:
        return {"commit": UNKNOWN, "dirty": UNKNOWN}
    status = _git("status", "--porcelain", root=root)
    return {"commit": head.strip(), "dirty": UNKNOWN if status is None else bool(status.strip())}
