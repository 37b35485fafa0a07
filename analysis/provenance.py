"""Which code made a file: the project's commit and whether its code had uncommitted changes.

A stage's ``stage.json`` records it (``analysis.study.stages.common``); a run's
``result.json`` gets it from ``yade_scripts/repose.py`` (runs made before that lack it).
Both use one definition, ``provenance`` of ``yade_scripts/runfiles.py`` (loaded through
:mod:`analysis.contract`): ``dirty`` looks at the code (``runfiles.CODE_PATHS``), not at
results the driver appends to. The "same run?" check (:func:`analysis.contract.same_run`)
never looks at it: a new commit does not make a finished run another run.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from analysis.contract import yade_module
from analysis.paths import ROOT

__all__ = ["UNKNOWN", "CODE_PATHS", "provenance", "changed_files", "segment_starts"]

_RUNFILES = yade_module("runfiles")
UNKNOWN: str = _RUNFILES.UNKNOWN  # no git, or not a git work tree
CODE_PATHS: tuple[str, ...] = _RUNFILES.CODE_PATHS


def provenance(root: Path = ROOT) -> dict[str, Any]:
    """The commit of the project tree at ``root`` and whether its code had uncommitted changes.

    Parameters
    ----------
    root
        The repository (default: this project).

    Returns
    -------
    dict
        ``commit``: ``git rev-parse HEAD`` (40 hex digits) or ``"unknown"``; ``dirty``:
        ``True`` when a file under :data:`CODE_PATHS` differs from the commit or is new
        and not ignored, ``False`` otherwise, ``"unknown"`` without git.
    """
    return _RUNFILES.provenance(Path(root))


def changed_files(a: str, b: str, *paths: str, root: Path = ROOT) -> list[str] | None:
    """Files under ``paths`` (relative to ``root``) that differ between commits ``a`` and ``b``.

    Returns
    -------
    list of str or None
        Their paths (empty: no change); ``None`` without git or when a commit is unknown.
    """
    return _RUNFILES.changed_files(Path(root), a, b, *paths)


# How repose.py's log opens a segment (its messages, after the "[HH:MM:SS] " stamp); a failed or
# refused resume logs otherwise and runs no segment.
_STARTS: tuple[tuple[str, str], ...] = (("new run:", "new"), ("resumed from the compact state ", "compact state"),
                                        ("resumed from ", "checkpoint"))


def segment_starts(log: str) -> list[str]:
    """How each segment of a run's latest attempt began, read from its ``yade.log`` text.

    Returns
    -------
    list of str
        One entry per segment since the last ``new run`` line, in order: ``"new"`` (from t = 0),
        ``"checkpoint"`` (YADE's own) or ``"compact state"`` (``state.npz``, the file git holds);
        empty when the log has no ``new run`` line.
    """
    starts: list[str] = []
    for line in log.splitlines():
        message = line.split("] ", 1)[-1]
        kind = next((k for prefix, k in _STARTS if message.startswith(prefix)), None)
        if kind == "new":
            starts = [kind]
        elif kind is not None and starts:
            starts.append(kind)
    return starts
