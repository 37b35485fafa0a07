#!/usr/bin/env bash
# The model-error study's repose runs, in the order they were run (each command resumes:
# finished runs are kept, unfinished ones go on from their checkpoints, which are
# committed while a run is unfinished so that the next session can go on from it).
# Full size (50 mm chassis, `fast` profile): about 3 h of one core per six-sphere run
# and about 8 h per twelve-sphere run on this 2-core machine; reduced heap: 1-2 min each.
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=.venv/bin/python
# the extension's inputs and the bench tests before and after (tiny profile, minutes)
"$PY" -m analysis model-error derive
"$PY" -m analysis model-error bench
# the 2 x 2 of grain and inputs on the reduced heap, 12 seeds per cell
for v in measured shape_only inputs_only extended; do
    "$PY" -m analysis model-error run "$v" --heap reduced --profile fast --seeds 12 --workers 1
done
# full size: the error against 28.14 deg before and after (a run left alone on the machine
# goes faster with --threads 2: extended_03 was resumed that way from t = 1.65 s)
"$PY" -m analysis model-error run extended --profile fast --seeds 3 --workers 2
"$PY" -m analysis model-error run measured --profile fast --seeds 3 --workers 2
"$PY" -m analysis model-error summary
"$PY" -m analysis stage report --results results
