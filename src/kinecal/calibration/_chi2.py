"""The chi-square quantile the outlier test needs, without importing scipy.

``chi2_isf(q, k)`` is the ``x`` with ``P(X > x) = q`` for ``X`` chi-square with ``k``
(integer) degrees of freedom: ``scipy.special.chdtri(k, q)``, ``scipy.stats.chi2.isf(q, k)``.
For integer ``k`` the survival function is closed-form (``a = k / 2``, ``t = x / 2``)::

    k even:  Q = exp(-t) sum_{i < a} t^i / i!
    k odd:   Q = erfc(sqrt t) + exp(-t) sum_{i < a - 1/2} t^(i + 1/2) / Gamma(i + 3/2)

and decreasing in ``x``, so bisection finds the quantile to the last bit. scipy.special's
import alone (about 0.1 s) was a fifth of a small command-line calibration.
"""

from __future__ import annotations

import math

import numpy as np


def chi2_sf(x: float, k: int) -> float:
    """``P(X > x)``, ``X`` chi-square with ``k >= 1`` (integer) degrees of freedom."""
    if x <= 0.0:
        return 1.0
    t = 0.5 * x
    if k % 2 == 0:
        term, total = 1.0, 1.0
        for i in range(1, k // 2):
            term *= t / i
            total += term
        return math.exp(-t) * total
    term = math.sqrt(t) / math.gamma(1.5)
    total = 0.0
    for i in range((k - 1) // 2):
        total += term
        term *= t / (i + 1.5)
    return math.erfc(math.sqrt(t)) + math.exp(-t) * total


def chi2_isf(q, k):
    """The ``x`` with ``chi2_sf(x, k) = q`` (``0 < q < 1``), elementwise over ``k``.

    Parameters
    ----------
    q : float
    k : int or array-like of int

    Returns
    -------
    float or array, the shape of ``k``
    """
    ks = np.asarray(k)
    if not np.all(ks == np.round(ks)) or np.any(ks < 1):
        raise ValueError("chi2_isf: degrees of freedom must be positive integers")
    out = {int(v): _isf_one(float(q), int(v)) for v in np.unique(ks)}
    if ks.ndim == 0:
        return out[int(ks)]
    return np.vectorize(out.get, otypes=[float])(ks)


def _isf_one(q: float, k: int) -> float:
    lo, hi = 0.0, max(1.0, float(k))
    while chi2_sf(hi, k) > q:
        lo, hi = hi, 2.0 * hi
    while True:
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            return hi
        if chi2_sf(mid, k) > q:
            lo = mid
        else:
            hi = mid
