"""Runs needed and error reached: the sequential calibration vs. the paper's full chain, on analytic responses.

Usage::

    .venv/bin/python benchmarks/bench_calibrate.py [--seeds 100] [--fakes paper,saturating] [--out DIR]

For each fake of ``analysis.stats.analytic_response`` and each seed 0 … N−1 (seeded noise, so every
number is reproducible):

``sequential (bbd)``
    ``analysis.study.calibrate`` with its defaults: E, F, G on the paper's Box–Behnken
    region, budget 12 (6 initial, 3 sequential, 3 verification runs).
``sequential (bbd), budget 9``
    the same without sequential runs (6 initial + 3 verification): what the
    sequential runs add.
``sequential (table2)``
    the same on Table 2's ranges of E, F, G: no knowledge from the paper's 19
    screening and steepest-ascent runs, only its choice of factors.
``full chain``
    the study's chain (``run_all.sh``: ``analysis.study.stages``) with the fake in place of
    the driver, every decision by the stages' own functions: Plackett–Burman (A–H +
    J, K, L, 12 runs + 1 centre) screened at α = 0.05 with the dummy error, the
    significant factors (padded to 3 by |effect|; ``stages.pb.choose_significant``)
    → 6-step steepest ascent from the lower- to the higher-angle end of their Table 2
    ranges (``stages.steepest.path_ends``) → the step of least relative error
    (``choose_step``) as Box–Behnken centre, its neighbours as low and high
    (``stages.bbd.levels``), 3 centre points → reduced quadratic solved for the target,
    point closest to the design centre (``rsm.analyse``) → 3 verification runs:
    13 + 6 + 15 + 3 = 37 runs for 3 factors.

Reported per fake and method: simulations used; the *true* error of the chosen point
(the fake's noise-free angle there, 100·|θ(x) − T|/T — what the calibration got
right); the verification error by the calibration's rule (mean of the verification
runs, 100·|ȳ − T|/T — what a user sees, noise included); the paper's average error
(mean of the per-run errors); medians, 90th percentiles and the fraction of seeds
within 1 %. With seed-to-seed sd σ and 3 verification runs the verification mean
alone has sd σ/√3, so even a perfect point is judged within 1 % (0.28°) only in
P(|Z| < 0.28·√3/σ) of seeds: 67 % for σ = 0.5°, 46 % for σ = 0.8°. Both methods
verify with 3 runs, so that ceiling is the same for both.

Writes ``fake_benchmark.json`` (settings, per-seed records, summary) and
``fake_benchmark.md`` (the table and the command) to ``--out`` (default
``results/calibration_benchmark``).
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from analysis import contract
from analysis.stats import analytic_response
from analysis.study import calibrate
from analysis.stats import designs, rsm, screening
from analysis.study.stages import bbd as bbd_stage, pb as pb_stage, steepest as steepest_stage
from analysis.errors import InputError
from analysis.paths import RESULTS
from analysis.tables import jsonable
from analysis.stats.verification import verify_values

TARGET = 28.14
N_STEPS = 6
OUT_DEFAULT = RESULTS / "calibration_benchmark"


def _simulate(fake: analytic_response.Response, table: pd.DataFrame) -> pd.DataFrame:
    """The design table joined with the fake's angles."""
    return table.merge(analytic_response.simulate(fake, table), on="run_id")


def _true_error_pct(fake: analytic_response.Response, factors: pd.DataFrame, point: dict[str, float]) -> float:
    """100·|θ(x) − T|/T of the noise-free fake at a point (symbols; the others at Table 2 middle)."""
    params = {row["name"]: [point.get(sym, row["centre"])] for sym, row in factors.iterrows()}
    return float(100 * abs(fake.true_angle(pd.DataFrame(params))[0] - TARGET) / TARGET)


