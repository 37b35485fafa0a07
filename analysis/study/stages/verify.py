"""Stage 4: verification runs at the calibrated point (the paper's three repeats, Fig. 7).

``python -m analysis stage verify [--results DIR] [run options] [--target DEG] [--repeats 3]``

Reads ``bbd/decisions.json`` (the calibrated point, the reduced model's prediction and
prediction interval there), runs ``--repeats`` simulations at that point with distinct
seeds (the other factors at their middle level) and compares them with the target:
relative errors, their mean (the paper's "average error"), one-sample t-test
(``analysis/stats/verification.py``).

Writes ``<results>/verify/``: ``design.csv``, runs, ``responses.csv``, ``verify.json``,
``stage.json``, ``figures/heap_<run_id>.png`` (each heap beside the target cone) and
``figures/predicted_vs_simulated.png``.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib


matplotlib.use("Agg")  # files only
import matplotlib.pyplot as plt
import numpy as np

from analysis import contract, figures
from analysis.contract import RESPONSE
from analysis.layout import DECISIONS_JSON, FIGURES, STAGE_ANALYSIS
from analysis.stats import verification
from analysis.stats.designs import verification as verification_design
from analysis.study.config import VerifyStageConfig
from analysis.study.stages.common import read_json, run_stage_design, stage_dir, write_json


def predicted_vs_simulated(angles: np.ndarray, run_ids: list[str], predicted: float, interval: list[float],
                           target: float, out: Path) -> Path:
    """The repeats' angles beside the model's prediction (with its interval) and the target.

    Parameters
    ----------
    angles
        Simulated angles [deg].
    run_ids
        Their run ids.
    predicted, interval
        The reduced model's prediction and prediction interval at the point [deg].
    target
        Measured angle [deg].
    out
        PNG path.

    Returns
    -------
    pathlib.Path
        ``out``.
    """
    fig, ax = plt.subplots(figsize=(5.5, 4))
    x = np.arange(len(angles))
    ax.axhspan(interval[0], interval[1], color="tab:blue", alpha=0.15, label="prediction interval")
    ax.axhline(predicted, color="tab:blue", label=f"predicted {predicted:.2f}°")
    ax.axhline(target, color="k", ls="--", label=f"target {target:g}°")
    ax.plot(x, angles, "o", color="tab:red", label="simulated")
    ax.axhline(float(np.mean(angles)), color="tab:red", ls=":", label=f"mean {np.mean(angles):.2f}°")
    ax.set_xticks(x, run_ids)
    ax.set_ylabel(f"{RESPONSE} [deg]")
    ax.set_title("Verification: simulated vs predicted")
    ax.legend(fontsize=7)
    return figures.save_figure(fig, out)


def main(config: VerifyStageConfig) -> int:
    """Run the repeats and compare them with the target."""
    target = config.target_deg()
    optimum = read_json(stage_dir(config.results, "bbd") / DECISIONS_JSON, "bbd")["optimum"]
    table = verification_design(contract.factors(), optimum["value"], config.repeats, config.base_seed)
    responses = run_stage_design("verify", table, config)
    result = verification.verify(responses, RESPONSE, target, config.alpha)
    result.update(point=optimum["value"], predicted=optimum["predicted"],
                  prediction_interval=optimum["prediction_interval"])
    folder = stage_dir(config.results, "verify")
    write_json(folder / STAGE_ANALYSIS["verify"], result)
    print(f"[verify] mean {result['mean']:.3f} deg vs target {target:g}: mean relative error "
          f"{result['mean_relative_error_pct']:.2f} %, t-test p = {result['t_test_p']:.3g}")
    fig = folder / FIGURES
    fig.mkdir(parents=True, exist_ok=True)
    for rid in responses["run_id"]:
        figures.heap_plot(folder / rid, target, fig / f"heap_{rid}.png")
    predicted_vs_simulated(responses[RESPONSE].to_numpy(float), list(responses["run_id"]), optimum["predicted"],
                           optimum["prediction_interval"], target, fig / "predicted_vs_simulated.png")
    return 0
