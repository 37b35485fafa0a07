"""The command line: ``python -m analysis COMMAND ...`` (the one layer that parses options).

Each command is a pair of functions here: ``_<command>_arguments(parser)`` declares its
options, ``_<command>(args)`` turns them into calls of the package and prints. The
statistics (``analysis.stats``) never see an option; the study (``analysis.study``) and
the report (``analysis.report``) are called with plain values.

Exit status: 0 done; 1 runs failed (named); 2 bad input (one line on stderr, nothing run).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pandas as pd

from analysis import contract, figures, report
from analysis.errors import InputError
from analysis.fileio import atomic_write
from analysis.layout import MODEL_ERROR_SUMMARY
from analysis.measured import load_measured, lookup
from analysis.paths import FACTORS_CSV, MEASURED_CSV, RESULTS
from analysis.stats import designs, discrepancy, joining, rsm, screening, verification
from analysis.study import calibrate, discrepancy_io, driver, extension, model_error, stages
from analysis.study.stages import bbd, common, pb, steepest, verify
from analysis.tables import (jsonable, numeric_column, parse_assignments, parse_floats, parse_list, print_json,
                             read_factors, read_table)

Arguments = Callable[[argparse.ArgumentParser], None]
Run = Callable[[argparse.Namespace], int]


# ------------------------------------------------------------------------------ design

def _design_arguments(parser: argparse.ArgumentParser) -> None:
    """Sub-commands ``pb``, ``steepest``, ``bbd``, ``verify``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = designs.__doc__
    sub = parser.add_subparsers(dest="kind", metavar="KIND")
    sub.required = True

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--base-seed", type=int, required=True, help="base of the per-run seeds")
        p.add_argument("--out", type=Path, required=True, help="CSV file to write")
        p.add_argument("--factors-csv", type=Path, default=FACTORS_CSV, help="factors table (default %(default)s)")

    p = sub.add_parser("pb", help="Plackett-Burman screening design + centre points",
                       description="Plackett-Burman design for the factors (default all of the factors "
                       "table) and dummy columns, e.g. A-H + J,K,L in 12 runs, plus centre points.")
    p.add_argument("--factors", help="real factors, comma-separated (default: all in the factors table)")
    p.add_argument("--dummies", default=",".join(designs.DUMMIES_DEFAULT), help="dummy columns (default %(default)s)")
    p.add_argument("--centre", type=int, default=1, help="centre points (default %(default)s)")
    p.add_argument("--matrix", choices=designs.PB_MATRICES, default="paper",
                   help="paper: Table 3's rows and signs; generated: pyDOE3's (default %(default)s)")
    common(p)

    p = sub.add_parser("steepest", help="steepest-ascent path",
                       description="Points along a line from --start: either --step (actual increments "
                       "per step) or --direction (coded units) with --coded-step.")
    p.add_argument("--factors", required=True, help="moved factors, e.g. E,F,G")
    p.add_argument("--start", required=True, help="actual values at step 1, e.g. 0.2,0.31,0.04")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--step", help="actual increment per step, e.g. 0.1,0.07,0.03")
    g.add_argument("--direction", help="direction in coded units, e.g. the effects 10.79,3.62,9.21")
    p.add_argument("--coded-step", type=float, default=1.0,
                   help="coded step of the leading factor with --direction (default %(default)s)")
    p.add_argument("--steps", type=int, required=True, help="number of points on the path")
    common(p)

    p = sub.add_parser("bbd", help="Box-Behnken design (k >= 3)",
                       description="Box-Behnken design; coded -1/+1 are --low/--high (default the "
                       "factors table's range).")
    p.add_argument("--factors", required=True, help="design factors, e.g. E,F,G")
    p.add_argument("--low", help="actual values at -1, e.g. 0.20,0.31,0.04")
    p.add_argument("--high", help="actual values at +1, e.g. 0.40,0.45,0.10")
    p.add_argument("--centre", type=int, default=3, help="centre points (default %(default)s)")
    common(p)

    p = sub.add_parser("verify", help="repeats at one point",
                       description="Repeated runs at one point with distinct seeds; factors not "
                       "given are at their middle level.")
    p.add_argument("--point", required=True, help="actual values, e.g. E=0.26,F=0.38,G=0.08")
    p.add_argument("--repeats", type=int, default=3, help="number of runs (default %(default)s)")
    common(p)


def write_design(table: pd.DataFrame, out: Path) -> None:
    """Write a design table as CSV (``%.10g`` numbers), creating the folder."""
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False, float_format="%.10g")


