"""The commands that simulate nothing: ``design``, ``screen``, ``rsm``, ``verify``, ``figures``, ``discrepancy``.

Each takes its configuration (:mod:`analysis.study.config`), calls :mod:`analysis.stats`
and :mod:`analysis.figures`, prints its result (text, or JSON with ``as_json``) and returns
the exit status 0; bad input raises :class:`~analysis.errors.InputError` before anything is
printed or written.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from analysis import contract, figures
from analysis.errors import InputError
from analysis.stats import designs, discrepancy, joining, rsm, screening, verification
from analysis.study import discrepancy_io
from analysis.study.config import (BbdDesignConfig, DesignConfig, DiscrepancyConfig, HeapFiguresConfig, PbDesignConfig,
                                   RsmConfig, RsmFiguresConfig, ScreenConfig, ScreenFiguresConfig,
                                   SteepestDesignConfig, SteepestFiguresConfig, VerifyConfig, VerifyDesignConfig,
                                   check_rule)
from analysis.tables import jsonable, numeric_column, print_json, read_factors, read_table


# ------------------------------------------------------------------------------ design

def design_table(config: DesignConfig) -> pd.DataFrame:
    """The design table of a ``design KIND`` configuration (:mod:`analysis.stats.designs`)."""
    factors = contract.factors(config.factors_csv)
    if isinstance(config, PbDesignConfig):
        return designs.plackett_burman(factors, list(config.factors) if config.factors else None,
                                       list(config.dummies), config.centre, config.base_seed, config.matrix)
    if isinstance(config, SteepestDesignConfig):
        return designs.steepest_ascent(factors, list(config.factors), list(config.start), config.steps,
                                       step=config.step, direction=config.direction, coded_step=config.coded_step,
                                       base_seed=config.base_seed)
    if isinstance(config, BbdDesignConfig):
        return designs.box_behnken(factors, list(config.factors), config.low, config.high, config.centre,
                                   config.base_seed)
    if isinstance(config, VerifyDesignConfig):
        return designs.verification(factors, config.point, config.repeats, config.base_seed)
    raise TypeError(f"not a design configuration: {type(config).__name__}")


def write_design(table: pd.DataFrame, out: Path) -> None:
    """Write a design table as CSV (``%.10g`` numbers), creating the folder."""
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False, float_format="%.10g")


def design_command(config: DesignConfig) -> int:
    """Build the design table and write it to ``config.out``."""
    table = design_table(config)
    write_design(table, config.out)
    print(f"wrote {config.out} ({len(table)} runs)")
    return 0


# ------------------------------------------------------------------------------ screen

def screening_of(config: ScreenConfig) -> dict:
    """:func:`analysis.stats.screening.screen` of the configuration's table."""
    return screening.screen(read_table(config.table), config.response,
                            None if config.factors is None else list(config.factors),
                            None if config.dummies is None else list(config.dummies), config.alpha)


def screen_command(config: ScreenConfig) -> int:
    """Run the screening and print it."""
    result = screening_of(config)
    if config.as_json:
        print_json(result)
        return 0
    eff = screening.effects_table(result)
    print(f"Screening of '{config.response}' ({result['n_factorial']} factorial + {result['n_centre']} centre runs)")
    print(eff[["symbol", "effect", "sum_sq", "contribution_pct", "t", "p_value", "rank"]]
          .to_string(index=False, float_format="%.4g"))
    print(f"significant at alpha={config.alpha} ({result['significance_basis']}): "
          f"{', '.join(result['significant']) or 'none'}")
    ln = result["lenth"]
    print(f"Lenth: PSE={ln['pse']:.4g}, ME={ln['me']:.4g}, significant: {', '.join(ln['significant']) or 'none'}")
    c = result["curvature"]
    if c["n_centre"]:
        print(f"curvature: centre {c['centre_mean']:.4g} vs factorial {c['factorial_mean']:.4g}, "
              f"p={c['p_value'] if c['p_value'] is None else format(c['p_value'], '.4g')}")
    return 0


# ------------------------------------------------------------------------------ rsm

def factors_optional(path: Path) -> pd.DataFrame | None:
    """The factors table if the file exists (it only maps symbols to column names for ``rsm``)."""
    return read_factors(path) if Path(path).is_file() else None


def rsm_command(config: RsmConfig) -> int:
    """Fit, reduce, optionally solve, and print (``rsm``)."""
    table = read_table(config.table)
    check_rule(config.rule, config.reference)
    result = rsm.analyse(table, config.response, list(config.factors), config.alpha, config.target,
                         config.reference, factors_optional(config.factors_csv), config.require_lack_of_fit,
                         config.level)
    if config.as_json:
        print_json(result)
        return 0
    for key in ("full", "reduced"):
        r = result[key]
        print(f"== {key} model: {' + '.join(r['terms'])}")
        anova = pd.DataFrame(r["anova"]).T[["sum_sq", "df", "F", "p_value"]]
        print(anova.to_string(float_format="%.4g"))
        print(f"R2={r['r2']:.4f} adjR2={r['r2_adj']:.4f} predR2={r['r2_pred']:.4f} std.dev={r['std_dev']:.4f} "
              f"CV%={r['cv_pct']:.3f} AdeqPrec={r['adeq_precision']:.3f} LOF p={r['lack_of_fit_p']}")
        eq = " ".join(f"{v:+.4g}" + ("" if t == "Intercept" else f"*{t}") for t, v in r["coef_actual"].items())
        print(f"actual units: {config.response} = {eq}")
        if r["diagnostics"]["influential"]:
            print(f"influential runs: {', '.join(r['diagnostics']['influential'])}")
    if "optimum" in result:
        o = result["optimum"]
        pts = ", ".join(f"{s}={o[s]:.4g}" for s in result["factors"])
        print(f"optimum ({o['rule']}): {pts}; predicted {o['predicted']:.4g}, "
              f"{100 * o['prediction_interval_level']:g}% PI [{o['prediction_interval'][0]:.4g}, "
              f"{o['prediction_interval'][1]:.4g}]")
        if o["solution_set"]:
            print("solution set extent: " + ", ".join(f"{s} {lo:.4g}..{hi:.4g}"
                                                      for s, (lo, hi) in o["solution_set"].items()))
    return 0


