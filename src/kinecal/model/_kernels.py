"""Compiled kernels of the chain: its numeric layout, forward kinematics, the Jacobian.

Each kernel is a plain Python function of arrays, written with scalar loops, that numba
compiles (``njit(cache=True)``: compiled once per machine, then loaded from numba's on-disk
cache) the first time it is needed. Where numba is not installed, or ``KINECAL_KERNEL=numpy``
is set, :func:`kernels` returns ``None`` and ``_kinematics`` runs its vectorised numpy path,
which gives the same numbers to 1e-12 (``tests/model/test_kernels.py``).

Which path runs is decided once per process, never by the size or the history of a call
(so a computation repeated in one process gives the same bits): ``KINECAL_KERNEL=numba`` or
``numpy`` where set; otherwise (``auto``) numba where it is installed, except that the
command line prefers numpy (:func:`preferring`): importing numba and loading its cached kernels
takes about 0.3 s, more than a command on a file of a few hundred rows spends in kinematics.

The layout a chain compiles to (``_kinematics`` module docstring), as arrays:

- ``consts (n+1, 4, 4)``: segment ``s``'s constant transform;
- ``axes_f, origins_f (E, 3)``: each element's axis and origin in the folded frame its
  segment starts in;
- ``bounds (n+2,)``: segment ``s`` holds elements ``bounds[s] .. bounds[s+1]-1``, the last of
  them (``s < n``) driven by joint ``s``.

``layout`` fills these from a parameter vector: a new parameter vector fills the same slots,
nothing is recompiled.
"""

from __future__ import annotations

import contextlib
import importlib
import math
import os
from typing import Any, Iterator

import numpy as np

_STATE: dict[str, Any] = {"kernels": None, "tried": False, "prefer": "numba", "mode": None}
_HELPERS = ("_times_const", "_joint", "_walk_one", "_put_pose", "_bad_row")


def mode() -> str:
    """The path this process runs: ``numba`` or ``numpy`` (module docstring)."""
    m = _STATE["mode"]
    if m is None:
        m = os.environ.get("KINECAL_KERNEL", "auto").strip().lower()
        m = _STATE["mode"] = m if m in ("numba", "numpy") else _STATE["prefer"]
    return m


@contextlib.contextmanager
def preferring(kind: str) -> Iterator[None]:
    """Within the block, ``auto`` takes the path ``kind`` (``numba`` or ``numpy``); the command
    line prefers numpy (module docstring)."""
    before = _STATE["prefer"]
    _STATE["prefer"], _STATE["mode"] = kind, None
    try:
        yield
    finally:
        _STATE["prefer"], _STATE["mode"] = before, None


def wanted():
    """The compiled kernels where this process runs them, else ``None`` (numpy)."""
    if mode() != "numba":
        return None
    return _STATE["kernels"] if _STATE["tried"] else kernels()


def kernels() -> Any:
    """The compiled kernels (a namespace of ``layout``, ``fk``, ``jacobian``), or ``None``
    where numba cannot be imported."""
    if _STATE["kernels"] is None and not _STATE["tried"]:
        _STATE["tried"] = True
        try:  # optional, heavy: loaded on first use (module docstring)
            numba = importlib.import_module("numba")
        except ImportError:
            return None
        jit = numba.njit(cache=True, nogil=True, error_model="numpy")
        g = globals()
        for name in _HELPERS:  # the kernels call them by their global names: compiled too
            g[name] = jit(g[name])
        _STATE["kernels"] = _Kernels(jit(layout_kernel), jit(fk_kernel), jit(jacobian_kernel))
    return _STATE["kernels"]


class _Kernels:
    __slots__ = ("layout", "fk", "jacobian")

    def __init__(self, layout, fk, jacobian):
        self.layout, self.fk, self.jacobian = layout, fk, jacobian


# -- the kernels: plain Python, compiled by numba ---------------------------------------------
# A frame is held as ``A (3, 4)``: rotation ``A[:, :3]``, origin ``A[:, 3]``.

