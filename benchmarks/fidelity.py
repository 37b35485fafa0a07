"""Fidelity of the `fast` profile: the command line of :mod:`analysis.study.fidelity`.

Usage::

    .venv/bin/python benchmarks/fidelity.py [--study NAME ...] [--workers N] [--seeds N] [--target-ci DEG] [--out DIR] [--report-only]

The studies, their points and groups, and what the tables hold are described in
``analysis/study/fidelity.py`` (the package holds them because the report titles its
tables with them; the runs go through the study driver).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from analysis import contract
from analysis.errors import InputError
from analysis.paths import RESULTS
from analysis.study import fidelity


def main(argv: list[str] | None = None) -> int:
    """Run (or resume) the studies, then tabulate every finished run; 1 when none has finished."""
    ap = argparse.ArgumentParser(description=fidelity.__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=fidelity.__doc__)
    ap.add_argument("--study", action="append", choices=sorted(fidelity.STUDIES),
                    help="studies to run (repeatable; default all, in the order above)")
    ap.add_argument("--workers", type=int, help="runs at a time (default: one per core)")
    ap.add_argument("--seeds", type=int, help="seeds per point (default: the study's; with --target-ci the most)")
    ap.add_argument("--target-ci", type=float, metavar="DEG",
                    help=f"add seed pairs ({fidelity.MIN_SEEDS} first, then {fidelity.SEED_STEP} at a time) "
                         "until every paired difference's 95 %% half width is at most DEG")
    ap.add_argument("--out", type=Path, default=RESULTS / "fidelity", help="folder (default %(default)s)")
    ap.add_argument("--report-only", action="store_true", help="tabulate the finished runs, run nothing")
    args = ap.parse_args(argv)
    if args.seeds is not None and args.seeds < 2:
        ap.error(f"--seeds: {args.seeds} is below 2 (a paired interval needs two pairs)")
    if args.target_ci is not None and not args.target_ci > 0:
        ap.error(f"--target-ci: {args.target_ci} is not a positive half width in degrees")
    if not args.report_only:
        try:
            for name in args.study or list(fidelity.STUDIES):
                fidelity.run_study(name, args.out, args.workers, args.seeds, args.target_ci)
        except (InputError, contract.ContractError) as exc:  # e.g. a group's folder held by another driver
            print(f"error: {exc}", file=sys.stderr)
            return 2
    text = fidelity.write_tables(args.out)
    if text is None:
        print(f"no finished runs under {args.out}", file=sys.stderr)
        return 1
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
