"""Design algebra on column-scaled pose Jacobians ``U (N, r, p)``; it never touches a robot.

The design criterion is computed on the identification Jacobian over the parameters that
the candidate set can identify, weighted by the measurement noise and column-scaled::

    U_i = diag(1/sigma) J_i[:, free] / s          rows of pose i (3, or 6 with orientation)
    s_k = sqrt(mean_c |J_c[:, k] / sigma|^2)       RMS column norm over the candidates c
    M   = sum_i U_i^T U_i                          the (scaled) information matrix
    D   = log det M                                (D-optimality, maximised)

Adding a pose changes ``log det M`` by ``log det(I + U A U^T)`` with ``A = M^-1``
(matrix determinant lemma) and ``A`` by Woodbury (three Sherman-Morrison steps), so a
greedy step scores every candidate at once; DETMAX-style exchanges (add the best candidate,
drop the least useful pose) then improve the design until no exchange helps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._progress import converged_fraction, report

CRITERIA = ("D", "A", "I")
RIDGE = 1e-6                        # start of the greedy search: M = RIDGE * I (scaled units)


def observability_indices(U, n_poses) -> dict:
    """The observability indices O1-O5 of a column-scaled pose-set Jacobian.

    With ``s_1 >= ... >= s_p`` the singular values of ``U`` (all rows of ``n_poses`` poses,
    ``p`` parameters) (Sun and Hollerbach 2008)::

        O1 = (s_1 ... s_p)^(1/p) / sqrt(n_poses)    (Borm and Menq)
        O2 = s_p / s_1                              (Driels and Pathre)
        O3 = s_p                                    (Nahvi et al.)
        O4 = s_p^2 / s_1                            (Nahvi and Hollerbach)
        O5 = 1 / (1/s_1 + ... + 1/s_p)              (Sun and Hollerbach)

    Parameters
    ----------
    U : array, shape (rows, p)
    """
    s = np.linalg.svd(U, compute_uv=False)
    if len(s) == 0 or s[-1] <= 0:
        return {"O1": 0.0, "O2": 0.0, "O3": 0.0, "O4": 0.0, "O5": 0.0}
    return {"O1": float(np.exp(np.mean(np.log(s))) / math.sqrt(n_poses)),
            "O2": float(s[-1] / s[0]), "O3": float(s[-1]), "O4": float(s[-1] ** 2 / s[0]),
            "O5": float(1.0 / np.sum(1.0 / s))}


# -- the search --------------------------------------------------------------------------------
def _det3(S):
    """Determinants of a batch of 3x3 matrices, shape (N,)."""
    return (S[:, 0, 0] * (S[:, 1, 1] * S[:, 2, 2] - S[:, 1, 2] * S[:, 2, 1])
            - S[:, 0, 1] * (S[:, 1, 0] * S[:, 2, 2] - S[:, 1, 2] * S[:, 2, 0])
            + S[:, 0, 2] * (S[:, 1, 0] * S[:, 2, 1] - S[:, 1, 1] * S[:, 2, 0]))


def _scores(Ainv, U, criterion, H, sign):
    """Change of the criterion (to maximise) for adding (sign +1) or removing (-1) each pose.

    With ``W_i = U_i A`` and ``S_i = I +- U_i A U_i^T`` (``U_i`` the pose's rows, shape
    (N, r, p)): D: ``log det M`` changes by ``log det S_i`` (matrix determinant lemma);
    A and I: ``trace(A H)`` changes by ``-+ trace(S_i^-1 W_i H W_i^T)`` (Woodbury), ``H = I``
    for A.
    """
    N, r, p = U.shape
    W = (U.reshape(-1, p) @ Ainv).reshape(N, r, p)
    S = sign * np.matmul(W, np.swapaxes(U, 1, 2))
    S += np.eye(r)
    if criterion == "D":
        det = _det3(S) if r == 3 else np.linalg.det(S)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(det > 0, np.log(np.where(det > 0, det, 1.0)), -np.inf)
    WH = W if H is None else (W.reshape(-1, p) @ H).reshape(N, r, p)
    X = np.matmul(WH, np.swapaxes(W, 1, 2))
    return sign * np.einsum("nij,nji->n", np.linalg.inv(S), X)


def _rank_update(Ainv, Ui, sign):
    """``(M +- U_i^T U_i)^-1`` from ``A = M^-1`` (Woodbury)."""
    W = Ui @ Ainv
    S = np.eye(Ui.shape[0]) + sign * (W @ Ui.T)
    return Ainv - sign * W.T @ np.linalg.solve(S, W)


def _criterion_value(M, criterion, H):
    if criterion == "D":
        return float(np.linalg.slogdet(M)[1])
    Minv = np.linalg.inv(M)
    return float(np.trace(Minv if H is None else Minv @ H))


def _information(U_keep, U, p):
    M = RIDGE * np.eye(p)
    for block in (U_keep, U):
        if block is not None and len(block):
            M = M + np.einsum("kri,krj->ij", block, block)
    return M


def _tolerance(M, criterion, Hc):
    """What an exchange must gain to count: 1e-9 of the criterion's scale."""
    if criterion == "D":
        return 1e-9
    return 1e-9 * abs(_criterion_value(M, criterion, Hc))