def _times_const(A, C, out):
    """``out = [A] @ C`` for a frame ``A (3, 4)`` and a transform ``C (4, 4)``."""
    for i in range(3):
        a0, a1, a2 = A[i, 0], A[i, 1], A[i, 2]
        for j in range(4):
            out[i, j] = a0 * C[0, j] + a1 * C[1, j] + a2 * C[2, j]
        out[i, 3] += A[i, 3]


def _joint(A, v, rot):
    """``A <- A @ Rz(v)`` (rot) or ``A @ Tz(v)``, in place."""
    if rot:  # sine and cosine from one tangent of the half angle, as the numpy path
        t = math.tan(0.5 * v)
        t2 = t * t
        d = 1.0 / (1.0 + t2)
        s = 2.0 * t * d
        c = (1.0 - t2) * d
        for i in range(3):
            r0, r1 = A[i, 0], A[i, 1]
            A[i, 0] = c * r0 + s * r1
            A[i, 1] = c * r1 - s * r0
    else:
        for i in range(3):
            A[i, 3] += A[i, 2] * v


def _walk_one(consts, jrot, joff, q, m, A, B, visit_W, visit_O, axes_f, origins_f, elems, ptr):
    """One configuration ``q[m]`` through the chain; returns the frame (``A`` or ``B``). The
    world axis and origin of the elements ``elems[ptr[s]:ptr[s+1]]`` are written to rows
    ``ptr[s]:ptr[s+1]`` of ``visit_W``, ``visit_O`` at the start of each segment ``s``."""
    n = jrot.shape[0]
    for i in range(3):
        for j in range(4):
            A[i, j] = 1.0 if i == j else 0.0
    for s in range(n + 1):
        if s == 0 and ptr[1] == ptr[0]:  # the base: [I 0] @ C is C, and nothing to visit
            for i in range(3):
                for j in range(4):
                    B[i, j] = consts[0, i, j]
            if n > 0:
                _joint(B, q[m, 0] + joff[0], jrot[0])
            A, B = B, A
            continue
        for c in range(ptr[s], ptr[s + 1]):
            k = elems[c]
            for i in range(3):
                visit_W[c, i] = A[i, 0] * axes_f[k, 0] + A[i, 1] * axes_f[k, 1] + A[i, 2] * axes_f[k, 2]
                visit_O[c, i] = (A[i, 0] * origins_f[k, 0] + A[i, 1] * origins_f[k, 1]
                                 + A[i, 2] * origins_f[k, 2] + A[i, 3])
        _times_const(A, consts[s], B)
        if s < n:
            _joint(B, q[m, s] + joff[s], jrot[s])
        A, B = B, A
    return A


def _put_pose(F, out, m):
    """``out[m] = [F; 0 0 0 1]`` for a frame ``F (3, 4)``."""
    for i in range(3):
        for j in range(4):
            out[m, i, j] = F[i, j]
    out[m, 3, 0] = 0.0
    out[m, 3, 1] = 0.0
    out[m, 3, 2] = 0.0
    out[m, 3, 3] = 1.0


def _bad_row(q):
    """The first row of ``q`` with a value that is not finite, else -1."""
    for m in range(q.shape[0]):
        for j in range(q.shape[1]):
            if not math.isfinite(q[m, j]):
                return m
    return -1


