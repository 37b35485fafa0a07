"""A small Gaussian-process regression for a few noisy simulations (numpy only).

The model of a response y at coded factor settings x ∈ [−1, 1]^k is

    y = f(x) + ε,   ε ~ N(0, σ_n²) (seed-to-seed noise),
    f ~ GP(ȳ, S0² + S1²·x·x' + σ_f²·exp(−|x − x'|²/(2ℓ²))),

a linear trend with broad priors (intercept sd S0 = 10°, slope sd S1 = 20° per
coded unit, i.e. integrated out rather than fitted) plus a smooth squared-
exponential departure from it. With 6–12 runs the hyperparameters (σ_f, ℓ, σ_n)
are poorly determined, so they are not optimised: they are integrated over a grid
with log-normal priors (σ_f median 1°, ℓ median 1 coded unit, σ_n median the
expected seed-to-seed sd), and predictions are the posterior mixture over the
grid. That is deterministic, needs no random restarts, and does not collapse to a
zero-noise interpolant when the runs happen to lie on a smooth surface.

``predict`` returns the mean of f and the sd of f (the *latent* sd: uncertainty
about the seed-averaged response, without the noise of one more run).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["GaussianProcess"]

S0: float = 10.0  # prior sd of the intercept, response units (degrees)
S1: float = 20.0  # prior sd of a slope per coded unit
_SF_MEDIAN, _SF_LOGSD = 1.0, 1.0
_ELL_MEDIAN, _ELL_LOGSD = 1.0, 0.5
_SN_LOGSD = 0.5
# Grids about one prior sd apart in log units (80 points): coarse, but the
# posterior over them is broad with this few runs, so every point counts.
_SF_GRID = np.geomspace(0.15, 6.0, 5)
_ELL_GRID = np.geomspace(0.4, 2.5, 4)
_SN_FACTORS = np.geomspace(0.5, 2.0, 4)
_MIN_WEIGHT = 1e-4  # grid points below this posterior weight are dropped from predictions


def _log_normal(v: np.ndarray, median: float, logsd: float) -> np.ndarray:
    """Log density of log(v) under N(log median, logsd²) (grids are uniform in log v)."""
    return -0.5 * ((np.log(v) - np.log(median)) / logsd) ** 2


def _sq_dist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum((a[:, None, :] - b[None, :, :]) ** 2, axis=-1)


def _trend(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Covariance of the linear trend between point sets ``a`` (m × k) and ``b`` (n × k)."""
    return S0**2 + S1**2 * (a @ b.T)


