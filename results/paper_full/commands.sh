#!/usr/bin/env bash
# One complete `paper`-profile run (E = 390 / 2350 MPa, 0.20 T_R, 50 mm chassis, fed at
# 3,000 grains/s until the heap is full) at the paper's calibrated point, seed 101: the
# full-size reference that the `fast` runs at the same point are compared with
# (benchmarks/bench_profiles.py, benchmarks/fidelity.py study paper_point).
# It takes hours at one thread.  Paused at t = 1.8 s under the rolling model before
# issue 18; its checkpoint was removed from the tree (no checkpoint is committed) and
# the run belongs to the old model: it is not to be resumed.
set -euo pipefail
cd "$(dirname "$0")/../.."
/usr/bin/python3 yade_scripts/repose.py results/paper_full/input.json results/paper_full/run