def fk_kernel(consts, jrot, joff, q, out):
    """Poses ``out (M, 4, 4)`` of joints ``q (M, n)``; returns the first non-finite row of
    ``q`` (nothing written) or -1. The frame is twelve scalars (the walk of
    :func:`_walk_one` without its visits), which the compiler keeps in registers."""
    bad = _bad_row(q)
    if bad >= 0:
        return bad
    n = jrot.shape[0]
    for m in range(q.shape[0]):
        C = consts[0]
        a00, a01, a02, a03 = C[0, 0], C[0, 1], C[0, 2], C[0, 3]
        a10, a11, a12, a13 = C[1, 0], C[1, 1], C[1, 2], C[1, 3]
        a20, a21, a22, a23 = C[2, 0], C[2, 1], C[2, 2], C[2, 3]
        for s in range(n):
            v = q[m, s] + joff[s]
            if jrot[s]:  # [A] @ Rz(v), sine and cosine from the half-angle tangent
                t = math.tan(0.5 * v)
                t2 = t * t
                d = 1.0 / (1.0 + t2)
                sn = 2.0 * t * d
                cs = (1.0 - t2) * d
                a00, a01 = cs * a00 + sn * a01, cs * a01 - sn * a00
                a10, a11 = cs * a10 + sn * a11, cs * a11 - sn * a10
                a20, a21 = cs * a20 + sn * a21, cs * a21 - sn * a20
            else:  # [A] @ Tz(v)
                a03 += a02 * v
                a13 += a12 * v
                a23 += a22 * v
            C = consts[s + 1]  # [A] @ C
            a00, a01, a02, a03 = (a00 * C[0, 0] + a01 * C[1, 0] + a02 * C[2, 0],
                                  a00 * C[0, 1] + a01 * C[1, 1] + a02 * C[2, 1],
                                  a00 * C[0, 2] + a01 * C[1, 2] + a02 * C[2, 2],
                                  a00 * C[0, 3] + a01 * C[1, 3] + a02 * C[2, 3] + a03)
            a10, a11, a12, a13 = (a10 * C[0, 0] + a11 * C[1, 0] + a12 * C[2, 0],
                                  a10 * C[0, 1] + a11 * C[1, 1] + a12 * C[2, 1],
                                  a10 * C[0, 2] + a11 * C[1, 2] + a12 * C[2, 2],
                                  a10 * C[0, 3] + a11 * C[1, 3] + a12 * C[2, 3] + a13)
            a20, a21, a22, a23 = (a20 * C[0, 0] + a21 * C[1, 0] + a22 * C[2, 0],
                                  a20 * C[0, 1] + a21 * C[1, 1] + a22 * C[2, 1],
                                  a20 * C[0, 2] + a21 * C[1, 2] + a22 * C[2, 2],
                                  a20 * C[0, 3] + a21 * C[1, 3] + a22 * C[2, 3] + a23)
        o = out[m]
        o[0, 0], o[0, 1], o[0, 2], o[0, 3] = a00, a01, a02, a03
        o[1, 0], o[1, 1], o[1, 2], o[1, 3] = a10, a11, a12, a13
        o[2, 0], o[2, 1], o[2, 2], o[2, 3] = a20, a21, a22, a23
        o[3, 0], o[3, 1], o[3, 2], o[3, 3] = 0.0, 0.0, 0.0, 1.0
    return -1


def jacobian_kernel(consts, jrot, joff, axes_f, origins_f, elem_rot, elems, order, ptr, q,
                    outT, outJ):
    """Poses ``outT (M, 4, 4)`` and the identification Jacobian ``outJ (M, rows, C)`` (rows 3
    or 6): its column ``order[c]`` is the derivative by the parameter of element ``elems[c]``,
    the ``elems`` grouped by segment (``ptr``, as :func:`_walk_one`). Returns as
    :func:`fk_kernel`."""
    bad = _bad_row(q)
    if bad >= 0:
        return bad
    C = elems.shape[0]
    rows = outJ.shape[1]
    A = np.empty((3, 4))
    B = np.empty((3, 4))
    W = np.empty((C, 3))
    O = np.empty((C, 3))
    for m in range(q.shape[0]):
        F = _walk_one(consts, jrot, joff, q, m, A, B, W, O, axes_f, origins_f, elems, ptr)
        _put_pose(F, outT, m)
        p0, p1, p2 = F[0, 3], F[1, 3], F[2, 3]
        for c in range(C):
            col = order[c]
            w0, w1, w2 = W[c, 0], W[c, 1], W[c, 2]
            if elem_rot[elems[c]]:
                d0, d1, d2 = p0 - O[c, 0], p1 - O[c, 1], p2 - O[c, 2]
                outJ[m, 0, col] = w1 * d2 - w2 * d1
                outJ[m, 1, col] = w2 * d0 - w0 * d2
                outJ[m, 2, col] = w0 * d1 - w1 * d0
                if rows == 6:
                    outJ[m, 3, col] = w0
                    outJ[m, 4, col] = w1
                    outJ[m, 5, col] = w2
            else:
                outJ[m, 0, col] = w0
                outJ[m, 1, col] = w1
                outJ[m, 2, col] = w2
                if rows == 6:
                    outJ[m, 3, col] = 0.0
                    outJ[m, 4, col] = 0.0
                    outJ[m, 5, col] = 0.0
    return -1


