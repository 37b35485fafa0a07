#!/bin/bash
# The runs of yade_scripts/BENCH_TESTS.md, "Shape of the rim: n spheres" (tiny profile, seed 1).
# Each job: NAME then the arguments of bench_tests.py (run with --profile tiny, nice -n 19).  A job writes
# results/bench_tests/rim_spheres/NAME.json (the script's JSON line) and NAME.time (wall, user and system
# seconds of /usr/bin/time; created when the job starts, so that two runners never take the same job).
# Usage: benchmarks/rim_spheres_run.sh [JOBS-IN-PARALLEL] [NAME-FILTER-REGEX]
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
here="$repo/results/bench_tests/rim_spheres"
par=${1:-4}
filter=${2:-.}
jobs() {  # the theory check first, then the rolling lines, sliding, drops; the glued-plate planar runs last
  for n in 6 12 24; do
    echo "planar_rolling_qp_mu0_n$n rolling --pair qp --repeats 6 --planar --set mu_r_qp=0 --set grain_spheres=$n"
  done
  for n in 6 12 24; do  # released level on chosen edges: the end (0) and the two beside the broad side's middle
    for k in $(printf '%s\n' 0 $((n / 4 - 1)) $((n / 4)) | sort -un); do
      echo "planar_rolling_qp_mu0_edge${k}_n$n rolling --pair qp --repeats 1 --planar --rest-edge $k --set mu_r_qp=0 --set grain_spheres=$n"
    done
    for mu in 0.03 0.10 0.19; do
      echo "rolling_qp_edge$((n / 4))_mu${mu}_n$n rolling --pair qp --repeats 1 --rest-edge $((n / 4)) --set mu_r_qp=$mu --set grain_spheres=$n"
    done
  done
  for n in 6 12 24; do
    for mu in 0.03 0.10 0.19; do
      echo "rolling_qp_mu${mu}_n$n rolling --pair qp --repeats 4 --set mu_r_qp=$mu --set grain_spheres=$n"
    done
    echo "drop_qp_n$n drop --pair qp --repeats 10 --set grain_spheres=$n"
    echo "drop_qp_flat_n$n drop --pair qp --repeats 1 --orientation flat --set grain_spheres=$n"
    echo "drop_qp_pointdown_n$n drop --pair qp --repeats 1 --orientation pointdown --set grain_spheres=$n"
    echo "drop_qq_n$n drop --pair qq --repeats 10 --set grain_spheres=$n"
    echo "sliding_qp_n$n sliding --pair qp --repeats 5 --set grain_spheres=$n"
  done
  for n in 6 12 24; do
    for mu in 0.05 0.19; do
      echo "rolling_qq_mu${mu}_n$n rolling --pair qq --repeats 6 --set mu_r_qq=$mu --set grain_spheres=$n"
    done
    echo "sliding_qq_n$n sliding --pair qq --repeats 5 --set grain_spheres=$n"
  done
  for n in 6 12 24; do
    echo "planar_rolling_qq_mu0_n$n rolling --pair qq --repeats 4 --planar --set mu_r_qq=0 --set grain_spheres=$n"
  done
}
one() {
  name=$1; shift
  ( set -C; : > "$here/$name.time" ) 2> /dev/null || { echo "$name: taken or done before"; return 0; }
  if /usr/bin/time -f '%e %U %S' -o "$here/$name.time" nice -n 19 /usr/bin/python3 "$repo/yade_scripts/bench_tests.py" \
      "$@" --profile tiny > "$here/$name.out" 2> "$here/$name.err"; then
    tail -n 1 "$here/$name.out" > "$here/$name.json" && rm -f "$here/$name.out" "$here/$name.err"
    echo "$name: $(cat "$here/$name.time")"
  else
    echo "$name: FAILED, see $name.err and $name.time (remove both to run it again)"
  fi
}
export -f one; export here repo
jobs | grep -E "$filter" | xargs -r -P "$par" -L 1 bash -c 'one "$@"' _
