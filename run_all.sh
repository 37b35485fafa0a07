#!/usr/bin/env bash
# The whole study: set-up, then `python -m analysis chain` with this script's arguments as
# they are (the options, their defaults and --help are the chain's, declared once in
# analysis/cli.py and the stage modules). The chain runs the stages in order, each reading
# only the files of the stages before it under the results folder:
#   pb        Plackett-Burman screening (13 runs)      -> significant factors
#   steepest  steepest ascent over them (6 runs)       -> best step
#   bbd       Box-Behnken around it (15 runs)           -> reduced model -> calibrated point
#   verify    3 runs at that point                     -> errors, t-test
#   report    results/report.md
# Run it again to resume: finished runs are skipped, half-finished ones resume from
# their checkpoints, and the report is rewritten even when a stage stops early.
#   ./run_all.sh --help      every option
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bash "$ROOT/tools/setup.sh"
exec "$ROOT/.venv/bin/python" -m analysis chain "$@"
