"""Every relative link and every repository path named in README.md and docs/*.md exists.

Two kinds of reference are checked, on every page:

- **Markdown links** ``[text](target)``: a relative target must exist (relative to the
  page), and an anchor ``file.md#part`` or ``#part`` must be a heading of that page
  (GitHub's anchor rule). Web links (``http:``, ``https:``, ``mailto:``) are not checked.
  Links inside code are not links and are skipped.
- **Repository paths in code**: every word of inline code and of fenced code blocks that
  begins with a top-level entry of the repository (``yade_scripts/``, ``analysis/``,
  ``results/``, ``docs/``, ``run_all.sh``, ...) must exist relative to the root. A word
  with a placeholder (``<run_id>``, ``...``, an upper-case word such as ``DIR``) is
  skipped; ``*`` and ``{a,b}`` must match at least one path each; a word after an output
  option (``--out``, ``--results``, ``--workdir``) names a folder a command makes and is
  skipped, and so is a ``.gitignore`` rule (``results/**/heap.vtk``). A path a page names
  on purpose although it is absent is listed, with its reason, in ``NAMED_ON_PURPOSE``.

A path that exists only as a git-ignored file (a checkpoint, a ``heap.vtk``) does not
count: a clean clone lacks it.
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess
from functools import lru_cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

FENCE = re.compile(r"^(```|~~~)[^\n]*\n(.*?)^\1[^\n]*$", re.MULTILINE | re.DOTALL)
INDENTED = re.compile(r"(?:^(?: {4}|\t)[^\n]*\n?)+", re.MULTILINE)
INLINE_CODE = re.compile(r"`([^`\n]*)`")
LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
EXTERNAL = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")
HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*#*\s*$", re.MULTILINE)

# The top level of the repository (README "Layout"); a code word starting with one of
# these is a repository path.
TOP_LEVEL = ("yade_scripts", "analysis", "doe_tables", "results", "tests", "docs", "tools",
             "benchmarks", "run_all.sh", "run_tests.sh", "README.md", "pyproject.toml",
             "requirements.txt", ".ci", ".gitignore")
PATH_WORD = re.compile(r"^(?:\./)?(?:" + "|".join(re.escape(t) for t in TOP_LEVEL) + r")(?:/|$)")
OUTPUT_OPTIONS = {"--out", "--results", "--workdir", "--output"}
PLACEHOLDER = re.compile(r"<|>|\.\.\.|…|\$|(?:^|/)[A-Z][A-Z0-9_]*(?:\.[a-z]+)?(?:/|$)")
BRACES = re.compile(r"\{([^{}]*)\}")

# Paths a page names on purpose although a clean clone lacks them, each with the reason.
# Keep this short: a path here is never checked.
NAMED_ON_PURPOSE = {
    "results/paper_full/run/checkpoint.yade.gz": "removed from the tree; the page says it stays in the history",
}


def _strip_code(text: str) -> str:
    return INLINE_CODE.sub("", INDENTED.sub("", FENCE.sub("", text)))


def relative_links(text: str) -> list[str]:
    """The relative link targets of a Markdown text, anchors kept (``file.md#part``, ``#part``)."""
    return [t for t in LINK.findall(_strip_code(text)) if not EXTERNAL.match(t)]


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: markup dropped, lower case, punctuation removed, spaces to ``-``."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link: its text
    text = text.replace("`", "").strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(text: str) -> set[str]:
    """Every heading anchor of a Markdown text (a repeated heading gets ``-1``, ``-2``, ...)."""
    text = FENCE.sub("", text)
    seen: dict[str, int] = {}
    out = set()
    for heading in HEADING.findall(text):
        base = slug(heading)
        n = seen.get(base, 0)
        out.add(base if n == 0 else f"{base}-{n}")
        seen[base] = n + 1
    return out


def code_paths(text: str) -> list[str]:
    """The repository paths named in the inline code and code blocks of a Markdown text."""
    chunks = [m.group(2) for m in FENCE.finditer(text)]
    rest = FENCE.sub("", text)
    chunks += [m.group(0) for m in INDENTED.finditer(rest)]
    chunks += INLINE_CODE.findall(INDENTED.sub("", rest))
    paths = []
    for chunk in chunks:
        words = chunk.replace("=", " ").split()
        for before, word in zip([""] + words, words):
            word = word.strip("\"'()[],;:").rstrip(".")
            if before in OUTPUT_OPTIONS or not PATH_WORD.match(word) or PLACEHOLDER.search(word):
                continue
            if "**" in word:  # a .gitignore rule, not a path
                continue
            paths.append(word.removeprefix("./"))
    return paths


def _expand(pattern: str) -> list[str]:
    """``{a,b}`` alternatives written out (shell brace expansion, one level at a time)."""
    m = BRACES.search(pattern)
    if not m:
        return [pattern]
    return [p for alt in m.group(1).split(",")
            for p in _expand(pattern[:m.start()] + alt + pattern[m.end():])]


@lru_cache(maxsize=None)
def _ignored(rel: str) -> bool:
    """True when git ignores ``rel`` (a clean clone does not have it); False without git."""
    if shutil.which("git") is None:
        return False
    cp = subprocess.run(["git", "-C", str(ROOT), "check-ignore", "-q", "--no-index", rel],
                        capture_output=True)
    return cp.returncode == 0


def path_exists(root: Path, pattern: str) -> bool:
    """Every brace alternative of ``pattern`` names (or globs to) at least one path under ``root`` that git keeps."""
    for alt in _expand(pattern):
        alt = alt.rstrip("/")
        if any(ch in alt for ch in "*?["):
            hits = [p for p in root.glob(alt) if not (root == ROOT and _ignored(str(p.relative_to(root))))]
        else:
            p = root / alt
            hits = [p] if p.exists() and not (root == ROOT and _ignored(alt)) else []
        if not hits:
            return False
    return True


def broken_references(page: Path, root: Path = ROOT) -> list[str]:
    """Every link, anchor and code path of ``page`` that does not resolve, as readable strings."""
    text = page.read_text(encoding="utf-8")
    broken = []
    for target in relative_links(text):
        path, _, anchor = target.partition("#")
        path = path.split("?", 1)[0]
        dest = (page.parent / path) if path else page
        if path and not dest.exists():
            broken.append(f"link {target}: no such file")
        elif anchor and dest.suffix == ".md" and dest.is_file() and \
                anchor.lower() not in anchors(dest.read_text(encoding="utf-8")):
            broken.append(f"link {target}: no heading #{anchor} in {path or page.name}")
    for word in code_paths(text):
        if word.rstrip("/") in NAMED_ON_PURPOSE and root == ROOT:
            continue
        if not path_exists(root, word):
            broken.append(f"path `{word}`: not in the repository")
    return broken


def test_the_pages_exist() -> None:
    assert (ROOT / "README.md").is_file()
    assert len(PAGES) > 1, "docs/ has no page"


def test_the_link_finder_finds_and_skips_what_it_should() -> None:
    text = (
        "[a](docs/a.md) [b](b.md#part) [web](https://example.org) [same](#top)\n"
        "`[code](not/a/link.md)`\n"
        "```\n[fenced](not/either.md)\n```\n"
        "![img](fig.png)\n"
    )
    assert relative_links(text) == ["docs/a.md", "b.md#part", "#top", "fig.png"]


def test_the_path_finder_finds_and_skips_what_it_should() -> None:
    text = (
        "Run `yade_scripts/repose.py PARAMS.json OUTDIR` or `.venv/bin/python tools/setup.sh`;\n"
        "see `results/<stage>/design.csv`, `results/x/{a,b}.json`, `heap.csv`, `DIR/responses.csv`,\n"
        "`results/**/heap.vtk`.\n"
        "```\n./run_all.sh --results results/new_folder\n"
        ".venv/bin/python benchmarks/fidelity.py --out results/made --workers 2\n```\n"
        "    /usr/bin/python3 yade_scripts/heap_vtk.py RUN_DIR\n"
    )
    assert code_paths(text) == ["run_all.sh", "benchmarks/fidelity.py", "yade_scripts/heap_vtk.py",
                                "yade_scripts/repose.py", "tools/setup.sh", "results/x/{a,b}.json"]


def test_github_anchors() -> None:
    assert slug("One design: `python -m analysis run`") == "one-design-python--m-analysis-run"
    assert slug("Reduced heap: grain against inputs (2 × 2)") == "reduced-heap-grain-against-inputs-2--2"
    assert slug("What `./run_all.sh` produces, and how long it takes") == \
        "what-run_allsh-produces-and-how-long-it-takes"
    assert anchors("# A\n## A\n```\n# not a heading\n```\n") == {"a", "a-1"}


def test_a_missing_path_link_or_anchor_fails(tmp_path: Path) -> None:
    """The test of the test: a synthetic page with one good and one bad reference of each kind."""
    (tmp_path / "tools").mkdir()
    (tmp_path / "tools" / "setup.sh").write_text("")
    (tmp_path / "other.md").write_text("# Other page\n## Its part\n")
    page = tmp_path / "page.md"
    page.write_text(
        "# Page\n"
        "[ok](other.md) [ok](other.md#its-part) [ok](#page) [ok](tools/setup.sh)\n"
        "[gone](missing.md) [moved](other.md#old-part) [here](#nowhere)\n"
        "Run `tools/setup.sh`, then `tools/no_such_script.py`; `tools/{setup,teardown}.sh`.\n"
    )
    assert broken_references(page, root=tmp_path) == [
        "link missing.md: no such file",
        "link other.md#old-part: no heading #old-part in other.md",
        "link #nowhere: no heading #nowhere in page.md",
        "path `tools/no_such_script.py`: not in the repository",
        "path `tools/{setup,teardown}.sh`: not in the repository",
    ]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_and_path_resolves(page: Path) -> None:
    broken = broken_references(page)
    assert not broken, f"{page.relative_to(ROOT)}:\n  " + "\n  ".join(broken)


def test_paths_named_on_purpose_are_still_absent_and_named() -> None:
    """An entry of NAMED_ON_PURPOSE goes once its path exists or no page names it any more."""
    named = {w.rstrip("/") for page in PAGES for w in code_paths(page.read_text(encoding="utf-8"))}
    for path, reason in NAMED_ON_PURPOSE.items():
        assert not path_exists(ROOT, path), f"{path} exists now ({reason}): drop it from NAMED_ON_PURPOSE"
        assert any(w == path or w.startswith(path + "/") for w in named), f"{path}: no page names it any more"


@pytest.mark.parametrize("example", sorted((ROOT / "docs" / "examples").glob("*.json")), ids=lambda p: p.name)
def test_example_parameter_files_are_valid(example: Path) -> None:
    """The README's one-run example is a parameter file that yade_scripts/params.py accepts."""
    from analysis.contract import params

    resolved = params.resolve(params.read_file(example))
    assert set(params.FACTORS) <= set(json.loads(example.read_text(encoding="utf-8")))
    assert resolved["profile"] == "tiny"


def test_the_readme_runs_the_example() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "yade_scripts/repose.py docs/examples/params_tiny.json" in text


# ------------------------------------------------ code comments that point at a doc section
# A comment or docstring such as  docs/model.md "Rolling"  or  README "Layout"  names a
# heading of that page; the heading must exist.
SECTION_POINTER = re.compile(r'\b(docs/[a-z_]+\.md|README(?:\.md)?)[,:]?\s*\(?\s*"([^"\n]+)"')
CODE_FILES = sorted(p for d in ("yade_scripts", "analysis", "tests", "benchmarks", "tools")
                    for p in (ROOT / d).rglob("*") if p.suffix in {".py", ".sh"})
# Stale pointers in files that may not change now, each with the reason. quinoa.py, repose.py,
# compact.py and heapmeasure.py are hashed into every run's physics fingerprint
# (yade_scripts/runfiles.py PHYSICS_FILES): an edit, a comment included, stops runs in flight
# from resuming: list a pointer a doc change leaves stale there, and fix it once the study's last run has ended.
FROZEN_STALE: dict[tuple[str, str, str], str] = {}


def section_pointers(text: str) -> list[tuple[str, str]]:
    """(page, heading) for every ``page "Heading"`` pointer in a code file's text."""
    out = []
    for page, heading in SECTION_POINTER.findall(text):
        out.append(("README.md" if page.startswith("README") else page, heading))
    return out


def stale_pointers(files: list[Path], root: Path = ROOT) -> list[tuple[str, str, str]]:
    """(file, page, heading) of every pointer whose page or heading does not exist."""
    stale = []
    for f in files:
        for page, heading in section_pointers(f.read_text(encoding="utf-8", errors="replace")):
            target = root / page
            if not target.is_file() or slug(heading) not in anchors(target.read_text(encoding="utf-8")):
                stale.append((str(f.relative_to(root)), page, heading))
    return stale


def test_the_section_pointer_finder(tmp_path: Path) -> None:
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "model.md").write_text("# Model\n## Rolling\n")
    (tmp_path / "README.md").write_text("# Title\n## Layout\n")
    code = tmp_path / "x.py"
    code.write_text('# see docs/model.md "Rolling" and README "Layout"\n'
                    '# gone: docs/model.md "Speed", README, "Geometry", docs/none.md "Rolling"\n')
    assert stale_pointers([code], root=tmp_path) == [
        ("x.py", "docs/model.md", "Speed"), ("x.py", "README.md", "Geometry"), ("x.py", "docs/none.md", "Rolling")]


def test_code_comments_point_at_existing_doc_sections() -> None:
    files = [f for f in CODE_FILES if f != Path(__file__).resolve()]
    stale = set(stale_pointers(files))
    new = sorted(stale - set(FROZEN_STALE))
    assert not new, "comments naming a doc section that does not exist:\n  " + "\n  ".join(map(str, new))
    fixed = sorted(set(FROZEN_STALE) - stale)
    assert not fixed, f"no longer stale, drop from FROZEN_STALE: {fixed}"
