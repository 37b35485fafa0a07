"""Markdown tables of a report, read back as rows of cells (for tests that check values in their cells)."""
from __future__ import annotations


def tables(text: str) -> list[tuple[int, list[dict[str, str]]]]:
    """Every pipe table of ``text``: (character offset of its header line, rows as {column: cell})."""
    out, lines, offset = [], text.splitlines(keepends=True), 0
    i = 0
    starts = []
    for line in lines:
        starts.append(offset)
        offset += len(line)
    while i < len(lines) - 1:
        head, rule = lines[i].strip(), lines[i + 1].strip()
        if head.startswith("|") and rule.startswith("|---"):
            columns = [c.strip() for c in head.strip("|").split("|")]
            rows, j = [], i + 2
            while j < len(lines) and lines[j].strip().startswith("|"):
                cells = [c.strip() for c in lines[j].strip().strip("|").split("|")]
                assert len(cells) == len(columns), f"row of {len(cells)} cells under {len(columns)} columns: {lines[j]}"
                rows.append(dict(zip(columns, cells)))
                j += 1
            out.append((starts[i], rows))
            i = j
        else:
            i += 1
    return out


def table_after(text: str, marker: str) -> list[dict[str, str]]:
    """The first table after the first occurrence of ``marker`` (which must occur)."""
    at = text.index(marker)
    for start, rows in tables(text):
        if start > at:
            return rows
    raise AssertionError(f"no table after {marker!r}")


def by(rows: list[dict[str, str]], *keys: str) -> dict:
    """Rows indexed by the cells of ``keys`` (one key: its cell; several: a tuple); keys must be unique."""
    index = {}
    for r in rows:
        k = r[keys[0]] if len(keys) == 1 else tuple(r[c] for c in keys)
        assert k not in index, f"two rows {k}"
        index[k] = r
    return index
