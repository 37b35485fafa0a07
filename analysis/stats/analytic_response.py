"""Analytic repose-angle responses: the ground truth of the many-seed benchmark of calibration methods.

Not a simulator and not a test fake: ``benchmarks/bench_calibrate.py`` compares the
sequential calibration with the paper's 37-run chain over 100 seeds on responses whose
true answer is known, which real runs cannot give; tests use them for the same reason.
The study itself never runs them (``calibrate`` has no option that selects one).

Each response maps a table of parameter rows (actual units, columns named as in
``doe_tables/factors.csv``: ``poisson_quinoa`` … ``mu_r_qp``, plus ``seed``) to a
repose angle in degrees: a noise-free response ``true_angle`` plus Gaussian
seed-to-seed noise drawn from ``np.random.default_rng(seed)`` of the row, so a
row always gives the same angle, like a seeded simulation.

``paper``
    The paper's reduced Eq. (5) in E, F, G (actual units), fitted by the paper on
    its Box–Behnken region E 0.20–0.40, F 0.31–0.45, G 0.04–0.10:
    θ = −14.25 + 37.88E + 133.56F + 7.25G + 72.50EF + 175.83EG − 66.69E² − 173.86F².
    Its E² and F² terms make θ fall with friction beyond their maxima, which lie
    inside Table 2's ranges (F at 0.43–0.53); a heap does not get flatter with more
    friction, so θ at (E, F) is the maximum of Eq. (5) over e ≤ E, f ≤ F (equal to
    Eq. (5) over nearly all of the Box–Behnken region). The
    other factors act linearly with half the paper's Plackett–Burman effects
    (Table 4) per coded unit of Table 2. Noise sd 0.5°.
``saturating``
    A different shape, so a method is not tuned to one quadratic: θ rises towards
    a plateau, θ = 16 + 28·(1 − exp(−s)), s = 1.2(E − 0.10) + 0.8(F − 0.25) +
    5(G − 0.02) + 6(E − 0.10)(G − 0.02), small linear effects of the others, noise
    sd 0.8° (the upper end of the seed-to-seed spread expected of the real runs).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np
import pandas as pd

from analysis import contract
from analysis.errors import InputError

__all__ = ["Response", "RESPONSES", "get_response", "simulate", "paper_angle", "saturating_angle"]

# Half of the paper's Table 4 effects of the screened-out factors, per coded unit
# of Table 2 (low/high of factors.csv): small but present, as in the paper.
_OTHERS_PAPER: dict[str, float] = {
    "poisson_quinoa": -0.07, "poisson_pla": 0.24, "restitution_qq": -0.81,
    "restitution_qp": -0.90, "mu_r_qp": 1.10,
}
_OTHERS_SATURATING: dict[str, float] = {
    "poisson_quinoa": 0.10, "poisson_pla": -0.15, "restitution_qq": -0.40,
    "restitution_qp": -0.30, "mu_r_qp": 0.60,
}


@lru_cache(maxsize=1)
def _table2() -> pd.DataFrame:
    """Table 2's centre and half-range by parameter name, to code the other factors."""
    return contract.factors().set_index("name")[["centre", "half_range"]]


def _others(params: pd.DataFrame, coef: dict[str, float]) -> np.ndarray:
    t2 = _table2()
    out = np.zeros(len(params))
    for name, c in coef.items():
        out += c * (params[name].to_numpy(dtype=float) - t2.at[name, "centre"]) / t2.at[name, "half_range"]
    return out


def paper_angle(params: pd.DataFrame) -> np.ndarray:
    """Noise-free angle of the ``paper`` response (module docstring), degrees."""
    e = params["mu_s_qq"].to_numpy(dtype=float)
    f = params["mu_s_qp"].to_numpy(dtype=float)
    g = params["mu_r_qq"].to_numpy(dtype=float)
    e_max, f_max = e, f
    for _ in range(30):  # coordinate ascent to the maximum over e <= E, f <= F (Eq. 5 is concave in E, F)
        f = np.minimum(f_max, (133.56 + 72.50 * e) / (2 * 173.86))  # dθ/dF = 0
        e = np.minimum(e_max, (37.88 + 72.50 * f + 175.83 * g) / (2 * 66.69))  # dθ/dE = 0
    theta = (-14.25 + 37.88 * e + 133.56 * f + 7.25 * g + 72.50 * e * f + 175.83 * e * g
             - 66.69 * e**2 - 173.86 * f**2)
    return theta + _others(params, _OTHERS_PAPER)


def saturating_angle(params: pd.DataFrame) -> np.ndarray:
    """Noise-free angle of the ``saturating`` response (module docstring), degrees."""
    e = params["mu_s_qq"].to_numpy(dtype=float) - 0.10
    f = params["mu_s_qp"].to_numpy(dtype=float) - 0.25
    g = params["mu_r_qq"].to_numpy(dtype=float) - 0.02
    s = 1.2 * e + 0.8 * f + 5.0 * g + 6.0 * e * g
    return 16.0 + 28.0 * (1.0 - np.exp(-s)) + _others(params, _OTHERS_SATURATING)


@dataclass(frozen=True)
class Response:
    """A noise-free response and the sd of its seed-to-seed noise (degrees)."""

    true_angle: Callable[[pd.DataFrame], np.ndarray]
    noise_sd: float


RESPONSES: dict[str, Response] = {
    "paper": Response(paper_angle, 0.5),
    "saturating": Response(saturating_angle, 0.8),
}


def get_response(name: str) -> Response:
    """The analytic response called ``name`` (``paper`` or ``saturating``)."""
    if name not in RESPONSES:
        raise InputError(f"unknown analytic response {name!r}; allowed are {', '.join(RESPONSES)}")
    return RESPONSES[name]


def simulate(response: Response, rows: pd.DataFrame, noise_sd: float | None = None) -> pd.DataFrame:
    """The analytic response at design rows, one angle per row, with seeded noise.

    Parameters
    ----------
    response
        The analytic response.
    rows
        Design rows: every parameter column of the factors table, ``seed`` and ``run_id``.
    noise_sd
        Seed-to-seed sd in degrees (default the response's own).

    Returns
    -------
    pandas.DataFrame
        ``run_id``, ``status`` (always ``ok``) and ``angle_height_deg`` (degrees).
    """
    sd = response.noise_sd if noise_sd is None else noise_sd
    noise = np.array([np.random.default_rng(int(s)).normal(0.0, sd) for s in rows["seed"]])
    return pd.DataFrame({
        "run_id": rows["run_id"].to_numpy(),
        "status": "ok",
        "angle_height_deg": response.true_angle(rows) + noise,
    })