def _design(args: argparse.Namespace) -> int:
    """Build the requested design and write it to ``--out``."""
    factors = contract.factors(args.factors_csv)
    if args.kind == "pb":
        symbols = parse_list(args.factors, "--factors") if args.factors else None
        table = designs.plackett_burman(factors, symbols, parse_list(args.dummies, "--dummies"),
                                        args.centre, args.base_seed, args.matrix)
    elif args.kind == "steepest":
        symbols = parse_list(args.factors, "--factors")
        table = designs.steepest_ascent(
            factors, symbols, parse_floats(args.start, "--start"), args.steps,
            step=parse_floats(args.step, "--step") if args.step else None,
            direction=parse_floats(args.direction, "--direction") if args.direction else None,
            coded_step=args.coded_step, base_seed=args.base_seed,
        )
    elif args.kind == "bbd":
        symbols = parse_list(args.factors, "--factors")
        table = designs.box_behnken(
            factors, symbols,
            parse_floats(args.low, "--low") if args.low else None,
            parse_floats(args.high, "--high") if args.high else None,
            args.centre, args.base_seed,
        )
    else:
        table = designs.verification(factors, parse_assignments(args.point, "--point"), args.repeats,
                                     args.base_seed)
    write_design(table, args.out)
    print(f"wrote {args.out} ({len(table)} runs)")
    return 0


# ------------------------------------------------------------------------------ screen

