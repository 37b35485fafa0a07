#!/usr/bin/env bash
# Idempotent set-up shared by run_all.sh and run_tests.sh: Debian's yade and a
# .venv with the pinned analysis stack. Safe to run again; does nothing when done.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

if ! command -v yade >/dev/null 2>&1 || [ ! -d /usr/lib/x86_64-linux-gnu/yade-double/py ]; then
    echo "setup: installing Debian's yade (apt-get)" >&2
    as_root apt-get update -q
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -q --no-install-recommends yade
fi

VENV="$ROOT/.venv"
STAMP="$VENV/.requirements.installed"
if [ ! -x "$VENV/bin/python" ] || ! cmp -s "$ROOT/requirements.txt" "$STAMP"; then
    echo "setup: creating $VENV with pinned packages" >&2
    PY="${PYTHON:-python3}"
    if ! "$PY" -m venv "$VENV" 2>/dev/null; then
        DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -q --no-install-recommends python3-venv
        "$PY" -m venv "$VENV"
    fi
    "$VENV/bin/python" -m pip install -q --disable-pip-version-check -r "$ROOT/requirements.txt"
    cp "$ROOT/requirements.txt" "$STAMP"
fi
# The analysis package, installed editable from pyproject.toml, so that
# `.venv/bin/python -m analysis` works from any folder and sees edits at once.
# Re-done when pyproject.toml changes (or a venv made by an older set-up lacks it).
PSTAMP="$VENV/.pyproject.installed"
if ! cmp -s "$ROOT/pyproject.toml" "$PSTAMP" || ! "$VENV/bin/python" -c 'import analysis' 2>/dev/null; then
    echo "setup: installing the analysis package (editable)" >&2
    rm -f "$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/quinoa_dem_repo.pth"
    "$VENV/bin/python" -m pip install -q --disable-pip-version-check --no-deps -e "$ROOT"
    cp "$ROOT/pyproject.toml" "$PSTAMP"
fi
