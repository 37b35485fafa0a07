"""The numerics of sequential calibration on a Gaussian-process surrogate (:mod:`analysis.study.calibrate`).

Points are coded: the region is [−1, 1]^k. Arrays and a fitted
:class:`~analysis.stats.gp.GaussianProcess` in, arrays out; the study around them
(settings, design tables, runs, files) is :mod:`analysis.study.calibrate`'s.
"""
from __future__ import annotations

import numpy as np
from scipy import optimize, stats
from scipy.stats import qmc

from analysis.errors import InputError
from analysis.stats.gp import GaussianProcess

__all__ = ["UNREACHABLE_Z", "N_CANDIDATES", "initial_design", "candidates", "check_reachable", "chosen_point",
           "consistent_mask"]

UNREACHABLE_Z = 3.0  # the target is out of reach when the surrogate's ±3 s band misses it everywhere
N_CANDIDATES = 1024  # quasi-random points of the region on which the surrogate is searched


def initial_design(k: int, n: int, rng: np.random.Generator) -> np.ndarray:
    """Latin hypercube of ``n`` points in [−1, 1]^k, optimised for centred discrepancy."""
    return 2 * qmc.LatinHypercube(d=k, optimization="random-cd", rng=rng).random(n) - 1


def candidates(k: int, rng: np.random.Generator, n: int = N_CANDIDATES) -> np.ndarray:
    """Scrambled Sobol points in [−1, 1]^k (``n`` a power of 2)."""
    return 2 * qmc.Sobol(d=k, rng=rng).random(n) - 1


def check_reachable(gp: GaussianProcess, target: float, cand: np.ndarray, n_runs: int) -> None:
    """Raise when the surrogate's ±3 s band over the whole region misses the target."""
    mu, sd = gp.predict(cand)
    hi, lo = np.max(mu + UNREACHABLE_Z * sd), np.min(mu - UNREACHABLE_Z * sd)
    if hi < target or lo > target:
        side = "above" if hi < target else "below"
        raise InputError(
            f"target {target:g} deg is out of reach of the region: the surrogate fitted to the {n_runs} runs so far "
            f"predicts {mu.min():.1f}-{mu.max():.1f} deg over it ({UNREACHABLE_Z:g}-sd band {lo:.1f}-{hi:.1f}), "
            f"the target lies {side}; widen `region` or calibrate other `factors` (runs done are kept)")


def chosen_point(gp: GaussianProcess, target: float, cand: np.ndarray) -> np.ndarray:
    """The point with predicted mean = ``target`` closest to the region centre (coded units).

    Parameters
    ----------
    gp
        Surrogate.
    target
        Angle to hit.
    cand
        Candidate points of the region (starting points of the search).

    Returns
    -------
    numpy.ndarray
        The coded point. When no point of the region is predicted to give the target,
        the point of closest prediction (its predicted angle, in the design table,
        then differs from the target).
    """
    k = cand.shape[1]
    mu = gp.mean(cand)
    bounds = [(-1.0, 1.0)] * k
    if mu.min() <= target <= mu.max():
        near = np.argsort(np.abs(mu - target))[: max(8, len(cand) // 50)]
        starts = cand[near[np.argsort(np.sum(cand[near] ** 2, axis=1))[:3]]]
        best, best_norm = starts[0], np.inf
        for z0 in starts:
            res = optimize.minimize(
                lambda z: float(z @ z), z0, jac=lambda z: 2 * z, method="SLSQP", bounds=bounds,
                constraints=[{"type": "eq", "fun": lambda z: gp.mean_and_gradient(z)[0] - target,
                              "jac": lambda z: gp.mean_and_gradient(z)[1]}],
                options={"ftol": 1e-10, "maxiter": 200},
            )
            z = np.clip(res.x, -1, 1)
            if abs(gp.mean_and_gradient(z)[0] - target) < 1e-6 and z @ z < best_norm:
                best, best_norm = z, float(z @ z)
        return best

    def miss(z: np.ndarray) -> tuple[float, np.ndarray]:
        m, g = gp.mean_and_gradient(z)
        return (m - target) ** 2, 2 * (m - target) * g

    res = optimize.minimize(miss, cand[np.argmin(np.abs(mu - target))], jac=True, method="L-BFGS-B", bounds=bounds)
    return np.clip(res.x, -1, 1)


def consistent_mask(gp: GaussianProcess, points: np.ndarray, target: float, target_sd: float,
                    level: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Which coded points are consistent with the target (module docstring, step 4).

    Returns
    -------
    mask, mean, sd, implausibility
        Per point: consistent or not, the surrogate's mean and latent sd (degrees), and
        |μ − T|/√(s² + σ_T²).
    """
    mu, sd = gp.predict(points)
    impl = np.abs(mu - target) / np.sqrt(sd**2 + target_sd**2)
    return impl <= stats.norm.ppf((1 + level) / 2), mu, sd, impl