def _exchange_scores(Ainv, Ui, U_cand, criterion, Hc):
    """Swapping the design pose with rows ``Ui`` (r, p) for each candidate of ``U_cand``.

    Returns
    -------
    gain : array, shape (N,), change of the criterion (to maximise) for each swap
    A_minus : array, shape (p, p), the inverse information without the pose
    """
    loss = _scores(Ainv, Ui[None], criterion, Hc, -1)[0]
    A_minus = _rank_update(Ainv, Ui, -1)
    return _scores(A_minus, U_cand, criterion, Hc, +1) + loss, A_minus


def design_search(U, n, *, U_keep=None, criterion="D", H=None, max_sweeps=3):
    """Choose ``n`` of the candidate poses ``U (N, r, p)``: greedy, then Fedorov exchanges.

    The greedy pass adds, one at a time, the candidate that improves the criterion most
    (from ``M = RIDGE * I`` plus the kept poses). Each exchange sweep then takes every
    chosen pose in turn, scores swapping it for each candidate, and makes the best swap
    where it improves the criterion; sweeps stop when one makes no swap.

    Parameters
    ----------
    U : array, shape (N, r, p), column-scaled weighted Jacobians of the candidates
    n : int, poses to choose
    U_keep : array, shape (K, r, p), optional, poses already in the design (never removed)
    criterion : "D" (max log det M), "A" (min trace M^-1) or "I" (min trace M^-1 H)
    H : array, shape (p, p), the held-out moment matrix for "I"

    Returns
    -------
    chosen : array of int, shape (n,), indices into ``U``
    exchanges : int, how many swaps improved the design
    """
    N, r, p = U.shape
    Hc = _normalised(H, criterion)
    Ainv = np.linalg.inv(_information(U_keep, None, p))
    chosen = []
    free = np.ones(N, dtype=bool)
    for _ in range(n):
        g = _scores(Ainv, U, criterion, Hc, +1)
        g[~free] = -np.inf
        j = int(np.argmax(g))
        chosen.append(j)
        free[j] = False
        Ainv = _rank_update(Ainv, U[j], +1)
        report(0.5 * len(chosen) / n)
    exchanges = 0
    for sweep in range(max_sweeps):
        report(0.5 + 0.5 * sweep / max_sweeps)
        M = _information(U_keep, U[chosen], p)
        Ainv, tol, swaps = np.linalg.inv(M), _tolerance(M, criterion, Hc), 0
        for pos in range(n):
            g, A_minus = _exchange_scores(Ainv, U[chosen[pos]], U, criterion, Hc)
            g[~free] = -np.inf
            j = int(np.argmax(g))
            if g[j] > tol:
                free[chosen[pos]], free[j] = True, False
                chosen[pos] = j
                Ainv = _rank_update(A_minus, U[j], +1)
                swaps += 1
        exchanges += swaps
        if not swaps:
            break
    return np.array(chosen, dtype=int), exchanges


@dataclass(frozen=True)
class DesignBound:
    """What no design of ``n`` poses from the candidates can beat (:func:`design_bound`).

    Attributes
    ----------
    criterion : str, "D", "A" or "I"
    bound : float, for D an upper bound on ``log det M``, for A and I a lower bound on
        ``trace M^-1`` / ``trace M^-1 H``, over every set of ``n`` candidate poses (with the
        kept ones); certified by convexity at any iteration (the tightest seen is kept)
    approximate : float, the criterion of the approximate optimal design found (weights)
    weights : array, shape (N,), that design's weights on the candidates (sum ``n``)
    iterations : int
    """

    criterion: str
    bound: float
    approximate: float
    weights: np.ndarray
    iterations: int

    def efficiency(self, value: float, p: int) -> float:
        """A lower bound on a design's efficiency (1 = as good as any ``n``-pose design can be):
        D: ``exp((log det M - bound) / p)``, the ratio of geometric-mean eigenvalues; A, I:
        ``bound / value``, the ratio of the (predicted mean squared) errors."""
        if self.criterion == "D":
            return float(math.exp((value - self.bound) / p))
        return float(self.bound / value)


