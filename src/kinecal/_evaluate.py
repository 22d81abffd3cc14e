"""Accuracy of a model: errors against measurements, predicted uncertainty, validation."""

from __future__ import annotations

import numpy as np

from ._identify import calibrate, row_errors
from ._kinematics import identification_jacobian
from ._validate import check_finite_errors
from ._progress import report


def evaluate(robot, data) -> dict:
    """Errors of a model against measurements (INTERFACE.md ``evaluate``).

    Returns
    -------
    dict with n, mean_mm, rms_mm, max_mm (and mean_deg, max_deg with orientation), and
    ``errors_m`` / ``errors_rad`` per row (arrays)
    """
    pos, ang = row_errors(robot, data)
    check_finite_errors(robot, data, pos)  # never `mean inf`
    out = {"n": int(len(pos)), "mean_mm": float(pos.mean() * 1e3),
           "rms_mm": float(np.sqrt(np.mean(pos ** 2)) * 1e3), "max_mm": float(pos.max() * 1e3)}
    if np.any(np.isfinite(ang)):
        out["mean_deg"] = float(np.degrees(np.nanmean(ang)))
        out["max_deg"] = float(np.degrees(np.nanmax(ang)))
    out["errors_m"] = pos
    out["errors_rad"] = ang
    return out


def predicted_position_std(result, q):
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


def split_holdout(n, fraction, rng=None):
    """Indices ``(fit, held_out)`` with ``round(fraction * n)`` rows held out, at random."""
    rng = np.random.default_rng(rng)
    k = int(round(fraction * n))
    perm = rng.permutation(n)
    return np.sort(perm[k:]), np.sort(perm[:k])


def cross_validate(robot, data, k=5, rng=None, **kwargs) -> dict:
    """K-fold cross-validation of the held-out position error.

    Returns
    -------
    dict with ``folds`` (list of dicts with mean_mm, rms_mm, max_mm, n), and the pooled
    ``mean_mm``, ``rms_mm``, ``max_mm`` over every held-out row
    """
    rng = np.random.default_rng(rng)
    n = len(data)
    if not 2 <= k <= n:
        from ._errors import InputError
        raise InputError(f"--cv {k}: needs 2 <= K <= the number of rows ({n})")
    folds = np.array_split(rng.permutation(n), k)
    errs, out = [], []
    for i, f in enumerate(folds):
        report(i / k, f"fold {i + 1} of {k}")
        train = np.setdiff1d(np.arange(n), f)
        res = calibrate(robot, data.subset(train), **kwargs)
        e, _ = row_errors(res.robot, data.subset(np.sort(f)))
        errs.append(e)
        out.append({"n": int(len(f)), "mean_mm": float(e.mean() * 1e3),
                    "rms_mm": float(np.sqrt(np.mean(e ** 2)) * 1e3), "max_mm": float(e.max() * 1e3)})
    e = np.concatenate(errs)
    return {"k": k, "folds": out, "mean_mm": float(e.mean() * 1e3),
            "rms_mm": float(np.sqrt(np.mean(e ** 2)) * 1e3), "max_mm": float(e.max() * 1e3)}


def predicted_workspace_error(result, n=2000, rng=None, limits=None) -> dict:
    """Predicted position uncertainty of a calibrated model over its workspace.

    Draws ``n`` configurations uniformly within the joint limits (seeded) and evaluates
    :func:`predicted_position_std` there.

    Returns
    -------
    dict with ``rms_mm`` (the RMS predicted position error), ``p50_mm``, ``p95_mm``,
    ``max_mm`` and ``n``
    """
    from ._simulate import random_configurations
    q = random_configurations(result.robot, n, rng, limits=limits)
    s = predicted_position_std(result, q) * 1e3
    return {"n": int(n), "rms_mm": float(np.sqrt(np.mean(s ** 2))), "p50_mm": float(np.median(s)),
            "p95_mm": float(np.percentile(s, 95)), "max_mm": float(s.max())}
