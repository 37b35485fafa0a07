"""What the study's stages share: folders, options, running a design, decisions.

Each stage writes ``<results>/<stage>/`` (the names: :mod:`analysis.layout`): ``design.csv``
(generated), the run folders, ``responses.csv`` (the driver's), its analysis as JSON,
``decisions.json``, ``stage.json`` (the options it ran with, its run counts and its
``provenance``: the project commit and whether the tree had uncommitted changes) and
``figures/``. A stage reads only the
files of earlier stages, so the chain can stop and restart anywhere; running a stage
again regenerates the same design, and the driver skips the runs already done.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis.errors import InputError
from analysis.fileio import write_if_changed
from analysis.layout import DESIGN_CSV, STAGE_JSON, stage_dir
from analysis.provenance import provenance
from analysis.study import driver
from analysis.study.config import StageConfig
from analysis.tables import jsonable


class StageFailed(Exception):
    """Runs of the stage failed: the stage stops (exit status 1) and names them."""


def write_text(path: Path, text: str) -> None:
    """Write atomically, and only if the content changes (a rerun leaves files untouched)."""
    write_if_changed(path, text)


def write_json(path: Path, obj: Any) -> None:
    """Strict JSON (NaN -> null), indented; see :func:`write_text`."""
    write_text(path, json.dumps(jsonable(obj), indent=2, allow_nan=False) + "\n")


def read_json(path: Path, stage: str) -> Any:
    """A JSON file of an earlier ``stage``; a missing one says which stage to run first."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path} is missing: run the stage '{stage}' first") from None


def read_csv(path: Path, stage: str) -> pd.DataFrame:
    """A CSV table of an earlier ``stage`` (see :func:`read_json`)."""
    if not Path(path).is_file():
        raise InputError(f"{path} is missing: run the stage '{stage}' first")
    return pd.read_csv(path)


def decision(value: Any, reason: str, override: str, automatic: bool) -> dict[str, Any]:
    """A decision record: its value, why, the flag that overrides it, automatic or given."""
    return {"value": value, "reason": reason, "override": override, "automatic": automatic}


def announce(stage: str, name: str, d: dict[str, Any]) -> None:
    """Print a decision with its reason and how to override it."""
    how = "automatic" if d["automatic"] else f"given by {d['override']}"
    print(f"[{stage}] decision: {name} = {d['value']} ({how})\n    why: {d['reason']}\n"
          f"    to override: {d['override']}")


def run_stage_design(stage: str, table: pd.DataFrame, config: StageConfig,
                     require_all: bool = True) -> pd.DataFrame:
    """Write the stage's design, run it with the driver, return ``responses.csv``.

    Parameters
    ----------
    stage
        Stage name (the folder under ``--results``).
    table
        The design table.
    config
        The stage's configuration: ``results``, ``base_seed`` and the run options.
    require_all
        Raise :class:`StageFailed` if any run failed (otherwise the caller decides).

    Returns
    -------
    pandas.DataFrame
        The design joined with the responses.
    """
    options = config.run
    folder = stage_dir(config.results, stage)
    design = folder / DESIGN_CSV
    write_text(design, table.to_csv(index=False, float_format="%.10g"))  # designs.write_table's format
    print(f"[{stage}] {len(table)} runs in {folder} (profile {options.profile})", flush=True)
    result = driver.run_design(design, folder, options, label=stage)
    print(f"[{stage}] " + driver.summary(result, "runs"), flush=True)
    write_json(folder / STAGE_JSON, {
        "stage": stage, "profile": options.profile, "overrides": options.overrides,
        "base_seed": config.base_seed, "runs": len(table), "failed": result.failed,
        "wall_time_s_total": float(np.nansum(pd.to_numeric(result.responses["wall_time_s"], errors="coerce"))),
        "provenance": provenance(),  # the commit that ran the stage (runs record their own in result.json)
    })
    if require_all and result.failed:
        raise StageFailed(f"{stage}: {len(result.failed)} of {len(table)} runs failed "
                          f"({', '.join(result.failed)}); see their driver.log; the stage needs all of them. "
                          "Run it again to retry them (finished runs are kept).")
    return result.responses


def ok_rows(responses: pd.DataFrame) -> pd.DataFrame:
    """The rows whose run finished with status ok."""
    return responses[responses["status"] == "ok"].reset_index(drop=True)
