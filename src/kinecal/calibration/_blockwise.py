"""Many measurements in blocks of rows: memory bounded by a block, not by the data.

A calibration's Jacobian has ``3 M`` rows (``6`` per full-pose row) and some 30 columns: at
a million poses each copy of it is most of a gigabyte. What the fit, the identifiability and
the covariance read of it are the inner products of its columns, so the rows are visited
``BLOCK_POSES`` measurements at a time and summed up:

- ``J^T J = sum_b J_b^T J_b`` (:func:`gram_update`), for the covariance;
- the upper-triangular factor ``R`` of a stacked matrix, ``R^T R = J^T J``, from the QR
  factorisation of ``[R; J_b]`` block after block (:func:`triangular_update`), for the
  identifiability and for the solver (``[J r]``: the least-squares steps, see
  :func:`compact_problem`).
"""

from __future__ import annotations

import numpy as np


BLOCK_POSES = 20000  # measurements per block: some 20 MB for each array of a 42-column Jacobian
TSQR_ROWS = 512      # rows per first-level QR factorisation in triangular_update


class _Rows:
    """Some rows of a :class:`~kinecal.formats._data.Measurements`, as views: every per-row
    array of it (``q``, ``position``, ``rotation``, ``has_rotation``, ``sigma_p``, ...,
    whatever the residual blocks read), sliced, and the rest as it is; no copy and no
    validation (the rows were validated as part of the whole)."""

    q: np.ndarray
    has_rotation: np.ndarray

    def __init__(self, data, sl):
        M = len(data)
        for k, v in vars(data).items():
            per_row = isinstance(v, np.ndarray) and v.ndim and v.shape[0] == M
            setattr(self, k, v[sl] if per_row else v)

    def __len__(self):
        return self.q.shape[0]

    @property
    def n_rotation(self) -> int:
        return int(self.has_rotation.sum())


def row_blocks(M, size=None) -> list:
    """Slices ``[0, s), [s, 2s), ...`` covering ``range(M)``, ``s = size or BLOCK_POSES``."""
    s = max(int(size or BLOCK_POSES), 1)
    return [slice(a, min(a + s, M)) for a in range(0, max(M, 1), s)]


def data_blocks(data, size=None):
    """``(slice, rows)`` for each block of ``data``'s measurements; the data itself where it
    is one block (the numbers are then exactly those of the whole)."""
    blocks = row_blocks(len(data), size)
    if len(blocks) == 1:
        return [(blocks[0], data)]
    return [(sl, _Rows(data, sl)) for sl in blocks]


def triangular_update(R, A, chunk=None):
    """The upper-triangular factor of ``[R; A]``.

    Parameters
    ----------
    R : array, shape (k, c), or None: the factor so far (``k <= c``)
    A : array, shape (N, c), new rows
    chunk : int, rows per first-level factorisation (default ``TSQR_ROWS``, at least ``4 c``)

    Returns
    -------
    R' : array, shape (min(k + N, c), c), upper triangular, ``R'^T R' = R^T R + A^T A``

    A tall ``A`` is factorised in two levels (TSQR): its chunks of ``chunk`` rows at once (one
    batched call), then their stacked factors with ``R``; each chunk stays in the cache, where
    one Householder sweep of the whole block would stream it from memory once per column.
    """
    c = A.shape[1]
    chunk = max(int(chunk or TSQR_ROWS), 4 * c)
    parts = [] if R is None else [R]
    m = A.shape[0] // chunk
    if m > 1:
        parts.append(np.asarray(np.linalg.qr(A[:m * chunk].reshape(m, chunk, c), mode="r")).reshape(-1, c))
        A = A[m * chunk:]
    parts.append(A)
    return np.linalg.qr(parts[0] if len(parts) == 1 else np.vstack(parts), mode="r")


def gram_update(H, A):
    """``H + A^T A`` (``H`` None: ``A^T A``); ``A`` shape (N, c), ``H`` shape (c, c)."""
    G = A.T @ A
    return G if H is None else H + G


def compact_problem(R_aug):
    """A least-squares problem of ``c + 1`` rows with the same steps as ``min |J dx + r|``.

    Parameters
    ----------
    R_aug : array, shape (c + 1, c + 1), the triangular factor of ``[J r]``

    Returns
    -------
    F : array, shape (c + 1, c), with ``F^T F = J^T J`` and ``F^T f = J^T r`` for
        ``f = |r| e_last``: the factor turned by the Householder reflection that takes its
        last column ``[Q^T r; e]`` to ``|r| e_last``. Gauss-Newton and Levenberg-Marquardt
        steps, predicted reductions and gradients of ``(F, f)`` are those of ``(J, r)``, and
        ``|f| = |r|``, so a solver that is given ``f`` from the residuals alone (no Jacobian)
        and ``F`` at the same point takes the same steps.
    """
    F, x = R_aug[:, :-1], R_aug[:, -1]
    n = float(np.linalg.norm(x))
    v = x.copy()
    head = float(x[:-1] @ x[:-1])
    # v = x - n e_last, its last entry without cancellation where x is nearly along e_last
    v[-1] = -head / (x[-1] + n) if x[-1] > 0 else x[-1] - n
    vv = head + v[-1] ** 2
    if vv > 0.0:
        F = F - np.outer(v, (2.0 / vv) * (v @ F))
    return F
