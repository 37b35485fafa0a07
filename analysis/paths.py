"""Every path of the project, derived from the repository root (never the working directory)."""
from __future__ import annotations

from pathlib import Path

ROOT: Path = Path(__file__).resolve().parents[1]
YADE_SCRIPTS: Path = ROOT / "yade_scripts"
DOE_TABLES: Path = ROOT / "doe_tables"
RESULTS: Path = ROOT / "results"
BENCHMARKS: Path = ROOT / "benchmarks"

FACTORS_CSV: Path = DOE_TABLES / "factors.csv"
MEASURED_CSV: Path = DOE_TABLES / "measured.csv"
REFERENCE_CSV: Path = DOE_TABLES / "reference.csv"  # the paper's reported results (analysis/reference.py)
REPOSE_SCRIPT: Path = YADE_SCRIPTS / "repose.py"
RUN_ALL: Path = ROOT / "run_all.sh"  # the whole study (set-up, then the stages of analysis/study/stages/)

# Debian's python that sees yade (module form: opens no network port).
YADE_PYTHON: Path = Path("/usr/bin/python3")

# Design tables written by ``python -m analysis design`` (committed).
PB_CSV: Path = DOE_TABLES / "pb.csv"
STEEPEST_CSV: Path = DOE_TABLES / "steepest.csv"
BBD_CSV: Path = DOE_TABLES / "bbd.csv"
VERIFY_CSV: Path = DOE_TABLES / "verify.csv"
