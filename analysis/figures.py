"""PNG figures of the study's statistical stages.

``python -m analysis figures STAGE TABLE.csv --response COL ... --out DIR``

``screen``   (PB table, options as ``screen``)
    ``pareto.png``: |standardised effect| (t with the dummy error, or effect/PSE when
    the error has no df) per factor, sorted, with the two-sided t limit at ``--alpha``.
``steepest`` (path table with a ``step`` column, else row order = step; ``--measured``)
    ``steepest.png``: response and relative error to the measured value per step.
``heap``     (a run folder of the repose test; ``--target``)
    ``heap.png``: the simulated heap seen from the side (every grain at its distance
    from the axis, signed by x) with its free surface, the cone of the Eq. (1) angle
    and the target cone, and from above -- like the paper's Fig. 7.
``rsm``      (table and options as ``rsm``)
    ``surface_<X>_<Y>.png`` for each interaction kept in the reduced model (surface
    and contours, other factors at the design centre, like the paper's Fig. 6);
    ``pred_vs_actual.png``; ``residuals.png`` (normal plot, residuals vs predicted,
    externally studentized residuals and Cook's distance per run with their limits);
    with ``--target``, ``target_trace.png``: the iso-line ŷ = target in each factor
    pair's plane at the third factors' low/centre/high, and the chosen point.
"""
from __future__ import annotations

from itertools import combinations
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from scipy import stats

from analysis.stats import rsm as rsm_mod
from analysis.errors import InputError

plt.switch_backend("Agg")  # files only; never a window (pyplot picks its backend lazily)


