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

__all__ = ["UNKNOWN", "CODE_PATHS", "provenance", "changed_files"]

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
