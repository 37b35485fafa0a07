"""The command line: ``python -m analysis COMMAND ...`` (the one layer that parses options).

Each command's options are declared here, their defaults read from :mod:`analysis.study.config`;
:func:`configuration` translates them into the command's configuration (:data:`CONFIGS`), which
the study's function of the command takes. A bad value raises :class:`InputError` naming a
parameter or field in backticks; :func:`message` puts the command's flag in its place.

Exit status: 0 done; 1 runs failed (named); 2 bad input (one line on stderr, nothing run).
"""
from __future__ import annotations

import argparse
import re
import sys
from dataclasses import fields
from functools import partial
from pathlib import Path
from typing import Any, Callable

from analysis import contract, figures, report
from analysis.errors import InputError
from analysis.paths import FACTORS_CSV, MEASURED_CSV
from analysis.stats import designs, discrepancy, rsm, screening, verification
from analysis.study import calibrate, chain, commands, discrepancy_io, driver, extension, model_error, stages
from analysis.study import config as cfg
from analysis.study.stages import bbd, pb, steepest, verify
from analysis.tables import parse_assignments, parse_floats, parse_list, parse_settings

DEFAULT = " (default %(default)s)"  # the end of an option's help that shows its default
PAPERS = " (default %(default)s, as the paper)"
RAW = argparse.RawDescriptionHelpFormatter  # the epilogs are module docstrings, laid out by hand

# An option's dest is its field's name. A parameter or field -> its flag, where that is not the name with
# dashes (`base_seed` is --base-seed) ...
FLAGS = {"timeout_s": "--timeout", "overrides": "--set", "encodings": "--encode", "as_json": "--json",
         "require_lack_of_fit=False": "--no-lack-of-fit", "symbols": "--factors", "n_centre": "--centre",
         "n_steps": "--steps", "n_repeats": "--repeats", "n_initial": "--initial", "n_verify": "--verify-runs"}
# ... and where a stage passes an option to a statistic's parameter of another name
COMMAND_FLAGS = {"stage pb": {"alpha": "--screen-alpha"}, "stage steepest": {"step": "--start/--end"},
                 "stage bbd": {"alpha": "--reduce-alpha"}, "stage verify": {"measured": "--target"}}


def flag(name: str, command: str = "") -> str:
    """The flag of a parameter or field ``name`` in ``command`` (e.g. ``stage pb``)."""
    return COMMAND_FLAGS.get(command, {}).get(name) or FLAGS.get(name) or "--" + name.replace("_", "-")


def message(exc: Exception, command: str) -> str:
    """The message of ``exc`` with each `name` it quotes shown as the flag of ``command``."""
    return re.sub(r"`(\w+(?:=\w+)?)`", lambda m: flag(m[1], command), str(exc))


# field -> its option's value as the field's, where that is not text of the field's type ...
OPTION_VALUES: dict[str, Callable[[Any, str], Any]] = {
    "overrides": parse_settings, "encodings": lambda specs, _: dict(map(discrepancy_io.parse_encoding, specs)),
    "ignore": lambda columns, _: tuple(columns)}
# ... field type -> an option's text as a value of it (an empty optional point or list of numbers: not given)
TEXT_VALUES: dict[str, Callable[[str, str], Any]] = {
    "tuple[str, ...]": lambda t, f: tuple(parse_list(t, f)),
    "tuple[str, ...] | None": lambda t, f: tuple(parse_list(t, f)),
    "tuple[float, ...]": lambda t, f: tuple(parse_floats(t, f)),
    "tuple[float, ...] | None": lambda t, f: tuple(parse_floats(t, f)) if t else None,
    "dict[str, float]": parse_assignments,
    "dict[str, float] | None": lambda t, f: parse_assignments(t, f) if t else None}
SUBCOMMANDS = ("command", "kind", "stage", "action")  # the words that name the command, not options


def configuration(kind: type[cfg.Config], args: argparse.Namespace) -> cfg.Config:
    """The configuration ``kind`` of the parsed options (text as the field's type; not given: its default)."""
    classes = [kind, cfg.RunOptions, *(cfg.STAGE_CONFIGS.values() if kind is cfg.ChainConfig else ())]
    types = {f.name: str(f.type) for c in classes for f in fields(c)}
    values = {}
    for field, value in ((f, v) for f, v in vars(args).items() if f not in SUBCOMMANDS and v is not None):
        convert = OPTION_VALUES.get(field) or (isinstance(value, str) and TEXT_VALUES.get(types.get(field, "")))
        values[field] = convert(value, flag(field)) if convert else value
    return kind.from_dict(values)


