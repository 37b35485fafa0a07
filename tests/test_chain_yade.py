"""The study chain with real YADE, `tiny` profile, reduced designs (slow; ./run_tests.sh --slow).

Plackett–Burman over E, F, G with one dummy (8 + 1 runs), a 3-step path, a Box–Behnken
design with 2 centre points (14 runs) and 2 verification repeats, 200 grains per heap:
28 YADE runs. A tiny heap is not quinoa's, so the target is the mean screening angle,
which the path then crosses. What is checked is the chain on real runs, not the physics.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from analysis.study import driver


def stage(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    p = subprocess.run([sys.executable, "-m", "analysis", "stage", *args], capture_output=True, text=True,
                       env=env, timeout=3600)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    return p


@pytest.mark.slow
@pytest.mark.yade
def test_tiny_chain_with_real_yade(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k != driver.COMMAND_ENV and not k.startswith("FAKE_REPOSE_")}
    results = tmp_path / "results"
    common = ["--results", str(results), "--profile", "tiny", "--set", "n_grains=200", "--timeout", "1200"]
    stage(env, "pb", *common, "--factors", "E,F,G", "--dummies", "J")
    pb = pd.read_csv(results / "pb" / "responses.csv")
    assert len(pb) == 9 and (pb["status"] == "ok").all()
    assert not pb["yade_version"].str.contains("fake").any()
    target = f"{pb['angle_height_deg'].mean():.3f}"
    stage(env, "steepest", *common, "--target", target, "--steps", "3")
    stage(env, "bbd", *common, "--target", target, "--centre", "2")
    stage(env, "verify", *common, "--target", target, "--repeats", "2")
    stage(env, "report", "--results", str(results))
    ver = json.loads((results / "verify" / "verify.json").read_text())
    assert ver["n"] == 2
    text = (results / "report.md").read_text()
    assert "FAKE" not in text and "Total: 28 runs" in text and "analogue of Table 8" in text
