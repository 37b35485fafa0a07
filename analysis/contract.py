"""The contract between the analysis package and the simulator: the one module that reads ``yade_scripts/``.

The two Pythons of the project meet only through files (a run's ``input.json`` in,
``result.json`` out).  What both sides must agree on is declared once, in
``yade_scripts/params.py`` (it runs under Debian's python3 inside YADE, and is pure
Python); this module loads that file **by path** (no ``sys.path`` edit) and hands its
declarations to the package:

* the eight factors (:data:`FACTORS`, and :func:`factors`, the ``doe_tables/factors.csv``
  table *checked* against ``params.FACTORS``: a disagreement stops with both files named);
* the settings and profiles (:data:`SETTINGS`, :data:`PROFILES`, :data:`DEFAULT_PROFILE`,
  :data:`REDUCED_HEAP`), validation (:func:`resolve`, :class:`ParamError`) and the one
  "same run?" check (:func:`same_run`);
* the result keys of ``result.json`` (:data:`RESULT_COLUMNS`, :data:`RESPONSE`);
* the measured values (:func:`measured_angle`, :func:`measured_coefficients`, from
  ``doe_tables/measured.csv``) and the paper's results (:data:`PAPER`, :data:`PAPER_OPTIMUM`,
  :func:`eq5`, from ``doe_tables/reference.csv``).

``tests/test_layers.py`` fails when any other module of ``analysis/``, ``tests/`` or
``benchmarks/`` reads ``yade_scripts/`` itself; tests of the scripts' pure-Python
modules load them through :func:`yade_module`.
"""
from __future__ import annotations

import importlib.util
import os
import sys
from functools import lru_cache
from pathlib import Path
from types import ModuleType
from typing import Any

import pandas as pd

from analysis import reference
from analysis.measured import load_measured, lookup
from analysis.paths import FACTORS_CSV, MEASURED_CSV, YADE_SCRIPTS
from analysis.tables import read_factors

__all__ = [
    "ContractError", "yade_module", "yade_env", "params", "FACTORS", "FACTOR_NAMES", "SETTINGS", "SPECS", "PROFILES",
    "DEFAULT_PROFILE", "REDUCED_HEAP", "ParamError", "resolve", "same_run", "RESULT_COLUMNS", "RESPONSE", "readings",
    "factors", "check_factors", "middle_levels", "measured_angle", "measured_coefficients", "MEASURED_OF",
    "PAPER", "PAPER_OPTIMUM", "EQ5_TERMS", "eq5",
]


class ContractError(RuntimeError):
    """The two sides of the contract disagree (e.g. ``factors.csv`` and ``params.FACTORS``)."""


def yade_module(name: str) -> ModuleType:
    """A module of ``yade_scripts/`` loaded by file path (once per process).

    Parameters
    ----------
    name
        File stem, e.g. ``params`` or ``heapmeasure``. Only modules importable without
        YADE make sense here (``params``, ``heapmeasure``, ``runfiles``; ``repose`` loads
        YADE lazily).

    Returns
    -------
    module
        Registered in ``sys.modules`` as ``yade_scripts_<name>`` (dataclasses look their
        module up there), never as the bare ``name``.
    """
    key = f"yade_scripts_{name}"
    if key in sys.modules:
        return sys.modules[key]
    path = YADE_SCRIPTS / f"{name}.py"
    spec = importlib.util.spec_from_file_location(key, path)
    if spec is None or spec.loader is None:
        raise ContractError(f"{path}: cannot be loaded as a module")
    module = importlib.util.module_from_spec(spec)
    sys.modules[key] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[key]
        raise
    return module


def yade_env(threads: int = 1) -> dict[str, str]:
    """The environment of a Debian-python process that imports ``yade_scripts``' modules by name.

    Parameters
    ----------
    threads
        ``OMP_NUM_THREADS`` of the process.

    Returns
    -------
    dict
        ``os.environ`` with ``PYTHONPATH`` = ``yade_scripts/`` (how code given to YADE's
        python with ``-c`` finds ``params`` and ``quinoa``, without editing ``sys.path``).
    """
    return dict(os.environ, OMP_NUM_THREADS=str(threads), PYTHONPATH=str(YADE_SCRIPTS))


params: ModuleType = yade_module("params")

