#!/usr/bin/env bash
# The test command: sets up (idempotently), then runs pytest.
#   ./run_tests.sh            fast analysis tests + small YADE runs, on both cores (default, < 20 min)
#   ./run_tests.sh --slow     the slow tests only (long YADE runs)
#   other arguments go to pytest
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bash "$ROOT/tools/setup.sh"
cd "$ROOT"
if [ "${1:-}" = "--slow" ]; then
    shift
    exec .venv/bin/python -m pytest -m slow "$@"
fi
exec .venv/bin/python -m pytest -m "not slow" -n 2 --dist loadfile "$@"