def full_chain(fake: analytic_response.Response, factors: pd.DataFrame, seed: int) -> dict[str, Any]:
    """The study's chain (``analysis.study.stages``' decisions) with the fake in place of the driver."""
    pb = _simulate(fake, designs.plackett_burman(factors, base_seed=seed))
    screened = screening.screen(pb, calibrate.RESPONSE, list(factors.index), list(designs.DUMMIES_DEFAULT), 0.05)
    symbols = pb_stage.choose_significant(screened, None, list(factors.index))["value"]
    start, end, _ = steepest_stage.path_ends(factors, symbols, screened["effects"], {}, {})
    increment = (end - start) / (N_STEPS - 1)
    path = _simulate(fake, designs.steepest_ascent(factors, symbols, start, N_STEPS, step=increment, base_seed=seed))
    rel = 100 * np.abs(path[calibrate.RESPONSE].to_numpy() - TARGET) / TARGET
    best = steepest_stage.choose_step(path["step"].to_numpy(), rel, [], None)["value"]
    steep = {"factors": symbols, "parameters": [factors.at[s, "name"] for s in symbols], "best_step": best,
             "increment": dict(zip(symbols, increment)), "steps": N_STEPS}
    _, low, high, _ = bbd_stage.levels(steep, path, automatic=True)
    bbd = _simulate(fake, designs.box_behnken(factors, symbols, low, high, 3, seed))
    opt = rsm.analyse(bbd, calibrate.RESPONSE, symbols, 0.10, TARGET, factors=factors)["optimum"]
    point = {s: opt[s] for s in symbols}
    ver = _simulate(fake, designs.verification(factors, point, 3, seed))
    v = verify_values(ver[calibrate.RESPONSE].to_numpy(), TARGET)
    return {"n_simulations": len(pb) + len(path) + len(bbd) + len(ver), "factors": symbols, "point": point,
            "true_error_pct": _true_error_pct(fake, factors, point),
            "verify_error_pct": v["relative_error_of_mean_pct"], "paper_error_pct": v["mean_relative_error_pct"],
            "target_reached_by_model": opt["target_reached"]}


def sequential(fake_name: str, factors: pd.DataFrame, seed: int, region: str, budget: int = 12) -> dict[str, Any]:
    """``analysis.study.calibrate`` with its defaults on ``region``, in a throw-away folder."""
    fake = calibrate.analytic_responses()[fake_name]
    settings = calibrate.make_settings(factors, TARGET, region=region, budget=budget, seed=seed, backend="analytic",
                                       fake=fake_name)
    with tempfile.TemporaryDirectory() as tmp:
        r = calibrate.run_calibration(settings, calibrate.analytic_simulator(fake_name), Path(tmp) / "cal", factors)
    point = {s: r["chosen"][s] for s in r["factors"]}
    v = r["verification"]
    return {"n_simulations": r["n_simulations"], "factors": r["factors"], "point": point,
            "true_error_pct": _true_error_pct(fake, factors, point),
            "verify_error_pct": v["relative_error_of_mean_pct"], "paper_error_pct": v["mean_relative_error_pct"],
            "reached": r["reached"], "predicted_sd_deg": r["predicted_sd_deg"],
            "consistent_share": r["consistent_set"]["share_of_region"]}


METHODS = {
    "sequential (bbd)": lambda name, factors, seed: sequential(name, factors, seed, "bbd"),
    "sequential (bbd), budget 9": lambda name, factors, seed: sequential(name, factors, seed, "bbd", 9),
    "sequential (table2)": lambda name, factors, seed: sequential(name, factors, seed, "table2"),
    "full chain": lambda name, factors, seed: full_chain(calibrate.analytic_responses()[name], factors, seed),
}


