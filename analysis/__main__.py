"""Command line: ``python -m analysis COMMAND ...``.

Each command lives in its own module, imported only when it is invoked, and
exposes ``add_arguments(parser)`` and ``main(args) -> int``.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from analysis.errors import InputError

# command -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "design": ("analysis.designs", "write design tables (pb, steepest, bbd, verify) as CSV"),
    "screen": ("analysis.screening", "Plackett-Burman screening of a table with responses"),
    "rsm": ("analysis.rsm", "quadratic response surface, ANOVA, reduction, solve for a target"),
    "verify": ("analysis.verification", "relative errors and t-test of repeated runs vs. a measured value"),
    "figures": ("analysis.figures", "write the PNG figures of a stage"),
    "discrepancy": ("analysis.discrepancy", "model-error study: what explains simulated vs. measured"),
    "model-error": ("analysis.model_error", "model-error study: repose runs with measured inputs, before and after the extension"),
    "calibrate": ("analysis.calibrate", "sequential calibration to a measured angle in few runs, with the consistent set"),
    "run": ("analysis.driver", "run every row of a design table (one per-run process per row; resumable)"),
    "stage": ("analysis.stages", "one stage of the study (pb, steepest, bbd, verify, report); run_all.sh runs them all"),
}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Top-level parser; the sub-parser of ``command`` (if given) is filled by its module."""
    parser = argparse.ArgumentParser(prog="python -m analysis", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (module_name, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            importlib.import_module(module_name).add_arguments(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    command = next((a for a in argv if a in COMMANDS), None)
    args = build_parser(command).parse_args(argv)
    module = importlib.import_module(COMMANDS[args.command][0])
    try:
        return int(module.main(args) or 0)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # Output piped into e.g. `head`: stop quietly, as Unix tools do.
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