# ------------------------------------------------------------------------------ verify

def verify_command(config: VerifyConfig) -> int:
    """Compute and print the verification statistics."""
    r = verification.verify(read_table(config.table), config.response, config.measured, config.alpha)
    if config.as_json:
        print_json(r)
        return 0
    errs = ", ".join(f"{e:.3f}" for e in r["relative_errors_pct"])
    print(f"relative errors %: {errs}")
    print(f"mean relative error {r['mean_relative_error_pct']:.3f} % (s.e. {r['error_of_mean_pct']:.3f}); "
          f"error of the mean {r['relative_error_of_mean_pct']:.3f} %")
    print(f"mean {r['mean']:.4g} vs measured {r['measured']:.4g}: t={r['t']:.3f}, df={r['df']}, "
          f"p={r['t_test_p']:.4g}")
    return 0


# ------------------------------------------------------------------------------ figures

FiguresConfig = ScreenFiguresConfig | SteepestFiguresConfig | RsmFiguresConfig | HeapFiguresConfig


def rsm_figures(config: RsmFiguresConfig) -> list[Path]:
    """Response surfaces of the reduced model's interactions, predicted vs actual, residuals, target trace."""
    table = read_table(config.table)
    symbols = list(config.factors)
    factors = factors_optional(config.factors_csv)
    full = rsm.fit_table(table, config.response, symbols, factors, config.require_lack_of_fit)
    reduced = rsm.backward_eliminate(full, config.alpha, config.require_lack_of_fit)
    written = []
    for t in reduced.terms:
        if len(t) == 2 and t[0] != t[1]:
            i, j = t
            written.append(figures.surface(reduced, i, j, config.response,
                                           config.out / f"surface_{symbols[i]}_{symbols[j]}.png"))
    written.append(figures.pred_vs_actual(reduced, config.response, config.out / "pred_vs_actual.png"))
    written.append(figures.residual_plots(reduced, config.out / "residuals.png"))
    if config.target is not None:
        check_rule(config.rule, config.reference)
        ref = None if config.reference is None else full.coding.code(
            np.array([config.reference.get(s, np.nan) for s in symbols]))
        if ref is not None and not np.all(np.isfinite(ref)):
            raise InputError(f"`reference`: give exactly one value per factor ({', '.join(symbols)})")
        opt = rsm.solve_target(reduced, config.target, ref, config.level)
        if len(symbols) >= 2:
            written.append(figures.target_trace(reduced, opt, config.out / "target_trace.png"))
    return written


def figure_files(config: FiguresConfig) -> list[Path]:
    """Write the figures of a ``figures STAGE`` configuration; their paths."""
    if isinstance(config, HeapFiguresConfig):
        return [figures.heap_plot(config.run_dir, config.target, config.out / "heap.png")]
    if isinstance(config, ScreenFiguresConfig):
        return [figures.pareto(screening_of(config), config.out / "pareto.png")]
    if isinstance(config, SteepestFiguresConfig):
        table = read_table(config.table)
        y = numeric_column(table, config.response)
        step = numeric_column(table, "step") if "step" in table.columns else np.arange(1, len(y) + 1)
        if len(y) < 2:
            raise InputError("a steepest-ascent plot needs at least 2 steps")
        return [figures.steepest_plot(step, y, config.measured, config.response, config.out / "steepest.png")]
    if isinstance(config, RsmFiguresConfig):
        return rsm_figures(config)
    raise TypeError(f"not a figures configuration: {type(config).__name__}")


def figures_command(config: FiguresConfig) -> int:
    """Write the stage's figures and list them."""
    written = figure_files(config)
    if config.as_json:
        print_json({"written": [str(p) for p in written]})
    else:
        for p in written:
            print(p)
    return 0


# ------------------------------------------------------------------------------ discrepancy

def discrepancy_command(config: DiscrepancyConfig) -> int:
    """Run the model-error comparison on two files and print the result."""
    measured, simulated, per_run = discrepancy_io.read_pair(config.measured, config.simulated, config.ignore,
                                                            config.quantity, config.pair)
    table, conditions, sources, unmatched = joining.join_tables(measured, simulated, config.encodings)
    result = discrepancy.analyse(table, conditions, config.alpha, sources)
    result["unmatched"] = unmatched
    result["per_run_columns"] = per_run
    if config.as_json:
        print(json.dumps(jsonable(result), indent=2, allow_nan=False))
    else:
        print(discrepancy_io.format_summary(result))
    return 0