def layout_kernel(rot, axes, bounds, fold, unfold, values, consts, axes_f, origins_f):
    """Fill ``consts``, ``axes_f``, ``origins_f`` (module docstring) from the parameter vector
    ``values (E,)``; ``rot (E,)``, ``axes (E, 3)``: the elements; ``fold``, ``unfold (n, 3, 3)``:
    each joint's ``P_j`` and ``P_j^T``."""
    n = bounds.shape[0] - 2
    acc = np.empty((3, 4))
    R = np.empty((3, 3))
    for s in range(n + 1):
        a, b = bounds[s], bounds[s + 1]
        for i in range(3):
            for j in range(3):
                acc[i, j] = (1.0 if i == j else 0.0) if s == 0 else unfold[s - 1, i, j]
            acc[i, 3] = 0.0
        last = b - 1 if s < n else b
        for k in range(a, b):
            u0, u1, u2 = axes[k, 0], axes[k, 1], axes[k, 2]
            for i in range(3):
                axes_f[k, i] = acc[i, 0] * u0 + acc[i, 1] * u1 + acc[i, 2] * u2
                origins_f[k, i] = acc[i, 3]
            if k == last:
                break
            v = values[k]
            if rot[k]:  # Rodrigues: I + sin K + (1 - cos) K^2, K = [u]x
                sn = math.sin(v)
                cc = 1.0 - math.cos(v)
                R[0, 0] = 1.0 + cc * (-u2 * u2 - u1 * u1)
                R[0, 1] = -sn * u2 + cc * (u0 * u1)
                R[0, 2] = sn * u1 + cc * (u0 * u2)
                R[1, 0] = sn * u2 + cc * (u0 * u1)
                R[1, 1] = 1.0 + cc * (-u2 * u2 - u0 * u0)
                R[1, 2] = -sn * u0 + cc * (u1 * u2)
                R[2, 0] = -sn * u1 + cc * (u0 * u2)
                R[2, 1] = sn * u0 + cc * (u1 * u2)
                R[2, 2] = 1.0 + cc * (-u1 * u1 - u0 * u0)
                for i in range(3):
                    a0, a1, a2 = acc[i, 0], acc[i, 1], acc[i, 2]
                    for j in range(3):
                        acc[i, j] = a0 * R[0, j] + a1 * R[1, j] + a2 * R[2, j]
            else:
                for i in range(3):
                    acc[i, 3] += (acc[i, 0] * u0 + acc[i, 1] * u1 + acc[i, 2] * u2) * v
        for i in range(3):
            for j in range(3):
                consts[s, i, j] = (acc[i, 0] * fold[s, 0, j] + acc[i, 1] * fold[s, 1, j]
                                   + acc[i, 2] * fold[s, 2, j]) if s < n else acc[i, j]
            consts[s, i, 3] = acc[i, 3]
        for j in range(3):
            consts[s, 3, j] = 0.0
        consts[s, 3, 3] = 1.0
