"""Files of a run folder, written atomically (temp file + rename), and the code's provenance.

Standard library + numpy.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np


def _jsonable(obj: Any) -> Any:
    """NaN/inf become null so the file is strict JSON."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    return obj


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` so that a reader never sees a partial file."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def atomic_write_json(path: Path, obj: Any) -> None:
    """Strict JSON (NaN -> null), indented, written atomically."""
    atomic_write_text(path, json.dumps(_jsonable(obj), indent=2, sort_keys=False, allow_nan=False) + "\n")


def write_heap_csv(path: Path, pos: np.ndarray, quat: np.ndarray, top: np.ndarray) -> None:
    """One row per grain: centre [m], orientation quaternion (w, x, y, z), top height [m]."""
    lines = ["grain,x_m,y_m,z_m,qw,qx,qy,qz,top_z_m"]
    for i, (p, q, t) in enumerate(zip(pos, quat, top)):
        lines.append(",".join([str(i)] + [f"{v:.7e}" for v in (*p, *q, t)]))
    atomic_write_text(path, "\n".join(lines) + "\n")


def write_vtk_spheres(path: Path, centres: np.ndarray, radii: np.ndarray, grain: np.ndarray) -> None:
    """Legacy VTK polydata of the member spheres (ParaView: Glyph, scale by ``radius``)."""
    n = len(centres)
    out = ["# vtk DataFile Version 3.0", "quinoa heap: clump member spheres", "ASCII",
           "DATASET POLYDATA", f"POINTS {n} double"]
    out += [f"{x:.7e} {y:.7e} {z:.7e}" for x, y, z in centres]
    out.append(f"VERTICES {n} {2 * n}")
    out += [f"1 {i}" for i in range(n)]
    out += [f"POINT_DATA {n}", "SCALARS radius double 1", "LOOKUP_TABLE default"]
    out += [f"{r:.7e}" for r in radii]
    out += ["SCALARS grain int 1", "LOOKUP_TABLE default"]
    out += [str(int(g)) for g in grain]
    atomic_write_text(path, "\n".join(out) + "\n")


UNKNOWN = "unknown"  # no git, or not a git work tree
# The files that make, drive or analyse a run. A run log or responses.csv that the driver
# appends to under results/ does not make the code differ from its commit.
CODE_PATHS = ("yade_scripts", "analysis", "benchmarks", "tools", "doe_tables", "run_all.sh",
              "requirements.txt", "pyproject.toml")


def _git(root: Path, *args: str) -> str | None:
    """``git -C root ARGS`` stdout, or ``None`` when git is missing or fails."""
    if shutil.which("git") is None:
        return None
    try:
        cp = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    return cp.stdout if cp.returncode == 0 else None


def provenance(root: Path) -> dict:
    """The commit of the project at ``root`` and whether its code differs from it; never raises.

    ``{"commit": 40 hex digits or "unknown", "dirty": bool or "unknown"}``: ``dirty`` is true
    when a file under :data:`CODE_PATHS` is changed, staged, deleted or new (untracked, not
    ignored); results do not count. Both Pythons use this one definition (the analysis
    package through ``analysis.provenance``).
    """
    head = _git(root, "rev-parse", "HEAD")
    if head is None:
        return {"commit": UNKNOWN, "dirty": UNKNOWN}
    status = _git(root, "status", "--porcelain", "--untracked-files=normal", "--", *CODE_PATHS)
    return {"commit": head.strip(), "dirty": UNKNOWN if status is None else bool(status.strip())}


# The files of yade_scripts/ that build and step the scene or measure the heap: a run must
# not change model between its segments (repose.py refuses to resume under another one).
PHYSICS_FILES = ("quinoa.py", "repose.py", "compact.py", "heapmeasure.py")


def physics_fingerprint(p: dict, yade_version: str, root: Path | None = None) -> str:
    """16 hex digits of sha256 over what shapes a run's physics; never raises on a missing file.

    Hashed, each part length-prefixed so that no two inputs give the same bytes: every
    file of :data:`PHYSICS_FILES` under ``root`` (default: this file's folder), by name in
    sorted order, as its name and bytes (a missing one as absent); the resolved parameters
    ``p`` as canonical JSON (sorted keys); the YADE version.
    """
    import hashlib

    root = Path(__file__).resolve().parent if root is None else Path(root)
    h = hashlib.sha256()

    def part(data: bytes) -> None:
        h.update(len(data).to_bytes(8, "little"))
        h.update(data)

    for name in sorted(PHYSICS_FILES):
        part(name.encode())
        try:
            part(b"file:" + (root / name).read_bytes())
        except OSError:
            part(b"absent")
    part(json.dumps(_jsonable(p), sort_keys=True, separators=(",", ":")).encode())
    part(str(yade_version).encode())
    return h.hexdigest()[:16]


def changed_files(root: Path, a: str, b: str, *paths: str) -> list[str] | None:
    """Files under ``paths`` that differ between commits ``a`` and ``b``; ``None`` without git or either commit."""
    out = _git(root, "diff", "--name-only", a, b, "--", *paths)
    return None if out is None else [line for line in out.splitlines() if line]


def machine(cpuinfo: Path = Path("/proc/cpuinfo")) -> dict:
    """The processor a run segment ran on: wall times and, across machines, heaps differ by it.

    ``{"cpu": "<model name> (family F, model M, stepping S)" or "unknown", "cores":
    os.cpu_count(), "avx512": bool or "unknown"}`` (the same seed and code gave other
    heaps from t = 0.2 s on another machine, likely because libm picks its code by the
    CPU's features: docs/speed.md).
    """
    fields: dict[str, str] = {}
    try:
        for line in cpuinfo.read_text(encoding="utf-8", errors="replace").splitlines():
            key, _, value = line.partition(":")
            key = key.strip()
            if not key and fields:
                break  # the first processor's block is enough
            fields.setdefault(key, value.strip())
    except OSError:
        pass
    name = fields.get("model name")
    cpu = (f"{name} (family {fields.get('cpu family', '?')}, model {fields.get('model', '?')}, "
           f"stepping {fields.get('stepping', '?')})") if name else UNKNOWN
    flags = fields.get("flags")
    return {"cpu": cpu, "cores": os.cpu_count(), "avx512": ("avx512f" in flags.split()) if flags else UNKNOWN}


def exit_now(code: int) -> None:
    """Flush and leave without interpreter teardown.

    YADE 2023.02a in module form can abort while Python tears its objects down
    (seen once in ~300 runs: ``terminate ... boost::bad_weak_ptr``, exit 134),
    which would turn a finished run into a crash; every file is written and
    fsync'ed before this point.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