def save_figure(fig: plt.Figure, path: Path) -> Path:
    """Write ``fig`` as PNG to ``path`` (folders made), close it, return ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def pareto(result: dict, out: Path) -> Path:
    """Pareto chart of standardised effects from a :func:`analysis.stats.screening.screen` result.

    Parameters
    ----------
    result
        Screening result.
    out
        PNG path.

    Returns
    -------
    pathlib.Path
        ``out``.
    """
    eff = result["effects"]
    use_t = result["error"]["df"] > 0
    std = {s: (e["t"] if use_t else e["lenth_t"]) for s, e in eff.items()}
    order = sorted(std, key=lambda s: abs(std[s]))
    alpha = result["alpha"]
    df = result["error"]["df"] if use_t else result["lenth"]["df"]
    limit = stats.t.ppf(1 - alpha / 2, df)
    fig, ax = plt.subplots(figsize=(6, 0.4 * len(order) + 1.5))
    colours = ["tab:red" if std[s] > 0 else "tab:blue" for s in order]
    ax.barh(order, [abs(std[s]) for s in order], color=colours)
    ax.axvline(limit, color="k", ls="--", label=f"t limit, α={alpha:g} (df={df:g})")
    ax.set_xlabel("|standardised effect| (" + ("effect / s.e., dummy error" if use_t else "effect / Lenth PSE") + ")")
    ax.set_title(f"Pareto of effects on {result['response']} (red: positive, blue: negative)")
    ax.legend(loc="lower right")
    return save_figure(fig, out)


def steepest_plot(step: np.ndarray, y: np.ndarray, measured: float, response: str, out: Path) -> Path:
    """Response and relative error (%) per steepest-ascent step.

    Parameters
    ----------
    step
        Step numbers.
    y
        Response per step (e.g. degrees).
    measured
        Measured target value (same unit).
    response
        Axis label.
    out
        PNG path.

    Returns
    -------
    pathlib.Path
        ``out``.
    """
    rel = 100 * np.abs(y - measured) / abs(measured)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(step, y, "o-", color="tab:blue", label=response)
    ax.axhline(measured, color="tab:blue", ls=":", label=f"measured {measured:g}")
    ax.set_xlabel("step")
    ax.set_ylabel(response, color="tab:blue")
    ax2 = ax.twinx()
    ax2.plot(step, rel, "s--", color="tab:red", label="relative error")
    ax2.set_ylabel("relative error [%]", color="tab:red")
    best = int(np.argmin(rel))
    ax2.annotate("min", (step[best], rel[best]), textcoords="offset points", xytext=(0, 8), ha="center")
    fig.legend(loc="upper left", bbox_to_anchor=(0.12, 0.88))
    ax.set_title("Steepest ascent")
    return save_figure(fig, out)


def _grid_predict(fit: rsm_mod.ModelFit, i: int, j: int, base: np.ndarray, n: int = 41):
    u = np.linspace(-1, 1, n)
    gi, gj = np.meshgrid(u, u, indexing="ij")
    pts = np.tile(base, (gi.size, 1))
    pts[:, i], pts[:, j] = gi.ravel(), gj.ravel()
    z = fit.predict(pts).reshape(gi.shape)
    xi = fit.coding.centre[i] + fit.coding.half_range[i] * gi
    xj = fit.coding.centre[j] + fit.coding.half_range[j] * gj
    return xi, xj, z


def surface(fit: rsm_mod.ModelFit, i: int, j: int, response: str, out: Path) -> Path:
    """Response surface and contour plot of factors ``i`` and ``j``, the others at the centre."""
    s = fit.coding.symbols
    xi, xj, z = _grid_predict(fit, i, j, np.zeros(len(s)))
    fig = plt.figure(figsize=(11, 4.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_surface(xi, xj, z, cmap="viridis", linewidth=0, antialiased=True)
    ax.set_xlabel(s[i]); ax.set_ylabel(s[j]); ax.set_zlabel(response, labelpad=8)
    ax.set_box_aspect(None, zoom=0.85)  # keeps the z label inside the panel
    ax2 = fig.add_subplot(1, 2, 2)
    cs = ax2.contourf(xi, xj, z, levels=15, cmap="viridis")
    ax2.contour(xi, xj, z, levels=15, colors="k", linewidths=0.4)
    fig.colorbar(cs, ax=ax2, label=response)
    ax2.set_xlabel(s[i]); ax2.set_ylabel(s[j])
    others = [k for k in range(len(s)) if k not in (i, j)]
    at = ", ".join(f"{s[k]}={fit.coding.centre[k]:.4g}" for k in others)
    fig.suptitle(f"{s[i]}{s[j]} interaction" + (f" ({at})" if at else ""))
    return save_figure(fig, out)


def pred_vs_actual(fit: rsm_mod.ModelFit, response: str, out: Path) -> Path:
    """Predicted against observed response, with the identity line."""
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    ax.scatter(fit.y, fit.fitted, color="tab:blue")
    lo, hi = min(fit.y.min(), fit.fitted.min()), max(fit.y.max(), fit.fitted.max())
    ax.plot([lo, hi], [lo, hi], "k--", lw=1)
    for rid, a, p in zip(fit.run_ids, fit.y, fit.fitted):
        ax.annotate(rid, (a, p), fontsize=7, textcoords="offset points", xytext=(3, 3))
    ax.set_xlabel(f"actual {response}"); ax.set_ylabel(f"predicted {response}")
    ax.set_title("Predicted vs actual")
    return save_figure(fig, out)


def residual_plots(fit: rsm_mod.ModelFit, out: Path) -> Path:
    """Normal plot, residuals vs predicted, ext. studentized residuals and Cook's distance per run."""
    d = fit.diagnostics()
    t_ext = np.array([r["ext_studentized"] for r in d["runs"]], dtype=float)
    cook = np.array([r["cooks_d"] for r in d["runs"]], dtype=float)
    runs = np.arange(1, fit.n + 1)
    fig, ax = plt.subplots(2, 2, figsize=(10, 8))
    stats.probplot(fit.resid, dist="norm", plot=ax[0, 0])
    ax[0, 0].set_title(f"Normal plot of residuals (Shapiro-Wilk p={d['shapiro_p']:.3g})")
    ax[0, 1].scatter(fit.fitted, fit.resid)
    ax[0, 1].axhline(0, color="k", lw=1)
    ax[0, 1].set_xlabel("predicted"); ax[0, 1].set_ylabel("residual"); ax[0, 1].set_title("Residuals vs predicted")
    ax[1, 0].plot(runs, t_ext, "o")
    if np.isfinite(d["ext_studentized_limit"]):
        for sgn in (1, -1):
            ax[1, 0].axhline(sgn * d["ext_studentized_limit"], color="r", ls="--")
    ax[1, 0].set_xlabel("run"); ax[1, 0].set_ylabel("externally studentized residual")
    ax[1, 0].set_title("Outliers (Bonferroni limit)")
    ax[1, 1].bar(runs, cook)
    ax[1, 1].axhline(d["cooks_d_limit"], color="r", ls="--")
    ax[1, 1].set_xlabel("run"); ax[1, 1].set_ylabel("Cook's distance"); ax[1, 1].set_title("Influence")
    for a in (ax[1, 0], ax[1, 1]):
        a.set_xticks(runs, fit.run_ids, rotation=90, fontsize=7)
    fig.tight_layout()
    return save_figure(fig, out)


