"""The project's layers, read from the imports and calls (ast) of every ``.py`` file of the repository.

Layers of ``analysis`` (a module may import its own layer and those below it, never above):

0. base: ``paths``, ``errors``, ``tables``, ``measured``, ``fileio``, ``provenance`` and
   ``contract`` (the one reader of ``yade_scripts/``); of these only ``fileio`` writes files;
1. ``stats``: pure statistics -- besides, no ``argparse``, no ``subprocess``, no file writing;
2. ``figures``: the plots;
3. ``study``: everything that runs simulations or writes ``results/``;
4. ``report``: reads the study's files, writes ``report.md``;
5. ``cli`` (and ``__main__``): the command line, the only module that imports ``argparse``.

Across the repository: nothing in ``analysis`` imports ``benchmarks`` or ``tests``; no
benchmark or tool imports ``tests``; nothing outside ``yade_scripts/`` imports ``yade`` (only
Debian's python3 has it); nothing but ``analysis/contract.py`` reads ``yade_scripts/``
(imports one of its modules, edits ``sys.path``, or loads a file as a module); no
``noqa: E402`` is left.

``yade_scripts/`` runs under Debian's python3, so its rules differ: it imports only the
standard library, numpy, yade and its own modules (never ``analysis``, ``benchmarks`` or
``tests``); it may put its own folder or Debian's yade library on ``sys.path`` (the ``yade``
executable runs a script without its folder there), and so keeps the ``noqa: E402`` of the
imports after that edit.

An import is an ``import`` statement (a relative one resolved against the module's package),
or ``importlib.import_module`` / ``__import__`` of a literal name; a computed name is refused,
since the guard could not read it. A file write is ``open`` (also ``Path.open``, ``os.open``,
``gzip.open``, ...) with a write mode, ``write_text``, ``mkdir``, ``unlink``, ``shutil``'s copies,
moves and removals, ``os.replace`` and its kin, ``Path.rename``/``Path.replace`` (a method of
that name given one non-literal target and nothing else: ``str.replace`` takes two,
``Series.rename("name")`` a literal), ``zipfile.ZipFile``
with a write mode, numpy's ``save``/``savez``/``savetxt``/``tofile``,
pandas' ``to_csv`` and kin given a path, ``savefig`` and the project's atomic writers.

The data folders (``results/``, ``doe_tables/``) hold no ``.py`` or ``.sh`` file: a results
folder keeps what a run made and, as text in its Markdown, the command that made it.

The checks are run on synthetic modules and folders too, so that they can fail.
"""
from __future__ import annotations

import ast
import io
import sys
import tokenize
from pathlib import Path

import pytest

from analysis.paths import DOE_TABLES, RESULTS, ROOT, YADE_SCRIPTS

BASE = {"analysis", "analysis.paths", "analysis.errors", "analysis.tables", "analysis.measured", "analysis.fileio",
        "analysis.provenance", "analysis.contract"}
RANK = {"base": 0, "stats": 1, "figures": 2, "study": 3, "report": 4, "cli": 5}
YADE_MODULES = {p.stem for p in YADE_SCRIPTS.glob("*.py")}  # params, quinoa, repose, heapmeasure, ...
# What Debian's python3 gives the YADE side besides its own modules.
YADE_SIDE_IMPORTS = set(sys.stdlib_module_names) | {"__main__", "numpy", "yade"}
# sys.path entries a YADE-side script may add: its own folder, Debian's yade library.
YADE_SIDE_PATH = ("str(Path(__file__).resolve().parent)",)
YADE_SIDE_PATH_PREFIX = "/usr/lib/"
STATS_FORBIDDEN_IMPORTS = {"argparse", "subprocess"}
BASE_WRITERS = {"analysis.fileio"}  # the one atomic write; the layers above write through it or themselves

# Methods (on any object) and functions that write, move or remove a file.
WRITERS = {"write_text", "write_bytes", "touch", "mkdir", "unlink", "rmdir", "symlink_to", "hardlink_to", "savefig",
           "imsave", "savez", "savez_compressed", "savetxt", "tofile", "atomic_write", "atomic_write_text",
           "atomic_write_json", "write_if_changed"}