FACTORS: dict[str, Any] = params.FACTORS
FACTOR_NAMES: tuple[str, ...] = tuple(params.FACTORS)
SETTINGS: dict[str, Any] = params.SETTINGS
SPECS: dict[str, Any] = params.SPECS
PROFILES: dict[str, dict[str, Any]] = params.PROFILES
DEFAULT_PROFILE: str = params.DEFAULT_PROFILE
REDUCED_HEAP: dict[str, Any] = params.REDUCED_HEAP
ParamError: type[Exception] = params.ParamError
resolve = params.resolve


def same_run(echo: Any, resolved: dict[str, Any]) -> bool:
    """The one "same run?" check: ``params.same_run`` of ``yade_scripts/params.py``.

    Parameters
    ----------
    echo
        The ``params`` echo of a run folder's ``result.json`` or ``params.json``.
    resolved
        ``resolve(raw)`` of the run asked for.

    Returns
    -------
    bool
        True when the folder holds that run. Only the inputs count: the provenance of a
        result (``result["provenance"]``, the commit that made it) is not part of the
        echo, so a new commit never makes a finished run look like another one.
    """
    return bool(params.same_run(echo, resolved))


# Keys of result.json that the driver copies into responses.csv (in this order).
RESULT_COLUMNS: tuple[str, ...] = (
    "stop_reason", "angle_height_deg", "angle_profile_deg", "angle_top5_deg", "heap_height_mm",
    "heap_height_top5_mm", "grains_generated",
    "grains_on_chassis", "grains_removed", "simulated_time_s", "steps", "time_step_s", "wall_time_s",
    "peak_memory_mb", "profile", "yade_version", "cpu_time_s", "rolling_fix_cpu_s", "profile_effective")
RESPONSE: str = "angle_height_deg"  # the paper's Eq. (1) angle [deg], the study's response


def readings() -> dict[str, str]:
    """The three angle readings of a heap and their definitions (``heapmeasure.READINGS``)."""
    return dict(yade_module("heapmeasure").READINGS)


def check_factors(table: pd.DataFrame, source: Path | str = FACTORS_CSV) -> None:
    """Fail loudly when a factors table and ``params.FACTORS`` disagree.

    Parameters
    ----------
    table
        :func:`analysis.tables.read_factors` output (indexed by symbol).
    source
        Where the table came from (for the message).

    Raises
    ------
    ContractError
        A parameter name that ``params.FACTORS`` lacks, or one of its factors missing,
        a symbol other than the one ``params.FACTORS`` documents, or a middle level
        (low + high) / 2 other than ``params.TABLE2_MIDDLE``'s; the message names both files.
    """
    names = list(table["name"])
    where = f"{source} and {YADE_SCRIPTS / 'params.py'} (FACTORS) disagree"
    unknown = [n for n in names if n not in FACTORS]
    missing = [n for n in FACTORS if n not in names]
    if unknown or missing:
        raise ContractError(f"{where}: only in the table: {', '.join(unknown) or 'none'}; "
                            f"only in params.FACTORS: {', '.join(missing) or 'none'}")
    for symbol, name in zip(table.index, names):
        documented = str(FACTORS[name].doc).split(":", 1)[0].strip()
        if documented and documented != symbol:
            raise ContractError(f"{where}: {name} is factor {symbol} in the table, {documented} in params.FACTORS")
    for name, centre in zip(names, table["centre"]):
        middle = params.TABLE2_MIDDLE.get(name)
        if middle is None or abs(float(middle) - float(centre)) > 1e-9:
            raise ContractError(f"{source} and {YADE_SCRIPTS / 'params.py'} (TABLE2_MIDDLE) disagree: "
                                f"{name}'s middle level is {float(centre):g} in the table, {middle} in params")


@lru_cache(maxsize=4)
def _factors(path: str) -> pd.DataFrame:
    table = read_factors(path)
    check_factors(table, path)
    return table


def factors(path: Path | str = FACTORS_CSV) -> pd.DataFrame:
    """``doe_tables/factors.csv`` (or ``path``), read and checked against ``params.FACTORS``.

    Returns
    -------
    pandas.DataFrame
        As :func:`analysis.tables.read_factors` (a copy: callers may change it).

    Raises
    ------
    InputError
        The file is unreadable or malformed.
    ContractError
        It disagrees with ``params.FACTORS`` (see :func:`check_factors`).
    """
    return _factors(str(path)).copy()


def middle_levels(path: Path | str = FACTORS_CSV) -> dict[str, float]:
    """Table 2's middle level of every factor [actual units], by parameter name."""
    t = factors(path)
    return {name: round(float(c), 10) for name, c in zip(t["name"], t["centre"])}


