"""Sequential calibration: the measured angle in ≤ 12 simulations, with the set of parameters consistent with it.

``python -m analysis calibrate --target 28.14 --out DIR [--factors E,F,G] [--region bbd|table2|E=LO:HI,...]
[--fixed A=0.25,...] [--budget 12] [--initial N] [--verify-runs 3] [--noise-sd 0.5] [--target-sd SD]
[--profile NAME] [--seed N] [--json]``

Method
    1. *Initial design*: ``--initial`` runs (default max(k + 2, 2k): 6 for the three
       factors) on a Latin hypercube of the region, optimised for space filling.
    2. *Sequential runs*, one at a time: a Gaussian process with a linear trend and a
       noise term (``analysis.stats.gp``; its hyperparameters integrated over a grid) is
       fitted to every run so far, and the next run goes to the *chosen point* — the
       point of the region where the predicted mean angle equals the target, closest
       (coded units) to the region's centre, the rule ``rsm`` uses. Running there
       corrects the surface where the answer will be read; this continues while the
       budget leaves room for the verification.
    3. *Verification*: ``--verify-runs`` repeats (own seeds) at the final chosen
       point, fixed before they run. The calibration has *reached* the target when
       the mean of the verification angles is within ``--tolerance-pct`` (1 %) of
       it: 100·|ȳ − T|/T ≤ 1. The paper's "average error" (mean of the per-run
       errors) and the t-test of ``analysis.stats.verification`` are reported too.
    4. *Consistent set*, from the surrogate refitted to all runs: the parameter
       combinations x of the region whose interval for the seed-averaged angle,
       widened by the measurement's sd, contains the target:
       |μ(x) − T| ≤ z·√(s(x)² + σ_T²), z the normal quantile of ``--level``, σ_T
       the measurement's standard uncertainty (``--target-sd``; default 1 % of the
       target, as the paper gives no spread of its 10 measurements). It is reported as
       its per-factor extent, its share of the region, and a sample of points
       (``consistent_set.csv``).

How it compares with the paper's 37-run chain on analytic responses, over 100 seeds:
``benchmarks/bench_calibrate.py`` (``results/calibration_benchmark/fake_benchmark.md``).

A target the region cannot produce stops the calibration with an error once the
surrogate's ±3 s band over the whole region stays on one side of it, checked from
the first sequential run on (that run goes to the point of closest prediction, so the
most promising corner has been simulated before the target is declared out of reach).

Region and fixed factors
    ``--region bbd`` (default): the paper's Box–Behnken region for E, F, G
    (E 0.20–0.40, F 0.31–0.45, G 0.04–0.10, Table 5 levels 1 and 3) and Table 2's
    range for any other factor; ``table2``: Table 2's ranges (``factors.csv``);
    ``E=0.2:0.35,G=0.05:0.12``: those factors as given, the others as ``bbd``.
    Factors not calibrated sit at Table 2's middle level unless ``--fixed`` sets them.

Output folder (resumable)
    ``settings.json``      the options; a rerun with other options is refused.
    ``batch_NN.csv``       each batch's design table, written *before* it runs, in the
                           layout of ``analysis.stats.designs`` (``run_id`` ``cal_NN``; coded
                           columns by symbol — calibrated factors coded on the region,
                           the others on Table 2 —; actual columns by parameter name for
                           all factors; ``batch``, ``phase`` (initial, sequential,
                           verify), ``predicted_deg`` and ``predicted_sd_deg`` (the
                           surrogate's mean and latent sd at proposal time); ``replicate``;
                           ``seed``, from ``--seed`` via ``analysis.stats.designs.derive_seeds``).
    ``responses.csv``      every run done: the design rows with ``status`` and
                           ``angle_height_deg`` (degrees), rewritten atomically after
                           each batch.
    ``calibration.json``   the result (also printed with ``--json``).
    ``consistent_set.csv`` the sample of the consistent set (actual units), with the
                           surrogate's ``predicted_deg``, ``predicted_sd_deg`` and
                           ``implausibility`` (|μ − T|/√(s² + σ_T²)).
    ``runs/``              the driver backend's run folders.
Rerunning the same command continues a killed calibration: batches already written
are reused and runs already in ``responses.csv`` are not run again (nor, with the
driver, runs it finished before the kill: it skips rows whose run folder holds their
result). Proposals depend only on the runs and on ``--seed``, so a resumed calibration
ends where an uninterrupted one would. A failed run counts against the budget and is
left out of the surrogate.

Simulations
    Every batch goes through the study driver (``analysis.study.driver.run_design``, in
    this process: one YADE process per run, one per core, with its locks, time limits and
    kill-on-exit), on ``DIR/runs`` with ``--profile``; it writes ``DIR/runs/responses.csv``
    and a folder per run. ``run_calibration`` takes any :data:`Simulator`: the many-seed
    benchmark (``benchmarks/bench_calibrate.py``) passes the analytic responses of
    ``analysis.stats.analytic_response`` (backend ``analytic``, which the command line
    does not offer).
"""
from __future__ import annotations

