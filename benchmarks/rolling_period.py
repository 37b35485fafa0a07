"""EDEM's rolling torque applied every k steps: what it leaves in an impact, against theory.

Usage::

    .venv/bin/python benchmarks/rolling_period.py          # writes results/rolling_period/
    .venv/bin/python benchmarks/rolling_period.py --print  # the table to stdout, no file written

For each profile (`fast`, `mid`, `paper`), impact speed (0.1, 0.3, 1 m/s) and pass period
k (1, 2, 4), one grain-on-grain impact with the study's rolling (``rolling_model`` 2):
``contact_checks.py --fix-period k impact --body clump --target grain --v V --omega 1000V
--mu-r 0.12`` (a clump meets a fixed clump head-on at 45 deg, sliding friction 0).  The
pass applies k times the torque every k steps; ``ratio`` is the spin lost over the
constant torque's mu_r R J_n / I with R each contact's arm (1 is exact).  Writes
``results/rolling_period/impacts.csv`` (one row per case: ``profile``, ``v_m_s``,
``period``, ``ratio`` [1], ``contact_steps``, ``contact_arm_mm``) and ``impacts.md``.
One scene is a few seconds; the scan about two minutes.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pandas as pd

from analysis.fileio import write_if_changed
from analysis.paths import RESULTS, YADE_PYTHON, YADE_SCRIPTS

PROFILES, SPEEDS, PERIODS = ("fast", "mid", "paper"), (0.1, 0.3, 1.0), (1, 2, 4)
OUT = RESULTS / "rolling_period"
COMMAND = ".venv/bin/python benchmarks/rolling_period.py"


def impact(profile: str, v: float, period: int) -> dict:
    """One grain-on-grain impact's JSON line (``contact_checks.py``)."""
    cmd = [str(YADE_PYTHON), str(YADE_SCRIPTS / "contact_checks.py"), "--profile", profile, "--rolling-model", "2",
           "--fix-period", str(period), "impact", "--body", "clump", "--target", "grain", "--v", str(v),
           "--omega", str(1000 * v), "--mu-r", "0.12"]
    cp = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    if cp.returncode != 0:
        raise SystemExit(f"error: {' '.join(cmd)} failed:\n{cp.stderr[-2000:]}")
    return json.loads(cp.stdout.strip().splitlines()[-1])


def scan() -> pd.DataFrame:
    """Every case; columns as the module docstring says."""
    rows = []
    for profile in PROFILES:
        for v in SPEEDS:
            for k in PERIODS:
                r = impact(profile, v, k)
                rows.append({"profile": profile, "v_m_s": v, "period": k, "ratio": r["ratio"],
                             "contact_steps": r["contact_steps"], "contact_arm_mm": 1e3 * r["contact_arm_m"]})
    return pd.DataFrame(rows)


def markdown(table: pd.DataFrame) -> str:
    """The ratios, one row per profile and speed, one column per period, and each period's worst case."""
    wide = table.pivot_table(index=["profile", "v_m_s", "contact_steps"], columns="period", values="ratio")
    lines = ["# EDEM's rolling torque every k steps: grain-on-grain impacts", "",
             f"Written by `{COMMAND}`. Spin lost over the constant torque's (1 is exact), "
             "the torque applied k times over every k steps.", "",
             "| profile | v [m/s] | contact steps | " + " | ".join(f"k = {k}" for k in wide.columns) + " |",
             "|---|---|---|" + "---|" * len(wide.columns)]
    for (profile, v, steps), row in wide.iterrows():
        lines.append(f"| {profile} | {v:g} | {steps} | " + " | ".join(f"{x:.3f}" for x in row) + " |")
    worst = (table.assign(off=(table["ratio"] - 1).abs()).groupby("period")["off"].max())
    lines += ["", "Largest departure from 1: " + "; ".join(f"k = {k}: {100 * w:.1f} %" for k, w in worst.items()), ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--print", action="store_true", help="print the table, write nothing")
    a = ap.parse_args(argv)
    table = scan()
    text = markdown(table)
    if a.print:
        print(text)
        return 0
    OUT.mkdir(parents=True, exist_ok=True)
    write_if_changed(OUT / "impacts.csv", table.to_csv(index=False))
    write_if_changed(OUT / "impacts.md", text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
