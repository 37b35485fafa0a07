"""The package's layers, read from the imports (ast) of every module of analysis/, tests/ and benchmarks/.

Layers of ``analysis`` (a module may import its own layer and those below it, never above):

0. base: ``paths``, ``errors``, ``tables``, ``measured``, ``fileio``, ``provenance`` and
   ``contract`` (the one reader of ``yade_scripts/``);
1. ``stats``: pure statistics -- besides, no ``argparse``, no ``subprocess``, no file writing;
2. ``figures``: the plots;
3. ``study``: everything that runs simulations or writes ``results/``;
4. ``report``: reads the study's files, writes ``report.md``;
5. ``cli`` (and ``__main__``): the command line, the only module that imports ``argparse``.

Across the repository: nothing in ``analysis`` imports ``benchmarks`` or ``tests``; no
benchmark imports ``tests``; nothing but ``analysis/contract.py`` reads ``yade_scripts/``
(imports one of its modules, edits ``sys.path``, or loads a file as a module); no
``noqa: E402`` is left. The checks are run on synthetic modules too, so that they can fail.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from analysis.paths import ROOT, YADE_SCRIPTS

BASE = {"analysis", "analysis.paths", "analysis.errors", "analysis.tables", "analysis.measured", "analysis.fileio",
        "analysis.provenance", "analysis.contract"}
RANK = {"base": 0, "stats": 1, "figures": 2, "study": 3, "report": 4, "cli": 5}
YADE_MODULES = {p.stem for p in YADE_SCRIPTS.glob("*.py")}  # params, quinoa, repose, heapmeasure, ...
# Modules (relative paths) that run under Debian's python3 inside YADE, not in the venv: they
# import yade_scripts' modules by name (their launcher puts yade_scripts/ on PYTHONPATH).
YADE_SIDE = {"benchmarks/bench_settled_bed.py": "its --worker mode runs in Debian's python3 with YADE",
             "benchmarks/bench_rolling_fix.py": "runs in Debian's python3 with YADE on a loaded checkpoint",
             "benchmarks/bench_step_engines.py": "resumes a copy of a run in Debian's python3 with YADE"}
STATS_FORBIDDEN_IMPORTS = {"argparse", "subprocess"}
WRITERS = {"write_text", "write_bytes", "to_csv", "to_json", "savefig", "mkdir", "atomic_write", "write_if_changed"}


def layer(module: str) -> str | None:
    """The layer of an ``analysis`` module name, ``None`` outside the package."""
    if module in BASE:
        return "base"
    parts = module.split(".")
    if parts[0] != "analysis":
        return None
    if parts[1] in ("stats", "study", "report"):
        return parts[1]
    if parts[1] == "figures":
        return "figures"
    if parts[1] in ("cli", "__main__"):
        return "cli"
    return "base"


def module_name(path: Path) -> str:
    """``analysis/study/driver.py`` -> ``analysis.study.driver``."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(tree: ast.AST, module: str) -> list[tuple[int, str]]:
    """Every module an AST imports (absolute names; relative imports resolved against ``module``)."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(module.split(".")[:-node.level] + ([base] if base else []))
            out.append((node.lineno, base))
            # ``from analysis import study`` imports the sub-package analysis.study
            out += [(node.lineno, f"{base}.{a.name}") for a in node.names if base.startswith("analysis")]
    return out


def _is_sys_path_edit(node: ast.AST) -> bool:
    """``sys.path.insert(...)``, ``sys.path.append(...)``, ``sys.path[...] = ...``, ``sys.path = ...``."""
    def is_sys_path(n: ast.AST) -> bool:
        return isinstance(n, ast.Attribute) and n.attr == "path" and isinstance(n.value, ast.Name) and n.value.id == "sys"
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
        return node.func.attr in ("insert", "append", "extend") and is_sys_path(node.func.value)
    if isinstance(node, (ast.Assign, ast.AugAssign)):
        targets = node.targets if isinstance(node, ast.Assign) else [node.target]
        return any(is_sys_path(t) or (isinstance(t, ast.Subscript) and is_sys_path(t.value)) for t in targets)
    return False


def _loads_a_file_as_module(node: ast.AST) -> bool:
    """``spec_from_file_location``, ``SourceFileLoader``, ``runpy.run_path``."""
    if isinstance(node, ast.Call):
        f = node.func
        name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
        return name in ("spec_from_file_location", "SourceFileLoader", "run_path")
    return False


def _writes_a_file(node: ast.AST) -> bool:
    """A call that writes a file: ``.write_text``, ``.to_csv``, ``savefig``, ``open(.., 'w')``, ..."""
    if not isinstance(node, ast.Call):
        return False
    f = node.func
    name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
    if name in WRITERS:
        return True
    if name == "open":
        modes = [a for a in node.args[1:2]] + [k.value for k in node.keywords if k.arg == "mode"]
        return any(isinstance(m, ast.Constant) and isinstance(m.value, str) and set(m.value) & set("wax+")
                   for m in modes)
    return False


def violations(rel: str, source: str) -> list[str]:
    """Every layering rule the module at ``rel`` (path relative to the repository) breaks."""
    path = ROOT / rel
    module = module_name(path)
    tree = ast.parse(source, filename=rel)
    own = layer(module)
    found = []
    for line, name in imports(tree, module):
        top = name.split(".")[0]
        where = f"{rel}:{line}"
        if own is not None:
            other = layer(name)
            if other is not None and RANK[other] > RANK[own]:
                found.append(f"{where}: {own} imports {name} ({other}, a layer above)")
            if top in ("benchmarks", "tests"):
                found.append(f"{where}: the package imports {name}")
            if own == "stats" and top in STATS_FORBIDDEN_IMPORTS:
                found.append(f"{where}: stats imports {top}")
            elif own != "cli" and top == "argparse":
                found.append(f"{where}: {own} imports argparse (only analysis.cli parses options)")
        if rel.startswith("benchmarks/") and top == "tests":
            found.append(f"{where}: a benchmark imports {name}")
        if top in YADE_MODULES and rel != "analysis/contract.py" and rel not in YADE_SIDE:
            found.append(f"{where}: imports yade_scripts' {top} (only analysis.contract reads yade_scripts/)")
    for node in ast.walk(tree):
        where = f"{rel}:{getattr(node, 'lineno', '?')}"
        if _is_sys_path_edit(node):
            found.append(f"{where}: edits sys.path")
        if _loads_a_file_as_module(node) and rel != "analysis/contract.py":
            found.append(f"{where}: loads a file as a module (only analysis.contract does, for yade_scripts/)")
        if own == "stats" and _writes_a_file(node):
            found.append(f"{where}: stats writes a file")
    if "noqa: E402" in source:
        found.append(f"{rel}: a 'noqa: E402' marker (imports after code)")
    return found


def project_modules() -> list[Path]:
    return sorted(p for d in ("analysis", "tests", "benchmarks") for p in (ROOT / d).rglob("*.py")
                  if "__pycache__" not in p.parts)


def test_every_module_keeps_to_its_layer() -> None:
    this = Path(__file__).resolve()
    found = [v for p in project_modules() if p != this
             for v in violations(p.relative_to(ROOT).as_posix(), p.read_text(encoding="utf-8"))]
    assert not found, "\n".join(found)


def test_the_layers_are_all_there() -> None:
    names = {module_name(p) for p in project_modules()}
    assert {"analysis.contract", "analysis.cli", "analysis.stats", "analysis.study", "analysis.study.driver",
            "analysis.report"} <= names
    assert {layer(n) for n in names if n.startswith("analysis")} == set(RANK)


@pytest.mark.parametrize("rel, source, said", [
    ("analysis/stats/bad.py", "from analysis.study import driver\n", "stats imports analysis.study"),
    ("analysis/stats/bad.py", "from analysis import report\n", "stats imports analysis.report"),
    ("analysis/stats/bad.py", "import analysis.cli\n", "stats imports analysis.cli"),
    ("analysis/stats/bad.py", "from ..study.driver import run_design\n", "stats imports analysis.study.driver"),
    ("analysis/stats/bad.py", "import argparse\n", "stats imports argparse"),
    ("analysis/stats/bad.py", "import subprocess\n", "stats imports subprocess"),
    ("analysis/stats/bad.py", "def f(df, p):\n    df.to_csv(p)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "def f(p):\n    open(p, 'w')\n", "stats writes a file"),
    ("analysis/study/bad.py", "from analysis.report import build_report\n", "study imports analysis.report"),
    ("analysis/study/bad.py", "import argparse\n", "study imports argparse (only analysis.cli parses options)"),
    ("analysis/report/bad.py", "from argparse import Namespace\n", "report imports argparse"),
    ("analysis/report/bad.py", "from analysis import cli\n", "report imports analysis.cli"),
    ("analysis/tables.py", "from analysis.stats import rsm\n", "base imports analysis.stats"),
    ("analysis/report/bad.py", "from benchmarks import fidelity\n", "the package imports benchmarks"),
    ("analysis/study/bad.py", "import tests.fake_repose\n", "the package imports tests.fake_repose"),
    ("benchmarks/bad.py", "from tests.yaderun import MIDDLE\n", "a benchmark imports tests.yaderun"),
    ("analysis/study/bad.py", "import params\n", "imports yade_scripts' params"),
    ("tests/test_bad.py", "import heapmeasure as H\n", "imports yade_scripts' heapmeasure"),
    ("tests/test_bad.py", "import sys\nsys.path.insert(0, 'yade_scripts')\n", "edits sys.path"),
    ("benchmarks/bad.py", "import sys\nsys.path.append('x')\n", "edits sys.path"),
    ("analysis/study/bad.py", "import importlib.util\nimportlib.util.spec_from_file_location('p', 'x.py')\n",
     "loads a file as a module"),
    ("analysis/figures.py", "import numpy  # noqa: E402\n", "noqa: E402"),
])
def test_a_module_against_the_layers_is_named(rel: str, source: str, said: str) -> None:
    found = violations(rel, source)
    assert any(said in v for v in found), found


@pytest.mark.parametrize("rel, source", [
    ("analysis/study/ok.py", "from analysis.stats import rsm\nfrom analysis import contract, figures\n"),
    ("analysis/report/ok.py", "from analysis.study.stages.common import STAGES\n"),
    ("analysis/stats/ok.py", "import pandas as pd\n\ndef f(path):\n    return pd.read_csv(path)\n"),
    ("analysis/contract.py", "import importlib.util\nimportlib.util.spec_from_file_location('p', 'x.py')\n"),
    ("tests/test_ok.py", "from analysis.contract import params, yade_module\nH = yade_module('heapmeasure')\n"),
])
def test_imports_along_the_layers_pass(rel: str, source: str) -> None:
    assert violations(rel, source) == []
