"""Levenberg-Marquardt for a least-squares fit, in numpy: ``min 0.5 |f(x)|^2``.

The method of ``scipy.optimize.least_squares(method="lm", x_scale="jac")`` (MINPACK's
``lmder``): the step solves ``min |J h + f|^2 + mu |D h|^2``, ``D`` the running maximum of
the Jacobian's column norms (the parameters' scales); ``mu`` falls after a step that lowered
the cost as predicted and rises after one that did not (Nielsen's rule). The Jacobian is
factored once per accepted point (``J = Q R``); each trial step is then a ``2p x p``
least-squares problem, so a rejected step costs one evaluation of ``f`` and no pass over
the rows.

It is here so that a calibration does not import ``scipy.optimize``, whose import alone
takes longer than a calibration of a few hundred poses (docs/performance.md); robust losses
still use scipy's trust-region solver.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_MESSAGES = {
    0: "the maximum number of function evaluations is exceeded",
    1: "gtol termination condition is satisfied",
    2: "ftol termination condition is satisfied",
    3: "xtol termination condition is satisfied",
    4: "both ftol and xtol termination conditions are satisfied",
}


@dataclass(frozen=True)
class LMResult:
    """What the solver returns, named as ``scipy.optimize.OptimizeResult``."""

    x: np.ndarray
    fun: np.ndarray
    cost: float
    status: int
    nfev: int
    njev: int

    @property
    def message(self) -> str:
        return _MESSAGES[self.status]

    @property
    def success(self) -> bool:
        return self.status > 0


def levenberg_marquardt(fun, jac, x0, *, ftol=1e-15, xtol=1e-15, gtol=1e-15, max_nfev=None):
    """Minimise ``0.5 |fun(x)|^2`` from ``x0``.

    Parameters
    ----------
    fun : callable, ``x (p,) -> f (m,)``, ``m >= p``
    jac : callable, ``x (p,) -> J (m, p)``; asked only at points whose ``fun`` was the last
        evaluated
    x0 : array-like, shape (p,)
    ftol, xtol, gtol : float, as scipy's: relative reduction of the cost, relative step
        (in the scaled norm), largest cosine between ``f`` and a column of ``J``
    max_nfev : int, optional, evaluations of ``fun`` (default ``100 (p + 1)``)

    Returns
    -------
    LMResult, ``status`` 0 (evaluation limit) or 1 to 4 (converged, as scipy's)
    """
    x = np.array(x0, dtype=float)
    p = len(x)
    max_nfev = 100 * (p + 1) if max_nfev is None else int(max_nfev)
    f = np.asarray(fun(x), dtype=float)
    J = np.asarray(jac(x), dtype=float)
    nfev = njev = 1
    cost = 0.5 * float(f @ f)
    D = np.linalg.norm(J, axis=0)
    D[D == 0.0] = 1.0
    mu, nu = None, 2.0
    status = 0
    while True:
        if cost == 0.0:
            status = 1
            break
        g = J.T @ f
        norms = np.linalg.norm(J, axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            cosines = np.abs(g) / (norms * np.sqrt(2.0 * cost))
        if float(np.nanmax(cosines, initial=0.0)) <= gtol:
            status = 1
            break
        Q, R = np.linalg.qr(J, mode="reduced")
        qf = Q.T @ f
        if mu is None:  # the first damping: small against the scaled curvature
            mu = 1e-3 * float(np.max(np.sum(R * R, axis=0) / D ** 2))
        while True:
            A = np.vstack([R, np.sqrt(mu) * np.diag(D)])
            b = np.concatenate([-qf, np.zeros(p)])
            h = np.linalg.lstsq(A, b, rcond=None)[0]
            Rh = R @ h
            predicted = -float(qf @ Rh) - 0.5 * float(Rh @ Rh)  # cost - model(h)
            x_new = x + h
            f_new = np.asarray(fun(x_new), dtype=float)
            nfev += 1
            cost_new = 0.5 * float(f_new @ f_new) if np.all(np.isfinite(f_new)) else np.inf
            actual = cost - cost_new
            rho = actual / predicted if predicted > 0 else -1.0
            small_step = float(np.linalg.norm(D * h)) <= xtol * float(np.linalg.norm(D * x_new))
            f_conv = predicted <= ftol * cost and abs(actual) <= ftol * cost
            if rho > 0:
                x, f, cost = x_new, f_new, cost_new
                mu *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
                nu = 2.0
                accepted = True
            else:
                mu *= nu
                nu *= 2.0
                accepted = False
            if f_conv or small_step:
                status = 4 if (f_conv and small_step) else (2 if f_conv else 3)
                break
            if accepted or nfev >= max_nfev:
                break
        if status or nfev >= max_nfev:
            break
        J = np.asarray(jac(x), dtype=float)
        njev += 1
        D = np.maximum(D, np.linalg.norm(J, axis=0))
    return LMResult(x, f, cost, status, nfev, njev)
