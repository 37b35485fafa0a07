"""The study's stages as commands: one (``stage NAME``), or all in order and the report (``chain``, ``run_all.sh``).

Exit status of a stage: 0 done, 1 runs failed (named on stderr), 130 interrupted; bad
input raises :class:`~analysis.errors.InputError`. The chain stops at the first stage
that does not end with 0, writes the report of what is done and returns that status.

The report belongs to the layer above the study (:mod:`analysis.report`), so it is passed
in as a :data:`ReportWriter`; so is the wording of a bad-input message, which names the
command line's flags (:mod:`analysis.cli`).
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable

from analysis.errors import InputError
from analysis.study.config import ChainConfig, ReportConfig, StageConfig
from analysis.study.stages import bbd, pb, steepest, verify
from analysis.study.stages.common import StageFailed

# results folder -> the report written there (analysis.report.write_report)
ReportWriter = Callable[[Path], Path]
# (stage, error) -> the message the user reads
Explain = Callable[[str, InputError], str]

STAGE_MAIN: dict[str, Callable] = {"pb": pb.main, "steepest": steepest.main, "bbd": bbd.main, "verify": verify.main}


def run_stage(name: str, config: StageConfig) -> int:
    """Run one stage; failed runs give exit status 1 with their names, Ctrl-C 130."""
    try:
        return int(STAGE_MAIN[name](config) or 0)
    except StageFailed as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted: the runs in flight were killed; run the stage again to resume", file=sys.stderr)
        return 130


def report(config: ReportConfig, write_report: ReportWriter) -> int:
    """Write ``<results>/report.md`` and say where."""
    print(f"[report] wrote {write_report(config.results)}")
    return 0


def _report_after_stop(results: Path, write_report: ReportWriter) -> None:
    """The report of what is done, after a stage stopped; its own failure is said, not raised."""
    try:
        print(f"[report] wrote {write_report(results)}")
    except Exception as exc:  # the stage's exit status is the one that counts; say why there is no report
        print(f"error: the report could not be written: {type(exc).__name__}: {exc}", file=sys.stderr)


def run_chain(config: ChainConfig, write_report: ReportWriter, explain: Explain) -> int:
    """Run the stages in order (stopping after ``config.stop_after``), then the report; the first failure's status.

    Parameters
    ----------
    config
        Every stage's configuration.
    write_report
        Writes the report of a results folder and returns its path.
    explain
        The message of a stage's bad input (exit status 2), as the user reads it.
    """
    for name, stage in config.stages().items():
        print(f"== stage {name}", file=sys.stderr, flush=True)
        try:
            status = run_stage(name, stage)
        except InputError as exc:
            print(f"error: {explain(name, exc)}", file=sys.stderr)
            status = 2
        if status != 0:
            print(f"run_all.sh: stage {name} stopped (exit {status}); writing the report of what is done",
                  file=sys.stderr)
            _report_after_stop(config.results, write_report)
            return status
        if name == config.stop_after:
            break
    return report(ReportConfig(results=config.results), write_report)
