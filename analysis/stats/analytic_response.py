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

Pure: the numbers come in as arguments (:class:`ResponseInputs`: Table 2's coding, Eq. (5)'s
coefficients, Table 4's effects), which the caller reads from ``doe_tables/factors.csv`` and
``doe_tables/reference.csv`` (``analysis.study.calibrate.analytic_inputs``).

``paper``
    The paper's reduced Eq. (5) in E, F, G (actual units), fitted by the paper on
    its Box–Behnken region E 0.20–0.40, F 0.31–0.45, G 0.04–0.10:
    θ = −14.25 + 37.88E + 133.56F + 7.25G + 72.50EF + 175.83EG − 66.69E² − 173.86F².
    Its E² and F² terms make θ fall with friction beyond their maxima, which lie
    inside Table 2's ranges (F at 0.43–0.53); a heap does not get flatter with more
    friction, so θ at (E, F) is the maximum of Eq. (5) over e ≤ E, f ≤ F (equal to
    Eq. (5) over nearly all of the Box–Behnken region). The
    other factors act linearly with half the paper's Plackett–Burman effects
    (Table 4) per coded unit of Table 2 (an effect is the change from −1 to +1). Noise sd 0.5°.
``saturating``
    A different shape, so a method is not tuned to one quadratic: θ rises towards
    a plateau, θ = 16 + 28·(1 − exp(−s)), s = 1.2(E − 0.10) + 0.8(F − 0.25) +
    5(G − 0.02) + 6(E − 0.10)(G − 0.02), small linear effects of the others, noise
    sd 0.8° (the upper end of the seed-to-seed spread expected of the real runs).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import Callable, Mapping

import numpy as np
import pandas as pd

from analysis.errors import InputError

__all__ = ["Coding", "ResponseInputs", "Response", "NAMES", "EQ5_KEYS", "check_name", "responses", "simulate",
           "paper_angle", "saturating_angle"]

NAMES: tuple[str, ...] = ("paper", "saturating")
# Eq. (5)'s terms in E, F, G (``1`` the intercept), the keys of ResponseInputs.eq5.
EQ5_KEYS: tuple[str, ...] = ("1", "E", "F", "G", "E:F", "E:G", "E^2", "F^2")

# Small linear effects of the other factors in the ``saturating`` response [deg per coded
# unit]: invented, so that a method is not tuned to the paper's numbers.
_OTHERS_SATURATING: dict[str, float] = {
    "poisson_quinoa": 0.10, "poisson_pla": -0.15, "restitution_qq": -0.40,
    "restitution_qp": -0.30, "mu_r_qp": 0.60,
}


@dataclass(frozen=True)
class Coding:
    """Table 2's coding of the factors, x = (X − centre)/half_range, by parameter name [actual units]."""

    centre: Mapping[str, float]
    half_range: Mapping[str, float]

    def coded(self, params: pd.DataFrame, name: str) -> np.ndarray:
        """Column ``name`` of ``params`` in coded units."""
        return (params[name].to_numpy(dtype=float) - self.centre[name]) / self.half_range[name]


@dataclass(frozen=True)
class ResponseInputs:
    """The numbers the analytic responses are built from.

    Attributes
    ----------
    coding
        Table 2's coding (``doe_tables/factors.csv``).
    eq5
        The coefficients of the paper's Eq. (5) [deg per actual unit], by term of :data:`EQ5_KEYS`.
    effects
        The paper's Table 4 effects [deg] of the factors outside Eq. (5), by parameter name
        (``poisson_quinoa``, ``poisson_pla``, ``restitution_qq``, ``restitution_qp``, ``mu_r_qp``).
    """

    coding: Coding
    eq5: Mapping[str, float]
    effects: Mapping[str, float]

    def __post_init__(self) -> None:
        missing = [k for k in EQ5_KEYS if k not in self.eq5]
        if missing:
            raise InputError(f"Eq. (5) coefficients lack the term(s) {', '.join(missing)}")
        if not (self.eq5["E^2"] < 0 and self.eq5["F^2"] < 0):
            raise InputError("Eq. (5) must be concave in E and F (E^2 and F^2 coefficients < 0): "
                             "the response takes its maximum over e <= E, f <= F")
        unknown = [n for n in self.effects if n not in self.coding.centre]
        if unknown:
            raise InputError(f"effects of factor(s) {', '.join(unknown)} that the coding lacks")


def _others(params: pd.DataFrame, coding: Coding, coef: Mapping[str, float]) -> np.ndarray:
    """Σ coef · x over the other factors, x coded."""
    out = np.zeros(len(params))
    for name, c in coef.items():
        out += c * coding.coded(params, name)
    return out


def paper_angle(params: pd.DataFrame, inputs: ResponseInputs) -> np.ndarray:
    """Noise-free angle of the ``paper`` response (module docstring), degrees.

    Parameters
    ----------
    params
        Parameter rows (actual units), columns named as in ``doe_tables/factors.csv``.
    inputs
        Table 2's coding, Eq. (5), Table 4's effects.

    Returns
    -------
    numpy.ndarray
        One angle per row [deg].
    """
    b = inputs.eq5
    e = params["mu_s_qq"].to_numpy(dtype=float)
    f = params["mu_s_qp"].to_numpy(dtype=float)
    g = params["mu_r_qq"].to_numpy(dtype=float)
    e_max, f_max = e, f
    for _ in range(30):  # coordinate ascent to the maximum over e <= E, f <= F (Eq. 5 is concave in E, F)
        f = np.minimum(f_max, (b["F"] + b["E:F"] * e) / (-2 * b["F^2"]))  # dθ/dF = 0
        e = np.minimum(e_max, (b["E"] + b["E:F"] * f + b["E:G"] * g) / (-2 * b["E^2"]))  # dθ/dE = 0
    theta = (b["1"] + b["E"] * e + b["F"] * f + b["G"] * g + b["E:F"] * e * f + b["E:G"] * e * g
             + b["E^2"] * e**2 + b["F^2"] * f**2)
    # An effect is the change from coded -1 to +1: half of it per coded unit.
    half = {name: effect / 2 for name, effect in inputs.effects.items()}
    return theta + _others(params, inputs.coding, half)


def saturating_angle(params: pd.DataFrame, coding: Coding) -> np.ndarray:
    """Noise-free angle of the ``saturating`` response (module docstring), degrees.

    Parameters
    ----------
    params
        Parameter rows (actual units), columns named as in ``doe_tables/factors.csv``.
    coding
        Table 2's coding (for the other factors' small linear effects).

    Returns
    -------
    numpy.ndarray
        One angle per row [deg].
    """
    e = params["mu_s_qq"].to_numpy(dtype=float) - 0.10
    f = params["mu_s_qp"].to_numpy(dtype=float) - 0.25
    g = params["mu_r_qq"].to_numpy(dtype=float) - 0.02
    s = 1.2 * e + 0.8 * f + 5.0 * g + 6.0 * e * g
    return 16.0 + 28.0 * (1.0 - np.exp(-s)) + _others(params, coding, _OTHERS_SATURATING)


@dataclass(frozen=True)
class Response:
    """A noise-free response and the sd of its seed-to-seed noise (degrees)."""

    true_angle: Callable[[pd.DataFrame], np.ndarray]
    noise_sd: float


def check_name(name: str) -> None:
    """Raise ``InputError`` unless ``name`` is one of :data:`NAMES`."""
    if name not in NAMES:
        raise InputError(f"unknown analytic response {name!r}; allowed are {', '.join(NAMES)}")


def responses(inputs: ResponseInputs) -> dict[str, Response]:
    """The analytic responses built from ``inputs``, by name (:data:`NAMES`).

    Parameters
    ----------
    inputs
        Table 2's coding, Eq. (5), Table 4's effects.

    Returns
    -------
    dict of str to Response
        ``paper`` (noise sd 0.5°) and ``saturating`` (0.8°).
    """
    return {
        "paper": Response(partial(paper_angle, inputs=inputs), 0.5),
        "saturating": Response(partial(saturating_angle, coding=inputs.coding), 0.8),
    }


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
