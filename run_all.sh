#!/usr/bin/env bash
# The main job. Until the study driver lands this runs one repose simulation at the
# paper's calibrated point and prints its angle.
#   ./run_all.sh [--profile paper|tiny] [--out DIR]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PROFILE=paper
OUT="$ROOT/results/single_run"
while [ $# -gt 0 ]; do
    case "$1" in
        --profile) PROFILE="$2"; shift 2 ;;
        --out) OUT="$2"; shift 2 ;;
        -h|--help) sed -n '2,4p' "$0"; exit 0 ;;
        *) echo "run_all.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
done
bash "$ROOT/tools/setup.sh"
mkdir -p "$OUT"
cat > "$OUT/input.json" <<JSON
{"profile": "$PROFILE", "poisson_quinoa": 0.25, "poisson_pla": 0.36, "restitution_qq": 0.38,
 "restitution_qp": 0.50, "mu_s_qq": 0.26, "mu_s_qp": 0.38, "mu_r_qq": 0.08, "mu_r_qp": 0.11}
JSON
/usr/bin/python3 "$ROOT/yade_scripts/repose.py" "$OUT/input.json" "$OUT/run"
"$ROOT/.venv/bin/python" -c "import json,sys; r=json.load(open(sys.argv[1])); print(f\"angle of repose: {r['angle_height_deg']:.2f} deg (Eq. 1), {r['angle_profile_deg']:.2f} deg (profile)\")" "$OUT/run/result.json"