def _design_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="kind", metavar="KIND", required=True)
    p = sub.add_parser("pb", help="Plackett-Burman screening design + centre points", description="Plackett-Burman "
                       "design for the factors (default all of the factors table) and dummy columns, e.g. A-H + "
                       "J,K,L in 12 runs, plus centre points.")
    p.add_argument("--factors", help="real factors, comma-separated (default: all in the factors table)")
    _pb_options(p)
    p = sub.add_parser("steepest", help="steepest-ascent path", description="Points along a line from --start: "
                       "either --step (actual increments per step) or --direction (coded units) with --coded-step.")
    p.add_argument("--factors", required=True, help="moved factors, e.g. E,F,G")
    p.add_argument("--start", required=True, help="actual values at step 1, e.g. 0.2,0.31,0.04")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--step", help="actual increment per step, e.g. 0.1,0.07,0.03")
    g.add_argument("--direction", help="direction in coded units, e.g. the effects 10.79,3.62,9.21")
    p.add_argument("--coded-step", type=float, default=cfg.SteepestDesignConfig.coded_step,
                   help="coded step of the leading factor with --direction" + DEFAULT)
    p.add_argument("--steps", type=int, required=True, help="number of points on the path")
    p = sub.add_parser("bbd", help="Box-Behnken design (k >= 3)", description="Box-Behnken design; coded -1/+1 "
                       "are --low/--high (default the factors table's range).")
    p.add_argument("--factors", required=True, help="design factors, e.g. E,F,G")
    p.add_argument("--low", help="actual values at -1, e.g. 0.20,0.31,0.04")
    p.add_argument("--high", help="actual values at +1, e.g. 0.40,0.45,0.10")
    p.add_argument("--centre", type=int, default=cfg.BbdDesignConfig.centre, help="centre points" + DEFAULT)
    p = sub.add_parser("verify", help="repeats at one point", description="Repeated runs at one point with distinct "
                       "seeds; factors not given are at their middle level.")
    p.add_argument("--point", required=True, help="actual values, e.g. E=0.26,F=0.38,G=0.08")
    p.add_argument("--repeats", type=int, default=cfg.VerifyDesignConfig.repeats, help="number of runs" + DEFAULT)
    for p in sub.choices.values():
        p.add_argument("--base-seed", type=int, required=True, help="base of the per-run seeds")
        p.add_argument("--out", type=Path, required=True, help="CSV file to write")
        p.add_argument("--factors-csv", type=Path, default=FACTORS_CSV, help="factors table" + DEFAULT)


def _pb_options(parser: argparse.ArgumentParser) -> None:
    """``--dummies``, ``--centre``, ``--matrix`` (``design pb`` and ``stage pb``)."""
    parser.add_argument("--dummies", default=",".join(cfg.PbOptions.dummies), help="dummy columns" + DEFAULT)
    parser.add_argument("--centre", type=int, default=cfg.PbOptions.centre, help="centre points" + DEFAULT)
    parser.add_argument("--matrix", choices=designs.PB_MATRICES, default=cfg.PbOptions.matrix,
                        help="paper: Table 3's rows and signs; generated: pyDOE3's" + DEFAULT)


def _screen_arguments(parser: argparse.ArgumentParser, printed: str = "the result") -> None:
    """The table and options of ``screen`` (and ``figures screen``, which prints the written paths)."""
    add = parser.add_argument
    add("table", type=Path, help="CSV: run_id, coded columns (-1/0/+1), the response")
    add("--response", required=True, help="response column, e.g. angle_height_deg")
    add("--factors", help="real factors, comma-separated (default: symbol-named columns)")
    add("--dummies", help="dummy columns for the error (default: J,K,L if present; '' for none)")
    add("--alpha", type=float, default=cfg.ScreenConfig.alpha, help="significance level" + DEFAULT)
    add("--json", action="store_true", dest="as_json", help=f"print {printed} as JSON")


