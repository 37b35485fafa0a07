"""Stage 3: Box–Behnken design around the best step, response surface, optimum (Tables 6–8).

``python -m analysis stage bbd [--results DIR] [run options] [--target DEG] [--reduce-alpha 0.10]
[--centre 3] [--rule centre|reference --reference E=..] [--optimum E=..,F=..,G=..]``

Reads ``steepest/steepest.json`` and ``steepest/design.csv``: the design's centre is the
best step, its low and high levels the neighbouring steps (centre ∓ one step), as in the
paper. After the runs, ``analysis/stats/rsm.py`` fits the full quadratic (Type III ANOVA, lack
of fit), reduces it by backward elimination at ``--reduce-alpha`` keeping hierarchy (the
paper's Table 8) and solves the reduced model for the target angle: the point of the
surface ŷ = target inside the design cube closest to the design centre (``--rule
reference`` with ``--reference``: closest to another point, e.g. the measured
coefficients). ``--optimum`` replaces that choice.

Writes ``<results>/bbd/``: ``design.csv``, runs, ``responses.csv``, ``rsm.json`` (full and
reduced models, optimum), ``decisions.json`` (levels, reduced model, optimum),
``stage.json``, ``figures/`` (surfaces, predicted vs actual, residuals, target trace).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from analysis import contract, figures
from analysis.contract import RESPONSE
from analysis.errors import InputError
from analysis.layout import DECISIONS_JSON, DESIGN_CSV, FIGURES, STAGE_ANALYSIS
from analysis.stats import rsm
from analysis.stats.designs import box_behnken
from analysis.study.config import BbdConfig
from analysis.study.stages.common import (announce, decision, read_csv, read_json, run_stage_design, stage_dir,
                                          write_json)


def levels(steepest: dict, path: pd.DataFrame, automatic: bool) -> tuple[list[str], np.ndarray, np.ndarray, dict]:
    """Low and high levels from the best step and its neighbours, with the decision record.

    Parameters
    ----------
    steepest
        ``steepest/steepest.json``.
    path
        ``steepest/design.csv``.
    automatic
        Whether the best step was chosen automatically.

    Returns
    -------
    tuple
        Symbols, low and high levels (actual units) and the decision.
    """
    symbols = steepest["factors"]
    k = steepest["best_step"]
    row = path[path["step"] == k]
    if row.empty:
        raise InputError(f"steepest/design.csv has no step {k}")
    centre = np.array([float(row[name].iloc[0]) for name in steepest["parameters"]])
    half = np.abs([steepest["increment"][s] for s in symbols])
    narrowed = []
    for i, name in enumerate(steepest["parameters"]):
        # A neighbour beyond the parameter's allowed range (e.g. a friction below 0 next to an
        # end step): keep the design centred on the best step, half-way to the bound.
        spec = contract.FACTORS[name]
        room = min(centre[i] - spec.lo, spec.hi - centre[i])
        if half[i] >= room:
            narrowed.append(f"{symbols[i]} to +-{room / 2:.4g} (one step, {half[i]:.4g}, would leave its allowed "
                            f"range {spec.interval()})")
            half[i] = room / 2
    low, high = centre - half, centre + half
    value = ", ".join(f"{s} {lo:.4g}-{hi:.4g}" for s, lo, hi in zip(symbols, low, high))
    reason = (f"centre = step {k} of the path ({', '.join(f'{s}={c:.4g}' for s, c in zip(symbols, centre))}); "
              f"low and high = the neighbouring steps {k - 1} and {k + 1} (one step either side"
              + (", beyond the end of the path" if k in (1, steepest["steps"]) else "") + ")")
    if narrowed:
        reason += "; narrowed " + "; ".join(narrowed)
    return symbols, low, high, decision(value, reason, "--best-step K (stage steepest)", automatic)


def reduction(full: rsm.ModelFit, reduced: rsm.ModelFit, alpha: float) -> dict:
    """The decision record of the model reduction (terms removed, their p in the full model)."""
    p = full.type3()["p_value"]
    removed = [t for t in full.names()[1:] if t not in reduced.names()]
    kept = reduced.names()[1:]
    reason = (f"backward elimination at alpha = {alpha:g}, keeping hierarchy: removed "
              + (", ".join(f"{t} (p = {p[t]:.3g} in the full model)" for t in removed) or "nothing")
              + f"; kept {', '.join(kept)}")
    return decision(" + ".join(kept), reason, "--reduce-alpha A", automatic=True)


def choose_optimum(analysis: dict, reduced: rsm.ModelFit, override: dict[str, float] | None,
                   target: float) -> dict:
    """The decision on the calibrated point: the rule's solution or the configuration's ``optimum``."""
    symbols = list(reduced.coding.symbols)
    point = ",".join(f"{s}=VALUE" for s in symbols)
    flag = f"--optimum {point} (or --rule reference --reference {point})"
    if override is None:
        o = analysis["optimum"]
        point = {s: o[s] for s in symbols}
        reason = (f"{o['rule']}; predicted {o['predicted']:.3f} deg, "
                  f"{100 * o['prediction_interval_level']:g} % prediction interval "
                  f"{o['prediction_interval'][0]:.2f}-{o['prediction_interval'][1]:.2f} deg")
        if o["solution_set"]:
            reason += "; the surface spans " + ", ".join(f"{s} {lo:.3g}-{hi:.3g}" for s, (lo, hi) in
                                                         o["solution_set"].items())
        else:
            reason += f"; the target {target:g} deg is NOT reached inside the design's range"
        d = decision(point, reason, flag, automatic=True)
        d.update(predicted=o["predicted"], prediction_interval=o["prediction_interval"],
                 target_reached=o["target_reached"], coded=o["coded"])
        return d
    if sorted(override) != sorted(symbols):
        raise InputError(f"`optimum`: give exactly one value per factor ({', '.join(symbols)})")
    x = reduced.coding.code(np.array([override[s] for s in symbols]))
    pred = float(reduced.predict(x)[0])
    pi = reduced.prediction_interval(x)
    reason = f"given on the command line; the reduced model predicts {pred:.3f} deg there"
    if np.any(np.abs(x) > 1 + 1e-9):
        reason += " (outside the design's range: an extrapolation)"
    d = decision({s: override[s] for s in symbols}, reason, flag, automatic=False)
    d.update(predicted=pred, prediction_interval=list(pi), coded=dict(zip(symbols, x.tolist())))
    return d


def main(config: BbdConfig) -> int:
    """Run the Box-Behnken design, fit, reduce and solve for the target."""
    target = config.target_deg()
    steep_dir = stage_dir(config.results, "steepest")
    steepest = read_json(steep_dir / STAGE_ANALYSIS["steepest"], "steepest")
    automatic = read_json(steep_dir / DECISIONS_JSON, "steepest")["best_step"]["automatic"]
    symbols, low, high, lev = levels(steepest, read_csv(steep_dir / DESIGN_CSV, "steepest"), automatic)
    announce("bbd", "levels", lev)
    factors = contract.factors()
    table = box_behnken(factors, symbols, low, high, config.centre, config.base_seed)
    responses = run_stage_design("bbd", table, config)
    analysis = rsm.analyse(responses, RESPONSE, symbols, config.reduce_alpha, target, config.reference, factors)
    full = rsm.fit_table(responses, RESPONSE, symbols, factors)
    reduced = rsm.backward_eliminate(full, config.reduce_alpha)
    red = reduction(full, reduced, config.reduce_alpha)
    announce("bbd", "reduced model", red)
    opt = choose_optimum(analysis, reduced, config.optimum, target)
    announce("bbd", "calibrated point", opt)
    folder = stage_dir(config.results, "bbd")
    analysis["parameters"] = {s: factors.at[s, "name"] for s in symbols}
    write_json(folder / STAGE_ANALYSIS["bbd"], analysis)
    write_json(folder / DECISIONS_JSON, {"levels": lev, "reduced_model": red, "optimum": opt})
    fig = folder / FIGURES
    for t in reduced.terms:
        if len(t) == 2 and t[0] != t[1]:
            i, j = t
            figures.surface(reduced, i, j, RESPONSE, fig / f"surface_{symbols[i]}_{symbols[j]}.png")
    figures.pred_vs_actual(reduced, RESPONSE, fig / "pred_vs_actual.png")
    figures.residual_plots(reduced, fig / "residuals.png")
    figures.target_trace(reduced, {**opt["value"], "coded": opt["coded"], "target": target}, fig / "target_trace.png")
    return 0
