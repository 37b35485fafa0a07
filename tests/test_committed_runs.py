"""Committed run folders are still finished runs: the driver skips them, runs nothing, moves nothing.

A refactor must never make a finished run look like another one (it would be superseded
and run again, for hours). The folders are copied from results/ as committed; a result
that carries the new ``provenance`` key (the commit that made it) is still the same run.
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from analysis import contract
from analysis.paths import RESULTS
from analysis.study import driver


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file of the run folders (not the driver's own responses.csv), with its bytes."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.parent != folder}


@pytest.mark.parametrize("stage", ["model_error/measured", "fidelity/timestep/dt0.20"])
def test_the_driver_skips_a_committed_run_folder_as_complete(stage: str, tmp_path: Path, monkeypatch) -> None:
    src = RESULTS / stage
    folder = tmp_path / stage
    shutil.copytree(src, folder, ignore=shutil.ignore_patterns("responses.csv"))
    # The options the runs were made with: each row's input.json is the design row plus them.
    first = json.loads(next(folder.glob("*/input.json")).read_text())
    overrides = {k: v for k, v in first.items() if k not in contract.FACTORS and k not in ("profile", "seed")}
    options = driver.RunOptions(profile=first["profile"], overrides=overrides, workers=1)
    # A run that carries the commit that made it is the same run (the check ignores provenance).
    one = next(folder.glob("*/result.json"))
    result = json.loads(one.read_text())
    result["provenance"] = {"commit": "0" * 40, "dirty": True}
    one.write_text(json.dumps(result, indent=1))
    before = snapshot(folder)
    monkeypatch.setenv(driver.COMMAND_ENV, "false")  # anything that runs would fail

    out = driver.run_design(folder / "design.csv", folder, options, stream=open("/dev/null", "w"))

    rows = len(pd.read_csv(src / "design.csv"))
    assert (out.ran, out.skipped, out.failed) == (0, rows, {})
    assert (out.responses["status"] == "ok").all()
    assert snapshot(folder) == before and not (folder / driver.SUPERSEDED).exists()
    committed = pd.read_csv(src / "responses.csv")
    assert out.responses["angle_height_deg"].tolist() == pytest.approx(committed["angle_height_deg"].tolist())


def test_the_committed_calibration_resumes_as_finished(tmp_path: Path, monkeypatch, capsys) -> None:
    # results/fewer_runs_tiny/calibrate, made with the command of results/fewer_runs_tiny/README.md:
    # the same options today find its settings.json equal and every run done, so nothing runs
    # and the result is the committed one.
    from analysis.cli import main

    src = RESULTS / "fewer_runs_tiny" / "calibrate"
    out = tmp_path / "calibrate"
    shutil.copytree(src, out)
    monkeypatch.setenv(driver.COMMAND_ENV, "false")  # anything that runs would fail
    code = main(["calibrate", "--factors", "E,F,G", "--target", "19.45", "--out", str(out), "--profile", "tiny",
                 "--region", "table2", "--json"])
    assert code == 0, capsys.readouterr().err
    got = json.loads((out / "calibration.json").read_text())
    want = json.loads((src / "calibration.json").read_text())
    assert got["chosen"]["params"] == pytest.approx(want["chosen"]["params"], rel=1e-9)
    assert got["n_simulations"] == want["n_simulations"]
    assert (out / "settings.json").read_text() == (src / "settings.json").read_text()
