"""Writing files so that a killed process never leaves one that looks complete.

The one temp-file-and-rename write of the package (the YADE side has its own in
``yade_scripts/runfiles.py``: the two Pythons share no code).
"""
from __future__ import annotations

import os
import threading
from pathlib import Path

__all__ = ["atomic_write", "write_if_changed"]


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file beside it, then rename.

    Parameters
    ----------
    path
        The file; its folder must exist.
    data
        Text (written as UTF-8) or bytes.

    Notes
    -----
    The temporary name carries the process and thread id, so concurrent writers of the
    same file (driver threads, Dask tasks) never share one; ``os.replace`` is atomic on
    one file system, so readers see the old file or the new one, never a part.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    try:
        if isinstance(data, bytes):
            tmp.write_bytes(data)
        else:
            tmp.write_text(data, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_if_changed(path: Path, text: str) -> bool:
    """:func:`atomic_write` of ``text``, creating the folder, only if the content changes.

    Returns
    -------
    bool
        True when the file was written (a rerun that changes nothing leaves files untouched).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists() and path.read_text(encoding="utf-8") == text:
        return False
    atomic_write(path, text)
    return True