import json
import sys
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import pandas as pd
from scipy import stats

from analysis import contract
from analysis.contract import RESPONSE
from analysis.errors import InputError
from analysis.fileio import atomic_write
from analysis.layout import CALIBRATION_JSON, RESPONSES
from analysis.stats import analytic_response
from analysis.stats.designs import derive_seeds
from analysis.stats.gp import GaussianProcess
from analysis.stats.sequential import candidates, check_reachable, chosen_point, consistent_mask, initial_design
from analysis.stats.verification import verify_values
from analysis.study import driver
from analysis.study.config import DEFAULT_FACTORS, CalibrateConfig
from analysis.tables import jsonable, parse_list, print_json, read_table


# Simulator: design rows (actual parameter columns by name, run_id, seed) ->
# run_id, status ("ok"/"failed") and angle_height_deg (degrees), one row per run.
Simulator = Callable[[pd.DataFrame], pd.DataFrame]

PAPER_BBD_REGION: dict[str, tuple[float, float]] = {"E": (0.20, 0.40), "F": (0.31, 0.45), "G": (0.04, 0.10)}
N_SET_CANDIDATES = 4096  # quasi-random points of the region on which the consistent set is mapped
N_SAMPLE = 100  # points of the consistent set written out
ACTUAL_DECIMALS = 5  # proposals are rounded to this many decimals in actual units
BACKENDS: tuple[str, ...] = ("driver", "analytic")
# Columns a calibration adds to the design-table layout (the driver accepts only that layout).
PROPOSAL_COLUMNS: tuple[str, ...] = ("batch", "phase", "predicted_deg", "predicted_sd_deg")