def _rsm_arguments(parser: argparse.ArgumentParser, printed: str = "the result") -> None:
    """The table and options of ``rsm`` (and ``figures rsm``, which prints the written paths)."""
    add = parser.add_argument
    add("table", type=Path, help="CSV: actual-unit factor columns and the response")
    add("--response", required=True, help="response column")
    add("--factors", required=True, help="factor symbols, e.g. E,F,G; actual values from the column named by the "
        "parameter (factors table, e.g. mu_s_qq) if present, else by the symbol")
    add("--alpha", type=float, default=cfg.RsmConfig.alpha, help="backward-elimination significance level" + DEFAULT)
    add("--target", type=float, help="solve the reduced model for this response")
    add("--rule", choices=cfg.RULES, default=cfg.RsmConfig.rule,
        help="which point of the target surface: closest to the design centre (default) or to --reference")
    add("--reference", help="reference point in actual units, e.g. E=0.468,F=0.545,G=0.141")
    add("--level", type=float, default=cfg.RsmConfig.level, help="prediction-interval coverage" + DEFAULT)
    add("--no-lack-of-fit", action="store_false", dest="require_lack_of_fit",
        help="allow tables without replicated points (lack_of_fit_p is then null)")
    add("--factors-csv", type=Path, default=FACTORS_CSV, help="factors table of parameter-named columns" + DEFAULT)
    add("--json", action="store_true", dest="as_json", help=f"print {printed} as JSON")


def _verify_arguments(parser: argparse.ArgumentParser) -> None:
    add = parser.add_argument
    add("table", type=Path, help="CSV with one row per repeated simulation")
    add("--response", required=True, help="response column, e.g. angle_height_deg")
    add("--measured", type=float, required=True, help="measured value, e.g. 28.14")
    add("--alpha", type=float, default=cfg.VerifyConfig.alpha, help="t-test level" + DEFAULT)
    add("--json", action="store_true", dest="as_json", help="print the result as JSON")


def _figures_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="stage", metavar="STAGE", required=True)
    paths = "the written paths"
    _screen_arguments(sub.add_parser("screen", help="Pareto chart of standardised effects", description="pareto.png "
                                     "from a Plackett-Burman table (options as `screen`)."), paths)
    p = sub.add_parser("steepest", help="response and relative error per step",
                       description="steepest.png from a steepest-ascent table with responses.")
    p.add_argument("table", type=Path)
    p.add_argument("--response", required=True)
    p.add_argument("--measured", type=float, required=True, help="measured value, e.g. 28.14")
    p = sub.add_parser("heap", help="a simulated heap beside the target cone (Fig. 7)",
                       description="heap.png from a repose run folder (result.json, heap.csv).")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--target", type=float, default=cfg.HeapFiguresConfig.target, help="measured angle [deg]")
    _rsm_arguments(sub.add_parser("rsm", help="response surfaces, diagnostics, target trace", description="surface_*"
                                  ".png, pred_vs_actual.png, residuals.png and, with --target, target_trace.png "
                                  "(options as `rsm`)."), paths)
    for name, p in sub.choices.items():
        p.add_argument("--out", type=Path, required=True, help="folder for the PNG" + ("" if name == "heap" else "s"))
        if name in ("steepest", "heap"):
            p.add_argument("--json", action="store_true", dest="as_json", help=f"print {paths} as JSON")


def _discrepancy_arguments(parser: argparse.ArgumentParser) -> None:
    add = parser.add_argument
    add("--measured", required=True, type=Path, help="CSV: condition_id, conditions..., value")
    add("--simulated", required=True, type=Path, help="CSV: condition_id, conditions..., value")
    add("--alpha", type=float, default=cfg.DiscrepancyConfig.alpha, help="Benjamini-Hochberg level (default 0.05)")
    add("--encode", action="append", default=[], metavar="COL=RULE", dest="encodings",
        help="numeric coding of a text condition: COL=onehot or COL=a:0,b:1 (repeatable)")
    add("--ignore", action="append", default=[], metavar="COL", help="not a condition (e.g. sd, note); repeatable")
    add("--quantity", metavar="Q", help="the measured file is in the measured-data format (doe_tables/measured.csv): "
        "take its rows of quantity Q, measurement_id as condition_id")
    add("--pair", metavar="P", help="with --quantity: only the rows of this pair, e.g. quinoa-PLA")
    add("--json", action="store_true", dest="as_json", help="print the result as JSON")


