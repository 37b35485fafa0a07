"""Every relative Markdown link in README.md and docs/*.md points to an existing file.

Links to web pages (``http:``, ``https:``, ``mailto:``) and links to an anchor on the
same page (``#...``) are not checked; for ``file.md#anchor`` only the file is checked.
Links inside fenced code blocks and inline code are ignored.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

FENCE = re.compile(r"^(```|~~~).*?^\1[^\n]*$", re.MULTILINE | re.DOTALL)
INLINE_CODE = re.compile(r"`[^`\n]*`")
LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
EXTERNAL = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def relative_links(text: str) -> list[str]:
    """The relative link targets of a Markdown text, anchors and queries removed."""
    text = INLINE_CODE.sub("", FENCE.sub("", text))
    targets = []
    for target in LINK.findall(text):
        if EXTERNAL.match(target) or target.startswith("#"):
            continue
        path = target.split("#", 1)[0].split("?", 1)[0]
        if path:
            targets.append(path)
    return targets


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
    assert relative_links(text) == ["docs/a.md", "b.md", "fig.png"]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(page: Path) -> None:
    broken = [
        target
        for target in relative_links(page.read_text(encoding="utf-8"))
        if not (page.parent / target).exists()
    ]
    assert not broken, f"{page.relative_to(ROOT)}: links to missing files: {broken}"
