"""The study's stages, in order: ``python -m analysis stage NAME [options]``.

``pb``        Plackett–Burman screening → significant factors
``steepest``  steepest ascent over them → best step
``bbd``       Box–Behnken around it → reduced quadratic model → calibrated point
``verify``    repeats at that point → errors, t-test
``report``    ``<results>/report.md`` from the stage files

Each stage reads only earlier stages' files under ``--results`` and can be run again:
the designs are regenerated identically and the driver skips finished runs. Every
automatic decision is printed with its reason and the flag that overrides it.
Exit status: 0 done, 1 runs failed (named), 2 bad input or an earlier stage missing.
``run_all.sh`` runs them all.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from analysis.study.stages.common import StageFailed

# stage -> (module, one-line help)
STAGE_MODULES: dict[str, tuple[str, str]] = {
    "pb": ("analysis.study.stages.pb", "Plackett-Burman screening: run, screen, decide the significant factors"),
    "steepest": ("analysis.study.stages.steepest", "steepest ascent over the significant factors: run, best step"),
    "bbd": ("analysis.study.stages.bbd", "Box-Behnken around the best step: run, response surface, calibrated point"),
    "verify": ("analysis.study.stages.verify", "repeats at the calibrated point: errors and t-test"),
    "report": ("analysis.stages.report", "write results/report.md from the stage files"),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """One sub-command per stage."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = __doc__
    sub = parser.add_subparsers(dest="stage", metavar="STAGE")
    sub.required = True
    for name, (module, help_text) in STAGE_MODULES.items():
        importlib.import_module(module).add_arguments(sub.add_parser(name, help=help_text, description=help_text))


def main(args: argparse.Namespace) -> int:
    """Run the stage; failed runs give exit status 1 with their names."""
    try:
        return int(importlib.import_module(STAGE_MODULES[args.stage][0]).main(args) or 0)
    except StageFailed as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted: the runs in flight were killed; run the stage again to resume", file=sys.stderr)
        return 130
