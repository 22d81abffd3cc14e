"""Residuals, their Jacobian, and what they can identify.

Weighted residuals, one block per measurement type (docs/conventions.md)::

    r_p = (p_model(q) - p_measured) / sigma_p                 shape (M, 3)
    r_R = log(R_model(q) R_measured^T) / sigma_r               shape (K, 3), K full-pose rows

and the Jacobian of ``r`` by the parameters ``x``: the identification Jacobian's position
rows, and ``J_l^{-1}(r_R)`` times its orientation rows (exact, not only at r = 0). The
identifiable subset of the free parameters follows from that Jacobian; the excitation report
says why data lose parameters that well-spread poses would identify.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._errors import InputError
from ..formats._data import Measurements
from ..formats._validate import CONSTANT_JOINT, _plural
from ..model._kinematics import forward_kinematics, identification_jacobian
from ..model._model import Convention, Robot
from ..model._transforms import left_jacobian_inverse, rotvec_from_matrix
from ._blockwise import data_blocks, gram_update, triangular_update
from ._simulate import random_configurations

DEPENDENCY_TOL = 1e-8    # relative residual of a unit column after projection: structural
ILL_CONDITIONED = 1e3    # condition number of the column-scaled Jacobian that earns a warning
WEAK_DIRECTION = 1e2     # ... and s_max / s_i above which direction i is named as weak
REFERENCE_POSES = 60         # random poses that show which parameters are identifiable at all
REFERENCE_SEED = 0           # their seed (recorded, fixed)


# -- residuals ---------------------------------------------------------------------------------
def residuals(robot: Robot, data, *, jacobian=True, columns=None):
    """Weighted residuals of a model against measurements, and their Jacobian.

    Parameters
    ----------
    robot : Robot with E parameters
    data : Measurements with M rows, K of them full-pose
    columns : sequence of int, optional: the Jacobian of only these parameters (indices into
        ``robot.param_names``), as ``J[:, columns]`` but computed alone

    Returns
    -------
    r : array, shape (3M + 3K,), position block (row-major) then orientation block
    J : array, shape (3M + 3K, E) (``E = len(columns)`` where given), or None without
        ``jacobian``
    """
    has = data.has_rotation
    need_rot = bool(has.any())
    if jacobian:
        T, Jfull = identification_jacobian(robot, data.q, orientation=need_rot, columns=columns)
    else:
        T = forward_kinematics(robot, data.q)
        Jfull = None
    rp = (T[:, :3, 3] - data.position) / data.sigma_p[:, None]
    parts = [rp.ravel()]
    jparts = []
    if jacobian:
        jparts.append((Jfull[:, :3] / data.sigma_p[:, None, None]).reshape(-1, Jfull.shape[-1]))
    if need_rot:
        Rm = T[has, :3, :3]
        rr = rotvec_from_matrix(Rm @ np.swapaxes(data.rotation[has], 1, 2))
        parts.append((rr / data.sigma_r[has, None]).ravel())
        if jacobian:
            Jr = left_jacobian_inverse(rr) @ Jfull[has, 3:]
            jparts.append((Jr / data.sigma_r[has, None, None]).reshape(-1, Jfull.shape[-1]))
    r = np.concatenate(parts)
    return r, (np.vstack(jparts) if jacobian else None)


def residual_vector(robot: Robot, data, *, block=None):
    """The weighted residuals of :func:`residuals` (same layout, shape (3M + 3K,)), computed
    ``block`` measurements at a time (default ``_blockwise.BLOCK_POSES``)."""
    blocks = data_blocks(data, block)
    if len(blocks) == 1:
        return residuals(robot, data, jacobian=False)[0]
    rp = np.empty((len(data), 3))
    rr = np.empty((data.n_rotation, 3))
    k = 0
    for sl, part in blocks:
        r = residuals(robot, part, jacobian=False)[0]
        m = len(part)
        rp[sl] = r[:3 * m].reshape(m, 3)
        kb = (len(r) - 3 * m) // 3
        rr[k:k + kb] = r[3 * m:].reshape(kb, 3)
        k += kb
    return np.concatenate([rp.ravel(), rr.ravel()])


def _jacobian_blocks(robot, data, columns=None, block=None):
    """``(r_b, J_b)`` of :func:`residuals` for each block of the measurements in turn."""
    for _, part in data_blocks(data, block):
        yield residuals(robot, part, columns=columns)


def _triangular_factor(robot, data, columns=None, *, with_residuals=False, extra=None, block=None):
    """The upper-triangular factor ``R`` of the Jacobian (``J``, or ``[J r]`` with
    ``with_residuals``) of all the measurements, accumulated block by block (see
    :mod:`kinecal.calibration._blockwise`), with the rows ``extra`` (shape (k, c)) appended.

    Returns
    -------
    R : array, shape (c, c) (fewer rows where the data have fewer than ``c``), ``R^T R`` the
        Gram matrix of the stacked matrix's columns
    """
    R = None
    for r, J in _jacobian_blocks(robot, data, columns, block):
        R = triangular_update(R, np.column_stack([J, r]) if with_residuals else J)
    return R if extra is None else triangular_update(R, extra)


def _column_factor(robot, data, block=None):
    """The matrix the identifiability reads: :func:`_column_equivalent` of the whole Jacobian
    (all parameters), without holding it where the data are large."""
    rows = 3 * len(data) + 3 * data.n_rotation
    if rows <= 4 * len(robot.param_names):
        return residuals(robot, data)[1]
    return _triangular_factor(robot, data, block=block)


def _gram(robot, data, columns, block=None):
    """``J^T J`` over ``columns`` of the Jacobian (shape (c, c)), accumulated block by block."""
    H = None
    for _, J in _jacobian_blocks(robot, data, columns, block):
        H = gram_update(H, J)
    return H


def row_errors(robot: Robot, data):
    """Unweighted errors per measurement.

    Returns
    -------
    pos : array, shape (M,), position error norm (m)
    ang : array, shape (M,), orientation error angle (rad), NaN where not measured
    """
    pos = np.empty(len(data))
    ang = np.full(len(data), np.nan)
    for sl, part in data_blocks(data):
        T = forward_kinematics(robot, part.q)
        pos[sl] = np.linalg.norm(T[:, :3, 3] - part.position, axis=1)
        if part.n_rotation:
            h = part.has_rotation
            a = ang[sl]  # a view: written in place
            a[h] = np.linalg.norm(rotvec_from_matrix(T[h, :3, :3] @ np.swapaxes(part.rotation[h], 1, 2)),
                                  axis=1)
    return pos, ang


def _row_norms(r, data):
    """Per measurement, the squared norm of its weighted residuals and their count."""
    M = len(data)
    d2 = np.sum(r[:3 * M].reshape(M, 3) ** 2, axis=1)
    dof = np.full(M, 3)
    if data.n_rotation:
        rr = r[3 * M:].reshape(-1, 3)
        d2[data.has_rotation] += np.sum(rr ** 2, axis=1)
        dof[data.has_rotation] += 3
    return d2, dof


# -- identifiability ---------------------------------------------------------------------------
def preference_order(robot: Robot, names) -> list:
    """Order in which parameters are admitted into the identified set.

    Base, then tool, then joint parameters in chain order; last the ones that are only a
    fallback: Hayati's ``beta_i`` of links whose axes are not parallel, and ``d_i`` of links
    whose axes are (Hayati: ``beta_i`` replaces ``d_i`` there).
    """
    names = list(names)
    parallel = set(robot.parallel)
    head, tail = [], []
    for n in robot.param_names:
        if n not in names:
            continue
        if robot.convention is Convention.STANDARD and not n.startswith(("base.", "tool.")):
            key = n.rstrip("0123456789")
            i = int(n[len(key):])
            if (key == "beta" and i not in parallel) or (key == "d" and i in parallel):
                tail.append(n)
                continue
        head.append(n)
    base = [n for n in head if n.startswith("base.")]
    tool = [n for n in head if n.startswith("tool.")]
    rest = [n for n in head if not n.startswith(("base.", "tool."))]
    return base + tool + rest + tail


@dataclass(frozen=True)
class Identifiability:
    """Which parameters a pose set can identify.

    Attributes
    ----------
    identified : tuple of str, in preference order
    unidentifiable : dict name -> reason (for every candidate not identified)
    rank : int, numerical rank of the column-scaled Jacobian of the candidates
    condition_number : float, of the column-scaled Jacobian of the identified set
    singular_values : array, of the column-scaled Jacobian of the identified set
    weak_directions : list of dict (name -> component), the right singular vectors of the
        smallest singular values where the condition number is large
    """

    identified: tuple
    unidentifiable: dict
    rank: int
    condition_number: float
    singular_values: np.ndarray
    weak_directions: list = field(default_factory=list)


def identifiability(robot: Robot, data, free=None, *, J=None, tol=DEPENDENCY_TOL,
                    first=()) -> Identifiability:
    """The identifiable subset of ``free`` by ordered, column-scaled Gram-Schmidt.

    Columns are scaled to unit norm, then admitted in :func:`preference_order`; a column
    whose component outside the span of those already admitted is below ``tol`` is held, and
    the admitted parameters it is a combination of are named. Names in ``first`` come before
    the others and are judged by the structural tolerance ``DEPENDENCY_TOL``.
    """
    names = list(robot.param_names)
    free = list(names if free is None else free)
    if J is None:
        _, J = residuals(robot, data)
    first = [n for n in first if n in free]
    order = first + [n for n in preference_order(robot, free) if n not in first]
    firsts = set(first)
    cols = {n: J[:, names.index(n)] for n in order}
    norms = {n: np.linalg.norm(c) for n, c in cols.items()}
    scale = max(norms.values()) if norms else 1.0
    # the orthonormal basis so far, rows Q[:k], and the admitted unit columns in it:
    # column_i = Q[:k].T @ Rg[:k, i], Rg upper triangular (a QR factorisation, built as we go)
    Q = np.empty((len(order), J.shape[0]))
    Rg = np.zeros((len(order), len(order)))
    chosen, held = [], {}
    for n in order:
        if norms[n] <= 1e-12 * scale:
            held[n] = "no effect on the measurements"
            continue
        v = cols[n] / norms[n]
        w = v.copy()
        k = len(chosen)
        Qk = Q[:k]
        c = np.zeros(k)
        for _ in range(2):  # twice is enough (Kahan-Parlett), one projection on the basis each
            dc = Qk @ w
            w -= Qk.T @ dc
            c += dc
        res = np.linalg.norm(w)
        if res < (DEPENDENCY_TOL if n in firsts else tol):
            # v = sum_i coef_i column_i: the least-squares coefficients, from Rg coef = c
            coef = np.linalg.solve(Rg[:k, :k], c)
            big = np.argsort(-np.abs(coef))
            cmax = np.abs(coef).max()
            partners = [chosen[i] for i in big if abs(coef[i]) > 0.05 * cmax][:4]
            held[n] = "indistinguishable from " + ", ".join(partners)
            continue
        Q[k] = w / res
        Rg[:k, k] = c
        Rg[k, k] = res
        chosen.append(n)
    s, Vt, cond = np.zeros(0), np.zeros((0, 0)), np.inf
    while chosen:
        A = np.column_stack([cols[c] / norms[c] for c in chosen])
        _, s, Vt = np.linalg.svd(A, full_matrices=False)
        cond = float(s[0] / s[-1]) if s[-1] > 0 else np.inf
        if cond * DEPENDENCY_TOL <= 1.0:
            break
        # each column is DEPENDENCY_TOL away from the span of those before it, and yet the
        # set is: a combination of several is the dependency. Hold the last-admitted of them
        v = np.abs(Vt[-1])
        part = [i for i in range(len(chosen)) if v[i] > 0.1 * v.max()]
        drop = part[-1]
        # its partners: the others of the direction, by weight (the largest ones where it
        # stands nearly alone above a tenth of the largest component)
        ranked = sorted((i for i in range(len(chosen)) if i != drop), key=lambda i: -v[i])
        others = [i for i in ranked if i in part] or ranked
        held[chosen[drop]] = ("indistinguishable from " + ", ".join(chosen[i] for i in others[:4])
                              + f" together (condition number {cond:.2g})")
        del chosen[drop]
    weak = []
    if cond > ILL_CONDITIONED:
        for i in range(len(s) - 1, max(len(s) - 4, -1), -1):
            if s[0] / s[i] <= WEAK_DIRECTION:
                break
            v = Vt[i]
            top = np.argsort(-np.abs(v))[:4]
            weak.append({chosen[t]: float(v[t]) for t in top if abs(v[t]) > 0.1})
    return Identifiability(tuple(chosen), held, len(chosen), cond, s, weak)


# -- what the data can identify ----------------------------------------------------------------
_REFERENCE_CACHE: dict = {}


def excitation_report(robot, data, candidates, ident):
    """Why parameters that well-spread poses would identify are not identified by ``data``.

    Parameters
    ----------
    robot : Robot, the model the identifiability was computed at
    data : Measurements
    candidates : sequence of str, the parameters free to be identified
    ident : Identifiability of ``candidates`` from ``data``

    Returns
    -------
    warnings : list of str
    reasons : dict name -> reason, for each parameter lost to the data (not to the structure)

    Raises
    ------
    InputError when the distinct poses give no more equations than identified parameters
    (the fit would be exact and say nothing).
    """
    q = np.asarray(data.q)
    distinct = len(np.unique(np.round(q, 12), axis=0))
    rows_per_pose = 6 if data.n_rotation else 3
    if distinct * rows_per_pose <= ident.rank:
        raise InputError(f"{data.source}: {_plural(len(data), 'row')} with "
                         f"{_plural(distinct, 'distinct pose')} give {distinct * rows_per_pose} "
                         f"independent equations for {ident.rank} parameters: too few poses to "
                         "calibrate (the fit would be exact and say nothing)")

    def reference(qr):
        T = forward_kinematics(robot, qr)
        rot = T[:, :3, :3] if data.n_rotation else None
        ref = Measurements(qr, T[:, :3, 3], rot, None, float(np.median(data.sigma_p)),
                           float(np.median(data.sigma_r)), source="reference")
        return set(identifiability(robot, ref, candidates).identified)

    rng = np.random.default_rng(REFERENCE_SEED)
    qr = random_configurations(robot, REFERENCE_POSES, rng)
    # the same nominal model and candidates give the same reference (cross-validation folds,
    # repeated fits): computed once
    key = (tuple((e.name, e.motion, e.axis, e.joint) for e in robot.elements), robot.params.tobytes(),
           robot.limits.tobytes(), tuple(candidates),
           bool(data.n_rotation), float(np.median(data.sigma_p)), float(np.median(data.sigma_r)))
    structural = _REFERENCE_CACHE.get(key)
    if structural is None:
        structural = reference(qr)
        if len(_REFERENCE_CACHE) >= 32:
            _REFERENCE_CACHE.pop(next(iter(_REFERENCE_CACHE)))
        _REFERENCE_CACHE[key] = structural
    lost = [n for n in candidates if n in structural and n not in ident.identified]
    warns, reasons = [], {}
    if not lost:
        return warns, reasons
    span = np.ptp(q, axis=0)
    explained = set()
    for j in np.flatnonzero(span < CONSTANT_JOINT):
        qc = qr.copy()
        qc[:, j] = q[0, j]
        by_joint = [n for n in lost if n not in reference(qc)]
        name = robot.joint_names[j]
        if by_joint:
            why = f"joint {name} never moves in the data (every row at {q[0, j]:.6g})"
            for n in by_joint:
                reasons[n] = why
            explained.update(by_joint)
            warns.append(f"{data.source}: {why}: {', '.join(by_joint)} cannot be identified and are "
                         "held at their given values")
        else:
            warns.append(f"{data.source}: joint {name} never moves in the data (every row at {q[0, j]:.6g})")
    rest = [n for n in lost if n not in explained]
    if rest:
        why = (f"the {distinct} distinct poses do not vary enough"
               + (f" ({len(data)} rows)" if distinct != len(data) else ""))
        for n in rest:
            reasons[n] = why
        warns.append(f"{data.source}: {why}: {', '.join(rest)} cannot be identified from this data "
                     "(well-spread poses would identify them) and are held at their given values")
    return warns, reasons
