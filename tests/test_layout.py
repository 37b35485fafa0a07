"""The results layout (analysis/layout.py): each name defined once in the package, and equal to the YADE side's.

``yade_scripts/repose.py`` runs in Debian's python3 and cannot import ``analysis``: it spells
the run folder's names again. Read with ``ast`` (no import, no YADE), its spellings must be
the layout's.
"""
from __future__ import annotations

import ast
from pathlib import Path

from analysis import layout
from analysis.paths import REPOSE_SCRIPT, ROOT


def _constants(path: Path) -> dict[str, str]:
    """The module-level ``NAME = "string"`` assignments of a file."""
    out = {}
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            out.update({t.id: node.value.value for t in node.targets if isinstance(t, ast.Name)})
    return out


def _strings(path: Path) -> set[str]:
    return {n.value for n in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
            if isinstance(n, ast.Constant) and isinstance(n.value, str)}


def test_repose_spells_the_checkpoint_and_the_compact_state_as_the_layout() -> None:
    names = _constants(REPOSE_SCRIPT)
    assert names["CHECKPOINT"] == layout.CHECKPOINT
    assert names["STATE"] == layout.COMPACT_STATE


def test_repose_writes_the_run_files_the_layout_names() -> None:
    """Every file of a finished run but the driver's own (input.json, driver.log) is written by repose.py."""
    written = set(layout.RUN_FILES) - {layout.INPUT_JSON, layout.DRIVER_LOG}
    assert written <= _strings(REPOSE_SCRIPT), written - _strings(REPOSE_SCRIPT)


def test_each_layout_name_is_defined_once_in_the_package() -> None:
    """No module of analysis/ (nor tools/, tests/) assigns a layout name a string of its own."""
    names = {k: v for k, v in vars(layout).items() if k.isupper() and isinstance(v, str)}
    found = []
    for path in sorted(p for d in ("analysis", "tools", "tests") for p in (ROOT / d).rglob("*.py")):
        if path == ROOT / "analysis" / "layout.py":
            continue
        for name, value in _constants(path).items():
            if name in names or value in names.values() and name.isupper():
                found.append(f"{path.relative_to(ROOT)}: {name} = {value!r}")
    assert not found, "\n".join(found)


def test_the_stages_each_have_an_analysis_file() -> None:
    assert set(layout.STAGE_ANALYSIS) == set(layout.STAGES)


def test_the_report_imports_nothing_of_the_study() -> None:
    """The report reads the study's files (named by analysis.layout), never the study's modules."""
    found = []
    for path in sorted((ROOT / "analysis" / "report").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] + [f"{node.module}.{a.name}" for a in node.names]
                     if isinstance(node, ast.ImportFrom) and node.level == 0 else [])
            found += [f"{path.relative_to(ROOT)}:{node.lineno}: {n}" for n in names
                      if n == "analysis.study" or n.startswith("analysis.study.")]
    assert not found, "\n".join(found)
