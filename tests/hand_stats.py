"""Student's t by hand, for tests that must not check scipy with scipy.

The code takes its p-values and quantiles from scipy; tests compute them another way:
Simpson's rule on the t density

    f(x) = Γ((ν+1)/2) / (√(νπ) Γ(ν/2)) · (1 + x²/ν)^(−(ν+1)/2)

(any ν > 0, also a Welch non-integer one) and quantiles by bisection. ``T975`` holds
printed table values, the source of the integer-ν quantiles the tests use directly:
upper 0.025 critical values of Student's t, as in any t table (e.g. NIST/SEMATECH
e-Handbook of Statistical Methods, section 1.4.2.3.4, "Upper critical values of the
Student's t distribution"), three decimals. ``tests/test_model_error.py`` checks the
helpers against those values and against closed forms (ν = 1 and 4).
"""
from __future__ import annotations

import math

import numpy as np

T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 8: 2.306, 11: 2.201, 44: 2.015}


def t_two_sided_p(t: float, nu: float, n: int = 20000) -> float:
    """P(|T_ν| > |t|) = 1 − 2 ∫_0^|t| f(x) dx, Simpson's rule with ``n`` (even) intervals."""
    x = np.linspace(0.0, abs(t), n + 1)
    c = math.gamma((nu + 1) / 2) / (math.sqrt(nu * math.pi) * math.gamma(nu / 2))
    f = c * (1 + x**2 / nu) ** (-(nu + 1) / 2)
    h = abs(t) / n
    return 1.0 - 2.0 * h / 3 * (f[0] + f[-1] + 4 * f[1:-1:2].sum() + 2 * f[2:-1:2].sum())


def t_upper_quantile(q: float, nu: float) -> float:
    """The t >= 0 with P(T_ν > t) = q (0 < q <= 1/2), by bisection on :func:`t_two_sided_p`."""
    lo, hi = 0.0, 1000.0
    for _ in range(70):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if t_two_sided_p(mid, nu) > 2 * q else (lo, mid)
    return (lo + hi) / 2


def t_quantile_975(nu: float) -> float:
    """The t with P(T_ν > t) = 0.025."""
    return t_upper_quantile(0.025, nu)
