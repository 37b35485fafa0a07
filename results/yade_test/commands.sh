#!/usr/bin/env bash
# The two YADE-test measurements committed in this folder (run from the repo root).
set -euo pipefail
# 1. A full run of a reduced heap at the paper's moduli and time step: 500 grains, 20 mm
#    chassis 10 mm under the outlet (the `tiny` geometry), the paper's calibrated point.
.venv/bin/python benchmarks/bench_repose.py --profile paper \
    --set n_grains=500 --set chassis_diameter=0.02 --set outlet_height=0.01 --set funnel_top_diameter=0.024 \
    --set mu_s_qq=0.26 --set mu_s_qp=0.38 --set mu_r_qq=0.08 \
    --out results/yade_test/reduced_heap --json > results/yade_test/reduced_heap.bench.json
# 2. The `paper` profile (7,000 grains, 50 mm chassis, E = 390 MPa, 0.20 T_R) for its first
#    1.0 s of simulated time: generation, the stream through the outlet, the first heap.
.venv/bin/python benchmarks/bench_repose.py --profile paper --span 1.0 \
    --set mu_s_qq=0.26 --set mu_s_qp=0.38 --set mu_r_qq=0.08 \
    --out results/yade_test/paper_shortened --json > results/yade_test/paper_shortened.bench.json