def target_trace(fit: rsm_mod.ModelFit, optimum: dict, out: Path) -> Path:
    """Iso-lines ŷ = target in each factor pair's plane (others at −1/0/+1) and the chosen point."""
    s = fit.coding.symbols
    pairs = list(combinations(range(len(s)), 2))
    fig, axes = plt.subplots(1, len(pairs), figsize=(4.5 * len(pairs), 4.2), squeeze=False)
    chosen = np.array([optimum["coded"][x] for x in s])
    target = optimum["target"]
    for ax, (i, j) in zip(axes[0], pairs):
        others = [k for k in range(len(s)) if k not in (i, j)]
        for level, ls in ((-1, ":"), (0, "-"), (1, "--")):
            base = np.zeros(len(s))
            base[others] = level
            xi, xj, z = _grid_predict(fit, i, j, base)
            if z.min() <= target <= z.max():
                ax.contour(xi, xj, z, levels=[target], colors="tab:blue", linestyles=ls)
            ax.plot([], [], color="tab:blue", ls=ls, label=f"others at {level:+d} (coded)" if others else "")
        ax.plot(optimum[s[i]], optimum[s[j]], "r*", ms=12, label="chosen point")
        ax.set_xlim(fit.coding.decode(-np.ones(len(s)))[i], fit.coding.decode(np.ones(len(s)))[i])
        ax.set_ylim(fit.coding.decode(-np.ones(len(s)))[j], fit.coding.decode(np.ones(len(s)))[j])
        ax.set_xlabel(s[i]); ax.set_ylabel(s[j])
        ax.legend(fontsize=7)
    fig.suptitle(f"Trace of the surface predicted = {target:g} (chosen: {', '.join(f'{x}={optimum[x]:.3g}' for x in s)}"
                 f"; coded distance {np.linalg.norm(chosen):.2f} from centre)")
    fig.tight_layout()
    return save_figure(fig, out)


def heap_plot(run_dir: Path, target: float, out: Path) -> Path:
    """Side and top view of a simulated heap with its cone and the target cone (Fig. 7)."""
    import json

    import pandas as pd

    try:
        res = json.loads((run_dir / "result.json").read_text())
        heap = pd.read_csv(run_dir / "heap.csv")
    except (OSError, ValueError) as exc:
        raise InputError(f"{run_dir}: not a finished run folder (result.json, heap.csv): {exc}")
    for col in ("x_m", "y_m", "top_z_m"):
        if col not in heap.columns:
            raise InputError(f"{run_dir / 'heap.csv'}: missing column {col!r}")
    radius = res["params"]["chassis_diameter"] / 2.0 * 1e3
    x, y, top = heap["x_m"] * 1e3, heap["y_m"] * 1e3, heap["top_z_m"] * 1e3
    on = (top < res["params"]["outlet_height"] * 1e3) & (np.hypot(x, y) <= radius)
    r_signed = np.sign(x) * np.hypot(x, y)
    fig, (side, above) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1.7, 1]})
    side.scatter(r_signed[on], top[on], s=4, color="0.45", label="grain tops")
    prof = res.get("surface_profile") or {}
    if prof.get("r_mm"):
        rr, hh = np.array(prof["r_mm"]), np.array(prof["h_mm"])
        side.plot(np.r_[-rr[::-1], rr], np.r_[hh[::-1], hh], color="tab:blue", lw=1.5, label="free surface")
    rline = np.array([-radius, 0.0, radius])
    for angle, style, name in ((res.get("angle_height_deg"), "tab:red", "simulated, Eq. (1)"),
                               (target, "k", "target")):
        if angle is not None:
            h = radius * np.tan(np.radians(angle))
            side.plot(rline, [0.0, h, 0.0], color=style, ls="--" if name == "target" else "-",
                      label=f"{name}: {angle:.2f}°")
    side.axhline(0.0, color="k", lw=0.8)
    side.set_xlim(-1.05 * radius, 1.05 * radius)
    side.set_aspect("equal")
    side.set_xlabel("distance from the axis, signed by x [mm]")
    side.set_ylabel("height above the chassis [mm]")
    side.legend(fontsize=7, loc="upper right")
    sc = above.scatter(x[on], y[on], c=top[on], s=4, cmap="viridis")
    above.add_patch(plt.Circle((0, 0), radius, fill=False, color="k"))
    above.set_aspect("equal")
    above.set_xlabel("x [mm]")
    above.set_ylabel("y [mm]")
    fig.colorbar(sc, ax=above, label="grain top [mm]")
    fig.suptitle(f"{run_dir.name}: {int(on.sum())} grains on the chassis, profile fit "
                 f"{res.get('angle_profile_deg') or float('nan'):.2f}°")
    return save_figure(fig, out)