def _run_options_arguments(parser: argparse.ArgumentParser) -> None:
    """The run options, shared by ``run``, ``model-error run``, the stages and the chain."""
    add, r = parser.add_argument, cfg.RunOptions
    add("--profile", default=r.profile, choices=sorted(contract.PROFILES), help="params.py profile" + DEFAULT)
    add("--workers", type=int, help="runs at a time here (default: one per core)")
    add("--threads", type=int, default=r.threads,
        help="YADE threads per run (OMP_NUM_THREADS; default 1, right for sweeps; more for a lone long run)")
    add("--timeout", type=float, dest="timeout_s", metavar="TIMEOUT", help="wall-time limit per run [s] (default none)")
    add("--scheduler", help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 (its workers replace --workers)")
    add("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
        help="a setting of params.py for every row, e.g. --set max_time_s=20 (repeatable)")


def _run_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("design", type=Path, help="design table (CSV, analysis/stats/designs.py layout)")
    parser.add_argument("--out", type=Path, required=True, help="folder of the run folders and responses.csv")
    _run_options_arguments(parser)


def _model_error_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    p = sub.add_parser("run", help="run one variant's repose runs")
    p.add_argument("variant", choices=model_error.VARIANTS)
    p.add_argument("--seeds", type=int, default=cfg.ModelErrorRunConfig.seeds, help="runs, each its own seed" + DEFAULT)
    p.add_argument("--heap", choices=model_error.HEAPS, default=cfg.ModelErrorRunConfig.heap,
                   help="full: the paper's 50 mm chassis; reduced: params.REDUCED_HEAP" + DEFAULT)
    _run_options_arguments(p)
    sub.add_parser("summary", help="compare the variants with the measured angle").add_argument(
        "--json", action="store_true", dest="as_json")
    derive = sub.add_parser("derive", help="derive the extension's inputs from the virtual bench tests")
    derive.add_argument("--spheres", type=int, default=cfg.DeriveConfig.spheres,
                        help="member spheres of the extended grain, even, 6-64" + DEFAULT)
    bench = sub.add_parser("bench", help="the bench tests on the measured and the extended model (bench.md)")
    for p, why in ((derive, ": the moduli of BENCH_TESTS.md"), (bench, "")):
        p.add_argument("--profile", choices=cfg.BENCH_PROFILES, default=cfg.BenchConfig.profile,
                       help=f"profile of the bench runs (default %(default)s{why})")
        p.add_argument("--workers", type=int, default=cfg.BenchConfig.workers, help="bench runs at a time" + DEFAULT)
    for p in sub.choices.values():
        p.add_argument("--results", type=Path, default=cfg.ModelErrorFiles.results, help="study folder" + DEFAULT)
        p.add_argument("--measured", type=Path, default=MEASURED_CSV, help="measured data" + DEFAULT)


def _calibrate_arguments(parser: argparse.ArgumentParser) -> None:
    add, d = parser.add_argument, cfg.CalibrateConfig
    add("--target", type=float, required=True, help="measured repose angle to reach, degrees")
    add("--out", type=Path, required=True, help="calibration folder (created; rerun to resume)")
    add("--factors", default=",".join(d.factors), help="factors to calibrate, by symbol" + DEFAULT)
    add("--region", default=d.region, help="bbd (default: the paper's E 0.20-0.40, F 0.31-0.45, G 0.04-0.10), "
        "table2, or SYM=LOW:HIGH,... (others as bbd)")
    add("--fixed", help="values of factors not calibrated, e.g. A=0.25,H=0.11 (default: Table 2 middle)")
    add("--budget", type=int, default=d.budget, help="total simulations, verification included" + DEFAULT)
    add("--initial", type=int, help="runs of the initial design (default max(k+2, 2k) for k factors)")
    add("--verify-runs", type=int, default=d.verify_runs, help="repeats at the chosen point" + DEFAULT)
    add("--noise-sd", type=float, default=d.noise_sd,
        help="expected seed-to-seed sd of one angle, degrees (prior median; default %(default)s)")
    add("--target-sd", type=float, help="uncertainty of the measured angle, degrees (default: --tolerance-pct of it)")
    add("--tolerance-pct", type=float, default=d.tolerance_pct,
        help="relative error of the verification mean counted as reached, %%" + DEFAULT)
    add("--level", type=float, default=d.level, help="coverage of intervals and consistent set" + DEFAULT)
    add("--profile", help="simulation profile passed to the driver (e.g. fast, paper)")
    add("--seed", type=int, default=d.seed, help="base of run seeds and proposals" + DEFAULT)
    add("--factors-csv", type=Path, default=FACTORS_CSV, help="factors table" + DEFAULT)
    add("--json", action="store_true", dest="as_json", help="print the result as JSON")


def _common_arguments(parser: argparse.ArgumentParser, target: bool = True) -> None:
    """``--results``, ``--base-seed``, the run options and, for stages that compare with it, ``--target``."""
    add = parser.add_argument
    add("--results", type=Path, default=cfg.StageConfig.results, help="study folder" + DEFAULT)
    add("--base-seed", type=int, default=cfg.BASE_SEED, help="base of run seeds (default %(default)s, as doe_tables/)")
    _run_options_arguments(parser)
    if target:
        add("--target", type=float, default=cfg.TargetStage.target,
            help="measured repose angle to calibrate to [deg] (default: doe_tables/measured.csv, 28.14)")


def _decisions(stage: str, parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """The options that override a stage's automatic decisions (also offered by ``run_all.sh``)."""
    add = parser.add_argument
    if stage == "pb":
        add("--screen-alpha", type=float, default=cfg.PbConfig.screen_alpha, help="significance level" + DEFAULT)
        add("--significant", help="override: the factors that go on, e.g. E,F,G")
    elif stage == "steepest":
        add("--start", help="override: actual values at step 1, e.g. E=0.2,F=0.31,G=0.04")
        add("--end", help="override: actual values at the last step, e.g. E=0.7,F=0.66,G=0.19")
        add("--best-step", type=int, help="override: the step that centres the Box-Behnken design")
    elif stage == "bbd":
        add("--reduce-alpha", type=float, default=cfg.BbdConfig.reduce_alpha, help="model-reduction level" + DEFAULT)
        add("--rule", choices=cfg.RULES, default=cfg.BbdConfig.rule,
            help="which point of the target surface (default: closest to the design centre)")
        add("--reference", help="with --rule reference: e.g. E=0.468,F=0.545,G=0.141")
        add("--optimum", help="override: the calibrated point, e.g. E=0.26,F=0.38,G=0.08")


def _stage_arguments(parser: argparse.ArgumentParser) -> None:
    """One sub-command per stage: the shared options, the stage's own, its decisions' overrides."""
    sub = parser.add_subparsers(dest="stage", metavar="STAGE", required=True)
    for name, help_text, doc in (
            ("pb", "Plackett-Burman screening: run, screen, decide the significant factors", pb.__doc__),
            ("steepest", "steepest ascent over the significant factors: run, best step", steepest.__doc__),
            ("bbd", "Box-Behnken around the best step: run, response surface, calibrated point", bbd.__doc__),
            ("verify", "repeats at the calibrated point: errors and t-test", verify.__doc__),
            ("report", "write results/report.md from the stage files", report.__doc__)):
        p = sub.add_parser(name, help=help_text, description=help_text, epilog=doc, formatter_class=RAW)
        if name == "report":
            p.add_argument("--results", type=Path, default=cfg.ReportConfig.results, help="study folder" + DEFAULT)
            continue
        _common_arguments(p, target=name != "pb")
        if name == "pb":
            p.add_argument("--factors", help="screened factors (default: all of factors.csv)")
            _pb_options(p)
        elif name == "steepest":
            p.add_argument("--steps", type=int, default=cfg.SteepestConfig.steps, help="points on the path" + PAPERS)
        elif name == "bbd":
            p.add_argument("--centre", type=int, default=cfg.BbdConfig.centre, help="centre points" + PAPERS)
        else:
            v = cfg.VerifyStageConfig
            p.add_argument("--repeats", type=int, default=v.repeats, help="runs at the point" + PAPERS)
            p.add_argument("--alpha", type=float, default=v.alpha, help="t-test level" + DEFAULT)
        _decisions(name, p)


def _chain_arguments(parser: argparse.ArgumentParser) -> None:
    """The stages' shared options, ``--stop-after`` and each stage's overrides of its decisions."""
    names = ", ".join(cfg.STAGE_CONFIGS)
    parser.description = (f"Runs (or resumes) the calibration study and writes RESULTS/report.md: the stages {names}, "
                          "then the report (also when a stage stops early). Each stage runs alone too: python -m "
                          "analysis stage NAME --help.")
    _common_arguments(parser)
    parser.add_argument("--stop-after", metavar="STAGE", help=f"stop after this stage ({names}); report still written")
    for name in ("pb", "steepest", "bbd"):
        _decisions(name, parser.add_argument_group(f"stage {name}: overrides of its automatic decisions (each "
                                                   "printed with its reason and written into the report)"))


# command words -> the configuration their options make, and the study's function that takes it
CONFIGS: dict[str, tuple[type[cfg.Config], Callable[[Any], int]]] = {
    **{f"design {kind}": (config, commands.design_command) for kind, config in (
        ("pb", cfg.PbDesignConfig), ("steepest", cfg.SteepestDesignConfig), ("bbd", cfg.BbdDesignConfig),
        ("verify", cfg.VerifyDesignConfig))},
    "screen": (cfg.ScreenConfig, commands.screen_command),
    "rsm": (cfg.RsmConfig, commands.rsm_command),
    "verify": (cfg.VerifyConfig, commands.verify_command),
    **{f"figures {stage}": (config, commands.figures_command) for stage, config in (
        ("screen", cfg.ScreenFiguresConfig), ("steepest", cfg.SteepestFiguresConfig), ("rsm", cfg.RsmFiguresConfig),
        ("heap", cfg.HeapFiguresConfig))},
    "discrepancy": (cfg.DiscrepancyConfig, commands.discrepancy_command),
    "model-error run": (cfg.ModelErrorRunConfig, model_error.run_variant),
    "model-error summary": (cfg.ModelErrorSummaryConfig, model_error.summary_main),
    "model-error derive": (cfg.DeriveConfig, extension.main),
    "model-error bench": (cfg.BenchConfig, extension.check_main),
    "calibrate": (cfg.CalibrateConfig, calibrate.main),
    "run": (cfg.RunDesignConfig, driver.main),
    **{f"stage {name}": (config, partial(chain.run_stage, name)) for name, config in cfg.STAGE_CONFIGS.items()},
    "stage report": (cfg.ReportConfig, partial(chain.report, write_report=report.write_report)),
    "chain": (cfg.ChainConfig, partial(chain.run_chain, write_report=report.write_report,
                                       explain=lambda stage, exc: message(exc, f"stage {stage}"))),
}
# command -> (its options, one-line help, its documentation)
COMMANDS: dict[str, tuple[Callable[[argparse.ArgumentParser], None], str, str | None]] = {
    "design": (_design_arguments, "write design tables (pb, steepest, bbd, verify) as CSV", designs.__doc__),
    "screen": (_screen_arguments, "Plackett-Burman screening of a table with responses", screening.__doc__),
    "rsm": (_rsm_arguments, "quadratic response surface, ANOVA, reduction, solve for a target", rsm.__doc__),
    "verify": (_verify_arguments, "relative errors and t-test of repeats vs. a measured value", verification.__doc__),
    "figures": (_figures_arguments, "write the PNG figures of a stage", figures.__doc__),
    "discrepancy": (_discrepancy_arguments, "model-error study: what explains simulated vs. measured",
                    discrepancy.__doc__),
    "model-error": (_model_error_arguments, "model-error study: repose runs with measured inputs, before and after "
                    "the extension", model_error.__doc__),
    "calibrate": (_calibrate_arguments, "sequential calibration to a measured angle in few runs, with the "
                  "consistent set", calibrate.__doc__),
    "run": (_run_arguments, "run every row of a design table (one process per row; resumable)", driver.__doc__),
    "chain": (_chain_arguments, "the whole study: every stage in order, then the report (run_all.sh)", stages.__doc__),
    "stage": (_stage_arguments, "one stage of the study (pb, steepest, bbd, verify, report); run_all.sh runs them "
              "all", stages.__doc__),
}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """Top-level parser; the sub-parser of ``command`` (if given) gets its options."""
    parser = argparse.ArgumentParser(prog="python -m analysis", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (arguments, help_text, doc) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text, epilog=doc, formatter_class=RAW)
        if name == command:
            arguments(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``), run the command, return its exit status."""
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser(next((a for a in argv if a in COMMANDS), None)).parse_args(argv)
    words = " ".join(getattr(args, w) for w in SUBCOMMANDS if getattr(args, w, None))  # e.g. "stage pb"
    try:
        kind, run = CONFIGS[words]
        return int(run(configuration(kind, args)) or 0)
    except (InputError, contract.ContractError) as exc:
        print(f"error: {message(exc, words)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # Output piped into e.g. `head`: stop quietly, as Unix tools do.
        sys.stderr.close()
        return 0
