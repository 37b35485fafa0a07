"""The results layout: the name of every stage folder and of every file the study writes and the report reads.

Beside :mod:`analysis.paths` (where the repository's folders are), this module says what a
results folder holds; it imports nothing of the package, so every layer may take names from it.

A results folder (``results/`` or ``--results``)::

    <stage>/                     one per stage of :data:`STAGES`
        design.csv               the stage's design (generated)
        responses.csv            the design joined with the responses (the driver's)
        <analysis>.json          the stage's analysis (:data:`STAGE_ANALYSIS`)
        decisions.json           every decision with its reason and override
        stage.json               the options it ran with, its run counts, its provenance
        figures/*.png
        <run_id>/                one run (:data:`RUN_FILES`, and while it runs the checkpoints)
        _superseded/             run folders of rows that changed, moved aside by the driver
    fidelity/, profile_check/,   side studies of the profiles (benchmarks/fidelity.py):
    calibrated_point/            fidelity_runs.csv, fidelity.csv, fidelity.md
    calibrate/calibration.json   the sequential calibration
    model_error/summary.json     the model-error study
    speed/profiles.json          the cost per run of the profiles
    report.md

The YADE side (``yade_scripts/repose.py``) cannot import this package: it spells the run
folder's names again, and ``tests/test_layout.py`` checks that both spellings are equal.
"""
from __future__ import annotations

from pathlib import Path

__all__ = ["STAGES", "STAGE_ANALYSIS", "DESIGN_CSV", "RESPONSES", "DECISIONS_JSON", "STAGE_JSON", "FIGURES",
           "INPUT_JSON", "PARAMS_JSON", "RESULT_JSON", "HEAP_CSV", "TRACE_CSV", "YADE_LOG", "DRIVER_LOG",
           "CHECKPOINT", "COMPACT_STATE", "RUN_FILES", "SUPERSEDED", "FIDELITY", "PROFILE_CHECK",
           "CALIBRATED_POINT", "FIDELITY_CSV", "FIDELITY_RUNS_CSV", "FIDELITY_MD", "CALIBRATE", "CALIBRATION_JSON",
           "MODEL_ERROR", "MODEL_ERROR_SUMMARY", "SPEED", "PROFILES_JSON", "REPORT_MD", "stage_dir"]

# The chain's stages, in order; each is a folder of the results folder.
STAGES: tuple[str, ...] = ("pb", "steepest", "bbd", "verify")
# The analysis file of each stage.
STAGE_ANALYSIS: dict[str, str] = {"pb": "screening.json", "steepest": "steepest.json", "bbd": "rsm.json",
                                  "verify": "verify.json"}

# Files of a stage folder (and of any driver folder: design.csv, responses.csv).
DESIGN_CSV = "design.csv"
RESPONSES = "responses.csv"
DECISIONS_JSON = "decisions.json"
STAGE_JSON = "stage.json"
FIGURES = "figures"

# Files of a run folder <driver folder>/<run_id>/.
INPUT_JSON = "input.json"     # the row's parameters as the driver wrote them
PARAMS_JSON = "params.json"   # repose.py's echo of the parameters it read
RESULT_JSON = "result.json"   # written last: a run is finished when it is there
HEAP_CSV = "heap.csv"
TRACE_CSV = "trace.csv"
YADE_LOG = "yade.log"
DRIVER_LOG = "driver.log"
CHECKPOINT = "checkpoint.yade.gz"  # repose.py's CHECKPOINT: YADE's, never committed
COMPACT_STATE = "state.npz"        # repose.py's STATE: what git holds of an in-flight run
# What a finished run commits (never a checkpoint).
RUN_FILES: tuple[str, ...] = (RESULT_JSON, HEAP_CSV, TRACE_CSV, YADE_LOG, DRIVER_LOG, INPUT_JSON, PARAMS_JSON)
# Run folders of rows that changed, moved aside by the driver (never read as results).
SUPERSEDED = "_superseded"

# Side studies of the profiles (analysis.study.fidelity), each a folder of the results folder.
FIDELITY = "fidelity"
PROFILE_CHECK = "profile_check"
CALIBRATED_POINT = "calibrated_point"
FIDELITY_CSV = "fidelity.csv"            # per study, point and group: means and paired differences
FIDELITY_RUNS_CSV = "fidelity_runs.csv"  # one row per run
FIDELITY_MD = "fidelity.md"

# Other studies' folders and the file of each that the report reads.
CALIBRATE = "calibrate"                # python -m analysis calibrate --out results/calibrate
CALIBRATION_JSON = "calibration.json"
MODEL_ERROR = "model_error"            # python -m analysis model-error
MODEL_ERROR_SUMMARY = "summary.json"
SPEED = "speed"                        # benchmarks/bench_profiles.py --json
PROFILES_JSON = "profiles.json"

REPORT_MD = "report.md"


def stage_dir(results: Path, stage: str) -> Path:
    """``<results>/<stage>``."""
    return Path(results) / stage