# Functions of a module that write (through the module's name or a name imported from it).
MODULE_WRITERS = {"numpy.save", "numpy.savez", "numpy.savez_compressed", "numpy.savetxt",
                  *(f"shutil.{f}" for f in ("copy", "copy2", "copyfile", "copytree", "copymode", "copystat", "move",
                                             "rmtree", "make_archive")),
                  *(f"os.{f}" for f in ("replace", "rename", "renames", "remove", "unlink", "makedirs", "mkdir",
                                         "rmdir", "removedirs", "symlink", "link", "truncate"))}
# pandas' writers: they return a string when given no path or buffer.
PANDAS_WRITERS = {"to_csv", "to_json", "to_excel", "to_parquet", "to_pickle", "to_hdf", "to_feather", "to_stata",
                  "to_markdown", "to_latex", "to_html", "to_string", "to_xml"}
PANDAS_PATH_ARGS = {"path_or_buf", "path", "buf", "excel_writer"}
# ``open`` functions whose mode is their second argument (``Path.open``'s is its first).
MODULE_OPENS = {"open", "io.open", "codecs.open", "gzip.open", "bz2.open", "lzma.open", "tarfile.open"}
# Methods that move a file when given one target alone (``Path.rename(t)``, ``Path.replace(t)``);
# ``str.replace(a, b)``, pandas' ``rename(columns=...)`` and ``rename("name")`` are left alone.
PATH_MOVERS = {"rename", "replace"}
# Archives opened by their class, the mode their second argument.
ARCHIVE_OPENS = {"zipfile.ZipFile", "zipfile.PyZipFile"}
OS_WRITE_FLAGS = {"O_WRONLY", "O_RDWR", "O_CREAT", "O_APPEND", "O_TRUNC"}
# Data folders: no code in them.
DATA_FOLDERS = (RESULTS, DOE_TABLES)
CODE_SUFFIXES = {".py", ".sh"}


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
    """``analysis/study/driver.py`` -> ``analysis.study.driver``; ``analysis/stats/__init__.py`` -> ``analysis.stats``."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def package_of(rel: str) -> str:
    """The package a module's relative imports start from: the module itself for an ``__init__.py``."""
    module = module_name(ROOT / rel)
    return module if rel.endswith("__init__.py") else module.rpartition(".")[0]


def absolute(name: str, level: int, package: str) -> str | None:
    """``from {'.' * level}{name} import ...`` inside ``package`` as an absolute name; ``None`` beyond the top."""
    if not level:
        return name
    parts = package.split(".") if package else []
    keep = len(parts) - (level - 1)  # one dot is the package itself, each further dot its parent
    if keep < 1:
        return None
    return ".".join(parts[:keep] + ([name] if name else []))


def _call_name(node: ast.Call) -> str:
    """The called function's last name: ``a.b.f(...)`` and ``f(...)`` -> ``f``."""
    f = node.func
    return f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""


def _literal(node: ast.AST | None) -> str | None:
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


def _arg(node: ast.Call, index: int, keyword: str) -> ast.AST | None:
    """A call's argument by position or keyword, ``None`` if not given."""
    if len(node.args) > index:
        return node.args[index]
    return next((k.value for k in node.keywords if k.arg == keyword), None)


def _dynamic_import(node: ast.Call, package: str) -> str | None:
    """The absolute name ``import_module(...)`` or ``__import__(...)`` imports; ``None`` if not a literal."""
    name = _literal(_arg(node, 0, "name"))
    if name is None:
        return None
    if _call_name(node) == "import_module":
        level = len(name) - len(name.lstrip("."))
        base = _literal(_arg(node, 1, "package"))
        return absolute(name[level:], level, package if base is None else base)
    level = _arg(node, 4, "level")
    return absolute(name, level.value if isinstance(level, ast.Constant) else 0, package)


