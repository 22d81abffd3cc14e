"""Predicted position uncertainty of a calibrated model, from the covariance of its parameters
(docs/uncertainty.md)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..model._kinematics import identification_jacobian, random_configurations

if TYPE_CHECKING:  # annotations only: _identify imports this module
    from numpy.typing import ArrayLike

    from ._identify import CalibrationResult


def predicted_position_std(result: CalibrationResult, q: ArrayLike) -> np.ndarray:
    """Predicted position uncertainty of the calibrated model at ``q`` from the covariance.

    ``sqrt(trace(J_p C J_p^T))`` with ``J_p`` the position rows of the identification
    Jacobian over the identified parameters and ``C`` their covariance: the RMS length of
    the model's position error at each configuration.

    Parameters
    ----------
    result : CalibrationResult
    q : array-like, shape (M, n)

    Returns
    -------
    std : array, shape (M,), metres
    """
    names = list(result.robot.param_names)
    idx = [names.index(n) for n in result.identified]
    _, J = identification_jacobian(result.robot, q, orientation=False)
    Jp = J[:, :, idx]  # (M, 3, p)
    var = np.einsum("mip,pq,miq->m", Jp, result.covariance, Jp)
    return np.sqrt(np.clip(var, 0, None))


def workspace_limits(result):
    """The joint ranges the predicted uncertainty covers: the robot's limits, except that a
    joint which never moved in the fit data stays at its one value there.

    What the parameters held for such a joint do where it moves is not in the data, nor in
    the covariance: a figure over its whole range would leave that out (docs/uncertainty.md).

    Returns
    -------
    limits : array, shape (n_joints, 2)
    """
    lim = np.array(result.robot.limits, dtype=float)
    for j, v in result.held_joints.items():
        lim[j] = v
    return lim


def predicted_workspace_error(result: CalibrationResult, n: int = 2000, rng: np.random.Generator | int | None = None,
                              limits: ArrayLike | None = None) -> dict:
    """Predicted position uncertainty of a calibrated model over its workspace.

    Draws ``n`` configurations uniformly within ``limits`` (default :func:`workspace_limits`:
    the joint limits, a joint that never moved in the data at its value) and evaluates
    :func:`predicted_position_std` there.

    Returns
    -------
    dict with ``rms_mm`` (the RMS predicted position error), ``p50_mm``, ``p95_mm``,
    ``max_mm``, ``n``, ``limits`` (shape (n_joints, 2), the ranges drawn from) and
    ``held_joints`` (name -> value of each joint held at its one value in the data)
    """
    held = {}
    if limits is None:
        limits = workspace_limits(result)
        held = {result.robot.joint_names[j]: v for j, v in sorted(result.held_joints.items())}
    q = random_configurations(result.robot, n, rng, limits=limits)
    s = predicted_position_std(result, q) * 1e3
    return {"n": int(n), "rms_mm": float(np.sqrt(np.mean(s ** 2))), "p50_mm": float(np.median(s)),
            "p95_mm": float(np.percentile(s, 95)), "max_mm": float(s.max()),
            "limits": np.asarray(limits, dtype=float).tolist(), "held_joints": held}