def summarise(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Medians, 90th percentiles and fractions within 1 % over the seeds that finished."""
    ok = [r for r in records if "error" not in r]
    out: dict[str, Any] = {"n_seeds": len(records), "n_failed": len(records) - len(ok)}
    if not ok:
        return out
    runs = np.array([r["n_simulations"] for r in ok])
    out["runs_median"], out["runs_max"] = float(np.median(runs)), int(runs.max())
    out["chose_EFG"] = float(np.mean([r["factors"] == ["E", "F", "G"] for r in ok]))
    for key in ("true_error_pct", "verify_error_pct", "paper_error_pct"):
        e = np.array([r[key] for r in ok])
        out[key] = {"median": float(np.median(e)), "p90": float(np.percentile(e, 90)),
                    "within_1pct": float(np.mean(e <= 1.0))}
    return out


def markdown(summary: dict[str, dict[str, Any]], command: str, seeds: int, wall_s: float) -> str:
    """The results table as Markdown."""
    lines = [
        "# Sequential calibration vs. the full chain (analytic fakes)",
        "",
        f"Command: `{command}` ({seeds} seeds per fake and method, {wall_s:.0f} s wall time).",
        "",
        "Errors in % of the target 28.14 deg: *true* = the fake's noise-free angle at the chosen point; "
        "*verification* = mean of the verification runs (the calibration's rule, within 1 % counts as reached); "
        "*paper* = mean of the per-run errors (the paper's average error). Columns: median / 90th percentile / "
        "fraction of seeds within 1 %. *Factors E, F, G*: share of seeds calibrating exactly those (the chain "
        "takes the ones its screening finds).",
        "",
        "| fake | method | runs (median, max) | factors E, F, G | true error | verification error "
        "| paper's average error | failed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for fake_name, methods in summary.items():
        for method, s in methods.items():
            if "runs_median" not in s:
                lines.append(f"| {fake_name} | {method} | - | - | - | - | - | {s['n_failed']} |")
                continue
            cells = [f"{s[k]['median']:.2f} / {s[k]['p90']:.2f} / {100 * s[k]['within_1pct']:.0f} %"
                     for k in ("true_error_pct", "verify_error_pct", "paper_error_pct")]
            lines.append(f"| {fake_name} | {method} | {s['runs_median']:g}, {s['runs_max']} | "
                         f"{100 * s['chose_EFG']:.0f} % | " + " | ".join(cells) + f" | {s['n_failed']} |")
    noise = ", ".join(f"{n}: sd {calibrate.analytic_responses()[n].noise_sd:g} deg" for n in summary)
    ceiling = ", ".join(f"{n}: {100 * (2 * stats.norm.cdf(0.2814 * np.sqrt(3) / calibrate.analytic_responses()[n].noise_sd) - 1):.0f} %"
                        for n in summary)
    lines += ["", f"Seed-to-seed noise: {noise}. Share of seeds a perfect point would pass with 3 verification "
              f"runs: {ceiling}.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--seeds", type=int, default=100, help="seeds per fake and method (default %(default)s)")
    parser.add_argument("--fakes", default=",".join(analytic_response.NAMES), help="fakes to use (default %(default)s)")
    parser.add_argument("--out", type=Path, default=OUT_DEFAULT, help="folder of the JSON and Markdown outputs")
    args = parser.parse_args(argv)
    factors = contract.factors()
    names = [n.strip() for n in args.fakes.split(",")]
    for n in names:
        analytic_response.check_name(n)
    t0 = time.time()
    records: dict[str, dict[str, list[dict[str, Any]]]] = {}
    summary: dict[str, dict[str, Any]] = {}
    for name in names:
        records[name], summary[name] = {}, {}
        for method, fn in METHODS.items():
            recs = []
            for seed in range(args.seeds):
                try:
                    recs.append({"seed": seed, **fn(name, factors, seed)})
                except InputError as exc:  # a method that cannot finish on this seed is counted, not hidden
                    recs.append({"seed": seed, "error": str(exc)})
            records[name][method], summary[name][method] = recs, summarise(recs)
            print(f"{name:10s} {method:28s} {json.dumps(jsonable(summary[name][method]))}", flush=True)
    wall = time.time() - t0
    command = "python benchmarks/bench_calibrate.py " + " ".join(argv if argv is not None else sys.argv[1:])
    md = markdown(summary, command.strip(), args.seeds, wall)
    print(md)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "fake_benchmark.json").write_text(json.dumps(jsonable(
        {"target": TARGET, "seeds": args.seeds, "fakes": names, "wall_time_s": wall, "command": command.strip(),
         "summary": summary, "records": records}), indent=1) + "\n")
    (args.out / "fake_benchmark.md").write_text(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
