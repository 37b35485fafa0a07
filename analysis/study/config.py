"""The study's configuration: one frozen, typed dataclass per command and stage.

:mod:`analysis.cli` builds these from the parsed options; the study's functions take them
and nothing else. A field is named as its option (``--base-seed`` is ``base_seed``) unless
its docstring says otherwise, and its default is declared here once: the command line
reads its defaults from these classes.

A class checks its values when it is built: a bad value raises
:class:`~analysis.errors.InputError` naming the field in backticks (`` `workers` ``), which
the command line shows as the flag (``--workers``). A value that the study or
:mod:`analysis.stats` refuses before anything runs is left to them; the stages' significance
levels, which they would refuse only after their runs, are checked here.

:meth:`Config.from_dict` builds a class from one flat dict of values, as GrainLearning's
``BayesianCalibration.from_dict`` builds its pieces from one dict: the run options (the
fields of :class:`RunOptions`) are gathered into ``run``, and :class:`ChainConfig` gives
each stage the values that are its own.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping, Self

from analysis import contract
from analysis.errors import InputError
from analysis.layout import STAGES
from analysis.paths import FACTORS_CSV, MEASURED_CSV, RESULTS
from analysis.stats.designs import DUMMIES_DEFAULT

BASE_SEED = 20240501  # the base seed of the committed doe_tables/ designs
DEFAULT_FACTORS: tuple[str, ...] = ("E", "F", "G")  # significant in the paper's screening (Table 4)
RULES: tuple[str, ...] = ("centre", "reference")  # which point of the target surface (analysis.stats.rsm)
BENCH_PROFILES: tuple[str, ...] = ("tiny", "fast", "paper")  # profiles of the virtual bench tests


def check_level(name: str, value: float) -> None:
    """Refuse a significance level or coverage ``value`` of the field ``name`` outside (0, 1)."""
    if not 0 < value < 1:
        raise InputError(f"`{name}`: {value} is not between 0 and 1")


def check_rule(rule: str, reference: Mapping[str, float] | None) -> None:
    """Refuse a target-surface rule without its reference point, or a point without the rule.

    Parameters
    ----------
    rule
        ``centre`` or ``reference`` (:func:`analysis.stats.rsm.solve_target`).
    reference
        Actual values by symbol, or ``None``.
    """
    if rule not in RULES:
        raise InputError(f"`rule`: {rule!r}; allowed: {', '.join(RULES)}")
    if rule == "reference" and not reference:
        raise InputError("`rule` reference needs `reference` SYMBOL=VALUE,...")
    if rule == "centre" and reference:
        raise InputError("`reference` is only used with `rule` reference")


def check_override(key: str, value: Any) -> None:
    """Refuse a setting for every row that is not a number of ``params.SETTINGS`` (field ``overrides``)."""
    if key in contract.FACTORS or key == "seed":
        raise InputError(f"`overrides` {key}: set by the design table, not for every row")
    if key == "profile":
        raise InputError("`overrides` profile: use `profile`")
    if key not in contract.SETTINGS:
        allowed = ", ".join(k for k in contract.SETTINGS if k != "seed")
        raise InputError(f"`overrides` {key}: unknown setting; allowed: {allowed}")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"`overrides` {key}: {value!r} is not a number")


def _check_workers(workers: int) -> None:
    if workers < 1:
        raise InputError(f"`workers`: {workers}; need at least 1")


@dataclass(frozen=True, kw_only=True)
class Config:
    """The base of every configuration: building one from a flat dict."""

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> Self:
        """The configuration of ``values`` (field name -> value; missing fields take their defaults).

        The fields of :class:`RunOptions` are gathered into ``run`` if the class has one.
        A key that is neither a field nor a run option raises :class:`InputError`.
        """
        names = {f.name for f in fields(cls)}
        run_names = {f.name for f in fields(RunOptions)} if "run" in names and "run" not in values else set()
        unknown = [k for k in values if k not in names | run_names]
        if unknown:
            raise InputError(f"`{unknown[0]}`: not an option of {cls.__name__} ({', '.join(sorted(names))})")
        run = {k: v for k, v in values.items() if k in run_names}
        own = {k: v for k, v in values.items() if k in names}
        return cls(**own, **({"run": RunOptions(**run)} if run else {}))


# -------------------------------------------------------------------- runs

@dataclass(frozen=True, kw_only=True)
class RunOptions(Config):
    """How the driver runs a design: profile, parallelism, limits, settings for every row.

    Attributes
    ----------
    profile : str
        Profile of ``yade_scripts/params.py`` (default ``params.DEFAULT_PROFILE``).
    workers : int or None
        Runs at a time on this machine; ``None``: one per core (``os.cpu_count()``).
    timeout_s : float or None
        Wall-time limit of one run [s] (option ``--timeout``); ``None``: none.
    scheduler : str or None
        Address of a Dask distributed scheduler, e.g. ``tcp://10.0.0.5:8786``; ``None``: run here.
    overrides : dict
        Settings of ``params.SETTINGS`` for every row, in their units (option ``--set``): not a
        factor, not the seed, not the profile.
    threads : int
        YADE threads of each run (``OMP_NUM_THREADS``), 1 to ``os.cpu_count()``.
    """

    profile: str = contract.DEFAULT_PROFILE
    workers: int | None = None
    timeout_s: float | None = None
    scheduler: str | None = None
    overrides: dict[str, float] = field(default_factory=dict)
    threads: int = 1

    def __post_init__(self) -> None:
        # Checked here, so that a caller learns of a bad option before it writes anything.
        for key, value in self.overrides.items():
            check_override(key, value)
        if self.workers is not None and self.workers < 1:
            raise InputError(f"`workers`: {self.workers} is not a positive number of processes")
        cores = os.cpu_count() or 1
        if not 1 <= self.threads <= cores:
            raise InputError(f"`threads`: {self.threads} is outside 1..{cores} (the cores of this machine)")
        if self.timeout_s is not None and not self.timeout_s > 0:
            raise InputError(f"`timeout_s`: {self.timeout_s} is not a positive number of seconds")


@dataclass(frozen=True, kw_only=True)
class RunDesignConfig(Config):
    """``run``: every row of a design table, one per-run process each.

    Attributes
    ----------
    design : pathlib.Path
        The design table (CSV, the layout of :mod:`analysis.stats.designs`).
    out : pathlib.Path
        Folder of the run folders and ``responses.csv``.
    run : RunOptions
        How the rows run.
    """

    design: Path
    out: Path
    run: RunOptions = field(default_factory=RunOptions)


# -------------------------------------------------------------------- the stages

@dataclass(frozen=True, kw_only=True)
class StageConfig(Config):
    """What every stage of the study takes.

    Attributes
    ----------
    results : pathlib.Path
        The study folder; a stage reads earlier stages' files there and writes ``results/<stage>/``.
    base_seed : int
        Base of the per-run seeds (default: that of the committed ``doe_tables/`` designs).
    run : RunOptions
        How the driver runs the stage's design.
    """

    results: Path = RESULTS
    base_seed: int = BASE_SEED
    run: RunOptions = field(default_factory=RunOptions)


@dataclass(frozen=True, kw_only=True)
class PbOptions(Config):
    """The Plackett–Burman design's options (``design pb`` and ``stage pb``).

    Attributes
    ----------
    factors : tuple of str or None
        Screened factors by symbol; ``None``: all of the factors table.
    dummies : tuple of str
        Dummy columns, whose effects estimate the error.
    centre : int
        Centre points (all factors at their middle level).
    matrix : str
        ``paper``: Table 3's rows and signs; ``generated``: pyDOE3's.
    """

    factors: tuple[str, ...] | None = None
    dummies: tuple[str, ...] = DUMMIES_DEFAULT
    centre: int = 1
    matrix: str = "paper"


@dataclass(frozen=True, kw_only=True)
class PbConfig(StageConfig, PbOptions):
    """``stage pb``: run and screen the Plackett–Burman design, decide the significant factors.

    Attributes
    ----------
    screen_alpha : float
        Significance level of the screening's t-test, in (0, 1).
    significant : tuple of str or None
        Override: the factors that go on (at least 3); ``None``: decided by the screening.
    """

    screen_alpha: float = 0.05
    significant: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        check_level("screen_alpha", self.screen_alpha)  # else refused only after the runs


@dataclass(frozen=True, kw_only=True)
class TargetStage(StageConfig):
    """A stage that compares the angle with the target.

    Attributes
    ----------
    target : float or None
        Measured repose angle to calibrate to [deg]; ``None``: ``doe_tables/measured.csv`` (28.14).
    """

    target: float | None = None

    def target_deg(self) -> float:
        """The target angle [deg]: ``target`` or the measured one."""
        return contract.measured_angle() if self.target is None else float(self.target)


@dataclass(frozen=True, kw_only=True)
class SteepestConfig(TargetStage):
    """``stage steepest``: the path over the significant factors and its best step.

    Attributes
    ----------
    steps : int
        Points on the path, at least 2 (the paper's 6).
    start, end : dict
        Override: actual values by symbol at the first and the last step (factor units).
    best_step : int or None
        Override: the step that centres the Box–Behnken design; ``None``: the lowest relative error.
    """

    steps: int = 6
    start: dict[str, float] = field(default_factory=dict)
    end: dict[str, float] = field(default_factory=dict)
    best_step: int | None = None

    def __post_init__(self) -> None:
        if self.steps < 2:
            raise InputError("`steps`: a path needs at least 2 steps")


@dataclass(frozen=True, kw_only=True)
class BbdConfig(TargetStage):
    """``stage bbd``: the Box–Behnken design around the best step, the reduced model, the calibrated point.

    Attributes
    ----------
    centre : int
        Centre points (the paper's 3).
    reduce_alpha : float
        Significance level of the backward elimination, in (0, 1).
    rule : str
        Which point of the target surface: ``centre`` (closest to the design centre) or ``reference``.
    reference : dict or None
        With the ``reference`` rule: the point, actual values by symbol (factor units).
    optimum : dict or None
        Override: the calibrated point, actual values by symbol (factor units).
    """

    centre: int = 3
    reduce_alpha: float = 0.10
    rule: str = "centre"
    reference: dict[str, float] | None = None
    optimum: dict[str, float] | None = None

    def __post_init__(self) -> None:
        check_level("reduce_alpha", self.reduce_alpha)
        check_rule(self.rule, self.reference)


@dataclass(frozen=True, kw_only=True)
class VerifyStageConfig(TargetStage):
    """``stage verify``: repeats at the calibrated point against the target.

    Attributes
    ----------
    repeats : int
        Runs at the point, each its own seed (the paper's 3).
    alpha : float
        Level of the one-sample t-test, in (0, 1).
    """

    repeats: int = 3
    alpha: float = 0.05

    def __post_init__(self) -> None:
        check_level("alpha", self.alpha)


# stage name -> its configuration, in the chain's order
STAGE_CONFIGS: dict[str, type[StageConfig]] = {"pb": PbConfig, "steepest": SteepestConfig, "bbd": BbdConfig,
                                                "verify": VerifyStageConfig}


@dataclass(frozen=True, kw_only=True)
class ReportConfig(Config):
    """``stage report``: ``<results>/report.md`` from the stage files.

    Attributes
    ----------
    results : pathlib.Path
        The study folder.
    """

    results: Path = RESULTS


@dataclass(frozen=True, kw_only=True)
class ChainConfig(Config):
    """``chain`` (``run_all.sh``): the stages in order, then the report.

    Attributes
    ----------
    pb, steepest, bbd, verify : StageConfig
        Each stage's configuration.
    stop_after : str or None
        The last stage to run (the report is written still); ``None``: all of them.
    """

    pb: PbConfig = field(default_factory=PbConfig)
    steepest: SteepestConfig = field(default_factory=SteepestConfig)
    bbd: BbdConfig = field(default_factory=BbdConfig)
    verify: VerifyStageConfig = field(default_factory=VerifyStageConfig)
    stop_after: str | None = None

    def __post_init__(self) -> None:
        if self.stop_after is not None and self.stop_after not in STAGES:
            raise InputError(f"`stop_after`: {self.stop_after!r} is not a stage ({', '.join(STAGES)})")
        if len({s.results for s in self.stages().values()}) > 1:
            raise InputError("`results`: the stages of one chain share one study folder")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> Self:
        """The chain of one flat dict: each stage takes the values that are its fields (or run options).

        A key that no stage takes (and not ``stop_after``) raises :class:`InputError`.
        """
        run_names = {f.name for f in fields(RunOptions)}
        taken = {"stop_after"}
        stages = {}
        for name, kind in STAGE_CONFIGS.items():
            own = {f.name for f in fields(kind)} | run_names
            stages[name] = kind.from_dict({k: v for k, v in values.items() if k in own})
            taken |= own
        unknown = [k for k in values if k not in taken]
        if unknown:
            raise InputError(f"`{unknown[0]}`: not an option of any stage")
        return cls(**stages, stop_after=values.get("stop_after"))

    @property
    def results(self) -> Path:
        """The study folder."""
        return self.pb.results

    def stages(self) -> dict[str, StageConfig]:
        """Stage name -> configuration, in order."""
        return {name: getattr(self, name) for name in STAGE_CONFIGS}


# -------------------------------------------------------------------- design tables

@dataclass(frozen=True, kw_only=True)
class DesignConfig(Config):
    """``design KIND``: what every design table takes.

    Attributes
    ----------
    out : pathlib.Path
        The CSV file to write (its folder is created).
    base_seed : int
        Base of the per-run seeds, non-negative.
    factors_csv : pathlib.Path
        The factors table (symbols, parameter names, ranges).
    """

    out: Path
    base_seed: int
    factors_csv: Path = FACTORS_CSV


@dataclass(frozen=True, kw_only=True)
class PbDesignConfig(DesignConfig, PbOptions):
    """``design pb``: a Plackett–Burman design and its centre points (options: :class:`PbOptions`)."""


@dataclass(frozen=True, kw_only=True)
class SteepestDesignConfig(DesignConfig):
    """``design steepest``: points along a line from ``start``.

    Attributes
    ----------
    factors : tuple of str
        The moved factors by symbol.
    start : tuple of float
        Actual values at step 1, one per factor (factor units).
    steps : int
        Points on the path.
    step : tuple of float or None
        Actual increment per step, one per factor (factor units); or else ``direction``.
    direction : tuple of float or None
        Direction in coded units, e.g. the screening effects; or else ``step``.
    coded_step : float
        With ``direction``: the coded step of the leading factor.
    """

    factors: tuple[str, ...]
    start: tuple[float, ...]
    steps: int
    step: tuple[float, ...] | None = None
    direction: tuple[float, ...] | None = None
    coded_step: float = 1.0


@dataclass(frozen=True, kw_only=True)
class BbdDesignConfig(DesignConfig):
    """``design bbd``: a Box–Behnken design (3 factors or more).

    Attributes
    ----------
    factors : tuple of str
        The design's factors by symbol.
    low, high : tuple of float or None
        Actual values at coded -1 and +1, one per factor (factor units); ``None``: the factors table's range.
    centre : int
        Centre points, at least 1.
    """

    factors: tuple[str, ...]
    low: tuple[float, ...] | None = None
    high: tuple[float, ...] | None = None
    centre: int = BbdConfig.centre


@dataclass(frozen=True, kw_only=True)
class VerifyDesignConfig(DesignConfig):
    """``design verify``: repeats at one point with distinct seeds.

    Attributes
    ----------
    point : dict
        Actual values by symbol (factor units); the factors not given at their middle level.
    repeats : int
        Runs, at least 1.
    """

    point: dict[str, float]
    repeats: int = VerifyStageConfig.repeats


# -------------------------------------------------------------------- statistics of a table

@dataclass(frozen=True, kw_only=True)
class ScreenConfig(Config):
    """``screen``: the Plackett–Burman screening of a table with a response.

    Attributes
    ----------
    table : pathlib.Path
        CSV: ``run_id``, coded columns (-1/0/+1), the response.
    response : str
        The response column, e.g. ``angle_height_deg``.
    factors : tuple of str or None
        Real factors; ``None``: the columns named like a symbol.
    dummies : tuple of str or None
        Dummy columns for the error; ``None``: J, K, L where present; ``()``: none.
    alpha : float
        Significance level.
    as_json : bool
        Print the result as JSON (option ``--json``).
    """

    table: Path
    response: str
    factors: tuple[str, ...] | None = None
    dummies: tuple[str, ...] | None = None
    alpha: float = 0.05
    as_json: bool = False


@dataclass(frozen=True, kw_only=True)
class RsmConfig(Config):
    """``rsm``: quadratic response surface, ANOVA, reduction, and the point of a target.

    Attributes
    ----------
    table : pathlib.Path
        CSV: actual-unit factor columns and the response.
    response : str
        The response column.
    factors : tuple of str
        Factor symbols; a factor's column is named by its parameter (factors table) if present, else by its symbol.
    alpha : float
        Significance level of the backward elimination.
    target : float or None
        Solve the reduced model for this response (its unit); ``None``: no solving.
    rule : str
        Which point of the target surface: ``centre`` or ``reference``.
    reference : dict or None
        The reference point in actual units by symbol (``rule`` reference).
    level : float
        Coverage of the prediction interval.
    require_lack_of_fit : bool
        Refuse a table without replicated points (option ``--no-lack-of-fit`` turns it off).
    factors_csv : pathlib.Path
        The factors table, to find parameter-named columns (ignored if the file does not exist).
    as_json : bool
        Print the result as JSON (option ``--json``).
    """

    table: Path
    response: str
    factors: tuple[str, ...]
    alpha: float = 0.10
    target: float | None = None
    rule: str = "centre"
    reference: dict[str, float] | None = None
    level: float = 0.95
    require_lack_of_fit: bool = True
    factors_csv: Path = FACTORS_CSV
    as_json: bool = False

    def __post_init__(self) -> None:
        if self.target is None and self.reference:
            raise InputError("`reference` needs `target`")


@dataclass(frozen=True, kw_only=True)
class VerifyConfig(Config):
    """``verify``: relative errors and t-test of repeated runs against a measured value.

    Attributes
    ----------
    table : pathlib.Path
        CSV with one row per repeated simulation.
    response : str
        The response column, e.g. ``angle_height_deg``.
    measured : float
        The measured value, in the response's unit (e.g. 28.14 deg).
    alpha : float
        Level of the t-test.
    as_json : bool
        Print the result as JSON (option ``--json``).
    """

    table: Path
    response: str
    measured: float
    alpha: float = 0.05
    as_json: bool = False


@dataclass(frozen=True, kw_only=True)
class DiscrepancyConfig(Config):
    """``discrepancy``: what explains simulated against measured values.

    Attributes
    ----------
    measured, simulated : pathlib.Path
        CSV: ``condition_id``, conditions..., ``value``.
    alpha : float
        Benjamini–Hochberg level.
    encodings : dict
        Numeric coding of text conditions by column: ``"onehot"`` or level -> number (option ``--encode``).
    ignore : tuple of str
        Columns that are not conditions (e.g. sd, note).
    quantity : str or None
        The measured file is in the measured-data format: take its rows of this quantity.
    pair : str or None
        With ``quantity``: only the rows of this pair, e.g. ``quinoa-PLA``.
    as_json : bool
        Print the result as JSON (option ``--json``).
    """

    measured: Path
    simulated: Path
    alpha: float = 0.05
    encodings: dict[str, str | dict[str, float]] = field(default_factory=dict)
    ignore: tuple[str, ...] = ()
    quantity: str | None = None
    pair: str | None = None
    as_json: bool = False

    def __post_init__(self) -> None:
        if self.pair is not None and self.quantity is None:
            raise InputError("`pair`: only with `quantity` (a measured-data file)")


# -------------------------------------------------------------------- figures

@dataclass(frozen=True, kw_only=True)
class ScreenFiguresConfig(ScreenConfig):
    """``figures screen``: ``pareto.png`` (the options of :class:`ScreenConfig`).

    Attributes
    ----------
    out : pathlib.Path
        Folder of the PNGs; ``as_json`` prints the written paths as JSON.
    """

    out: Path


@dataclass(frozen=True, kw_only=True)
class RsmFiguresConfig(RsmConfig):
    """``figures rsm``: surfaces, predicted vs actual, residuals, target trace (the options of :class:`RsmConfig`).

    Attributes
    ----------
    out : pathlib.Path
        Folder of the PNGs; ``as_json`` prints the written paths as JSON.
    """

    out: Path


@dataclass(frozen=True, kw_only=True)
class SteepestFiguresConfig(Config):
    """``figures steepest``: ``steepest.png``, the response and relative error per step.

    Attributes
    ----------
    table : pathlib.Path
        A steepest-ascent table with responses (``step`` column optional).
    response : str
        The response column.
    measured : float
        The measured value, in the response's unit.
    out : pathlib.Path
        Folder of the PNG.
    as_json : bool
        Print the written paths as JSON (option ``--json``).
    """

    table: Path
    response: str
    measured: float
    out: Path
    as_json: bool = False


@dataclass(frozen=True, kw_only=True)
class HeapFiguresConfig(Config):
    """``figures heap``: ``heap.png``, a simulated heap beside the target cone (Fig. 7).

    Attributes
    ----------
    run_dir : pathlib.Path
        A repose run folder (``result.json``, ``heap.csv``).
    target : float
        The measured angle [deg].
    out : pathlib.Path
        Folder of the PNG.
    as_json : bool
        Print the written paths as JSON (option ``--json``).
    """

    run_dir: Path
    out: Path
    target: float = 28.14
    as_json: bool = False


# -------------------------------------------------------------------- model error

@dataclass(frozen=True, kw_only=True)
class ModelErrorFiles(Config):
    """The model-error study's folders.

    Attributes
    ----------
    results : pathlib.Path
        The study folder (its ``model_error/``).
    measured : pathlib.Path
        The measured data (``doe_tables/measured.csv`` format).
    """

    results: Path = RESULTS
    measured: Path = MEASURED_CSV


@dataclass(frozen=True, kw_only=True)
class ModelErrorRunConfig(ModelErrorFiles):
    """``model-error run``: one variant's repose runs.

    Attributes
    ----------
    variant : str
        One of :data:`analysis.study.model_error.VARIANTS`.
    heap : str
        ``full`` (the paper's 50 mm chassis) or ``reduced`` (``params.REDUCED_HEAP``).
    seeds : int
        Repeats, each its own seed; at least 2 (the run-to-run spread).
    run : RunOptions
        How the runs go.
    """

    variant: str
    heap: str = "full"
    seeds: int = 3
    run: RunOptions = field(default_factory=RunOptions)

    def __post_init__(self) -> None:
        if self.seeds < 2:
            raise InputError(f"`seeds`: {self.seeds}; need at least 2 to show the run-to-run spread")


@dataclass(frozen=True, kw_only=True)
class ModelErrorSummaryConfig(ModelErrorFiles):
    """``model-error summary``: the variants against the measured angle.

    Attributes
    ----------
    as_json : bool
        Print the summary as JSON (option ``--json``).
    """

    as_json: bool = False


@dataclass(frozen=True, kw_only=True)
class BenchConfig(ModelErrorFiles):
    """``model-error bench``: the virtual bench tests of the measured and the extended model.

    Attributes
    ----------
    profile : str
        Profile of the bench runs (moduli, time step); ``tiny`` gives the moduli of ``BENCH_TESTS.md``.
    workers : int
        Bench runs at a time, at least 1.
    """

    profile: str = "tiny"
    workers: int = 1

    def __post_init__(self) -> None:
        _check_workers(self.workers)


@dataclass(frozen=True, kw_only=True)
class DeriveConfig(BenchConfig):
    """``model-error derive``: the extension's inputs from the virtual bench tests.

    Attributes
    ----------
    spheres : int
        Member spheres of the extended grain: even, 6 to 64.
    """

    spheres: int = 12

    def __post_init__(self) -> None:
        if not 6 <= self.spheres <= 64 or self.spheres % 2:
            raise InputError(f"`spheres`: {self.spheres}; allowed: even integers in [6, 64]")
        super().__post_init__()


# -------------------------------------------------------------------- calibration

@dataclass(frozen=True, kw_only=True)
class CalibrateConfig(Config):
    """``calibrate``: the sequential calibration to a measured angle in few runs.

    The values are checked by :func:`analysis.study.calibrate.make_settings`.

    Attributes
    ----------
    target : float
        Measured repose angle to reach [deg].
    out : pathlib.Path
        The calibration folder (created; rerun to resume).
    factors : tuple of str
        Factors to calibrate, by symbol.
    region : str
        ``bbd`` (the paper's E 0.20-0.40, F 0.31-0.45, G 0.04-0.10), ``table2``, or ``SYM=LOW:HIGH,...``.
    fixed : dict or None
        Actual values of factors not calibrated, by symbol; ``None``: Table 2's middle.
    budget : int
        Total simulations, verification included.
    initial : int or None
        Runs of the initial design; ``None``: max(k + 2, 2k) for k factors.
    verify_runs : int
        Repeats at the chosen point.
    noise_sd : float
        Expected seed-to-seed sd of one angle [deg] (prior median).
    target_sd : float or None
        Standard uncertainty of the measured angle [deg]; ``None``: ``tolerance_pct`` of it.
    tolerance_pct : float
        Relative error of the verification mean counted as reached [%].
    level : float
        Coverage of the intervals and of the consistent set.
    profile : str or None
        Simulation profile of the driver; ``None``: its default.
    seed : int
        Base of the run seeds and of the proposals.
    factors_csv : pathlib.Path
        The factors table.
    as_json : bool
        Print the result as JSON (option ``--json``).
    """

    target: float
    out: Path
    factors: tuple[str, ...] = DEFAULT_FACTORS
    region: str = "bbd"
    fixed: dict[str, float] | None = None
    budget: int = 12
    initial: int | None = None
    verify_runs: int = 3
    noise_sd: float = 0.5
    target_sd: float | None = None
    tolerance_pct: float = 1.0
    level: float = 0.95
    profile: str | None = None
    seed: int = 0
    factors_csv: Path = FACTORS_CSV
    as_json: bool = False