@dataclass(frozen=True)
class Settings:
    """Everything that determines a calibration (saved as ``settings.json``).

    Attributes
    ----------
    target
        Measured angle to reach, degrees.
    factors
        Calibrated factor symbols.
    low, high
        The region in actual units, one per calibrated factor.
    fixed
        Actual value by symbol of every factor not calibrated.
    budget
        Total simulations allowed, verification included.
    n_initial, n_verify
        Runs of the initial design and of the verification.
    noise_sd
        Expected seed-to-seed sd of one simulated angle (prior median), degrees.
    target_sd
        Standard uncertainty of the measured angle, degrees.
    tolerance_pct
        Relative error of the verification mean counted as reached, %.
    level
        Coverage of the reported intervals and of the consistent set.
    seed
        Base of the run seeds and of the proposals' random numbers.
    backend, fake, profile
        How runs are simulated (see the module docstring): ``driver`` with a profile, or
        ``analytic`` with the name of the analytic response in ``fake`` (the key keeps its
        old name so that ``settings.json`` of finished calibrations still matches).
    """

    target: float
    factors: tuple[str, ...]
    low: tuple[float, ...]
    high: tuple[float, ...]
    fixed: dict[str, float]
    budget: int
    n_initial: int
    n_verify: int
    noise_sd: float
    target_sd: float
    tolerance_pct: float
    level: float
    seed: int
    backend: str
    fake: str | None
    profile: str | None

    @property
    def centre(self) -> np.ndarray:
        return (np.array(self.low) + np.array(self.high)) / 2

    @property
    def half_range(self) -> np.ndarray:
        return (np.array(self.high) - np.array(self.low)) / 2

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form (tuples as lists), as stored in ``settings.json``."""
        return json.loads(json.dumps(asdict(self)))


def default_initial(k: int) -> int:
    """Initial-design size for ``k`` factors: a linear trend and the noise need k + 2; 2k fills better."""
    return max(k + 2, 2 * k)


def make_settings(
    factors_table: pd.DataFrame,
    target: float,
    factors: Sequence[str] = DEFAULT_FACTORS,
    region: str = "bbd",
    fixed: dict[str, float] | None = None,
    budget: int = 12,
    n_initial: int | None = None,
    n_verify: int = 3,
    noise_sd: float = 0.5,
    target_sd: float | None = None,
    tolerance_pct: float = 1.0,
    level: float = 0.95,
    seed: int = 0,
    backend: str = "driver",
    fake: str = "paper",
    profile: str | None = None,
) -> Settings:
    """Validated :class:`Settings` from user options (every check names the parameter).

    Parameters
    ----------
    factors_table
        From :func:`analysis.tables.read_factors`.
    target
        Measured angle, degrees (0 < target < 90).
    factors
        Symbols to calibrate.
    region
        ``bbd``, ``table2`` or ``SYM=LOW:HIGH,...`` (module docstring).
    fixed
        Actual values of non-calibrated factors by symbol (default Table 2 middle).
    budget, n_initial, n_verify, noise_sd, target_sd, tolerance_pct, level, seed, backend, profile
        See :class:`Settings`; ``n_initial`` defaults to :func:`default_initial`,
        ``target_sd`` to ``tolerance_pct`` % of the target (the paper gives no spread of
        its 10 measurements).
    fake
        Name of the analytic response, used with ``backend="analytic"`` only.

    Returns
    -------
    Settings
    """
    if not (np.isfinite(target) and 0 < target < 90):
        raise InputError(f"`target`: {target} is not a repose angle; give degrees between 0 and 90")
    factors = list(factors)
    if not factors:
        raise InputError("`factors`: no factors given")
    unknown = [s for s in factors if s not in factors_table.index]
    if unknown:
        raise InputError(f"`factors`: {', '.join(unknown)} not in the factors table; "
                         f"allowed are {', '.join(factors_table.index)}")
    k = len(factors)
    low, high = _region(factors_table, factors, region)
    fixed = dict(fixed or {})
    clash = [s for s in fixed if s in factors]
    bad = [s for s in fixed if s not in factors_table.index]
    if bad:
        raise InputError(f"`fixed`: {', '.join(bad)} not in the factors table")
    if clash:
        raise InputError(f"`fixed`: {', '.join(clash)} is calibrated (`factors`); a calibrated factor cannot be fixed")
    fixed_all = {s: float(fixed.get(s, factors_table.at[s, "centre"])) for s in factors_table.index if s not in factors}
    n_initial = default_initial(k) if n_initial is None else n_initial
    if n_initial < k + 2:
        raise InputError(f"`n_initial`: {n_initial} runs cannot fit a trend in {k} factors and the noise; "
                         f"give at least {k + 2}")
    if n_verify < 2:
        raise InputError(f"`n_verify`: {n_verify}; the verification needs at least 2 repeats")
    if budget < n_initial + n_verify:
        raise InputError(f"`budget`: {budget} is too small: the initial design needs {n_initial} runs (`n_initial`) "
                         f"and the verification {n_verify} (`n_verify`); give at least {n_initial + n_verify}")
    for name, v in (("noise_sd", noise_sd), ("tolerance_pct", tolerance_pct)):
        if not (np.isfinite(v) and v > 0):
            raise InputError(f"`{name}`: {v} must be a positive number")
    target_sd = target * tolerance_pct / 100 if target_sd is None else target_sd
    if not (np.isfinite(target_sd) and target_sd >= 0):
        raise InputError(f"`target_sd`: {target_sd} must be a non-negative number")
    if not 0 < level < 1:
        raise InputError(f"`level`: {level} is not between 0 and 1")
    if seed < 0:
        raise InputError(f"`seed`: {seed} is negative; give a non-negative integer")
    if backend not in BACKENDS:
        raise InputError(f"`backend` {backend!r}: allowed are {', '.join(BACKENDS)}")
    if backend == "analytic":
        analytic_response.check_name(fake)
        if profile is not None:
            raise InputError("`profile`: only the driver backend runs profiles")
    elif profile is not None and profile not in driver_profiles():
        raise InputError(f"`profile`: {profile!r} is unknown; allowed are {', '.join(driver_profiles())}")
    return Settings(float(target), tuple(factors), tuple(low), tuple(high), fixed_all, budget, n_initial, n_verify,
                    float(noise_sd), float(target_sd), float(tolerance_pct), float(level), seed, backend,
                    fake if backend == "analytic" else None, profile)


def _region(factors_table: pd.DataFrame, factors: list[str], spec: str) -> tuple[list[float], list[float]]:
    """Low and high of each calibrated factor from a ``region`` value."""
    def base(s: str) -> tuple[float, float]:
        if spec != "table2" and s in PAPER_BBD_REGION:
            return PAPER_BBD_REGION[s]
        return float(factors_table.at[s, "low"]), float(factors_table.at[s, "high"])

    given: dict[str, tuple[float, float]] = {}
    if spec not in ("bbd", "table2"):
        for item in parse_list(spec, "`region`"):
            sym, sep, rng_text = item.partition("=")
            lo_text, colon, hi_text = rng_text.partition(":")
            try:
                if not (sep and colon):
                    raise ValueError
                lo, hi = float(lo_text), float(hi_text)
            except ValueError:
                raise InputError(f"`region`: {item!r} is not SYMBOL=LOW:HIGH (e.g. E=0.2:0.4), "
                                 "nor 'bbd' or 'table2'") from None
            sym = sym.strip()
            if sym not in factors:
                raise InputError(f"`region`: {sym} is not calibrated (`factors` {','.join(factors)})")
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise InputError(f"`region`: factor {sym}: low {lo:g} must be below high {hi:g}")
            given[sym] = (lo, hi)
    bounds = [given.get(s, base(s)) for s in factors]
    return [b[0] for b in bounds], [b[1] for b in bounds]


# ---------------------------------------------------------------- design tables

def _coded_to_actual(settings: Settings, coded: np.ndarray) -> np.ndarray:
    return np.round(settings.centre + settings.half_range * np.atleast_2d(coded), ACTUAL_DECIMALS)


def coded_points(settings: Settings, table: pd.DataFrame, factors_table: pd.DataFrame) -> np.ndarray:
    """The calibrated factors of a table's rows in region-coded units, n × k."""
    actual = np.column_stack([table[factors_table.at[s, "name"]].to_numpy(dtype=float) for s in settings.factors])
    return (actual - settings.centre) / settings.half_range