def _screen_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``python -m analysis screen``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = screening.__doc__
    parser.add_argument("table", type=Path, help="CSV: run_id, coded columns (-1/0/+1), the response")
    parser.add_argument("--response", required=True, help="response column, e.g. angle_height_deg")
    parser.add_argument("--factors", help="real factors, comma-separated (default: symbol-named columns)")
    parser.add_argument("--dummies", help="dummy columns for the error (default: J,K,L if present; '' for none)")
    parser.add_argument("--alpha", type=float, default=0.05, help="significance level (default %(default)s)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def _screening_of(args: argparse.Namespace) -> dict:
    """:func:`analysis.stats.screening.screen` of the table and options of ``screen`` (or ``figures screen``)."""
    return screening.screen(
        read_table(args.table), args.response,
        parse_list(args.factors, "--factors") if args.factors is not None else None,
        parse_list(args.dummies, "--dummies") if args.dummies is not None else None,
        args.alpha,
    )


def _screen(args: argparse.Namespace) -> int:
    """Run the screening and print it."""
    result = _screening_of(args)
    if args.json:
        print_json(result)
        return 0
    eff = screening.effects_table(result)
    print(f"Screening of '{args.response}' ({result['n_factorial']} factorial + {result['n_centre']} centre runs)")
    print(eff[["symbol", "effect", "sum_sq", "contribution_pct", "t", "p_value", "rank"]]
          .to_string(index=False, float_format="%.4g"))
    print(f"significant at alpha={args.alpha} ({result['significance_basis']}): "
          f"{', '.join(result['significant']) or 'none'}")
    ln = result["lenth"]
    print(f"Lenth: PSE={ln['pse']:.4g}, ME={ln['me']:.4g}, significant: {', '.join(ln['significant']) or 'none'}")
    c = result["curvature"]
    if c["n_centre"]:
        print(f"curvature: centre {c['centre_mean']:.4g} vs factorial {c['factorial_mean']:.4g}, "
              f"p={c['p_value'] if c['p_value'] is None else format(c['p_value'], '.4g')}")
    return 0


# ------------------------------------------------------------------------------ rsm

def _rsm_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``python -m analysis rsm``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = rsm.__doc__
    parser.add_argument("table", type=Path, help="CSV: actual-unit factor columns and the response")
    parser.add_argument("--response", required=True, help="response column")
    parser.add_argument("--factors", required=True,
                        help="factor symbols, e.g. E,F,G; actual values from the column named by the "
                             "parameter (factors table, e.g. mu_s_qq) if present, else by the symbol")
    parser.add_argument("--alpha", type=float, default=0.10,
                        help="backward-elimination significance level (default %(default)s)")
    parser.add_argument("--target", type=float, help="solve the reduced model for this response")
    parser.add_argument("--rule", choices=("centre", "reference"), default="centre",
                        help="which point of the target surface: closest to the design centre (default) "
                             "or to --reference")
    parser.add_argument("--reference", help="reference point in actual units, e.g. E=0.468,F=0.545,G=0.141")
    parser.add_argument("--level", type=float, default=0.95, help="prediction-interval coverage (default %(default)s)")
    parser.add_argument("--no-lack-of-fit", action="store_true",
                        help="allow tables without replicated points (lack_of_fit_p is then null)")
    parser.add_argument("--factors-csv", type=Path, default=FACTORS_CSV,
                        help="factors table used to find parameter-named columns (default %(default)s)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def _factors_optional(path: Path) -> pd.DataFrame | None:
    """The factors table if the file exists (it only maps symbols to column names for ``rsm``)."""
    return read_factors(path) if Path(path).is_file() else None


def _rsm(args: argparse.Namespace) -> int:
    """Fit, reduce, optionally solve, and print."""
    if args.target is None and args.reference:
        raise InputError("--reference needs --target")
    result = rsm.analyse(
        read_table(args.table), args.response, parse_list(args.factors, "--factors"), args.alpha,
        args.target, common.parse_reference(args.rule, args.reference), _factors_optional(args.factors_csv),
        not args.no_lack_of_fit, args.level,
    )
    if args.json:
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
        print(f"actual units: {args.response} = {eq}")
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

def _verify_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``python -m analysis verify``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = verification.__doc__
    parser.add_argument("table", type=Path, help="CSV with one row per repeated simulation")
    parser.add_argument("--response", required=True, help="response column, e.g. angle_height_deg")
    parser.add_argument("--measured", type=float, required=True, help="measured value, e.g. 28.14")
    parser.add_argument("--alpha", type=float, default=0.05, help="t-test level (default %(default)s)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def _verify(args: argparse.Namespace) -> int:
    """Compute and print the verification statistics."""
    r = verification.verify(read_table(args.table), args.response, args.measured, args.alpha)
    if args.json:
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

def _figures_arguments(parser: argparse.ArgumentParser) -> None:
    """Sub-commands ``screen``, ``steepest``, ``rsm``, ``heap``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = figures.__doc__
    sub = parser.add_subparsers(dest="stage", metavar="STAGE")
    sub.required = True

    p = sub.add_parser("screen", help="Pareto chart of standardised effects",
                       description="pareto.png from a Plackett-Burman table (options as `screen`).")
    p.add_argument("table", type=Path)
    p.add_argument("--response", required=True)
    p.add_argument("--factors")
    p.add_argument("--dummies")
    p.add_argument("--alpha", type=float, default=0.05)
    p.add_argument("--out", type=Path, required=True, help="folder for the PNGs")
    p.add_argument("--json", action="store_true", help="print the written paths as JSON")

    p = sub.add_parser("steepest", help="response and relative error per step",
                       description="steepest.png from a steepest-ascent table with responses.")
    p.add_argument("table", type=Path)
    p.add_argument("--response", required=True)
    p.add_argument("--measured", type=float, required=True, help="measured value, e.g. 28.14")
    p.add_argument("--out", type=Path, required=True, help="folder for the PNGs")
    p.add_argument("--json", action="store_true", help="print the written paths as JSON")

    p = sub.add_parser("heap", help="a simulated heap beside the target cone (Fig. 7)",
                       description="heap.png from a repose run folder (result.json, heap.csv).")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--target", type=float, default=28.14, help="measured angle [deg]")
    p.add_argument("--out", type=Path, required=True, help="folder for the PNG")
    p.add_argument("--json", action="store_true", help="print the written paths as JSON")

    p = sub.add_parser("rsm", help="response surfaces, diagnostics, target trace",
                       description="surface_*.png, pred_vs_actual.png, residuals.png and, with "
                       "--target, target_trace.png (options as `rsm`).")
    p.add_argument("table", type=Path)
    p.add_argument("--response", required=True)
    p.add_argument("--factors", required=True)
    p.add_argument("--alpha", type=float, default=0.10)
    p.add_argument("--target", type=float)
    p.add_argument("--rule", choices=("centre", "reference"), default="centre")
    p.add_argument("--reference")
    p.add_argument("--level", type=float, default=0.95)
    p.add_argument("--no-lack-of-fit", action="store_true")
    p.add_argument("--factors-csv", type=Path, default=FACTORS_CSV)
    p.add_argument("--out", type=Path, required=True, help="folder for the PNGs")
    p.add_argument("--json", action="store_true", help="print the written paths as JSON")


def _figures(args: argparse.Namespace) -> int:
    """Write the stage's figures and list them."""
    out: Path = args.out
    written: list[Path] = []
    if args.stage == "heap":
        written.append(figures.heap_plot(args.run_dir, args.target, out / "heap.png"))
    elif args.stage == "screen":
        written.append(figures.pareto(_screening_of(args), out / "pareto.png"))
    elif args.stage == "steepest":
        table = read_table(args.table)
        y = numeric_column(table, args.response)
        step = numeric_column(table, "step") if "step" in table.columns else np.arange(1, len(y) + 1)
        if len(y) < 2:
            raise InputError("a steepest-ascent plot needs at least 2 steps")
        written.append(figures.steepest_plot(step, y, args.measured, args.response, out / "steepest.png"))
    else:
        table = read_table(args.table)
        symbols = parse_list(args.factors, "--factors")
        if args.target is None and args.reference:
            raise InputError("--reference needs --target")
        factors = _factors_optional(args.factors_csv)
        full = rsm.fit_table(table, args.response, symbols, factors, not args.no_lack_of_fit)
        reduced = rsm.backward_eliminate(full, args.alpha, not args.no_lack_of_fit)
        for t in reduced.terms:
            if len(t) == 2 and t[0] != t[1]:
                i, j = t
                written.append(figures.surface(reduced, i, j, args.response,
                                               out / f"surface_{symbols[i]}_{symbols[j]}.png"))
        written.append(figures.pred_vs_actual(reduced, args.response, out / "pred_vs_actual.png"))
        written.append(figures.residual_plots(reduced, out / "residuals.png"))
        if args.target is not None:
            reference = common.parse_reference(args.rule, args.reference)
            ref = None if reference is None else full.coding.code(np.array([reference.get(s, np.nan)
                                                                             for s in symbols]))
            if ref is not None and not np.all(np.isfinite(ref)):
                raise InputError(f"--reference: give exactly one value per factor ({', '.join(symbols)})")
            opt = rsm.solve_target(reduced, args.target, ref, args.level)
            if len(symbols) >= 2:
                written.append(figures.target_trace(reduced, opt, out / "target_trace.png"))
    if args.json:
        print_json({"written": [str(p) for p in written]})
    else:
        for p in written:
            print(p)
    return 0


# ------------------------------------------------------------------------------ discrepancy

def _discrepancy_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``python -m analysis discrepancy``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = discrepancy.__doc__
    parser.add_argument("--measured", required=True, type=Path, help="CSV: condition_id, conditions..., value")
    parser.add_argument("--simulated", required=True, type=Path, help="CSV: condition_id, conditions..., value")
    parser.add_argument("--alpha", type=float, default=0.05, help="Benjamini-Hochberg level (default 0.05)")
    parser.add_argument("--encode", action="append", default=[], metavar="COL=RULE",
                        help="numeric coding of a text condition: COL=onehot or COL=a:0,b:1 (repeatable)")
    parser.add_argument("--ignore", action="append", default=[], metavar="COL",
                        help="column that is not a condition (e.g. sd, note); repeatable")
    parser.add_argument("--quantity", metavar="Q",
                        help="the measured file is in the measured-data format (doe_tables/measured.csv): take "
                             "its rows of quantity Q, measurement_id as condition_id")
    parser.add_argument("--pair", metavar="P", help="with --quantity: only the rows of this pair, e.g. quinoa-PLA")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def _discrepancy(args: argparse.Namespace) -> int:
    """Run the study on two files and print the result."""
    encodings = dict(discrepancy_io.parse_encoding(spec) for spec in args.encode)
    if args.pair is not None and args.quantity is None:
        raise InputError("--pair: only with --quantity (a measured-data file)")
    measured, simulated, per_run = discrepancy_io.read_pair(args.measured, args.simulated, tuple(args.ignore),
                                                            args.quantity, args.pair)
    table, conditions, sources, unmatched = joining.join_tables(measured, simulated, encodings)
    result = discrepancy.analyse(table, conditions, args.alpha, sources)
    result["unmatched"] = unmatched
    result["per_run_columns"] = per_run
    if args.json:
        print(json.dumps(jsonable(result), indent=2, allow_nan=False))
    else:
        print(discrepancy_io.format_summary(result))
    return 0


# ------------------------------------------------------------------------------ run (the driver)



def _run_options_arguments(parser: argparse.ArgumentParser) -> None:
    """``--profile``, ``--workers``, ``--threads``, ``--timeout``, ``--scheduler``, ``--set`` (shared with the stages)."""
    parser.add_argument("--profile", default=contract.DEFAULT_PROFILE, choices=sorted(contract.PROFILES),
                        help="profile of yade_scripts/params.py (default %(default)s)")
    parser.add_argument("--workers", type=int, help="runs at a time here (default: one per core)")
    parser.add_argument("--threads", type=int, default=1,
                        help="YADE threads per run (OMP_NUM_THREADS; default 1, right for sweeps; more "
                        "for a lone long run)")
    parser.add_argument("--timeout", type=float, help="wall-time limit of one run in seconds (default: none)")
    parser.add_argument("--scheduler", help="Dask distributed scheduler address, e.g. tcp://10.0.0.5:8786 "
                        "(the cluster's workers replace --workers)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a setting of params.py for every row, e.g. --set max_time_s=20 (repeatable)")


def _run_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``python -m analysis run``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = driver.__doc__
    parser.add_argument("design", type=Path, help="design table (CSV, analysis/stats/designs.py layout)")
    parser.add_argument("--out", type=Path, required=True, help="folder of the run folders and responses.csv")
    _run_options_arguments(parser)


def _run(args: argparse.Namespace) -> int:
    """Run the design and print the summary; 1 if any row failed."""
    options = driver.run_options(args)
    try:
        result = driver.run_design(args.design, args.out, options)
    except KeyboardInterrupt:
        print("interrupted: the runs in flight were killed; run the same command again to resume",
              file=sys.stderr)
        return 130
    print(driver.summary(result, str(args.out)))
    print(f"responses: {args.out / driver.RESPONSES}")
    return 1 if result.failed else 0


# ------------------------------------------------------------------------------ the stages' options



def _common_arguments(parser: argparse.ArgumentParser, runs: bool = True, target: bool = True) -> None:
    """``--results``, and for stages that simulate the run options, ``--base-seed``, ``--target``."""
    parser.add_argument("--results", type=Path, default=RESULTS, help="study folder (default %(default)s)")
    if runs:
        parser.add_argument("--base-seed", type=int, default=common.BASE_SEED,
                            help="base of the per-run seeds (default %(default)s, as doe_tables/)")
        _run_options_arguments(parser)
    if target:
        parser.add_argument("--target", type=float, default=None,
                            help="measured repose angle to calibrate to [deg] "
                                 "(default: doe_tables/measured.csv, 28.14)")


def _pb_stage_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``stage pb``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = pb.__doc__
    _common_arguments(parser, target=False)
    parser.add_argument("--factors", help="screened factors (default: all of factors.csv)")
    parser.add_argument("--dummies", default=",".join(designs.DUMMIES_DEFAULT), help="dummy columns (default %(default)s)")
    parser.add_argument("--centre", type=int, default=1, help="centre points (default %(default)s)")
    parser.add_argument("--matrix", choices=designs.PB_MATRICES, default="paper",
                        help="paper: Table 3's rows and signs; generated: pyDOE3's (default %(default)s)")
    _pb_decisions(parser)


def _pb_decisions(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """The options that override this stage's automatic decisions (also offered by ``run_all.sh``)."""
    parser.add_argument("--screen-alpha", type=float, default=0.05, help="significance level (default %(default)s)")
    parser.add_argument("--significant", help="override: the factors that go on, e.g. E,F,G")


def _steepest_stage_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``stage steepest``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = steepest.__doc__
    _common_arguments(parser)
    parser.add_argument("--steps", type=int, default=6, help="points on the path (default %(default)s, as the paper)")
    _steepest_decisions(parser)


def _steepest_decisions(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """The options that override this stage's automatic decisions (also offered by ``run_all.sh``)."""
    parser.add_argument("--start", help="override: actual values at step 1, e.g. E=0.2,F=0.31,G=0.04")
    parser.add_argument("--end", help="override: actual values at the last step, e.g. E=0.7,F=0.66,G=0.19")
    parser.add_argument("--best-step", type=int, help="override: the step that centres the Box-Behnken design")


def _bbd_stage_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``stage bbd``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = bbd.__doc__
    _common_arguments(parser)
    parser.add_argument("--centre", type=int, default=3, help="centre points (default %(default)s, as the paper)")
    _bbd_decisions(parser)


def _bbd_decisions(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """The options that override this stage's automatic decisions (also offered by ``run_all.sh``)."""
    parser.add_argument("--reduce-alpha", type=float, default=0.10, help="model-reduction level (default %(default)s)")
    parser.add_argument("--rule", choices=("centre", "reference"), default="centre",
                        help="which point of the target surface (default: closest to the design centre)")
    parser.add_argument("--reference", help="with --rule reference: e.g. E=0.468,F=0.545,G=0.141")
    parser.add_argument("--optimum", help="override: the calibrated point, e.g. E=0.26,F=0.38,G=0.08")


def _verify_stage_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``stage verify``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = verify.__doc__
    _common_arguments(parser)
    parser.add_argument("--repeats", type=int, default=3, help="runs at the point (default %(default)s, as the paper)")
    parser.add_argument("--alpha", type=float, default=0.05, help="t-test level (default %(default)s)")


# ------------------------------------------------------------------------------ calibrate



def _calibrate_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``python -m analysis calibrate``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = calibrate.__doc__
    parser.add_argument("--target", type=float, required=True, help="measured repose angle to reach, degrees")
    parser.add_argument("--out", type=Path, required=True, help="calibration folder (created; rerun to resume)")
    parser.add_argument("--factors", default=",".join(calibrate.DEFAULT_FACTORS),
                        help="factors to calibrate, by symbol (default %(default)s)")
    parser.add_argument("--region", default="bbd",
                        help="bbd (default: the paper's E 0.20-0.40, F 0.31-0.45, G 0.04-0.10), table2, or "
                             "SYM=LOW:HIGH,... (others as bbd)")
    parser.add_argument("--fixed",
                        help="values of factors not calibrated, e.g. A=0.25,H=0.11 (default: Table 2 middle)")
    parser.add_argument("--budget", type=int, default=12,
                        help="total simulations, verification included (default %(default)s)")
    parser.add_argument("--initial", type=int, help="runs of the initial design (default max(k+2, 2k) for k factors)")
    parser.add_argument("--verify-runs", type=int, default=3, help="repeats at the chosen point (default %(default)s)")
    parser.add_argument("--noise-sd", type=float, default=0.5,
                        help="expected seed-to-seed sd of one angle, degrees (prior median; default %(default)s)")
    parser.add_argument("--target-sd", type=float,
                        help="standard uncertainty of the measured angle, degrees (default: --tolerance-pct of it)")
    parser.add_argument("--tolerance-pct", type=float, default=1.0,
                        help="relative error of the verification mean counted as reached, %% (default %(default)s)")
    parser.add_argument("--level", type=float, default=0.95,
                        help="coverage of intervals and consistent set (default %(default)s)")
    parser.add_argument("--profile", help="simulation profile passed to the driver (e.g. fast, paper)")
    parser.add_argument("--seed", type=int, default=0, help="base of run seeds and proposals (default %(default)s)")
    parser.add_argument("--factors-csv", type=Path, default=FACTORS_CSV, help="factors table (default %(default)s)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def _calibrate(args: argparse.Namespace) -> int:
    """Run or resume the calibration and print its result."""
    factors_table = contract.factors(args.factors_csv)
    settings = calibrate.make_settings(
        factors_table, args.target, parse_list(args.factors, "--factors"), args.region,
        parse_assignments(args.fixed, "--fixed") if args.fixed else None, args.budget, args.initial,
        args.verify_runs, args.noise_sd, args.target_sd, args.tolerance_pct, args.level, args.seed,
        "driver", "paper", args.profile,
    )
    result = calibrate.run_calibration(settings, calibrate.make_simulator(settings, args.out), args.out, factors_table)
    if args.json:
        print_json(result)
        return 0
    c, v = result["chosen"], result["verification"]
    print("chosen point: " + ", ".join(f"{s}={c[s]:.4g}" for s in result["factors"]))
    print(f"predicted {result['predicted_deg']:.3f} deg, {100 * result['level']:g}% interval of the mean "
          f"[{result['interval_mean_deg'][0]:.3f}, {result['interval_mean_deg'][1]:.3f}], of one run "
          f"[{result['interval_new_run_deg'][0]:.3f}, {result['interval_new_run_deg'][1]:.3f}]")
    print(f"simulations: {result['n_simulations']} of {result['budget']} ({result['n_initial']} initial, "
          f"{result['n_sequential']} sequential, {result['n_verify']} verification)")
    if "mean" in v:
        angles = ", ".join(f"{a:.3f}" for a in v["angles_deg"])
        print(f"verification: {angles} deg, mean {v['mean']:.3f}; error of the mean "
              f"{v['relative_error_of_mean_pct']:.3f} %, mean relative error {v['mean_relative_error_pct']:.3f} %")
    print(f"reached: {'yes' if result['reached'] else 'no'} ({result['rule']})")
    cs = result["consistent_set"]
    if cs["extent"][result["factors"][0]] is not None:
        print(f"consistent set ({100 * cs['share_of_region']:.1f} % of the region): "
              + ", ".join(f"{s} {lo:.4g}..{hi:.4g}" for s, (lo, hi) in cs["extent"].items()))
    else:
        print("consistent set: empty")
    print(f"files: {args.out}")
    return 0


# ------------------------------------------------------------------------------ model-error



def _model_error_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``python -m analysis model-error``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = model_error.__doc__
    sub = parser.add_subparsers(dest="action", metavar="ACTION")
    sub.required = True
    run = sub.add_parser("run", help="run one variant's repose runs")
    run.add_argument("variant", choices=model_error.VARIANTS)
    run.add_argument("--seeds", type=int, default=3, help="repeats, each its own seed (default %(default)s)")
    run.add_argument("--heap", choices=model_error.HEAPS, default="full",
                     help="full: the paper's 50 mm chassis; reduced: params.REDUCED_HEAP (default %(default)s)")
    _run_options_arguments(run)
    summary = sub.add_parser("summary", help="compare the variants with the measured angle")
    summary.add_argument("--json", action="store_true")
    derive = sub.add_parser("derive", help="derive the extension's inputs from the virtual bench tests")
    derive.add_argument("--spheres", type=int, default=12,
                        help="member spheres of the extended grain, even, 6-64 (default %(default)s)")
    derive.add_argument("--profile", choices=("tiny", "fast", "paper"), default="tiny",
                        help="profile of the bench runs (default %(default)s: the moduli of BENCH_TESTS.md)")
    derive.add_argument("--workers", type=int, default=1, help="bench runs at a time (default %(default)s)")
    bench = sub.add_parser("bench", help="the bench tests on the measured and the extended model (bench.md)")
    bench.add_argument("--profile", choices=("tiny", "fast", "paper"), default="tiny",
                       help="profile of the bench runs (default %(default)s)")
    bench.add_argument("--workers", type=int, default=1, help="bench runs at a time (default %(default)s)")
    for p in (run, summary, derive, bench):
        p.add_argument("--results", type=Path, default=RESULTS, help="study folder (default %(default)s)")
        p.add_argument("--measured", type=Path, default=MEASURED_CSV, help="measured data (default %(default)s)")


def _model_error(args: argparse.Namespace) -> int:
    """Run a variant or print the summary."""
    if args.action == "run":
        if args.seeds < 2:
            raise InputError(f"--seeds: {args.seeds}; need at least 2 to show the run-to-run spread")
        return model_error.run_variant(args.variant, args)
    if args.action == "derive":
        return extension.main(args, model_error.measured_factors(args.measured))
    if args.action == "bench":
        return extension.check_main(args, model_error.measured_factors(args.measured))
    measured = load_measured(args.measured)
    s = model_error.summarize(args.results, lookup(measured, "repose_angle"), measured)
    path = model_error.folder(args.results) / MODEL_ERROR_SUMMARY
    path.parent.mkdir(parents=True, exist_ok=True)
    # strict JSON: the sd and interval of a single run are null, not NaN
    text = json.dumps(jsonable(s), indent=1, allow_nan=False)
    atomic_write(path, text)
    if args.json:
        print(text)
        return 0
    if not s["variants"] and not s.get("reduced"):
        print(f"no variant has finished runs under {model_error.folder(args.results)} "
              "(python -m analysis model-error run VARIANT first)")
    for name, v in s["variants"].items():
        print(f"{name:9s} angle {v['mean_deg']:.2f} ± {_spread(v)} deg (n = {v['n']}), "
              f"error {v['error_deg']:+.2f} deg ({v['error_pct']:+.1f} %)")
    if "gain" in s:
        g = s["gain"]
        print(f"gain: |error| {g['abs_error_before_deg']:.2f} -> {g['abs_error_after_deg']:.2f} deg")
    elif "gain_provisional" in s:
        g = s["gain_provisional"]
        print(f"gain so far ({g['n_measured']} and {g['n_extended']} runs, no Welch interval before 2 each): "
              f"|error| {g['abs_error_before_deg']:.2f} -> {g['abs_error_after_deg']:.2f} deg, "
              f"shift {g['mean_shift_deg']:+.2f} deg")
    pooled = (s.get("gain") or s.get("gain_provisional") or {}).get("pooled")
    if pooled:
        print(f"gain, {_pooled_words(pooled)}")
    flank = (s.get("gain") or {}).get("flanks")
    if flank:
        print(f"flanks' line fit: {_shift(flank)}; {_pooled_words(flank['pooled'])}")
    for name, g in s.get("shifts", {}).items():
        print(f"{name} against measured: {_shift(g)}")
    reduced = s.get("reduced", {})
    for name, v in reduced.get("variants", {}).items():
        print(f"reduced heap: {name:11s} angle {v['mean_deg']:.2f} ± {_spread(v)} deg (n = {v['n']})")
    for name, g in reduced.get("shifts", {}).items():
        print(f"reduced heap: {name} against measured: {_shift(g)}")
    for heap, where in ((s, ""), (reduced, "reduced heap: ")):
        for term, t in heap.get("parts", {}).get("terms", {}).items():
            print(f"{where}2 x 2 term {term}: {t['effect_deg']:+.2f} deg, 95 % CI [{t['ci95_deg'][0]:+.2f}, "
                  f"{t['ci95_deg'][1]:+.2f}], p = {t['p_value']:.3g}")
    return 0


def _spread(variant: dict[str, Any]) -> str:
    """A variant's run-to-run sd [deg] as text; '–' for a single run."""
    sd = variant["sd_deg"]
    return f"{sd:.2f}" if math.isfinite(sd) else "–"


def _pooled_words(pooled: dict[str, Any]) -> str:
    """A :func:`pooled_shift` result in words."""
    lo, hi = pooled["mean_shift_ci95_deg"]
    return (f"pooled variance (sd {pooled['sd_deg']:.2f} deg, {pooled['df']} df): shift "
            f"{pooled['mean_shift_deg']:+.2f} deg, 95 % CI [{lo:+.2f}, {hi:+.2f}], p = {pooled['p']:.3g}")


def _shift(gain: dict[str, Any]) -> str:
    """The extended-minus-measured shift of the mean angle, with its Welch interval, in words."""
    lo, hi = gain["mean_shift_ci95_deg"]
    return (f"shift {gain['mean_shift_deg']:+.2f} deg, 95 % CI [{lo:+.2f}, {hi:+.2f}], "
            f"Welch p = {gain['welch_p']:.3g}")


# ------------------------------------------------------------------------------ stage

def _report_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``stage report``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = report.__doc__
    parser.add_argument("--results", type=Path, default=RESULTS, help="study folder (default %(default)s)")


def _report(args: argparse.Namespace) -> int:
    """Write ``<results>/report.md``."""
    print(f"[report] wrote {report.write_report(args.results)}")
    return 0


# stage -> (its options, its entry, one-line help); the entries take the parsed options.
STAGES: dict[str, tuple[Arguments, Run, str]] = {
    "pb": (_pb_stage_arguments, pb.main, "Plackett-Burman screening: run, screen, decide the significant factors"),
    "steepest": (_steepest_stage_arguments, steepest.main,
                 "steepest ascent over the significant factors: run, best step"),
    "bbd": (_bbd_stage_arguments, bbd.main, "Box-Behnken around the best step: run, response surface, calibrated point"),
    "verify": (_verify_stage_arguments, verify.main, "repeats at the calibrated point: errors and t-test"),
    "report": (_report_arguments, _report, "write results/report.md from the stage files"),
}
# The overrides of each stage's automatic decisions, also offered by the chain (run_all.sh).
DECISIONS: dict[str, Arguments] = {"pb": _pb_decisions, "steepest": _steepest_decisions, "bbd": _bbd_decisions}


def _stage_arguments(parser: argparse.ArgumentParser) -> None:
    """One sub-command per stage."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = stages.__doc__
    sub = parser.add_subparsers(dest="stage", metavar="STAGE")
    sub.required = True
    for name, (arguments, _, help_text) in STAGES.items():
        arguments(sub.add_parser(name, help=help_text, description=help_text))


def _stage(args: argparse.Namespace) -> int:
    """Run the stage; failed runs give exit status 1 with their names."""
    try:
        return int(STAGES[args.stage][1](args) or 0)
    except common.StageFailed as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted: the runs in flight were killed; run the stage again to resume", file=sys.stderr)
        return 130


# ------------------------------------------------------------------------------ chain (run_all.sh)

CHAIN: tuple[str, ...] = common.STAGES  # pb, steepest, bbd, verify; then the report


def _stage_name(text: str) -> str:
    if text not in CHAIN:
        raise argparse.ArgumentTypeError(f"'{text}' is not a stage ({', '.join(CHAIN)})")
    return text


def _chain_arguments(parser: argparse.ArgumentParser) -> None:
    """The stages' shared options, ``--stop-after`` and each stage's overrides of its decisions."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.description = ("Runs (or resumes) the calibration study and writes RESULTS/report.md: the stages "
                          f"{', '.join(CHAIN)}, then the report (also when a stage stops early). Each stage can "
                          "also be run alone: python -m analysis stage NAME --help.")
    parser.epilog = stages.__doc__
    _common_arguments(parser)
    parser.add_argument("--stop-after", type=_stage_name, metavar="STAGE",
                        help=f"stop after this stage ({', '.join(CHAIN)}); the report is still written")
    for name, decisions in DECISIONS.items():
        decisions(parser.add_argument_group(f"stage {name}: overrides of its automatic decisions (each printed "
                                            "with its reason and written into the report)"))


def _stage_namespace(stage: str, args: argparse.Namespace) -> argparse.Namespace:
    """The options of ``stage NAME``: its own defaults, overridden by the chain's options it knows."""
    parser = argparse.ArgumentParser(add_help=False)
    STAGES[stage][0](parser)
    own = vars(parser.parse_args([]))
    return argparse.Namespace(**{**own, **{k: v for k, v in vars(args).items() if k in own}}, stage=stage)


def _write_report_after_stop(results: Path) -> None:
    """The report of what is done, after a stage stopped; its own failure is said, not raised."""
    try:
        print(f"[report] wrote {report.write_report(results)}")
    except Exception as exc:  # the stage's exit status is the one that counts; say why there is no report
        print(f"error: the report could not be written: {type(exc).__name__}: {exc}", file=sys.stderr)


def _chain(args: argparse.Namespace) -> int:
    """Run the stages in order (stopping after ``--stop-after``), then the report; the first failure's status."""
    for stage in CHAIN:
        print(f"== stage {stage}", file=sys.stderr, flush=True)
        try:
            status = _stage(_stage_namespace(stage, args))
        except InputError as exc:
            print(f"error: {exc}", file=sys.stderr)
            status = 2
        if status != 0:
            print(f"run_all.sh: stage {stage} stopped (exit {status}); writing the report of what is done",
                  file=sys.stderr)
            _write_report_after_stop(args.results)
            return status
        if stage == args.stop_after:
            break
    return _report(args)


# command -> (options, entry, one-line help)
COMMANDS: dict[str, tuple[Arguments, Run, str]] = {
    "design": (_design_arguments, _design, "write design tables (pb, steepest, bbd, verify) as CSV"),
    "screen": (_screen_arguments, _screen, "Plackett-Burman screening of a table with responses"),
    "rsm": (_rsm_arguments, _rsm, "quadratic response surface, ANOVA, reduction, solve for a target"),
    "verify": (_verify_arguments, _verify, "relative errors and t-test of repeated runs vs. a measured value"),
    "figures": (_figures_arguments, _figures, "write the PNG figures of a stage"),
    "discrepancy": (_discrepancy_arguments, _discrepancy,
                    "model-error study: what explains simulated vs. measured"),
    "model-error": (_model_error_arguments, _model_error,
                    "model-error study: repose runs with measured inputs, before and after the extension"),
    "calibrate": (_calibrate_arguments, _calibrate,
                  "sequential calibration to a measured angle in few runs, with the consistent set"),
    "run": (_run_arguments, _run,
            "run every row of a design table (one per-run process per row; resumable)"),
    "chain": (_chain_arguments, _chain, "the whole study: every stage in order, then the report (run_all.sh)"),
    "stage": (_stage_arguments, _stage,
              "one stage of the study (pb, steepest, bbd, verify, report); run_all.sh runs them all"),
}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Top-level parser; the sub-parser of ``command`` (if given) gets its options."""
    parser = argparse.ArgumentParser(prog="python -m analysis", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (arguments, _, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            arguments(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``), run the command, return its exit status."""
    argv = sys.argv[1:] if argv is None else argv
    command = next((a for a in argv if a in COMMANDS), None)
    args = build_parser(command).parse_args(argv)
    try:
        return int(COMMANDS[args.command][1](args) or 0)
    except (InputError, contract.ContractError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # Output piped into e.g. `head`: stop quietly, as Unix tools do.
        sys.stderr.close()
        return 0