def imports(tree: ast.AST, package: str) -> list[tuple[int, str | None]]:
    """Every module an AST imports, as absolute names (``None``: a name the guard cannot read).

    Relative imports are resolved against ``package`` (:func:`package_of`); ``from a import b``
    imports ``a`` and, if ``b`` is a sub-module, ``a.b``; ``importlib.import_module`` and
    ``__import__`` count with a literal name, a computed one gives ``None``.
    """
    out: list[tuple[int, str | None]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = absolute(node.module or "", node.level, package)
            out.append((node.lineno, base))
            if base is not None:
                # ``from analysis import study`` imports the sub-package analysis.study
                out += [(node.lineno, f"{base}.{a.name}") for a in node.names if a.name != "*"]
        elif isinstance(node, ast.Call) and _call_name(node) in ("import_module", "__import__"):
            out.append((node.lineno, _dynamic_import(node, package)))
    return out


def _is_sys_path(n: ast.AST) -> bool:
    return isinstance(n, ast.Attribute) and n.attr == "path" and isinstance(n.value, ast.Name) and n.value.id == "sys"


def _sys_path_edit(node: ast.AST) -> ast.AST | bool | None:
    """The entry a ``sys.path.insert/append/extend(...)`` adds; ``True`` for ``sys.path[...] = ``/``sys.path = ``."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
        if node.func.attr in ("insert", "append", "extend") and _is_sys_path(node.func.value) and node.args:
            return node.args[-1]
    if isinstance(node, (ast.Assign, ast.AugAssign)):
        targets = node.targets if isinstance(node, ast.Assign) else [node.target]
        if any(_is_sys_path(t) or (isinstance(t, ast.Subscript) and _is_sys_path(t.value)) for t in targets):
            return True
    return None


def _yade_side_path(entry: ast.AST | bool) -> bool:
    """An entry a YADE-side script may put on ``sys.path``: its own folder or Debian's yade library."""
    if entry is True:
        return False
    value = _literal(entry)
    return ast.unparse(entry) in YADE_SIDE_PATH or (value is not None and value.startswith(YADE_SIDE_PATH_PREFIX))


def _loads_a_file_as_module(node: ast.AST) -> bool:
    """``spec_from_file_location``, ``SourceFileLoader``, ``runpy.run_path``."""
    return isinstance(node, ast.Call) and _call_name(node) in ("spec_from_file_location", "SourceFileLoader",
                                                               "run_path")


def module_aliases(tree: ast.AST) -> dict[str, str]:
    """Local names of modules and of module functions: ``np`` -> ``numpy``, ``copy`` -> ``shutil.copy``."""
    out: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                out[a.asname or a.name.split(".")[0]] = a.name if a.asname else a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            for a in node.names:
                out[a.asname or a.name] = f"{node.module}.{a.name}"
    return out


def _qualified(node: ast.Call, aliases: dict[str, str]) -> str:
    """``np.save(...)`` -> ``numpy.save``, ``copy(...)`` (from shutil) -> ``shutil.copy``; else ``""``."""
    f = node.func
    if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and f.value.id in aliases:
        return f"{aliases[f.value.id]}.{f.attr}"
    if isinstance(f, ast.Name):
        return aliases.get(f.id, "builtins.open" if f.id == "open" else "")
    return ""


def _write_mode(node: ast.AST | None) -> bool:
    mode = _literal(node)
    return mode is not None and bool(set(mode) & set("wax+"))


def _writes_a_file(node: ast.AST, aliases: dict[str, str]) -> bool:
    """A call that writes, moves or removes a file (see the module docstring)."""
    if not isinstance(node, ast.Call):
        return False
    name, qualified = _call_name(node), _qualified(node, aliases)
    if name in WRITERS or qualified in MODULE_WRITERS:
        return True
    if name in PANDAS_WRITERS:
        return bool(node.args) or any(k.arg in PANDAS_PATH_ARGS for k in node.keywords)
    if name in PATH_MOVERS and isinstance(node.func, ast.Attribute) and len(node.args) == 1 and not node.keywords:
        return _literal(node.args[0]) is None  # a target path, not pandas' ``Series.rename("name")``
    if qualified in ARCHIVE_OPENS:
        return _write_mode(_arg(node, 1, "mode"))
    if qualified == "os.open":
        flags = _arg(node, 1, "flags")
        return flags is not None and any(isinstance(n, ast.Attribute) and n.attr in OS_WRITE_FLAGS
                                         for n in ast.walk(flags))
    if name == "open":
        if qualified == "builtins.open" or qualified in MODULE_OPENS:
            return _write_mode(_arg(node, 1, "mode"))
        return _write_mode(_arg(node, 0, "mode"))  # Path.open(mode)
    return False


def noqa_e402_lines(source: str) -> list[int]:
    """Lines whose comment says ``noqa: E402`` (comments only: a string that quotes one does not count)."""
    tokens = tokenize.generate_tokens(io.StringIO(source).readline)
    return [t.start[0] for t in tokens if t.type == tokenize.COMMENT and "noqa: E402" in t.string]


def violations(rel: str, source: str) -> list[str]:
    """Every layering rule the module at ``rel`` (path relative to the repository) breaks."""
    module = module_name(ROOT / rel)
    tree = ast.parse(source, filename=rel)
    own = layer(module)
    yade_side = rel.startswith("yade_scripts/")
    found = []
    for line, name in imports(tree, package_of(rel)):
        where = f"{rel}:{line}"
        if name is None:
            found.append(f"{where}: an import the guard cannot read (relative beyond the top package, or a computed "
                         "name given to import_module or __import__)")
            continue
        top = name.split(".")[0]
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
        if rel.startswith(("benchmarks/", "tools/")) and top == "tests":
            found.append(f"{where}: a benchmark or tool imports {name}")
        if yade_side:
            if top not in YADE_SIDE_IMPORTS | YADE_MODULES:
                found.append(f"{where}: yade_scripts imports {name} (Debian's python3: the standard library, numpy, "
                             "yade and yade_scripts/ only)")
        else:
            if top in YADE_MODULES and rel != "analysis/contract.py":
                found.append(f"{where}: imports yade_scripts' {top} (only analysis.contract reads yade_scripts/)")
            if top == "yade":
                found.append(f"{where}: imports {name} outside yade_scripts/ (only Debian's python3 has yade)")
    aliases = module_aliases(tree)
    for node in ast.walk(tree):
        where = f"{rel}:{getattr(node, 'lineno', '?')}"
        entry = _sys_path_edit(node)
        if entry is not None and not (yade_side and _yade_side_path(entry)):
            found.append(f"{where}: edits sys.path" + (" (yade_scripts: its own folder or Debian's yade only)"
                                                      if yade_side else ""))
        if _loads_a_file_as_module(node) and rel != "analysis/contract.py":
            found.append(f"{where}: loads a file as a module (only analysis.contract does, for yade_scripts/)")
        if own == "stats" and _writes_a_file(node, aliases):
            found.append(f"{where}: stats writes a file")
        if own == "base" and module not in BASE_WRITERS and _writes_a_file(node, aliases):
            found.append(f"{where}: base writes a file (only analysis.fileio does)")
    if not yade_side:
        found += [f"{rel}:{line}: a 'noqa: E402' marker (imports after code)" for line in noqa_e402_lines(source)]
    return found


def project_modules(root: Path = ROOT) -> list[Path]:
    """Every ``.py`` file of the repository but those of virtual environments, caches and build metadata."""
    def skipped(part: str) -> bool:
        return part.startswith(".") or part == "__pycache__" or part.endswith(".egg-info")
    return sorted(p for p in root.rglob("*.py") if not any(skipped(d) for d in p.relative_to(root).parts[:-1]))


def code_in_data_folders(folders: tuple[Path, ...] = DATA_FOLDERS) -> list[Path]:
    """Scripts (``.py``, ``.sh``) under the data folders: the code belongs in benchmarks/ or tools/."""
    return sorted(p for d in folders for p in d.rglob("*") if p.suffix in CODE_SUFFIXES and p.is_file())


def test_every_module_keeps_to_its_layer() -> None:
    found = [v for p in project_modules()
             for v in violations(p.relative_to(ROOT).as_posix(), p.read_text(encoding="utf-8"))]
    assert not found, "\n".join(found)


def test_the_layers_are_all_there() -> None:
    paths = project_modules()
    names = {module_name(p) for p in paths}
    assert {"analysis.contract", "analysis.cli", "analysis.stats", "analysis.study", "analysis.study.driver",
            "analysis.report"} <= names
    assert {layer(n) for n in names if n.startswith("analysis")} == set(RANK)
    # the scan covers every folder that holds code, the YADE side included
    assert {p.relative_to(ROOT).parts[0] for p in paths} >= {"analysis", "benchmarks", "tests", "tools",
                                                               "yade_scripts"}


def test_the_scan_skips_environments_and_caches(tmp_path: Path) -> None:
    for rel in ("a/m.py", ".venv/lib/x.py", "a/__pycache__/m.py", "b.egg-info/y.py", "top.py"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("")
    assert [p.relative_to(tmp_path).as_posix() for p in project_modules(tmp_path)] == ["a/m.py", "top.py"]


def test_data_folders_hold_no_code() -> None:
    found = code_in_data_folders()
    assert not found, "move these to benchmarks/ or tools/ and leave the command as text in the folder's Markdown:\n" \
        + "\n".join(p.relative_to(ROOT).as_posix() for p in found)


def test_code_in_a_data_folder_is_found(tmp_path: Path) -> None:
    results, tables = tmp_path / "results", tmp_path / "doe_tables"
    for rel in ("results/run/summarize.py", "results/run/run.sh", "results/run/heap.csv", "results/README.md",
                "doe_tables/make.py", "doe_tables/pb.csv"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text("")
    assert [p.relative_to(tmp_path).as_posix() for p in code_in_data_folders((results, tables))] == [
        "doe_tables/make.py", "results/run/run.sh", "results/run/summarize.py"]


@pytest.mark.parametrize("rel, source, said", [
    ("analysis/stats/bad.py", "from analysis.study import driver\n", "stats imports analysis.study"),
    ("analysis/stats/bad.py", "from analysis import report\n", "stats imports analysis.report"),
    ("analysis/stats/bad.py", "import analysis.cli\n", "stats imports analysis.cli"),
    ("analysis/stats/bad.py", "from ..study.driver import run_design\n", "stats imports analysis.study.driver"),
    # relative imports in a package's __init__.py start from the package itself
    ("analysis/stats/__init__.py", "from ..study import driver\n", "stats imports analysis.study"),
    ("analysis/stats/__init__.py", "from .. import study\n", "stats imports analysis.study"),
    ("analysis/stats/__init__.py", "from .. import cli\n", "stats imports analysis.cli"),
    ("analysis/study/stages/bad.py", "from ...report import build\n", "study imports analysis.report"),
    ("analysis/bad.py", "from ... import x\n", "an import the guard cannot read"),
    # imports by name at run time
    ("analysis/stats/bad.py", "import importlib\nimportlib.import_module('analysis.study')\n",
     "stats imports analysis.study"),
    ("analysis/stats/bad.py", "from importlib import import_module\nimport_module('..report', 'analysis.stats')\n",
     "stats imports analysis.report"),
    ("analysis/stats/bad.py", "import importlib\nimportlib.import_module('.cli', 'analysis')\n",
     "stats imports analysis.cli"),
    ("analysis/stats/bad.py", "__import__('analysis.study.driver')\n", "stats imports analysis.study.driver"),
    ("analysis/stats/bad.py", "__import__('subprocess')\n", "stats imports subprocess"),
    ("analysis/study/bad.py", "import importlib\nname = 'params'\nimportlib.import_module(name)\n",
     "an import the guard cannot read"),
    ("tests/test_bad.py", "import importlib\nimportlib.import_module('heapmeasure')\n",
     "imports yade_scripts' heapmeasure"),
    ("analysis/stats/bad.py", "import argparse\n", "stats imports argparse"),
    ("analysis/stats/bad.py", "import subprocess\n", "stats imports subprocess"),
    # file writes in stats
    ("analysis/stats/bad.py", "def f(df, p):\n    df.to_csv(p)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "def f(df, p):\n    df.to_json(path_or_buf=p)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "def f(p):\n    open(p, 'w')\n", "stats writes a file"),
    ("analysis/stats/bad.py", "def f(p):\n    open(p, mode='a')\n", "stats writes a file"),
    ("analysis/stats/bad.py", "def f(p):\n    p.open('w')\n", "stats writes a file"),
    ("analysis/stats/bad.py", "def f(p):\n    with p.open(mode='wb') as fh:\n        fh.write(b'')\n",
     "stats writes a file"),
    ("analysis/stats/bad.py", "import gzip\ndef f(p):\n    gzip.open(p, 'wt')\n", "stats writes a file"),
    ("analysis/stats/bad.py", "import os\ndef f(p):\n    os.open(p, os.O_WRONLY | os.O_CREAT)\n",
     "stats writes a file"),
    ("analysis/stats/bad.py", "def f(p):\n    p.write_text('x')\n", "stats writes a file"),
    ("analysis/stats/bad.py", "def f(p):\n    p.write_bytes(b'x')\n", "stats writes a file"),
    ("analysis/stats/bad.py", "import shutil\ndef f(a, b):\n    shutil.copy(a, b)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "import shutil\ndef f(a, b):\n    shutil.copyfile(a, b)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "import shutil\ndef f(a, b):\n    shutil.copy2(a, b)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "import shutil\ndef f(a, b):\n    shutil.move(a, b)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "from shutil import copy as cp\ndef f(a, b):\n    cp(a, b)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "import os\ndef f(a, b):\n    os.replace(a, b)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "def f(p):\n    p.unlink()\n", "stats writes a file"),
    ("analysis/stats/bad.py", "def f(p, q):\n    p.rename(q)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "def f(p, q):\n    p.replace(q)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "import zipfile\ndef f(p):\n    zipfile.ZipFile(p, 'w')\n", "stats writes a file"),
    ("analysis/stats/bad.py", "from zipfile import ZipFile\ndef f(p):\n    ZipFile(p, mode='a')\n",
     "stats writes a file"),
    ("analysis/stats/bad.py", "import numpy as np\ndef f(p, x):\n    np.save(p, x)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "import numpy\ndef f(p, x):\n    numpy.savez(p, x=x)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "from numpy import save\ndef f(p, x):\n    save(p, x)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "import numpy as np\ndef f(p, x):\n    np.savetxt(p, x)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "def f(p, x):\n    x.tofile(p)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "def f(fig, p):\n    fig.savefig(p)\n", "stats writes a file"),
    ("analysis/stats/bad.py", "from analysis.fileio import write_if_changed\ndef f(p):\n    write_if_changed(p, '')\n",
     "stats writes a file"),
    ("analysis/tables.py", "def f(p):\n    p.write_text('x')\n", "base writes a file"),
    ("analysis/contract.py", "import shutil\ndef f(a, b):\n    shutil.copy(a, b)\n", "base writes a file"),
    ("analysis/study/bad.py", "from analysis.report import build_report\n", "study imports analysis.report"),
    ("analysis/study/bad.py", "import argparse\n", "study imports argparse (only analysis.cli parses options)"),
    ("analysis/report/bad.py", "from argparse import Namespace\n", "report imports argparse"),
    ("analysis/report/bad.py", "from analysis import cli\n", "report imports analysis.cli"),
    ("analysis/tables.py", "from analysis.stats import rsm\n", "base imports analysis.stats"),
    ("analysis/report/bad.py", "from benchmarks import fidelity\n", "the package imports benchmarks"),
    ("analysis/study/bad.py", "import tests.fake_repose\n", "the package imports tests.fake_repose"),
    ("benchmarks/bad.py", "from tests.yaderun import MIDDLE\n", "a benchmark or tool imports tests.yaderun"),
    ("tools/bad.py", "import tests.yaderun\n", "a benchmark or tool imports tests.yaderun"),
    ("analysis/study/bad.py", "import params\n", "imports yade_scripts' params"),
    ("tests/test_bad.py", "import heapmeasure as H\n", "imports yade_scripts' heapmeasure"),
    ("benchmarks/bad.py", "import quinoa as Q\n", "imports yade_scripts' quinoa"),
    ("analysis/study/bad.py", "from yade import utils\n", "imports yade outside yade_scripts/"),
    ("benchmarks/bad.py", "import yade\n", "imports yade outside yade_scripts/"),
    ("tests/test_bad.py", "import sys\nsys.path.insert(0, 'yade_scripts')\n", "edits sys.path"),
    ("benchmarks/bad.py", "import sys\nsys.path.append('x')\n", "edits sys.path"),
    ("tools/bad.py", "import sys\nsys.path = ['x']\n", "edits sys.path"),
    ("analysis/study/bad.py", "import importlib.util\nimportlib.util.spec_from_file_location('p', 'x.py')\n",
     "loads a file as a module"),
    ("benchmarks/bad.py", "import runpy\nrunpy.run_path('yade_scripts/params.py')\n", "loads a file as a module"),
    ("analysis/figures.py", "import numpy  # noqa: E402\n", "noqa: E402"),
    ("benchmarks/bad.py", "import sys\nimport os  # noqa: E402\n", "noqa: E402"),
    # the YADE side: Debian's python3 has no analysis package, pandas or scipy
    ("yade_scripts/bad.py", "from analysis import contract\n", "yade_scripts imports analysis"),
    ("yade_scripts/bad.py", "import analysis.paths\n", "yade_scripts imports analysis.paths"),
    ("yade_scripts/bad.py", "import importlib\nimportlib.import_module('analysis.contract')\n",
     "yade_scripts imports analysis.contract"),
    ("yade_scripts/bad.py", "import pandas as pd\n", "yade_scripts imports pandas"),
    ("yade_scripts/bad.py", "from benchmarks import bench_settled_bed\n", "yade_scripts imports benchmarks"),
    ("yade_scripts/bad.py", "import tests.yaderun\n", "yade_scripts imports tests.yaderun"),
    ("yade_scripts/bad.py", "import sys\nsys.path.insert(0, '/work/main')\n", "edits sys.path (yade_scripts"),
    ("yade_scripts/bad.py", "import sys\nfrom pathlib import Path\nsys.path.append(str(Path(__file__).parents[1]))\n",
     "edits sys.path (yade_scripts"),
    ("yade_scripts/bad.py", "import runpy\nrunpy.run_path('x.py')\n", "loads a file as a module"),
])
def test_a_module_against_the_layers_is_named(rel: str, source: str, said: str) -> None:
    found = violations(rel, source)
    assert any(said in v for v in found), found


@pytest.mark.parametrize("rel, source", [
    ("analysis/study/ok.py", "from analysis.stats import rsm\nfrom analysis import contract, figures\n"),
    ("analysis/report/ok.py", "from analysis.study.stages.common import STAGES\n"),
    ("analysis/stats/ok.py", "import pandas as pd\n\ndef f(path):\n    return pd.read_csv(path)\n"),
    ("analysis/stats/ok.py", "def f(df, p):\n    s = df.to_csv(index=False)\n    with open(p) as fh:\n"
                             "        return s, fh.read(), p.open().read(), p.open('rb').read()\n"),
    ("analysis/stats/__init__.py", "from . import rsm\nfrom .rsm import fit\nfrom .. import errors, tables\n"),
    ("analysis/stats/ok.py", "import importlib\nimportlib.import_module('.rsm', 'analysis.stats')\n"),
    ("analysis/study/ok.py", "import shutil\nimport numpy as np\ndef f(a, b, x):\n    shutil.copy(a, b)\n"
                             "    np.save(b, x)\n"),
    ("analysis/contract.py", "import importlib.util\nimportlib.util.spec_from_file_location('p', 'x.py')\n"),
    ("analysis/stats/ok.py", "def f(t, df, s):\n    return t.replace(':', '-'), df.rename(columns={'a': 'b'}), "
                             "s.rename('x')\n"),
    ("analysis/stats/ok.py", "import zipfile\ndef f(p):\n    return zipfile.ZipFile(p).namelist()\n"),
    ("analysis/fileio.py", "import os\ndef f(tmp, p):\n    tmp.write_text('x')\n    os.replace(tmp, p)\n"),
    ("tests/test_ok.py", "from analysis.contract import params, yade_module\nH = yade_module('heapmeasure')\n"),
    ("tests/test_ok.py", "S = 'import sys  # noqa: E402'\n"),
    ("benchmarks/ok.py", "from analysis import contract\nimport shutil\nshutil.copy('a', 'b')\n"),
    ("yade_scripts/ok.py", "import sys\nfrom pathlib import Path\n\nsys.path.insert(0, str(Path(__file__).resolve().parent))"
                           "\nimport params as P  # noqa: E402\nimport numpy as np  # noqa: E402\n"
                           "from yade import utils  # noqa: E402\nimport __main__\n"),
    ("yade_scripts/ok.py", "import sys\nsys.path.insert(0, '/usr/lib/x86_64-linux-gnu/yade-double/py')\n"),
])
def test_imports_along_the_layers_pass(rel: str, source: str) -> None:
    assert violations(rel, source) == []