def design_table(
    settings: Settings,
    factors_table: pd.DataFrame,
    coded: np.ndarray,
    first: int,
    batch: int,
    phase: str,
    previous: pd.DataFrame,
    predicted: tuple[float, float] | None = None,
) -> pd.DataFrame:
    """A batch's design table in the layout of ``analysis.stats.designs`` (module docstring).

    Parameters
    ----------
    settings
        The calibration.
    factors_table
        Factors table.
    coded
        Region-coded points of the calibrated factors, m × k.
    first
        Number of runs in earlier batches (run ids and seeds continue from it).
    batch, phase
        Batch number (1-based) and ``initial``, ``sequential`` or ``verify``.
    previous
        Earlier batches' rows (to count replicates of a point).
    predicted
        The surrogate's mean and latent sd at the proposed point (``None``: no surrogate yet).

    Returns
    -------
    pandas.DataFrame
    """
    actual = _coded_to_actual(settings, coded)
    m = len(actual)
    out = pd.DataFrame({"run_id": [f"cal_{first + i + 1:02d}" for i in range(m)]})
    values: dict[str, np.ndarray] = {}
    for sym, row in factors_table.iterrows():
        if sym in settings.factors:
            j = settings.factors.index(sym)
            v = actual[:, j]
            out[sym] = np.round((v - settings.centre[j]) / settings.half_range[j], 10)
        else:
            v = np.full(m, settings.fixed[sym])
            out[sym] = np.round((v - row["centre"]) / row["half_range"], 10)
        values[row["name"]] = v
    for name, v in values.items():
        out[name] = v
    out["batch"] = batch
    out["phase"] = phase
    out["predicted_deg"] = np.nan if predicted is None else predicted[0]
    out["predicted_sd_deg"] = np.nan if predicted is None else predicted[1]
    names = [factors_table.at[s, "name"] for s in settings.factors]
    both = pd.concat([previous[names], out[names]], ignore_index=True) if len(previous) else out[names]
    out["replicate"] = (both.round(ACTUAL_DECIMALS).groupby(names, sort=False).cumcount() + 1).to_numpy()[-m:]
    out["seed"] = derive_seeds(settings.seed, "calibrate", settings.budget)[first:first + m]
    return out


