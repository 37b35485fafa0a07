"""Rebuild a run's ``heap.vtk`` (member spheres for ParaView) from its ``heap.csv``.

Usage (Debian's python3)::

    /usr/bin/python3 yade_scripts/heap_vtk.py RUN_DIR [RUN_DIR ...]

``heap.vtk`` is large (about 3 MB for a full-size heap) and is not committed: every
run folder keeps ``heap.csv`` (grain centres, orientations, tops) and ``params.json``
(the grain's size and sphere count), from which this writes ``RUN_DIR/heap.vtk`` as the
run wrote it, to the 8 significant digits that ``heap.csv`` keeps.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

import heapmeasure as H  # the script's own folder is on sys.path when run as a script
from runfiles import write_vtk_spheres


def rebuild(run: Path) -> Path:
    """Write ``run/heap.vtk`` from ``run/heap.csv`` and ``run/params.json``; return its path."""
    import quinoa as Q  # the grain template (imports yade, which opens no port in module form)

    p = json.loads((run / "params.json").read_text())["params"]
    template = Q.grain_template(p["grain_length"], p["grain_width"], p["grain_thickness"], p["grain_spheres"])
    offsets = np.array([m[0] for m in template])
    radii = np.array([m[1] for m in template])
    rows = np.loadtxt(run / "heap.csv", delimiter=",", skiprows=1, ndmin=2)
    pos, quat = rows[:, 1:4], rows[:, 4:8]
    centres = H.member_positions(pos, quat, offsets) if len(pos) else np.zeros((0, 3))
    out = run / "heap.vtk"
    write_vtk_spheres(out, centres, np.tile(radii, len(pos)), np.repeat(np.arange(len(pos)), len(radii)))
    return out


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__, file=sys.stderr)
        return 2
    for arg in argv:
        run = Path(arg)
        if not (run / "heap.csv").exists() or not (run / "params.json").exists():
            print(f"error: {run}: needs heap.csv and params.json (a finished run folder)", file=sys.stderr)
            return 2
        print(rebuild(run))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
