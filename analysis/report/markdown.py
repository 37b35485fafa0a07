"""The report's Markdown toolkit: tables, number formats, "not run yet" lines, included files.

:func:`md_table`, :func:`num` and :func:`fmt` are :mod:`analysis.mdtable`'s (the study writes tables with them too).
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from analysis.mdtable import fmt, md_table, num
from analysis.paths import ROOT

__all__ = ["md_table", "fmt_value", "num", "fmt", "sig", "interval", "shown_path", "not_run", "stage_not_run", "include_markdown"]


def fmt_value(v: Any) -> str:
    if isinstance(v, dict):
        return ", ".join(f"{k} = {x:.4g}" if isinstance(x, float) else f"{k} = {x}" for k, x in v.items())
    if isinstance(v, list):
        return ", ".join(map(str, v))
    return str(v)


def sig(v: Any) -> str | None:
    """A figure to 4 significant digits, large ones in full with thousands separators (90,000, not 9e+04)."""
    x = num(v)
    if x is None:
        return None
    return f"{x:,.0f}" if abs(x) >= 1e4 else f"{x:.4g}"


def interval(pair: Any, spec: str = ".2f", unit: str = "°") -> str:
    """``[lo, hi]`` as ``lo–hi unit``; ``–`` if either end is missing."""
    if not isinstance(pair, (list, tuple)) or len(pair) != 2:
        return "–"
    lo, hi = fmt(pair[0], spec), fmt(pair[1], spec)
    return "–" if lo is None or hi is None else f"{lo} to {hi}{unit}"


def shown_path(path: Path) -> str:
    """``path`` as a command would name it: relative to the repository when inside it."""
    try:
        return Path(path).resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return str(path)


def not_run(command: str, what: str = "") -> str:
    """The line of a missing file: ``<what>not run yet: `command```.

    Parameters
    ----------
    command
        The command that writes the file.
    what
        Optional lead-in, e.g. ``"Sequential calibration: "``.

    Returns
    -------
    str
        One markdown line.
    """
    return f"{what}not run yet: `{command}`"


def stage_not_run(stage: str, results: Path, what: str = "Not run yet") -> str:
    """The line of a chain stage that has not run: the command of the whole chain and of the stage alone."""
    r = shown_path(results)
    return (f"{what}: `./run_all.sh --results {r}` runs it with the stages before it (this stage alone: "
            f"`.venv/bin/python -m analysis stage {stage} --results {r}`).")


def include_markdown(path: Path, shift: int = 2) -> list[str]:
    """A markdown file's lines as they are, its headings ``shift`` levels down (to nest under a section).

    Parameters
    ----------
    path
        The file (UTF-8).
    shift
        Levels added to each heading (at most level 6); lines in code fences are left alone.

    Returns
    -------
    list of str
        The lines, trailing blank lines dropped.
    """
    out: list[str] = []
    fence = False
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.lstrip().startswith(("```", "~~~")):
            fence = not fence
        elif not fence and re.match(r"#{1,6} ", line):
            hashes = len(line) - len(line.lstrip("#"))
            line = "#" * min(6, hashes + shift) + line[hashes:]
        out.append(line)
    while out and not out[-1].strip():
        out.pop()
    return out
