"""How far a calibration's figures can be trusted, in plain words (docs/uncertainty.md).

Built from plain results: a :class:`CalibrationResult`, optionally the fit data (for the
assumed noise) and a cross-validation (:func:`kinecal.calibration._evaluate.cross_validate`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

if TYPE_CHECKING:
    from ._identify import CalibrationResult

import numpy as np

from ._identify import MIN_EQUATIONS_PER_PARAMETER

SIGMA_CHECK = 2.0          # a-posteriori sigma above this: more noise than assumed, or model errors
BAD_FRACTION = 0.25        # flagged rows beyond this fraction: the fit's rows are not one population
CV_CHECK = 1.5             # cross-validated rms over the fit's beyond this: the fit follows its rows
CV_BAD = 3.0


def verdict(result: CalibrationResult, cv: dict | None = None) -> tuple:
    """One plain-language verdict on a calibration: ``"trust"``, ``"check"`` or
    ``"do not use"``, and why.

    Parameters
    ----------
    result : CalibrationResult
    cv : dict, optional, a :func:`cross_validate` of the same fit

    Returns
    -------
    (level, reasons) : str, list of str (what earned the level; for "trust", what was checked)
    """
    bad, check = [], []
    p = len(result.identified)
    n_eq = result.dof + p
    per = n_eq / p if p else np.inf
    if per < MIN_EQUATIONS_PER_PARAMETER:  # the figures stay honest (Student t), the model is weak
        check.append(f"few equations ({per:.2g} per parameter)")
    s = float(result.sigma)
    if s > SIGMA_CHECK:
        # the figures use the residuals' own scale, so a noise given too small does not make
        # them wrong; errors the model cannot represent do (they are not noise)
        check.append(f"the residuals are {s:.3g}x the assumed noise: more noise than assumed "
                     "(--sigma-mm), or errors the model cannot represent (then the predicted "
                     "uncertainty is optimistic)")
    n_out = len(result.outliers)
    n_rows = len(result.errors_after)
    if n_out > BAD_FRACTION * n_rows:
        bad.append(f"{n_out} of {n_rows} rows flagged as outliers")
    elif n_out and result.loss == "linear" and result.used_rows is None:
        check.append(f"{n_out} outliers pull the least-squares fit (--loss huber or --drop-outliers)")
    if result.held_joints:
        names = ", ".join(result.robot.joint_names[j] for j in sorted(result.held_joints))
        check.append(f"joint {names} never moved: its held parameters are unknown where it moves")
    if result.weak_directions:
        check.append(f"poorly conditioned (condition number {result.condition_number:.3g})")
    if cv is not None:
        good = np.ones(len(result.errors_after), bool)
        good[list(result.outliers)] = False  # as the cross-validated figure: rows not flagged
        fit_rms = float(np.sqrt(np.mean(np.asarray(result.errors_after)[good] ** 2)) * 1e3)
        ratio = cv["rms_mm"] / fit_rms if fit_rms > 0 else np.inf
        if ratio > CV_BAD:
            bad.append(f"the cross-validated error is {ratio:.3g}x the fit's (the fit follows its rows)")
        elif ratio > CV_CHECK:
            check.append(f"the cross-validated error is {ratio:.3g}x the fit's")
    if bad:
        return "do not use", bad + check
    if check:
        return "check", check
    ok = [f"residuals at {s:.3g}x the assumed noise", f"{per:.3g} equations per parameter",
          "no outliers" if not n_out else f"{n_out} outliers " + ("dropped" if result.used_rows is not None
                                                                   else "down-weighted")]
    if cv is not None:
        ok.append("cross-validation agrees with the fit")
    return "trust", ok


def verdict_line(result, cv=None) -> str:
    """``verdict: trust (residuals at 1.02x the assumed noise, ...)``"""
    return format_verdict(*verdict(result, cv))


def format_verdict(level: str, reasons: Sequence[str]) -> str:
    return f"verdict: {level} ({'; '.join(reasons)})"


def sigma_line(result, data=None) -> str:
    """The a-posteriori sigma in words, next to the noise the data were weighted with."""
    s = float(result.sigma)
    what = "robust scale" if result.loss != "linear" else "rms"
    assumed = ""
    if data is not None:
        sp = np.asarray(data.sigma_p, dtype=float)
        assumed = f" ({np.median(sp) * 1e3:.4g} mm per axis" + (", median" if np.ptp(sp) > 0 else "")
        if data.n_rotation:
            assumed += f"; {np.degrees(np.median(data.sigma_r)):.4g} deg"
        assumed += ")"
    return (f"a-posteriori sigma {s:.3g}: the {what} of the residuals is {s:.3g}x the assumed measurement "
            f"noise{assumed}; the standard errors, intervals and predicted uncertainty use the residuals' "
            f"own scale (sigma 1 means the assumed noise was right), on {result.dof} degrees of freedom")


def cv_text(cv, seed=None) -> str:
    """A :func:`cross_validate` in words: the rows not flagged (the accuracy figure), then,
    where rows were flagged, all rows."""
    head = f"{cv['k']}-fold cross-validation" + (f" (seed {seed})" if seed is not None else "")

    def stats(c):
        return f"mean {c['mean_mm']:.4f} mm, rms {c['rms_mm']:.4f} mm, max {c['max_mm']:.4f} mm"
    if not cv["flagged"]:
        return f"{head}: {stats(cv)}"
    return (f"{head}, the {cv['n']} rows not flagged as outliers: {stats(cv)}\n"
            f"{head}, all rows (the {cv['flagged']} flagged included): {stats(cv['all'])}")


def predicted_text(pw) -> str:
    """A :func:`predicted_workspace_error` in words, saying which joint ranges it covers (or
    why it is withheld)."""
    if pw.get("withheld"):
        return f"predicted uncertainty of the calibrated model: withheld ({pw['withheld']})"
    where = "within the limits"
    if pw.get("held_joints"):
        held = ", ".join(f"{n} at {v:.6g}" for n, v in pw["held_joints"].items())
        where += (f", {held} as in the data (it never moved: what its held parameters do elsewhere "
                  "is not covered)")
    seed = f", seed {pw['seed']}" if "seed" in pw else ""
    return (f"predicted uncertainty of the calibrated model over the workspace ({pw['n']} poses {where}"
            f"{seed}): rms {pw['rms_mm']:.4f} mm, 95% {pw['p95_mm']:.4f} mm, max {pw['max_mm']:.4f} mm")