# ---------------------------------------------------------------- surrogate and solving

def fit_surrogate(settings: Settings, runs: pd.DataFrame, factors_table: pd.DataFrame) -> GaussianProcess:
    """The GP fitted to the successful runs of ``runs`` (region-coded inputs)."""
    ok = runs[runs["status"] == "ok"]
    if len(ok) < len(settings.factors) + 2:
        failed = ", ".join(runs.loc[runs["status"] != "ok", "run_id"])
        raise InputError(f"only {len(ok)} successful runs; the surrogate needs at least "
                         f"{len(settings.factors) + 2} (failed runs: {failed})")
    return GaussianProcess.fit(coded_points(settings, ok, factors_table), ok[RESPONSE].to_numpy(dtype=float),
                               settings.noise_sd)


# ---------------------------------------------------------------- the loop

def _write_atomic(df: pd.DataFrame, path: Path) -> None:
    """A table as CSV (``%.10g`` numbers), atomically."""
    atomic_write(path, df.to_csv(index=False, float_format="%.10g"))


def _prepare(settings: Settings, out: Path) -> None:
    """Create ``out`` with ``settings.json``, or check that it holds this calibration."""
    path = out / "settings.json"
    if path.is_file():
        saved = json.loads(path.read_text())
        new = settings.to_json()
        diff = sorted(k for k in set(saved) | set(new) if saved.get(k) != new.get(k))
        if diff:
            shown = "; ".join(f"{k}: {saved.get(k)} -> {new.get(k)}" for k in diff)
            raise InputError(f"{out}: holds a calibration with other settings ({shown}); rerun with the same "
                             "options to resume it, or give a new --out")
        return
    if out.exists() and any(out.iterdir()):
        raise InputError(f"{out}: exists and is not a calibration folder (no settings.json); give a new --out")
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(path, json.dumps(settings.to_json(), indent=2) + "\n")


def _next_batch(settings: Settings, factors_table: pd.DataFrame, runs: pd.DataFrame, batch: int,
                rng: np.random.Generator) -> pd.DataFrame | None:
    """The next batch's design table, or ``None`` once the verification has run."""
    k = len(settings.factors)
    if len(runs) == 0:
        return design_table(settings, factors_table, initial_design(k, settings.n_initial, rng), 0, batch,
                            "initial", runs)
    if (runs["phase"] == "verify").any():
        return None
    gp = fit_surrogate(settings, runs, factors_table)
    cand = candidates(k, rng)
    room = len(runs) + 1 + settings.n_verify <= settings.budget
    if (runs["phase"] == "sequential").any() or not room:
        # Not after the initial design alone: a target near a corner it left empty would be
        # refused; the first sequential run goes to the point of closest prediction instead.
        check_reachable(gp, settings.target, cand, len(runs))
    point = chosen_point(gp, settings.target, cand)
    mu, sd = gp.predict(point)
    if room:
        return design_table(settings, factors_table, point[None], len(runs), batch, "sequential", runs,
                            (float(mu[0]), float(sd[0])))
    return design_table(settings, factors_table, np.repeat(point[None], settings.n_verify, axis=0), len(runs),
                        batch, "verify", runs, (float(mu[0]), float(sd[0])))


def _checked_responses(rows: pd.DataFrame, got: pd.DataFrame) -> pd.DataFrame:
    """The simulator's answer for ``rows``, checked: one ok/failed row per run, finite angles when ok."""
    missing = sorted(set(rows["run_id"]) - set(got["run_id"]))
    if missing:
        raise BackendError(f"the simulator returned no result for {', '.join(missing)}")
    got = got.drop_duplicates("run_id", keep="last").set_index("run_id").loc[rows["run_id"]]
    bad_status = got.index[~got["status"].isin(["ok", "failed"])]
    if len(bad_status):
        raise BackendError(f"run {bad_status[0]}: status {got.at[bad_status[0], 'status']!r} is neither ok nor failed")
    angle = pd.to_numeric(got[RESPONSE], errors="coerce")
    bad = got.index[(got["status"] == "ok") & ~np.isfinite(angle)]
    if len(bad):
        raise BackendError(f"run {bad[0]}: status ok but {RESPONSE} is not a finite number")
    return pd.DataFrame({"run_id": rows["run_id"].to_numpy(), "status": got["status"].to_numpy(),
                         RESPONSE: angle.to_numpy(dtype=float)})


