#!/usr/bin/env bash
# The whole study: set-up, then the chain of stages (python -m analysis stage NAME),
# each reading only the files of the stages before it under the results folder:
#   pb        Plackett-Burman screening (13 runs)      -> significant factors
#   steepest  steepest ascent over them (6 runs)       -> best step
#   bbd       Box-Behnken around it (15 runs)           -> reduced model -> calibrated point
#   verify    3 runs at that point                     -> errors, t-test
#   report    results/report.md
# Run it again to resume: finished runs are skipped, half-finished ones resume from
# their checkpoints, and the report is rewritten even when a stage stops early.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

usage() {
    local profile
    profile="$(python3 -c 'import sys; sys.path.insert(0, sys.argv[1]); import params; print(params.DEFAULT_PROFILE)' \
        "$ROOT/yade_scripts" 2>/dev/null || echo "DEFAULT_PROFILE of yade_scripts/params.py")"
    cat <<EOF
usage: ./run_all.sh [options]

Runs (or resumes) the calibration study and writes RESULTS/report.md.

Study:
  --profile NAME         simulation profile of yade_scripts/params.py (default: $profile)
  --workers N            simulations at a time on this machine (default: one per core)
  --timeout SECONDS      wall-time limit of one simulation (default: none)
  --scheduler ADDRESS    run the simulations on a Dask distributed scheduler instead
  --target DEG           measured repose angle to calibrate to (default: 28.14, doe_tables/measured.csv)
  --stop-after STAGE     pb, steepest, bbd or verify: stop after it (the report is still written)
  --results DIR          study folder (default: results/)
  --set KEY=VALUE        a params.py setting for every simulation, e.g. --set max_time_s=20 (repeatable)
  --base-seed N          base of the per-run seeds (default 20240501, as doe_tables/)

Overrides of the automatic decisions (each printed with its reason and written into the report):
  --significant E,F,G    factors kept by the screening (stage pb)
  --screen-alpha A       significance level of the screening (default 0.05)
  --start E=..,F=..      start of the steepest-ascent path (default: from the effects' signs)
  --end E=..,F=..        end of the path
  --best-step K          the step that centres the Box-Behnken design (default: lowest relative error)
  --reduce-alpha A       level of the model reduction (default 0.10)
  --rule centre|reference, --reference E=..,F=..,G=..
                         which point of the target surface (default: closest to the design centre)
  --optimum E=..,F=..,G=..  the calibrated point itself

  -h, --help             this help

Each stage can also be run alone: .venv/bin/python -m analysis stage NAME --help
EOF
}

COMMON=() TARGET=() PB=() STEEP=() BBD=() STOP_AFTER="" RESULTS="$ROOT/results"
need() { [ $# -ge 2 ] || { echo "run_all.sh: $1 needs a value (see --help)" >&2; exit 2; }; }
while [ $# -gt 0 ]; do
    case "$1" in
        -h|--help) usage; exit 0 ;;
        --profile|--workers|--timeout|--scheduler|--set|--base-seed) need "$@"; COMMON+=("$1" "$2"); shift 2 ;;
        --results) need "$@"; RESULTS="$2"; shift 2 ;;
        --target) need "$@"; TARGET=(--target "$2"); shift 2 ;;
        --stop-after) need "$@"; STOP_AFTER="$2"; shift 2 ;;
        --significant) need "$@"; PB+=(--significant "$2"); shift 2 ;;
        --screen-alpha) need "$@"; PB+=("$1" "$2"); shift 2 ;;
        --start|--end|--best-step) need "$@"; STEEP+=("$1" "$2"); shift 2 ;;
        --reduce-alpha|--rule|--reference|--optimum) need "$@"; BBD+=("$1" "$2"); shift 2 ;;
        *) echo "run_all.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
done
case "$STOP_AFTER" in
    ""|pb|steepest|bbd|verify) ;;
    *) echo "run_all.sh: --stop-after: '$STOP_AFTER' is not a stage (pb, steepest, bbd, verify)" >&2; exit 2 ;;
esac

bash "$ROOT/tools/setup.sh"
PY="$ROOT/.venv/bin/python"
report() { "$PY" -m analysis stage report --results "$RESULTS"; }

for stage in pb steepest bbd verify; do
    case "$stage" in
        pb) extra=("${PB[@]}") ;;
        steepest) extra=("${TARGET[@]}" "${STEEP[@]}") ;;
        bbd) extra=("${TARGET[@]}" "${BBD[@]}") ;;
        verify) extra=("${TARGET[@]}") ;;
    esac
    echo "== stage $stage" >&2
    status=0
    "$PY" -m analysis stage "$stage" --results "$RESULTS" "${COMMON[@]}" "${extra[@]}" || status=$?
    if [ "$status" -ne 0 ]; then
        echo "run_all.sh: stage $stage stopped (exit $status); writing the report of what is done" >&2
        report || true
        exit "$status"
    fi
    [ "$stage" = "$STOP_AFTER" ] && break
done
report
