#!/usr/bin/env bash
# One complete `paper`-profile run (E = 390 / 2350 MPa, 0.20 T_R, 50 mm chassis, fed at
# 3,000 grains/s until the heap is full) at the paper's calibrated point, seed 101: the
# full-size reference that the `fast` runs at the same point are compared with
# (benchmarks/bench_profiles.py, benchmarks/fidelity.py study paper_point).
# It takes hours at one thread: run it again to resume from its checkpoint
# (run/checkpoint.yade.gz, committed while the run is unfinished so that the next
# session can go on from it).
set -euo pipefail
cd "$(dirname "$0")/../.."
/usr/bin/python3 yade_scripts/repose.py results/paper_full/input.json results/paper_full/run