def run_calibration(settings: Settings, simulator: Simulator, out: Path,
                    factors_table: pd.DataFrame) -> dict[str, Any]:
    """Run (or resume) a calibration in ``out`` and return its result.

    Parameters
    ----------
    settings
        From :func:`make_settings`.
    simulator
        Runs design rows; see :data:`Simulator`.
    out
        The calibration folder (module docstring).
    factors_table
        Factors table.

    Returns
    -------
    dict
        The result written to ``calibration.json`` (see :func:`report`).
    """
    out = Path(out)
    _prepare(settings, out)
    path = out / RESPONSES
    runs = read_table(path) if path.is_file() else pd.DataFrame()
    batch = 0
    while True:
        batch += 1
        batch_path = out / f"batch_{batch:02d}.csv"
        if batch_path.is_file():
            table = read_table(batch_path)
        else:
            rng = np.random.default_rng([settings.seed, batch])  # proposals reproducible on resume
            table = _next_batch(settings, factors_table, runs, batch, rng)
            if table is None:
                break
            _write_atomic(table, batch_path)
        done = set(runs["run_id"]) if len(runs) else set()
        pending = table[~table["run_id"].isin(done)]
        if len(pending):
            got = _checked_responses(pending, simulator(pending.reset_index(drop=True)))
            runs = pd.concat([runs, pending.merge(got, on="run_id")], ignore_index=True)
            _write_atomic(runs, path)
    result = report(settings, runs, factors_table, np.random.default_rng([settings.seed, 0]))
    sample = pd.DataFrame(result["consistent_set"].pop("sample_table"))
    _write_atomic(sample, out / "consistent_set.csv")
    result["files"] = {name: str(out / name) for name in
                       ("settings.json", RESPONSES, "consistent_set.csv", CALIBRATION_JSON)}
    atomic_write(out / CALIBRATION_JSON, json.dumps(jsonable(result), indent=2, allow_nan=False) + "\n")
    return result


