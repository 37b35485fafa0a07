"""Committed run folders are still finished runs: the driver skips them, runs nothing, moves nothing.

A refactor must never make a finished run look like another one (it would be superseded
and run again, for hours). The folders are copied from results/ as committed; a result
that carries another commit in its ``provenance`` is still the same run.  Runs of
older rolling models are another model: they must not pass for today's.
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


def copy_finished(src: Path, folder: Path) -> list[str]:
    """Copy the finished run folders of ``src`` and its design rows of them; their run_ids."""
    design = pd.read_csv(src / "design.csv")
    done = [r for r in design["run_id"] if (src / r / "result.json").is_file()]
    for r in done:
        shutil.copytree(src / r, folder / r)
    design[design["run_id"].isin(done)].to_csv(folder / "design.csv", index=False)
    return done


def run_committed(folder: Path, monkeypatch, as_made: bool = False) -> driver.DesignResult:
    """The driver on ``folder`` with the options its runs were made with; nothing may run.

    ``as_made``: also give, as overrides, the settings whose profile value has changed since
    (the time step fraction, the rest threshold and the rolling model of the runs before the
    quinoa-quinoa fix), so that the rows ask for exactly the runs the folders hold.
    """
    # Each row's input.json is the design row plus the options.
    first = json.loads(next(folder.glob("*/input.json")).read_text())
    overrides = {k: v for k, v in first.items() if k not in contract.FACTORS and k not in ("profile", "seed")}
    if as_made:
        echo = json.loads(next(folder.glob("*/result.json")).read_text())["params"]
        today = contract.PROFILES[first["profile"]]
        overrides |= {k: echo[k] for k in contract.SETTINGS
                      if k not in overrides and k != "seed" and k in echo and echo[k] != today.get(k)}
        # A setting younger than the runs counts as its legacy value there (the rolling model: the spring).
        overrides |= {k: spec.legacy for k, spec in contract.SETTINGS.items()
                      if k not in overrides and k not in echo and spec.legacy is not None
                      and spec.legacy != today.get(k)}
    options = driver.RunOptions(profile=first["profile"], overrides=overrides, workers=1)
    monkeypatch.setenv(driver.COMMAND_ENV, "false")  # anything that runs would fail
    return driver.run_design(folder / "design.csv", folder, options, stream=open("/dev/null", "w"))


def test_the_driver_skips_a_committed_run_folder_as_complete(tmp_path: Path, monkeypatch) -> None:
    # Runs of the capped rolling spring (the fast-against-paper comparison), asked for with the
    # settings they were made with (0.20 T_R, rest at 1e-4: today's profile differs).
    src = RESULTS / "profile_check_old_model" / "profile" / "fast"
    folder = tmp_path / "fast"
    folder.mkdir()
    done = copy_finished(src, folder)
    assert len(done) >= 2
    # A run that carries another commit is the same run (the check ignores provenance).
    one = folder / done[0] / "result.json"
    result = json.loads(one.read_text())
    assert "provenance" in result
    result["provenance"] = {"commit": "0" * 40, "dirty": True}
    one.write_text(json.dumps(result, indent=1))
    before = snapshot(folder)

    out = run_committed(folder, monkeypatch, as_made=True)

    assert (out.ran, out.skipped, out.failed) == (0, len(done), {})
    assert (out.responses["status"] == "ok").all()
    assert snapshot(folder) == before and not (folder / driver.SUPERSEDED).exists()
    for r in done:
        angle = json.loads((src / r / "result.json").read_text())["angle_height_deg"]
        assert out.responses.set_index("run_id").at[r, "angle_height_deg"] == pytest.approx(angle)


@pytest.mark.parametrize("stage", ["model_error/measured", "fidelity/timestep/dt0.20"])
def test_runs_of_the_first_rolling_model_are_not_taken_for_todays(stage: str, tmp_path: Path,
                                                                   monkeypatch) -> None:
    # Their params echo the old rolling settings (rolling_stiffness_factor, rolling_young_*): today
    # the same design row is another model, so it is not skipped as finished (here nothing can run,
    # so every row fails and the old folders are kept aside, never overwritten).
    src = RESULTS / stage
    folder = tmp_path / stage
    shutil.copytree(src, folder, ignore=shutil.ignore_patterns("responses.csv"))
    echo = json.loads(next(folder.glob("*/result.json")).read_text())["params"]
    assert "rolling_stiffness_factor" in echo and "rolling_stability" not in echo
    first = json.loads(next(folder.glob("*/input.json")).read_text())
    old_settings = {k for k in first if k not in contract.SPECS and k != "profile"}
    for f in folder.glob("*/input.json"):  # the options as given then, less the settings that are gone
        f.write_text(json.dumps({k: v for k, v in json.loads(f.read_text()).items() if k not in old_settings}))
    out = run_committed(folder, monkeypatch)
    assert out.skipped == 0 and len(out.failed) == len(pd.read_csv(src / "design.csv"))
    kept = [p for p in folder.rglob("result.json")]
    assert len(kept) == len(pd.read_csv(src / "design.csv"))  # every old result is still there


def test_runs_before_the_quinoa_quinoa_fix_are_not_taken_for_todays(tmp_path: Path, monkeypatch) -> None:
    # The profile comparison ran at 0.20 T_R and a rest threshold of 1e-4; today's profiles run
    # 0.25 T_R and 1e-3 (with the quinoa-quinoa rolling fix): the same design rows asked with
    # today's options are other runs, never skipped as finished, and the old folders are kept aside.
    src = RESULTS / "profile_check_old_model" / "profile" / "fast"
    folder = tmp_path / "fast"
    folder.mkdir()
    done = copy_finished(src, folder)[:3]
    design = pd.read_csv(folder / "design.csv")
    design[design["run_id"].isin(done)].to_csv(folder / "design.csv", index=False)
    out = run_committed(folder, monkeypatch)
    assert out.skipped == 0 and len(out.failed) == len(done)
    assert len(list(folder.rglob("result.json"))) >= len(done)  # every old result is still there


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