def design_bound(U, n, *, U_keep=None, criterion="D", H=None, rtol=5e-3, max_iter=2000):
    """The approximate optimal design over the candidates, and the bound it certifies.

    Weights ``w_c >= 0`` with ``sum w_c = n`` relax the choice of ``n`` candidates, so the best
    weighted design is at least as good as the best exact one. The multiplicative algorithm
    finds it: with ``A = M(w)^-1`` and ``d_c = trace(U_c A U_c^T)`` (D) or
    ``trace(U_c A H A U_c^T)`` (A: ``H = I``; I), ``w_c <- w_c d_c / mean`` (D) or
    ``w_c sqrt(d_c) / mean`` (A, I). The criterion is convex in ``M``, so its tangent at any
    ``M(w)`` bounds it for every design ``M'`` of ``n`` poses:
    ``log det M' <= log det M + n max_c d_c - sum_c w_c d_c`` (D) and
    ``trace M'^-1 H >= trace M^-1 H + sum_c w_c d_c - n max_c d_c`` (A, I). Iterations stop when
    the bound is within ``rtol`` of the weighted design's value (D: ``rtol * p`` in log det).

    Parameters
    ----------
    U : array, shape (N, r, p), column-scaled weighted Jacobians of the candidates
    n : int, poses of the design
    U_keep : array, shape (K, r, p), optional, poses in every design
    criterion : "D", "A" or "I"; H : array (p, p), for "I"

    Returns
    -------
    DesignBound
    """
    N, r, p = U.shape
    Hc = np.eye(p) if criterion == "A" else H
    M0 = _information(U_keep, None, p)
    flat = U.reshape(N * r, p)
    # full-pose rows: each pose's information U_c^T U_c, (N, p*p), halves the time per
    # iteration (measured; for 3 rows the two are alike), kept while under 128 MiB
    G = np.einsum("nri,nrj->nij", U, U).reshape(N, p * p) if r > 3 and N * p * p <= 2 ** 24 else None
    w = np.full(N, n / N)
    best = None  # the tightest bound seen: every iteration's is valid
    for it in range(1, max_iter + 1):
        if G is None:
            M = M0 + (flat * np.repeat(w, r)[:, None]).T @ flat
        else:
            M = M0 + (w @ G).reshape(p, p)
        A = np.linalg.inv(M)
        B = A if criterion == "D" else A @ Hc @ A
        if G is None:
            d = np.einsum("ni,ni->n", flat @ B, flat).reshape(N, r).sum(axis=1)
        else:
            d = G @ B.reshape(-1)
        if criterion == "D":
            value = float(np.linalg.slogdet(M)[1])
            bound = value + n * d.max() - w @ d
            best = bound if best is None else min(best, bound)
            gap = (best - value) / p
            step = d
        else:
            value = float(np.trace(A @ Hc))
            bound = value + w @ d - n * d.max()
            best = bound if best is None else max(best, bound)
            gap = (value - best) / value
            step = np.sqrt(d)
        report(converged_fraction(gap, rtol, it, max_iter))
        if gap <= rtol or it == max_iter:
            break
        w = w * step
        w *= n / w.sum()
    assert best is not None  # the loop ran at least once
    return DesignBound(criterion=criterion, bound=float(best), approximate=value, weights=w,
                       iterations=it)


def _normalised(H, criterion):
    """The I-criterion's ``H`` scaled to trace ``p`` (values of the order of A's); None for A."""
    if criterion == "A" or H is None:
        return None
    return H * (H.shape[0] / np.trace(H))


def _rms_floor(U, n, U_keep, H):
    """The I bound over the candidate rows ``U`` for ``n`` poses, and it as an rms (m)."""
    b = design_bound(U, n, U_keep=U_keep, criterion="I", H=H)
    return b, math.sqrt(max(b.bound, 0.0))
