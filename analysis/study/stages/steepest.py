"""Stage 2: steepest ascent over the significant factors (the paper's Table 5).

``python -m analysis stage steepest [--results DIR] [run options] [--target DEG] [--steps 6]
[--start E=..,F=..] [--end E=..,F=..] [--best-step K]``

Reads ``pb/decisions.json`` (the significant factors) and ``pb/screening.json`` (their
effects). The path moves every significant factor in equal coded steps from the end of
its ``factors.csv`` range where the angle is lower to the end where it is higher (effect
> 0: low to high; effect < 0: high to low), the others at their middle level — as the
paper's Table 5, whose E, F, G all move by 0.43 of their half-range per step in the
direction of their effects. ``--start``/``--end`` replace ends of the path.

The step with the lowest relative error 100·|angle − target|/target among the runs
that finished is the centre of the Box–Behnken design (``--best-step`` replaces that
decision); failed steps are left out and named.

Writes ``<results>/steepest/``: ``design.csv``, runs, ``responses.csv``,
``steepest.json`` (path, relative errors, best step), ``decisions.json``, ``stage.json``,
``figures/steepest.png``.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from analysis import contract, figures
from analysis.contract import RESPONSE
from analysis.errors import InputError
from analysis.layout import DECISIONS_JSON, FIGURES, STAGE_ANALYSIS
from analysis.stats.designs import steepest_ascent
from analysis.study.config import SteepestConfig
from analysis.study.stages.common import (StageFailed, announce, decision, ok_rows, read_json, run_stage_design,
                                          stage_dir, write_json)


def path_ends(factors: pd.DataFrame, symbols: list[str], effects: dict, start_over: dict[str, float],
              end_over: dict[str, float]) -> tuple[np.ndarray, np.ndarray, dict]:
    """Start and end of the path (actual units) and the decision record of its direction.

    Parameters
    ----------
    factors
        Factors table.
    symbols
        The path's factors.
    effects
        Screening effects by symbol (``effect`` in degrees).
    start_over, end_over
        The configuration's ``start`` and ``end``: actual values by symbol.

    Returns
    -------
    tuple
        start, end (one value per symbol) and the decision.
    """
    for name, given in (("start", start_over), ("end", end_over)):
        extra = [s for s in given if s not in symbols]
        if extra:
            raise InputError(f"`{name}`: {', '.join(extra)} not on the path ({', '.join(symbols)})")
    start, end, why = [], [], []
    for s in symbols:
        lo, hi = factors.at[s, "low"], factors.at[s, "high"]
        e = effects[s]["effect"]
        a, b = (lo, hi) if e >= 0 else (hi, lo)  # from the lower-angle end to the higher
        why.append(f"{s} ({factors.at[s, 'name']}) effect {e:+.3g} deg: {a:g} -> {b:g}")
        start.append(start_over.get(s, a))
        end.append(end_over.get(s, b))
    given = bool(start_over or end_over)
    value = ", ".join(f"{s} {a:g} -> {b:g}" for s, a, b in zip(symbols, start, end))
    reason = ("from the lower-angle to the higher-angle end of each factor's range, by the sign of its "
              "screening effect: " + "; ".join(why))
    if given:
        reason += "; ends replaced on the command line: " + ", ".join(
            f"{k}={v:g}" for k, v in {**start_over, **end_over}.items())
    return np.array(start), np.array(end), decision(value, reason, "--start SYMBOL=VALUE,... --end SYMBOL=VALUE,...",
                                                    automatic=not given)


def choose_step(steps: np.ndarray, rel: np.ndarray, failed: list[int], override: int | None) -> dict:
    """The decision on the best step (lowest relative error among the finished steps)."""
    table = ", ".join(f"step {int(k)}: {r:.2f} %" for k, r in zip(steps, rel))
    skipped = f"; failed steps left out: {', '.join(map(str, failed))}" if failed else ""
    if override is not None:
        if override not in set(steps.astype(int)):
            done = ", ".join(map(str, steps.astype(int)))
            raise InputError(f"`best_step`: {override} is not a finished step ({done})")
        return decision(override, f"given on the command line; relative errors {table}{skipped}",
                        "--best-step K", automatic=False)
    best = int(steps[int(np.argmin(rel))])
    return decision(best, f"lowest relative error to the target: {table}{skipped}", "--best-step K", automatic=True)


def main(config: SteepestConfig) -> int:
    """Run the path and choose its best step."""
    target = config.target_deg()
    pb = stage_dir(config.results, "pb")
    symbols = read_json(pb / DECISIONS_JSON, "pb")["significant"]["value"]
    effects = read_json(pb / STAGE_ANALYSIS["pb"], "pb")["effects"]
    factors = contract.factors()
    start, end, path = path_ends(factors, symbols, effects, dict(config.start), dict(config.end))
    announce("steepest", "path", path)
    increment = (end - start) / (config.steps - 1)
    table = steepest_ascent(factors, symbols, start, config.steps, step=increment, base_seed=config.base_seed)
    responses = run_stage_design("steepest", table, config, require_all=False)
    ok = ok_rows(responses)
    if ok.empty:
        raise StageFailed("steepest: every step failed; see the driver.log of each run")
    rel = 100 * np.abs(ok[RESPONSE].to_numpy(float) - target) / target
    failed = [int(k) for k in responses.loc[responses["status"] != "ok", "step"]]
    best = choose_step(ok["step"].to_numpy(), rel, failed, config.best_step)
    announce("steepest", "best step", best)
    folder = stage_dir(config.results, "steepest")
    write_json(folder / STAGE_ANALYSIS["steepest"], {
        "factors": symbols, "parameters": [factors.at[s, "name"] for s in symbols],
        "start": dict(zip(symbols, start)), "end": dict(zip(symbols, end)),
        "increment": dict(zip(symbols, increment)), "steps": config.steps, "target": target,
        "relative_error_pct": {int(k): r for k, r in zip(ok["step"], rel)}, "failed_steps": failed,
        "best_step": best["value"],
    })
    write_json(folder / DECISIONS_JSON, {"path": path, "best_step": best})
    if len(ok) >= 2:
        figures.steepest_plot(ok["step"].to_numpy(), ok[RESPONSE].to_numpy(float), target, RESPONSE,
                              folder / FIGURES / "steepest.png")
    return 0
