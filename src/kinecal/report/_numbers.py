"""The numbers the report shows and its pictures draw: errors per pose and axis, correlated pairs."""

from __future__ import annotations

import numpy as np

from ..calibration._evaluate import point_errors
from ..model._kinematics import forward_kinematics
from ..model._transforms import rotvec_from_matrix

HIGH_CORRELATION = 0.95   # listed in the identifiability section


def pose_errors(result, holdout=None) -> dict:
    """Position (m) and orientation (rad, NaN where not measured) errors per pose.

    Returns
    -------
    dict with ``fit_before``, ``fit_after`` (shape (M,)), ``held_before``, ``held_after``
    (shape (H,), empty without ``holdout``), and the same with ``_ang`` for orientation
    """
    out = {"fit_before": np.asarray(result.errors_before), "fit_after": np.asarray(result.errors_after),
           "fit_before_ang": np.asarray(result.angle_errors_before),
           "fit_after_ang": np.asarray(result.angle_errors_after)}
    if holdout is not None:
        out["held_before"], out["held_before_ang"] = point_errors(result.nominal, holdout)
        out["held_after"], out["held_after_ang"] = point_errors(result.robot, holdout)
    else:
        for k in ("held_before", "held_after", "held_before_ang", "held_after_ang"):
            out[k] = np.zeros(0)
    return out


def axis_residuals(robot, data) -> dict:
    """Residuals per axis, model minus measured, in the measurement frame.

    Returns
    -------
    dict with ``position`` : array, shape (M, 3), metres, and ``rotation`` : array, shape
    (M, 3), the rotation vector of ``R_model R_measured^T`` (rad), NaN where not measured
    """
    T = forward_kinematics(robot, data.q)
    rot = np.full((len(data), 3), np.nan)
    h = np.asarray(data.has_rotation, dtype=bool)
    if h.any():
        rot[h] = rotvec_from_matrix(T[h, :3, :3] @ np.swapaxes(data.rotation[h], 1, 2))
    return {"position": T[:, :3, 3] - data.position, "rotation": rot}


def error_stats(e) -> dict:
    """``n``, ``mean``, ``rms``, ``max`` of the finite values of ``e`` (NaN when there are none)."""
    e = np.asarray(e, dtype=float)
    e = e[np.isfinite(e)]
    if not len(e):
        return {"n": 0, "mean": np.nan, "rms": np.nan, "max": np.nan}
    return {"n": int(len(e)), "mean": float(e.mean()), "rms": float(np.sqrt(np.mean(e ** 2))),
            "max": float(e.max())}


def correlated_pairs(result, threshold=HIGH_CORRELATION):
    """Pairs of identified parameters whose estimates correlate at least ``threshold``.

    Returns
    -------
    list of (name, name, r), strongest first
    """
    corr = np.asarray(result.correlation, dtype=float)
    names = list(result.identified)
    if corr.shape != (len(names), len(names)) or len(names) < 2:
        return []
    i, j = np.triu_indices(len(names), 1)
    c = np.nan_to_num(corr[i, j])
    order = [k for k in np.argsort(-np.abs(c), kind="stable") if abs(c[k]) >= threshold]
    return [(names[i[k]], names[j[k]], float(c[k])) for k in order]