def report(settings: Settings, runs: pd.DataFrame, factors_table: pd.DataFrame,
           rng: np.random.Generator) -> dict[str, Any]:
    """The result of a finished calibration.

    Parameters
    ----------
    settings
        The calibration.
    runs
        Every run (``responses.csv``), the verification included.
    factors_table
        Factors table.
    rng
        For the candidate points of the consistent set and its sample.

    Returns
    -------
    dict
        ``chosen`` (actual value by symbol and ``params`` by parameter name for every
        factor), ``predicted_deg``, ``predicted_sd_deg``, ``interval_mean_deg`` and
        ``interval_new_run_deg`` (``level`` coverage; from the surrogate refitted to all
        runs), ``noise_sd_deg``, ``n_simulations``, ``n_initial``, ``n_sequential``,
        ``n_verify``, ``verification`` (see :func:`analysis.stats.verification.verify_values`,
        plus ``run_ids`` and ``angles_deg``), ``reached`` and ``rule``,
        ``consistent_set`` (``criterion``, ``share_of_region``, ``extent`` {symbol:
        [min, max]}, ``sample`` and ``sample_table``), ``history`` (per batch: phase,
        run ids, points, predicted and simulated angles) and the settings.
    """
    names = {s: factors_table.at[s, "name"] for s in factors_table.index}
    ver = runs[runs["phase"] == "verify"]
    point_actual = ver[[names[s] for s in settings.factors]].iloc[0].to_numpy(dtype=float)
    point = (point_actual - settings.centre) / settings.half_range
    gp = fit_surrogate(settings, runs, factors_table)
    mu, sd = (float(v[0]) for v in gp.predict(point))
    z = float(stats.norm.ppf((1 + settings.level) / 2))
    sd_run = float(np.hypot(sd, gp.noise_sd))
    ok = ver[ver["status"] == "ok"]
    angles = ok[RESPONSE].to_numpy(dtype=float)
    if len(angles) >= 2:
        verification = {**verify_values(angles, settings.target), "run_ids": ok["run_id"].tolist(),
                        "angles_deg": angles.tolist()}
        reached = verification["relative_error_of_mean_pct"] <= settings.tolerance_pct
    else:
        verification = {"n": len(angles), "run_ids": ok["run_id"].tolist(), "angles_deg": angles.tolist(),
                        "note": "fewer than 2 verification runs succeeded"}
        reached = False

    k = len(settings.factors)
    cand = candidates(k, rng, N_SET_CANDIDATES)
    mask, cmu, csd, impl = consistent_mask(gp, cand, settings.target, settings.target_sd, settings.level)
    inside = np.flatnonzero(mask)
    pick = np.sort(rng.choice(inside, size=min(N_SAMPLE, len(inside)), replace=False)) if len(inside) else inside
    actual = settings.centre + settings.half_range * cand
    sample_table = {names[s]: actual[pick, j] for j, s in enumerate(settings.factors)}
    sample_table.update(predicted_deg=cmu[pick], predicted_sd_deg=csd[pick], implausibility=impl[pick])
    extent = {s: [float(actual[inside, j].min()), float(actual[inside, j].max())] if len(inside) else None
              for j, s in enumerate(settings.factors)}

    history = []
    for b, rows in runs.groupby("batch", sort=True):
        history.append({
            "batch": int(b), "phase": rows["phase"].iloc[0], "run_ids": rows["run_id"].tolist(),
            "points": [{s: float(r[names[s]]) for s in settings.factors} for _, r in rows.iterrows()],
            "predicted_deg": rows["predicted_deg"].iloc[0], "predicted_sd_deg": rows["predicted_sd_deg"].iloc[0],
            "angles_deg": rows[RESPONSE].tolist(), "status": rows["status"].tolist(),
        })
    phases = runs["phase"].value_counts()
    return {
        "target": settings.target,
        "tolerance_pct": settings.tolerance_pct,
        "factors": list(settings.factors),
        "region": {s: [settings.low[j], settings.high[j]] for j, s in enumerate(settings.factors)},
        "fixed": settings.fixed,
        "chosen": {**{s: float(point_actual[j]) for j, s in enumerate(settings.factors)},
                   "coded": {s: float(point[j]) for j, s in enumerate(settings.factors)},
                   "params": {names[s]: float(ver[names[s]].iloc[0]) for s in factors_table.index}},
        "predicted_deg": mu,
        "predicted_sd_deg": sd,
        "interval_mean_deg": [mu - z * sd, mu + z * sd],
        "interval_new_run_deg": [mu - z * sd_run, mu + z * sd_run],
        "level": settings.level,
        "noise_sd_deg": gp.noise_sd,
        "n_simulations": len(runs),
        "budget": settings.budget,
        "n_initial": int(phases.get("initial", 0)),
        "n_sequential": int(phases.get("sequential", 0)),
        "n_verify": int(phases.get("verify", 0)),
        "verification": verification,
        "reached": bool(reached),
        "rule": (f"reached when the mean of the {settings.n_verify} verification runs at the chosen point is "
                 f"within {settings.tolerance_pct:g} % of the target: 100*|mean - target|/target <= "
                 f"{settings.tolerance_pct:g}"),
        "consistent_set": {
            "criterion": (f"|mu(x) - target| <= {z:.3f} * sqrt(s(x)^2 + target_sd^2), target_sd = "
                          f"{settings.target_sd:g} deg; mu, s: the surrogate's mean and latent sd from all runs"),
            "share_of_region": float(mask.mean()),
            "extent": extent,
            "n_candidates": len(cand),
            "sample": [{s: float(actual[i, j]) for j, s in enumerate(settings.factors)} for i in pick],
            "sample_table": sample_table,
        },
        "history": history,
        "settings": settings.to_json(),
    }


# ---------------------------------------------------------------- backends

class BackendError(InputError):
    """The simulator failed or answered out of contract; the command line reports it in one line (exit 2)."""


