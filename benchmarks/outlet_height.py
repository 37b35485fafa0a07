"""The profile comparison's outlet: the same `fast` seeds on the reduced heap with the outlet 10 mm and 12 mm up.

Usage::

    .venv/bin/python benchmarks/outlet_height.py            # writes results/profile_check/outlet_height.md
    .venv/bin/python benchmarks/outlet_height.py --print    # the Markdown to stdout, no file written

Reads the finished runs (``result.json``, status ok) of each profile group found in both
``results/profile_check_outlet10/profile/`` (outlet 10 mm, ``params.REDUCED_HEAP``) and
``results/profile_check/profile/`` (12 mm, ``fidelity_studies.PROFILE_HEAP``): the same
study, so the same seed at each point.  Per point and group: runs, the heap height
(apex, mm) mean and largest, how many runs ended with grains above the outlet, the apex
angle (Eq. 1) mean, and the 12 mm minus 10 mm paired difference with its 95 % half width.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import pandas as pd

from analysis.fileio import write_if_changed
from analysis.layout import RESULT_JSON
from analysis.mdtable import md_table
from analysis.paths import RESULTS
from analysis.study.fidelity import paired_difference

FOLDERS = {10: RESULTS / "profile_check_outlet10", 12: RESULTS / "profile_check"}
OUT = RESULTS / "profile_check" / "outlet_height.md"


def finished(folder: Path) -> pd.DataFrame:
    """One row per finished run: ``group``, ``point``, ``replicate``, ``angle_deg``, ``heap_mm``, ``in_funnel``."""
    rows = []
    for path in sorted((folder / "profile").glob(f"*/*/{RESULT_JSON}")):
        r = json.loads(path.read_text())
        if r.get("status") != "ok":
            continue
        point, _, seed = path.parent.name.rpartition("_s")
        rows.append({"group": path.parent.parent.name, "point": point, "replicate": int(seed),
                     "angle_deg": r["angle_height_deg"], "heap_mm": r["heap_height_mm"],
                     "in_funnel": r.get("grains_in_funnel", 0)})
    return pd.DataFrame(rows, columns=["group", "point", "replicate", "angle_deg", "heap_mm", "in_funnel"])


def table(runs: dict[int, pd.DataFrame]) -> pd.DataFrame:
    """Per point, group and outlet height [mm]: the summary the module docstring lists."""
    out = []
    groups = sorted(set(runs[10]["group"]) & set(runs[12]["group"]))
    for point in ("low", "high"):
        for group in groups:
            by = {h: r[(r["group"] == group) & (r["point"] == point)].set_index("replicate") for h, r in runs.items()}
            diff, half = paired_difference(by[12]["angle_deg"], by[10]["angle_deg"])
            for h, sub in by.items():
                out.append({"point": point, "group": group, "outlet [mm]": h, "runs": len(sub),
                            "heap mean [mm]": sub["heap_mm"].mean(), "heap max [mm]": sub["heap_mm"].max(),
                            "runs with grains above the outlet": int((sub["in_funnel"] > 0).sum()),
                            "angle mean [°]": sub["angle_deg"].mean(),
                            "12 − 10 mm, paired [°]": diff if h == 12 else None,
                            "95 % CI ± [°]": half if h == 12 else None,
                            "pairs": int(by[12].index.isin(by[10].index).sum()) if h == 12 else None})
    return pd.DataFrame(out)


def markdown(summary: pd.DataFrame) -> str:
    return ("# The profile comparison's outlet height\n\n"
            "Written by `.venv/bin/python benchmarks/outlet_height.py` from the finished runs of "
            "`results/profile_check_outlet10` (outlet 10 mm above the 20 mm chassis) and `results/profile_check` "
            "(12 mm), the same seeds. Heap: the apex height the angle is read from (`heap_height_mm`). "
            "A heap as high as the outlet holds the funnel's last grains on its apex, and Eq. (1) "
            "then reads the outlet (atan(10/10) = 45°).\n\n"
            + (md_table(summary) if not summary.empty else "No group has finished runs at both outlet heights yet.")
            + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--print", action="store_true", help="write the Markdown to stdout, no file")
    args = ap.parse_args(argv)
    runs = {h: finished(folder) for h, folder in FOLDERS.items()}
    text = markdown(table(runs))
    if args.print:
        sys.stdout.write(text)
    else:
        write_if_changed(OUT, text)
        print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
