"""The report, ``<results>/report.md``, written from the study's files only (one module per section).

``python -m analysis stage report [--results DIR]`` (:func:`write_report`)

For each stage that has run: the design with its responses (the analogues of the
paper's Tables 3, 5, 6), the screening and ANOVA tables (Tables 4, 7, 8), the regression
equation in actual units, the calibrated parameters beside the paper's (0.26, 0.38,
0.08) and the measured coefficients (``doe_tables/measured.csv``), the verification,
every figure, the run costs, every decision with its reason and override, and a list of
where this study differs from the paper and what that means. Stages not run yet are
named as such. The paper's numbers below are transcribed from its tables and text
(``tests/data/`` and ``analysis/PAPER_CHECK.md`` check them).

After them, three sections from the side studies, each from its files under the results
folder only, and each naming the command that makes a missing file ("not run yet: ..."):

* *Speed*: ``fidelity/fidelity.csv`` (``benchmarks/fidelity.py``), one table per study
  with its largest paired difference, and ``speed/profiles.json``
  (``benchmarks/bench_profiles.py --json``), the fast profile's figures against the
  paper profile's with their ratio.
* *Fewer runs*: ``calibrate/calibration.json`` (``python -m analysis calibrate``) beside
  the chain's own runs and verification, and ``calibration_benchmark/fake_benchmark.md``
  (``benchmarks/bench_calibrate.py``) included.
* *Model error*: ``model_error/summary.json`` (``python -m analysis model-error
  summary``), and ``model_error/bench.md`` and ``model_error/cause.md`` (hand-written)
  included as they are, their headings moved two levels down.

Provenance: the report lists the commits its runs came from (``provenance`` of each
run's ``result.json`` where recorded, "not recorded" otherwise; :mod:`analysis.report.provenance`).

Modules: ``markdown`` (the toolkit), ``files`` (the study's files), and one per
section: ``differences``, ``decisions``, ``screening``, ``steepest``, ``bbd``, ``verify``,
``costs``, ``speed`` (with ``settling``), ``calibration``, ``model_error``, ``provenance``. The paper's
reference values are :data:`analysis.contract.PAPER`. The report imports no benchmark:
what it needs of one lives in the package (e.g. :mod:`analysis.fidelity_studies`). It reads the
study's files, named by :mod:`analysis.layout`, and imports nothing of :mod:`analysis.study`.
"""
from __future__ import annotations

import time
from pathlib import Path

from analysis import contract
from analysis.fileio import write_if_changed
from analysis.layout import REPORT_MD
from analysis.report.bbd import bbd_section
from analysis.report.calibration import calibration_section
from analysis.report.costs import costs_section
from analysis.report.decisions import decisions_section
from analysis.report.differences import differences
from analysis.report.files import load_study
from analysis.report.model_error import model_error_section
from analysis.report.provenance import provenance_section
from analysis.report.screening import pb_section
from analysis.report.speed import fidelity_section, profiles_section, speed_section
from analysis.report.steepest import steepest_section
from analysis.report.verify import verify_section

__all__ = ["build_report", "write_report", "load_study", "differences", "decisions_section", "pb_section",
           "steepest_section", "bbd_section", "verify_section", "costs_section", "speed_section",
           "fidelity_section", "profiles_section", "calibration_section", "model_error_section",
           "provenance_section"]


def build_report(results: Path) -> str:
    """The whole report as markdown."""
    factors = contract.factors()
    study = load_study(results)
    steepest = study["steepest"]["analysis"]
    target = steepest["target"] if steepest else contract.measured_angle()
    measured = contract.measured_angle()
    where = ("the measured repose angle, `doe_tables/measured.csv`" if target == measured else
             f"given with --target; the measured repose angle is {measured:g}°")
    lines = ["# Calibration of quinoa DEM parameters on the repose angle: study report", "",
             f"Written by `python -m analysis stage report` on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} "
             f"from the files under `{results.name}/`; regenerate it instead of editing it. Target: {target:g}° "
             f"({where}). Angles are the paper's Eq. (1), θ = arctan(2l/D), with l the heap's apex, unless a "
             "column says otherwise. Each run gives three readings:", "",
             *[f"- `{k}`{' (the response)' if k == contract.RESPONSE else ''}: {v}."
               for k, v in contract.readings().items()], "",
             "Runs made before the apex reading was adopted (on the study's first rolling model) have no apex "
             "reading: their Eq. (1) angle is the median of the five highest grain tops.", "",
             "## Where this study differs from the paper", "",
             *[f"- {t}" for t in differences(study, factors, results)], "",
             "## Decisions", "", *decisions_section(study), "",
             "## 1. Plackett–Burman screening", "", *pb_section(study["pb"], factors, results), "",
             "## 2. Steepest ascent", "", *steepest_section(study["steepest"], results), "",
             "## 3. Box–Behnken design and response surface", "", *bbd_section(study["bbd"], results), "",
             "## 4. Calibrated parameters and verification", "",
             *verify_section(study["verify"], study, factors, results), "",
             "## Run costs", "", *costs_section(study), "",
             "## Speed: the fast profile against the paper profile", "", *speed_section(results), "",
             "## Fewer runs: sequential calibration against the full chain", "",
             *calibration_section(results, study, factors), "",
             "## Model error: what the simulation gets wrong", "", *model_error_section(results), "",
             "## Provenance: the code that made the runs", "", *provenance_section(results), ""]
    return "\n".join(lines)


def write_report(results: Path) -> Path:
    """Write ``<results>/report.md`` (only if its text changes); its path."""
    path = Path(results) / REPORT_MD
    write_if_changed(path, build_report(Path(results)))
    return path