def analytic_inputs(factors_csv: Path | None = None) -> analytic_response.ResponseInputs:
    """The numbers of the analytic responses: Table 2's coding, Eq. (5) and Table 4's effects.

    Parameters
    ----------
    factors_csv
        The factors table (default ``doe_tables/factors.csv``), for the coding; Eq. (5) and
        Table 4 come from ``doe_tables/reference.csv`` (:data:`analysis.contract.PAPER`).

    Returns
    -------
    analysis.stats.analytic_response.ResponseInputs
        Table 4's effects of the factors outside Eq. (5) (A, B, C, D, H), by parameter name.
    """
    t = contract.factors() if factors_csv is None else contract.factors(factors_csv)
    coding = analytic_response.Coding(dict(zip(t["name"], t["centre"].astype(float))),
                                      dict(zip(t["name"], t["half_range"].astype(float))))
    effects = {t.at[sym, "name"]: contract.PAPER["effect"][sym] for sym in t.index if sym not in ("E", "F", "G")}
    return analytic_response.ResponseInputs(coding, contract.eq5(), effects)


def analytic_responses() -> dict[str, analytic_response.Response]:
    """The analytic responses (:mod:`analysis.stats.analytic_response`) on the committed tables, by name."""
    return analytic_response.responses(analytic_inputs())


def analytic_simulator(name: str) -> Simulator:
    """The analytic response ``name`` of :mod:`analysis.stats.analytic_response` as a :data:`Simulator`."""
    analytic_response.check_name(name)
    response = analytic_responses()[name]
    return lambda rows: analytic_response.simulate(response, rows)


def driver_profiles() -> list[str]:
    """Profile names the driver accepts (``yade_scripts/params.py``, through :mod:`analysis.contract`)."""
    return sorted(contract.PROFILES)


def driver_simulator(runs_dir: Path, profile: str | None = None) -> Simulator:
    """The study driver as a :data:`Simulator` — the only code that knows the driver's interface.

    Per call the rows are written, in the design-table columns the driver accepts, to
    ``runs_dir/design_<first>-<last>.csv`` and run by :func:`analysis.study.driver.run_design`
    on ``runs_dir`` (``profile``: the driver's default if ``None``); the driver skips rows
    already done in ``runs_dir`` and writes ``runs_dir/responses.csv`` (``run_id``,
    ``status``, ``angle_height_deg``, ...), from which the rows' results are read. A failed
    row is an answer (its status says so); a design the driver refuses stops the
    calibration. The driver's summary goes to stderr so that ``--json`` output stays clean.
    """
    def run(rows: pd.DataFrame) -> pd.DataFrame:
        runs_dir.mkdir(parents=True, exist_ok=True)
        design = runs_dir / f"design_{rows['run_id'].iloc[0]}-{rows['run_id'].iloc[-1]}.csv"
        _write_atomic(rows[[c for c in rows.columns if c not in PROPOSAL_COLUMNS]], design)
        options = driver.RunOptions(profile=profile) if profile else driver.RunOptions()
        try:
            result = driver.run_design(design, runs_dir, options)
        except InputError as exc:
            raise BackendError(f"the driver refused {design}: {exc}. Runs finished are kept: rerun the same "
                               "command to resume") from None
        print(driver.summary(result, str(runs_dir)), file=sys.stderr)
        table = read_table(runs_dir / RESPONSES)
        for col in ("run_id", "status", RESPONSE):
            if col not in table.columns:
                raise BackendError(f"{runs_dir / 'responses.csv'}: no column {col!r}")
        return table[table["run_id"].isin(rows["run_id"])][["run_id", "status", RESPONSE]]

    return run


def make_simulator(settings: Settings, out: Path) -> Simulator:
    """The simulator of ``settings.backend`` for a calibration in ``out``."""
    if settings.backend == "analytic":
        return analytic_simulator(settings.fake or "")
    return driver_simulator(out / "runs", settings.profile)


# ---------------------------------------------------------------- command line

def main(config: CalibrateConfig) -> int:
    """``python -m analysis calibrate``: run or resume the calibration and print its result."""
    factors_table = contract.factors(config.factors_csv)
    settings = make_settings(factors_table, config.target, config.factors, config.region, config.fixed,
                             config.budget, config.initial, config.verify_runs, config.noise_sd, config.target_sd,
                             config.tolerance_pct, config.level, config.seed, "driver", "paper", config.profile)
    result = run_calibration(settings, make_simulator(settings, config.out), config.out, factors_table)
    if config.as_json:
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
    print(f"files: {config.out}")
    return 0
