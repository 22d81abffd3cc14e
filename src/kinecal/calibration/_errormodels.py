"""Error models by name: which parameters are candidates for identification.

- ``full``: every parameter (base, tool, every joint parameter); the identifiability
  analysis then holds the ones the data cannot tell apart. For a URDF chain these are the
  six placement errors of every joint (its origin's ``x y z yaw pitch roll``), the two
  tilts of its axis (needed where the origin's pitch is +-90 degrees, redundant elsewhere)
  and its offset: the identifiability analysis keeps a minimal set.
- ``joint-offsets``: base, tool and one offset per joint (the joint-driven parameter).
- ``registration``: base and tool only (the nominal chain is trusted).

:func:`select_by_press` further prunes an identified set by the predicted leave-one-out
error of the training data alone (a model-selection step for small pose sets).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .._errors import InputError
from ..model._transforms import common_normal
from ._identifiability import residuals
from ._identify import CalibrationResult, calibrate
from ..model._model import dh_robot, element_matrix
from ..model._kinematics import forward_kinematics

if TYPE_CHECKING:
    from ..formats._data import Measurements
    from ..model._model import Robot

ERROR_MODELS = ("full", "joint-offsets", "registration")


def candidate_parameters(robot: Robot, model: str = "full") -> list[str]:
    """Candidate parameter names of ``robot`` under the error model ``model``."""
    names = list(robot.param_names)
    frames = [n for n in names if n.startswith(("base.", "tool."))]
    if model == "full":
        return names
    if model == "joint-offsets":
        offsets = [e.name for e in robot.elements if e.joint >= 0]
        return [n for n in names if n in frames or n in offsets]
    if model == "registration":
        return frames
    raise InputError(f"unknown error model {model!r} ({', '.join(ERROR_MODELS)})")


def press(J, r, n_rows):
    """Predicted residual sum of squares of a linear least-squares fit, leaving out one
    measurement (a block of rows) at a time.

    With the hat matrix ``H = J (J^T J)^+ J^T`` the leave-one-out residual of block ``i``
    is ``(I - H_ii)^-1 e_i`` (exact for a linear model, first order for a nonlinear one
    at its solution), ``e = r - H r`` the fit's residual.

    Parameters
    ----------
    J : array, shape (N, p), weighted residual Jacobian at the solution
    r : array, shape (N,), weighted residuals at the point the model is linearised about
    n_rows : sequence of int, rows per measurement, in order (sum N)

    Returns
    -------
    float, the sum over measurements of ``|e_loo_i|^2``
    """
    Q, R = np.linalg.qr(J)
    keep = np.abs(np.diag(R)) > 1e-12 * max(np.abs(np.diag(R)).max(), 1e-300)
    Q = Q[:, keep]
    e = r - Q @ (Q.T @ r)
    total = 0.0
    start = 0
    for k in n_rows:
        sl = slice(start, start + k)
        Hii = Q[sl] @ Q[sl].T
        try:
            total += float(np.sum(np.linalg.solve(np.eye(k) - Hii, e[sl]) ** 2))
        except np.linalg.LinAlgError:
            return np.inf
        start += k
    return total


def select_by_press(robot: Robot, data: Measurements, model: str = "full", *,
                    keep: Sequence[str] = ("base", "tool"), max_rounds: int | None = None,
                    **calibrate_kwargs: Any) -> tuple[CalibrationResult, list[tuple[str | None, float]]]:
    """Backward elimination of an error model's identified parameters by PRESS.

    Calibrates with the model's candidates, then repeatedly drops the joint parameter whose
    removal lowers the predicted leave-one-out error (:func:`press`, position and
    orientation rows weighted as in the fit) the most, refitting after each drop, until no
    removal lowers it. Only the training ``data`` are used. The ``keep`` groups (default the
    base and tool frames) are never dropped.

    Returns
    -------
    result : CalibrationResult of the final set
    history : list of (dropped name or None, PRESS), the first entry for the full set
    """
    protected = set(robot.select(keep)) if keep else set()
    free = candidate_parameters(robot, model)
    res = calibrate(robot, data, free=free, **calibrate_kwargs)
    rows = [3 + (3 if h else 0) for h in data.has_rotation]
    perm = _row_order(data)

    def score(result, names):
        r, J = residuals(result.robot, data)
        idx = [result.robot.param_names.index(n) for n in names]
        return press(J[perm][:, idx], r[perm], rows), r[perm], J[perm]

    current = list(res.identified)
    best, r, J = score(res, current)
    history: list[tuple[str | None, float]] = [(None, best)]
    rounds = 0
    while max_rounds is None or rounds < max_rounds:
        rounds += 1
        names = res.robot.param_names
        trial = []
        for n in current:
            if n in protected:
                continue
            # hold n at its nominal value, refit the others linearly
            k = names.index(n)
            shift = J[:, k] * (robot.params[k] - res.robot.params[k])
            rest = [names.index(m) for m in current if m != n]
            trial.append((press(J[:, rest], r + shift, rows), n))
        if not trial:
            break
        value, name = min(trial)
        if not value < best:
            break
        current.remove(name)
        res = calibrate(robot, data, free=current, **calibrate_kwargs)
        best, r, J = score(res, list(res.identified))
        current = list(res.identified)
        history.append((name, best))
    return res, history


def _row_order(data):
    """A permutation of the residual vector (position block, then orientation block) into
    per-measurement blocks (3 or 6 rows each, in measurement order)."""
    M = len(data)
    order: list[int] = []
    k = 0
    rot_index: dict[int, int] = {}
    for r in np.flatnonzero(data.has_rotation):
        rot_index[int(r)] = 3 * M + 3 * k
        k += 1
    for i in range(M):
        order += [3 * i, 3 * i + 1, 3 * i + 2]
        if i in rot_index:
            order += [rot_index[i], rot_index[i] + 1, rot_index[i] + 2]
    return np.array(order)


# -- the DH/Hayati re-parametrisation of a chain ------------------------------------------------
def joint_axes(robot, q=None):
    """Each joint's axis at the configuration ``q`` (default zero), in the measurement frame.

    Returns
    -------
    P : array, shape (n, 3), a point of each axis (the origin of the frame it acts in)
    Z : array, shape (n, 3), its unit direction, signed as the joint's motion
    """
    q = np.zeros(robot.n_joints) if q is None else np.asarray(q, dtype=float)
    P = np.zeros((robot.n_joints, 3))
    Z = np.zeros((robot.n_joints, 3))
    acc = np.eye(4)
    for e in robot.elements:
        if e.joint >= 0:
            P[e.joint] = acc[:3, 3]
            Z[e.joint] = acc[:3, :3] @ np.asarray(e.axis, dtype=float)
            acc = acc @ element_matrix(e, e.value + q[e.joint])
        else:
            acc = acc @ element_matrix(e, e.value)
    return P, Z


def dh_from_chain(robot: Robot, *, name: str | None = None) -> Robot:
    """The standard-DH robot (with Hayati's ``beta`` for parallel consecutive axes) that has
    the same forward kinematics as a chain robot (a URDF's, say), base and tool included.

    DH frame ``k`` (``k = 0 .. n-1``) has its ``z`` on joint ``k+1``'s axis at the zero
    configuration, signed as the joint's motion, its ``x`` on the common normal from axis
    ``k`` to axis ``k+1`` and its origin at that normal's foot (frame 0: the normal to axis
    2; parallel axes: the perpendicular from the previous origin, so ``d = 0``). The base is
    frame 0 in the measurement frame, the last DH frame is frame ``n-1`` (``A_n`` the last
    joint's motion alone) and the tool what is left. Every chain of revolute and prismatic
    joints has such a table; the result is checked against the chain's kinematics.

    Returns
    -------
    Robot, ``Convention.STANDARD``, the same joint names, types and limits
    """
    n = robot.n_joints
    P, Z = joint_axes(robot)
    T0 = forward_kinematics(robot, np.zeros(n))

    def frame(x, z, o):
        F = np.eye(4)
        F[:3, 0], F[:3, 1], F[:3, 2], F[:3, 3] = x, np.cross(z, x), z, o
        return F

    if n > 1:
        x, o, _ = common_normal(P[0], Z[0], P[1], Z[1], _perp(Z[0]))
    else:
        x, o = _perp(Z[0]), P[0]
    F = [frame(x, Z[0], o)]
    for k in range(1, n):
        x, _, o = common_normal(o, Z[k - 1], P[k], Z[k], x)
        F.append(frame(x, Z[k], o))
    F.append(F[-1])
    rows = []
    for k in range(n):
        A = np.linalg.inv(F[k]) @ F[k + 1]
        th = float(np.arctan2(A[1, 0], A[0, 0]))
        rows.append({"theta": th, "d": float(A[2, 3]),
                     "a": float(A[0, 3] * np.cos(th) + A[1, 3] * np.sin(th)),
                     "alpha": float(np.arctan2(A[2, 1], A[2, 2])), "beta": 0.0})
    out = dh_robot(rows, "standard", name=name or f"{robot.name}-dh", joint_types=robot.joint_types,
                   limits=robot.limits, base=F[0], tool=np.linalg.inv(F[-1]) @ T0,
                   joint_names=robot.joint_names, meta={**robot.meta, "reparametrised_from": robot.name})
    Q = np.random.default_rng(0).uniform(-1.0, 1.0, (8, n))  # a self-check at recorded draws
    err = float(np.abs(forward_kinematics(out, Q) - forward_kinematics(robot, Q)).max())
    if not err < 1e-9:
        raise InputError(f"robot {robot.name!r}: the DH table does not reproduce the chain "
                         f"(differs by {err:.3g}); keep the chain's own parameters")
    return out


def _perp(z):
    """A unit vector perpendicular to the unit vector ``z``."""
    e = np.eye(3)[int(np.argmin(np.abs(z)))]
    v = e - (e @ z) * z
    return v / np.linalg.norm(v)