@dataclass(frozen=True)
class GaussianProcess:
    """A fitted GP: the kept hyperparameter grid points and their posterior weights.

    Attributes
    ----------
    x
        Coded inputs of the runs, n × k.
    y_mean
        Mean of the responses (the trend is relative to it).
    weight, sf, ell, sn
        Per kept grid point: posterior weight (sums to 1), σ_f, ℓ and σ_n.
    alpha
        K⁻¹(y − ȳ) per grid point, c × n.
    k_inv
        K⁻¹ per grid point, c × n × n.
    """

    x: np.ndarray
    y_mean: float
    weight: np.ndarray
    sf: np.ndarray
    ell: np.ndarray
    sn: np.ndarray
    alpha: np.ndarray
    k_inv: np.ndarray

    @classmethod
    def fit(cls, x: np.ndarray, y: np.ndarray, noise_sd: float) -> "GaussianProcess":
        """Posterior over the hyperparameter grid given runs ``(x, y)``.

        Parameters
        ----------
        x
            Coded inputs, n × k.
        y
            Responses, length n (degrees).
        noise_sd
            Prior median of the seed-to-seed sd σ_n (degrees).

        Returns
        -------
        GaussianProcess
        """
        x = np.atleast_2d(np.asarray(x, dtype=float))
        y = np.asarray(y, dtype=float)
        n = len(y)
        y_mean = float(y.mean())
        r = y - y_mean
        sf, ell, sn = (g.ravel() for g in np.meshgrid(_SF_GRID, _ELL_GRID, noise_sd * _SN_FACTORS, indexing="ij"))
        d2 = _sq_dist(x, x)
        lin = _trend(x, x)
        k = (lin[None] + sf[:, None, None] ** 2 * np.exp(-d2[None] / (2 * ell[:, None, None] ** 2))
             + sn[:, None, None] ** 2 * np.eye(n)[None])
        chol = np.linalg.cholesky(k)
        eye = np.broadcast_to(np.eye(n), k.shape)
        l_inv = np.linalg.solve(chol, eye)
        k_inv = np.transpose(l_inv, (0, 2, 1)) @ l_inv
        alpha = k_inv @ r
        log_ml = -0.5 * alpha @ r - np.sum(np.log(np.diagonal(chol, axis1=1, axis2=2)), axis=1)
        log_post = (log_ml + _log_normal(sf, _SF_MEDIAN, _SF_LOGSD) + _log_normal(ell, _ELL_MEDIAN, _ELL_LOGSD)
                    + _log_normal(sn, noise_sd, _SN_LOGSD))
        w = np.exp(log_post - log_post.max())
        w /= w.sum()
        keep = np.flatnonzero(w >= _MIN_WEIGHT)
        wk = w[keep] / w[keep].sum()
        return cls(x, y_mean, wk, sf[keep], ell[keep], sn[keep], alpha[keep], k_inv[keep])

    @property
    def noise_sd(self) -> float:
        """Posterior mean of the seed-to-seed sd σ_n."""
        return float(self.weight @ self.sn)

    def _cross(self, xs: np.ndarray) -> np.ndarray:
        """k(xs, x) per grid point, c × m × n."""
        se = np.exp(-_sq_dist(xs, self.x)[None] / (2 * self.ell[:, None, None] ** 2))
        return _trend(xs, self.x)[None] + self.sf[:, None, None] ** 2 * se

    def mean(self, xs: np.ndarray) -> np.ndarray:
        """Posterior mean of f at coded points ``xs`` (m × k): :meth:`predict` without the sd, faster."""
        xs = np.atleast_2d(np.asarray(xs, dtype=float))
        d2 = _sq_dist(xs, self.x)
        out = self.y_mean + _trend(xs, self.x) @ (self.weight @ self.alpha)
        # the grid has few length scales: one exponential per scale, the components summed first
        for ell in np.unique(self.ell):
            sel = self.ell == ell
            beta = (self.weight[sel] * self.sf[sel] ** 2) @ self.alpha[sel]
            out += np.exp(-d2 / (2 * ell**2)) @ beta
        return out

    def predict(self, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean and latent sd of f at coded points ``xs`` (m × k).

        Returns
        -------
        mean, sd
            Arrays of length m (degrees); sd excludes the seed-to-seed noise.
        """
        xs = np.atleast_2d(np.asarray(xs, dtype=float))
        ks = self._cross(xs)
        mu = np.einsum("cmn,cn->cm", ks, self.alpha)
        prior = S0**2 + S1**2 * np.sum(xs**2, axis=1)[None] + self.sf[:, None] ** 2
        var = prior - np.einsum("cmn,cmn->cm", np.einsum("cmn,cnp->cmp", ks, self.k_inv, optimize=True), ks)
        mean = self.weight @ mu
        # mixture over the grid: within-component variance plus the spread of the component means
        total = self.weight @ (np.maximum(var, 0.0) + mu**2) - mean**2
        return self.y_mean + mean, np.sqrt(np.maximum(total, 0.0))

    def mean_and_gradient(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """Posterior mean of f at one coded point and its gradient in coded units."""
        x = np.asarray(x, dtype=float)
        diff = x[None, :] - self.x  # n × k
        se = np.exp(-np.sum(diff**2, axis=1)[None] / (2 * self.ell[:, None] ** 2))  # c × n
        ks = _trend(x[None], self.x) + self.sf[:, None] ** 2 * se
        mean = float(self.weight @ np.sum(ks * self.alpha, axis=1))
        # d/dx of S1²·x·x_i is S1²·x_i; of the SE term, −σ_f²·se·(x − x_i)/ℓ²
        g_lin = S1**2 * (self.alpha @ self.x)  # c × k
        coef = self.alpha * se * (self.sf[:, None] ** 2 / self.ell[:, None] ** 2)  # c × n
        g_se = -(coef.sum(axis=1)[:, None] * x[None, :] - coef @ self.x)
        return self.y_mean + mean, self.weight @ (g_lin + g_se)
