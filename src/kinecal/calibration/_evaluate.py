"""Accuracy of a model: errors against measurements, predicted uncertainty, validation."""

from __future__ import annotations

import numpy as np

from ._blocks import blocks_for
from ._identify import calibrate, row_errors
from ._markers import MarkerBlock, body_rotation_errors, marker_errors
from ..formats._validate import check_finite_errors
from .._progress import report
from .._errors import InputError


def evaluate(robot, data) -> dict:
    """Errors of a model against measurements (INTERFACE.md ``evaluate``).

    Returns
    -------
    dict with n, mean_mm, rms_mm, max_mm (and mean_deg, max_deg with orientation), and
    ``errors_m`` / ``errors_rad`` per row (arrays); the position figures are those of the
    measured point (marker 1, on the rows that saw it; ``errors_m`` NaN elsewhere). With
    markers 2..K, ``markers``: one dict per marker with ``marker`` (k), ``n``, ``mean_mm``,
    ``rms_mm``, ``max_mm`` and ``offset`` (where its place came from, ``"robot"`` or
    ``"closed form from these data"``), and where three markers or more not on one line were
    seen, the measured body's orientation error ``body_n``, ``body_mean_deg``,
    ``body_max_deg`` (:func:`~kinecal.calibration._markers.body_rotation_errors`)
    """
    pos, ang = point_errors(robot, data)
    seen = np.asarray(data.has_position)
    check_finite_errors(robot, data.subset(seen), pos[seen])  # never `mean inf`
    out = _error_stats(pos[seen])
    if np.any(np.isfinite(ang)):
        out["mean_deg"] = float(np.degrees(np.nanmean(ang)))
        out["max_deg"] = float(np.degrees(np.nanmax(ang)))
    others = marker_errors(robot, data)
    if others:
        out["markers"] = [{"marker": m["marker"], **_error_stats(m["errors_m"]), "offset": m["offset"]}
                          for m in others]
        body = body_rotation_errors(robot, data)
        body = body[np.isfinite(body)]
        if len(body):  # three markers or more, not on one line: the body's orientation
            out.update(body_n=int(len(body)), body_mean_deg=float(np.degrees(body.mean())),
                       body_max_deg=float(np.degrees(body.max())))
    out["errors_m"] = pos
    out["errors_rad"] = ang
    return out


def point_errors(robot, data) -> tuple:
    """Per row, the measured point's (marker 1's) distance error (m, NaN where the row did
    not see it) and the orientation's angle (rad, NaN where not measured): markers 2..K,
    whose places a model may not carry, are :func:`marker_errors`' business."""
    pos, ang = row_errors(robot, data, [b for b in blocks_for(data) if not isinstance(b, MarkerBlock)])
    return np.where(data.has_position, pos, np.nan), ang


def split_holdout(n, fraction, rng=None):
    """Indices ``(fit, held_out)`` with ``round(fraction * n)`` rows held out, at random."""
    rng = np.random.default_rng(rng)
    k = int(round(fraction * n))
    perm = rng.permutation(n)
    return np.sort(perm[k:]), np.sort(perm[:k])


def cross_validate(robot, data, k=5, rng=None, flagged=(), **kwargs) -> dict:
    """K-fold cross-validation of the held-out position error.

    Parameters
    ----------
    flagged : sequence of int, rows (0-based) a calibration of all of ``data`` flagged as
        outliers: still held out in their folds, but not part of the accuracy figure

    Returns
    -------
    dict with ``folds`` (list of dicts with mean_mm, rms_mm, max_mm, n, each over the fold's
    rows that are not flagged), the pooled ``mean_mm``, ``rms_mm``, ``max_mm``, ``n`` over
    every held-out row that is not flagged (the accuracy figure), ``all`` (the same over
    every row, flagged ones included) and ``flagged`` (how many)
    """
    rng = np.random.default_rng(rng)
    n = len(data)
    if not 2 <= k <= n:
        raise InputError(f"--cv {k}: needs 2 <= K <= the number of rows ({n})")
    good = np.ones(n, bool)
    good[np.asarray(flagged, dtype=int)] = False
    folds = np.array_split(rng.permutation(n), k)
    seen = np.asarray(data.has_position)  # the rows whose marker 1 gives the accuracy figure
    errs = np.empty(n)
    out = []
    for i, f in enumerate(folds):
        report(i / k, f"fold {i + 1} of {k}")
        f = np.sort(f)
        train = np.setdiff1d(np.arange(n), f)
        res = calibrate(robot, data.subset(train), **kwargs)
        errs[f], _ = point_errors(res.robot, data.subset(f))
        out.append(_error_stats(errs[f[good[f] & seen[f]]]))
    return {"k": k, "folds": out, **_error_stats(errs[good & seen]), "all": _error_stats(errs[seen]),
            "flagged": int(n - good.sum())}


def _error_stats(e) -> dict:
    """``n``, ``mean_mm``, ``rms_mm``, ``max_mm`` of position errors ``e`` (m; NaN when empty)."""
    if not len(e):
        return {"n": 0, "mean_mm": float("nan"), "rms_mm": float("nan"), "max_mm": float("nan")}
    return {"n": int(len(e)), "mean_mm": float(e.mean() * 1e3), "rms_mm": float(np.sqrt(np.mean(e ** 2)) * 1e3),
            "max_mm": float(e.max() * 1e3)}