# Which measured coefficient each factor is (quantity, pair in measured.csv).
MEASURED_OF: dict[str, tuple[str, str]] = {
    "C": ("restitution", "quinoa-quinoa"), "D": ("restitution", "quinoa-PLA"),
    "E": ("static_friction", "quinoa-quinoa"), "F": ("static_friction", "quinoa-PLA"),
    "G": ("rolling_friction", "quinoa-quinoa"), "H": ("rolling_friction", "quinoa-PLA"),
}


def measured_angle(path: Path | str = MEASURED_CSV) -> float:
    """The measured repose angle [deg] of ``doe_tables/measured.csv`` (28.14, the paper's)."""
    return lookup(load_measured(path), "repose_angle")


def measured_coefficients(path: Path | str = MEASURED_CSV) -> dict[str, float]:
    """The measured contact coefficients by parameter name (C-H of Table 2; not A, B)."""
    measured = load_measured(path)
    t = factors()
    return {t.at[sym, "name"]: lookup(measured, q, pair) for sym, (q, pair) in MEASURED_OF.items()}


# Eq. (5)'s terms in the paper's order, and their rows of doe_tables/reference.csv.
EQ5_TERMS: dict[str, str] = {"1": "paper_eq5_1", "E": "paper_eq5_E", "F": "paper_eq5_F", "G": "paper_eq5_G",
                             "E:F": "paper_eq5_EF", "E:G": "paper_eq5_EG", "E^2": "paper_eq5_E2", "F^2": "paper_eq5_F2"}


def eq5() -> dict[str, float]:
    """The coefficients of the paper's reduced Eq. (5) [deg per actual unit], by term (``1`` the intercept)."""
    return {term: reference.value(row) for term, row in EQ5_TERMS.items()}


def _eq5_text(coef: dict[str, float]) -> str:
    """Eq. (5) as the paper prints it: θ = −14.25 + 37.88E + … − 173.86F²."""
    shown = {"1": "", "E:F": "EF", "E:G": "EG", "E^2": "E²", "F^2": "F²"}
    text = f"θ = {'−' if coef['1'] < 0 else ''}{abs(coef['1']):.2f}"
    for term, c in list(coef.items())[1:]:
        text += f" {'−' if c < 0 else '+'} {abs(c):.2f}{shown.get(term, term)}"
    return text


def _by_symbol(prefix: str, symbols: str) -> dict[str, float]:
    return {s: reference.value(f"{prefix}_{s}") for s in symbols}


def _paper() -> dict[str, Any]:
    """The paper's results from ``doe_tables/reference.csv`` (each row names its table or section)."""
    coef = eq5()
    return {
        "significant": ["E", "F", "G"],  # the text after Table 4 (a finding, not a number)
        "effect": _by_symbol("paper_effect", "ABCDEFGH"),  # Table 4 [deg]
        "contribution_pct": _by_symbol("paper_contribution", "ABCDEFGH"),  # Table 4 [%]
        "best_step": int(reference.value("paper_best_step")),  # Table 5
        "best_step_point": _by_symbol("paper_best_step", "EFG"),
        "bbd_levels": {s: (reference.value(f"paper_bbd_low_{s}"), reference.value(f"paper_bbd_high_{s}"))
                       for s in "EFG"},  # Table 6
        "reduced_terms": [t for t in coef if t != "1"],  # Table 8 = Eq. (5)'s terms
        "reduced_fit": {k: reference.value(f"paper_reduced_{k}")
                        for k in ("r2", "r2_adj", "r2_pred", "cv_pct", "adeq_precision", "lack_of_fit_p")},
        "equation": _eq5_text(coef),
        "optimum": _by_symbol("paper_optimum", "EFG"),
        "middle": _by_symbol("paper_middle", "ABCDH"),
        "verification": [reference.value(f"paper_verification_{i}") for i in (1, 2, 3)],
        "mean_relative_error_pct": reference.value("paper_mean_relative_error_pct"),
    }


# The paper's results (sources in doe_tables/reference.csv), in the shape the report reads.
PAPER: dict[str, Any] = _paper()


def _paper_optimum() -> dict[str, float]:
    t = factors()
    point = {**PAPER["middle"], **PAPER["optimum"]}
    return {t.at[sym, "name"]: float(point[sym]) for sym in t.index}


# The paper's calibrated point by parameter name (E, F, G of the abstract, the others
# at the middle levels it names): where results/paper_full runs.
PAPER_OPTIMUM: dict[str, float] = _paper_optimum()

