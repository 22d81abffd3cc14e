"""Identification: residuals, identifiability, Levenberg-Marquardt and Gauss-Newton.

Weighted residuals, one block per measurement type (docs/conventions.md)::

    r_p = (p_model(q) - p_measured) / sigma_p                 shape (M, 3)
    r_R = log(R_model(q) R_measured^T) / sigma_r               shape (K, 3), K full-pose rows

and the Jacobian of ``r`` by the parameters ``x``: the identification Jacobian's position
rows, and ``J_l^{-1}(r_R)`` times its orientation rows (exact, not only at r = 0).
"""

from __future__ import annotations

import time
import warnings as _warnings
from dataclasses import dataclass, field, replace

import numpy as np

from ._blockwise import compact_problem, data_blocks
from ._chi2 import chi2_isf
from .._errors import ComputationError, InputError
from ..model._kinematics import forward_kinematics, rebind
from ._lm import levenberg_marquardt
from ._prediction import predicted_workspace_error
from ..model._model import FRAME_PARAMS, Robot
from ..model._transforms import kabsch, rpy_from_matrix
from ..formats._validate import CONSTANT_JOINT, check_finite_errors, check_fit, check_improvement
from ._identifiability import (DEPENDENCY_TOL, ILL_CONDITIONED, WEAK_DIRECTION, Identifiability,  # noqa: F401 (re-exported)
                               preference_order, _column_factor,
                               _gram, _row_norms, _triangular_factor, excitation_report,
                               identifiability, residual_vector, residuals, row_errors)

METHODS = ("lm", "gauss-newton")
LOSSES = ("linear", "huber", "soft_l1")
OUTLIER_SCALE_FLOOR = 1e-3  # weighted residuals below this many assumed sigmas are never outliers
SECOND_LOOK_TOL = 1.0 / WEAK_DIRECTION  # component a held column needs at the fitted model
ROBUST_TUNING = {"huber": 1.345, "soft_l1": 1.0}  # f_scale over the residuals' robust scale
ROBUST_ITERATIONS = 10   # robust fits at most, each at the scale of the one before's residuals
MIN_EQUATIONS_PER_PARAMETER = 3  # fewer earns a warning (the scale rests on few dof)
ROBUST_SCALE_TOL = 1e-2  # ... until the scale changes by less than this fraction


# -- the result --------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class CalibrationResult:
    """A calibration, with the fields of ``scipy.optimize.OptimizeResult`` that apply.

    Attributes
    ----------
    x : array, shape (p,), the identified parameters' values (SI)
    cost : float, half the sum of squared weighted residuals at the solution
    status, message, success, nfev, njev : as scipy's
    robot, nominal : Robot, the calibrated and the starting model
    identified : tuple of str (p names), fixed : tuple of str (held, given or not identifiable)
    unidentifiable : dict name -> why it was held
    corrections : dict name -> identified minus starting value (SI), every parameter
    std_errors : dict name -> standard error (SI) of each identified parameter
    covariance, correlation : arrays, shape (p, p), over ``identified``
    rank, condition_number, singular_values : of the column-scaled Jacobian
    sigma : float, the a-posteriori scale of the weighted residuals (the robust scale with a
        robust loss): 1 where the assumed measurement sigmas are right
    dof : int, residual degrees of freedom of the fit
    held_joints : dict joint index -> value, joints that never moved in the data
    errors_before, errors_after : arrays, shape (M,), position error per row (m)
    outliers : tuple of int, 0-based row indices flagged as outliers
    warnings : tuple of str
    """

    x: np.ndarray
    cost: float
    status: int
    message: str
    success: bool
    nfev: int
    njev: int
    robot: Robot
    nominal: Robot
    identified: tuple
    fixed: tuple
    unidentifiable: dict
    corrections: dict
    std_errors: dict
    covariance: np.ndarray
    correlation: np.ndarray
    rank: int
    condition_number: float
    singular_values: np.ndarray
    sigma: float
    errors_before: np.ndarray
    errors_after: np.ndarray
    angle_errors_before: np.ndarray
    angle_errors_after: np.ndarray
    outliers: tuple
    method: str
    loss: str
    warnings: tuple = ()
    weak_directions: list = field(default_factory=list)
    registration: str = ""
    notes: tuple = ()  # how the fit was reached, worth knowing but not a warning
    _predicted: dict = field(default_factory=dict, repr=False)  # predicted_workspace's results
    elapsed_s: float = 0.0
    used_rows: np.ndarray = None
    dof: int = 0  # residual degrees of freedom: equations minus identified parameters
    held_joints: dict = field(default_factory=dict)  # joint index -> the one value it had in the data

    def intervals(self, level=0.95) -> dict:
        """Half-widths of the ``level`` confidence intervals of the identified parameters
        (SI): ``t_{dof}`` quantile times the standard error. With the scale estimated from
        ``dof`` residual degrees of freedom, Student's t, not the normal, is the right law."""
        return {n: student_t(level, self.dof) * se for n, se in self.std_errors.items()}

    @property
    def rms_mm(self):
        e = self.errors_after[self.used_rows] if self.used_rows is not None else self.errors_after
        return float(np.sqrt(np.mean(e ** 2)) * 1e3)

    def __repr__(self) -> str:
        """A few lines: what was identified, the errors, the warnings; the full data are the
        attributes (``covariance``, ``std_errors``, ``errors_after`` ...) and ``summary()``."""
        used = self.used_rows if self.used_rows is not None else slice(None)
        e = self.errors_after[used] * 1e3

        def names(seq, k=8):
            seq = list(seq)
            return ", ".join(seq[:k]) + (f", ... ({len(seq) - k} more)" if len(seq) > k else "")
        lines = [f"CalibrationResult(success={bool(self.success)}, method={self.method!r}, loss={self.loss!r}, "
                 f"rows={len(e)}, rank={self.rank}, condition_number={self.condition_number:.3g})",
                 f"  identified {len(self.identified)}: {names(self.identified)}",
                 f"  held {len(self.fixed)}: {names(self.fixed)}",
                 f"  position error after: rms {np.sqrt(np.mean(e ** 2)):.4f} mm, mean {e.mean():.4f} mm, "
                 f"max {e.max():.4f} mm; outliers {len(self.outliers)}"]
        lines += [f"  warning: {w if len(w) <= 160 else w[:157] + '...'}" for w in self.warnings[:3]]
        if len(self.warnings) > 3:
            lines.append(f"  ... {len(self.warnings) - 3} more warnings (.warnings)")
        lines.append("  (full data: .robot, .std_errors, .covariance, .correlation, .errors_after, ...; .summary())")
        return "\n".join(lines)

    def predicted_workspace(self, n=1000, seed=0) -> dict:
        """Predicted position uncertainty of the calibrated model over its workspace: the
        covariance carried to ``n`` configurations drawn within the joint limits (``seed``),
        in the measurement noise that the residuals show (see docs/conventions.md)."""
        key = (n, seed)
        if key not in self._predicted:  # the summary and the report ask for the same numbers
                self._predicted[key] = {**predicted_workspace_error(self, n=n, rng=seed), "seed": seed}
        return dict(self._predicted[key])

    def summary(self) -> dict:
        """Plain numbers (JSON-ready) of the fit."""
        used = self.used_rows if self.used_rows is not None else np.arange(len(self.errors_after))
        ea, eb = self.errors_after[used], self.errors_before[used]
        ci = self.intervals(0.95)
        out = {
            "success": bool(self.success), "status": int(self.status), "message": self.message,
            "method": self.method, "loss": self.loss, "nfev": int(self.nfev),
            "n": int(len(self.errors_after)), "n_used": int(len(used)),
            "rank": int(self.rank), "condition_number": float(self.condition_number),
            "identified": list(self.identified), "fixed": list(self.fixed),
            "unidentifiable": dict(self.unidentifiable),
            "rms_mm": float(np.sqrt(np.mean(ea ** 2)) * 1e3), "mean_mm": float(ea.mean() * 1e3),
            "max_mm": float(ea.max() * 1e3),
            "before_rms_mm": float(np.sqrt(np.mean(eb ** 2)) * 1e3),
            "before_mean_mm": float(eb.mean() * 1e3), "before_max_mm": float(eb.max() * 1e3),
            "sigma": float(self.sigma), "dof": int(self.dof), "outliers": [int(i) for i in self.outliers],
            "warnings": list(self.warnings), "registration": self.registration, "notes": list(self.notes),
            "elapsed_s": float(self.elapsed_s),
            "predicted": self.predicted_workspace(),
            "parameters": {n: {"value": float(self.robot.param(n)),
                               "correction": float(self.corrections[n]),
                               **({"std_error": float(self.std_errors[n]), "ci95": float(ci[n])}
                                  if n in self.std_errors else {})}
                           for n in self.identified},
        }
        aa = self.angle_errors_after[used]
        if np.any(np.isfinite(aa)):
            out["mean_deg"] = float(np.degrees(np.nanmean(aa)))
            out["max_deg"] = float(np.degrees(np.nanmax(aa)))
        return out


def student_t(level, dof) -> float:
    """The two-sided ``level`` quantile of Student's t with ``dof`` degrees of freedom
    (the normal's where ``dof`` is 0, unknown)."""
    from scipy.special import ndtri, stdtrit  # not scipy.stats: its import alone is slow
    p = 0.5 + 0.5 * level
    return float(stdtrit(dof, p) if dof > 0 else ndtri(p))


def equations_warning(n_eq, p, per_pose):
    """A warning when ``n_eq`` equations carry ``p`` parameters with fewer than
    ``MIN_EQUATIONS_PER_PARAMETER`` each, with the pose count that would suffice; else None."""
    if n_eq >= MIN_EQUATIONS_PER_PARAMETER * p:
        return None
    need = int(np.ceil(MIN_EQUATIONS_PER_PARAMETER * p / per_pose))
    dof = n_eq - p
    return (f"few equations: {n_eq} for {p} parameters ({n_eq / p:.2g} per parameter, {dof} residual "
            f"degrees of freedom): the fit may follow the noise, and the noise scale rests on few "
            f"residuals (the 95% intervals use Student t: {student_t(0.95, dof) / student_t(0.95, 0):.3g}x "
            f"the normal ones); {need} poses would give {MIN_EQUATIONS_PER_PARAMETER} per parameter")


# -- registration ------------------------------------------------------------------------------
def register_frames(robot: Robot, data, *, estimate_tool=True, iterations=20):
    """Closed-form start for the base (and tool point): Kabsch against the model's points,
    alternated with the linear least squares for the tool point.

    Returns
    -------
    Robot with the base (and tool translation) set
    """

    def frame_values(T):  # as Robot.with_frame writes a frame: x y z yaw pitch roll
        rpy = rpy_from_matrix(T[:3, :3])
        return np.array([T[0, 3], T[1, 3], T[2, 3], rpy[2], rpy[1], rpy[0]])

    # the flange poses do not depend on the base and tool being registered: computed once,
    # and the frames iterate as numbers; one robot is made at the end
    flange = forward_kinematics(robot.with_frame("base", np.eye(4)).with_frame("tool", np.eye(4)), data.q)
    names = [f"{f}.{k}" for f in ("base", "tool") for k in FRAME_PARAMS]
    v = np.array([robot.param(n) for n in names])
    Rf, pf = flange[:, :3, :3], flange[:, :3, 3]
    for _ in range(iterations):
        pts = Rf @ v[6:9] + pf  # only the tool point moves: its angles keep their rpy form
        B = _kabsch(pts, data.position)
        v_new = v.copy()
        v_new[:6] = frame_values(B)
        if estimate_tool:
            # p_meas = R_B (R_F t + p_F) + p_B  ->  (R_B R_F) t = p_meas - p_B - R_B p_F
            A = (B[:3, :3] @ Rf).reshape(-1, 3)
            b = (data.position - B[:3, 3] - pf @ B[:3, :3].T).ravel()
            v_new[6:9] = np.linalg.lstsq(A, b, rcond=None)[0]
        done = bool(np.all(np.abs(v_new - v) <= 1e-12 + 1e-5 * np.abs(v)))  # np.allclose's test
        v = v_new
        if done:
            break
    return robot.with_params(v, names)


def _kabsch(src, dst):
    return kabsch(src, dst)


# -- calibration -------------------------------------------------------------------------------
def _check_data(robot, data):
    if data.q.shape[1] != robot.n_joints:
        raise InputError(f"{data.source}: {data.q.shape[1]} joint columns, robot {robot.name!r} has {robot.n_joints}")


def robust_sigma(r, data):
    """MAD-based scale of the weighted residuals (1 where the assumed sigmas are right)."""
    s = 1.4826 * np.median(np.abs(r - np.median(r)))
    return float(s) if s > 0 else float(np.sqrt(np.mean(r ** 2)) or 1.0)


def influence(r, loss, f_scale):
    """The influence ``psi(r)`` of a robust loss and its derivative ``psi'(r)``, per residual.

    scipy's losses ``rho(z)``, ``z = (r / c)^2``, ``c = f_scale``: the cost is
    ``c^2 rho(z) / 2``, so ``psi = rho'(z) r`` and ``psi' = rho'(z) + 2 z rho''(z)``.
    Huber: ``psi = r`` inside ``c``, ``c sign(r)`` outside (``psi'`` 1 and 0); soft-L1:
    ``psi = r / sqrt(1 + z)``, ``psi' = (1 + z)^-3/2``. The linear loss: ``psi = r``, 1.

    Returns
    -------
    psi, dpsi : arrays, the shape of ``r``
    """
    r = np.asarray(r, dtype=float)
    z = (r / f_scale) ** 2
    if loss == "huber":
        inside = z <= 1.0
        return np.where(inside, r, f_scale * np.sign(r)), inside.astype(float)
    if loss == "soft_l1":
        return r / np.sqrt(1.0 + z), (1.0 + z) ** -1.5
    return r.copy(), np.ones_like(r)


def flag_outliers(r, data, sigma, p_quantile=0.9999):
    """Rows whose weighted residual norm exceeds the chi-square quantile at scale sigma."""
    d2, dof = _row_norms(r, data)
    lim = chi2_isf(1.0 - p_quantile, dof)  # chi2.ppf(p, k), without importing scipy (_chi2)
    if not sigma > 0:  # an exact fit: no row stands out
        return np.array([], dtype=int)
    # residuals far below the assumed measurement sigmas (rounding, in a noise-free
    # simulation) are not a scale to judge rows by
    sigma = max(sigma, OUTLIER_SCALE_FLOOR)
    return np.flatnonzero(d2 / sigma ** 2 > lim)


def calibrate(robot: Robot, data, *, fix=(), free=None, method="lm", loss="linear",
              prior_sigma_length=None, prior_sigma_angle=None, register=True,
              drop_outliers=False, max_iterations=200, outlier_quantile=0.9999) -> CalibrationResult:
    """Identify a robot's parameters from measurements.

    Parameters
    ----------
    robot : Robot, the nominal model and starting point
    data : Measurements
    fix : sequence of str, parameter names, groups (``base``, ``tool``, ``joints``,
        ``offsets``, ``jointN``) or globs held at their given values
    free : sequence of str, optional; when given, only these are candidates
    method : ``"lm"`` (Levenberg-Marquardt, default) or ``"gauss-newton"`` (the seed's
        iterated ``Delta = J^+ dT``)
    loss : ``"linear"``, ``"huber"`` or ``"soft_l1"``; robust losses use a scale from the
        median absolute deviation of a first linear fit
    prior_sigma_length, prior_sigma_angle : float, optional (m, rad): a Gaussian prior
        centred on the starting values of the joint parameters (regularisation)
    register : bool, start the base (and tool point) from a closed-form registration when
        that lowers the cost
    drop_outliers : bool, refit once without the rows flagged as outliers
    """
    t0 = time.perf_counter()
    if method not in METHODS:
        raise InputError(f"unknown method {method!r} ({', '.join(METHODS)})")
    if loss not in LOSSES:
        raise InputError(f"unknown loss {loss!r} ({', '.join(LOSSES)})")
    if method == "gauss-newton" and loss != "linear":
        raise InputError("the gauss-newton method takes only the linear loss")
    _check_data(robot, data)
    eb, ab = row_errors(robot, data)  # the nominal model's: finite, or there is nothing to fit
    check_finite_errors(robot, data, eb)
    names = list(robot.param_names)
    held_given = set(robot.select(fix)) if fix else set()
    candidates = [n for n in (robot.select(free) if free is not None else names) if n not in held_given]
    if not data.n_rotation:
        pass  # orientation-only parameters are found to have no effect by identifiability
    nominal = robot
    start = robot
    registration = ""
    base_free = all(f"base.{k}" in candidates for k in ("x", "y", "z", "yaw", "pitch", "roll"))
    if register and base_free and len(data) >= 3:
        tool_free = all(f"tool.{k}" in candidates for k in ("x", "y", "z"))
        try:
            reg = register_frames(robot, data, estimate_tool=tool_free)
            c0 = np.sum(residual_vector(robot, data) ** 2)
            c1 = np.sum(residual_vector(reg, data) ** 2)
            if c1 < c0:
                start = reg
                registration = "base" + (" and tool point" if tool_free else "") + " from closed-form registration"
        except np.linalg.LinAlgError:
            pass
    rows = np.arange(len(data))
    result = _solve(nominal, start, data, candidates, held_given, method, loss,
                    prior_sigma_length, prior_sigma_angle, max_iterations, outlier_quantile)
    if any(n.startswith("tool.") for n in candidates):
        # The nominal tool point may sit on the last joint's axis (the flange centre, an
        # unknown reflector given as zero) while the real point is off it: then the last
        # links' parameters the nominal structure held are separable after all. Admit those
        # that are clearly separable at the fitted model (a component of at least
        # 1/WEAK_DIRECTION outside the span of the rest: not a direction that would be named
        # weak; a point a millimetre off the axis, where a joint error moved the fitted one,
        # makes a5 and theta5 only barely separable and their fit worse), and refit from there.
        fitted = result.robot
        look = identifiability(fitted, data, candidates, tol=SECOND_LOOK_TOL,
                               J=_column_factor(fitted, data),
                               first=result.identified)
        if set(look.identified) > set(result.identified):
            added = [n for n in look.identified if n not in result.identified]
            try:
                again = _solve(nominal, fitted, data, candidates, held_given, method, loss,
                               prior_sigma_length, prior_sigma_angle, max_iterations, outlier_quantile,
                               structure=fitted, admit_tol=SECOND_LOOK_TOL,
                               first=result.identified, ident=look)
                added = [n for n in again.identified if n not in result.identified]
            except ComputationError:  # the first fit stands
                again = None
            if again is not None and _significant(result, again, data):
                result = replace(
                    again,
                    warnings=[w for w in result.warnings if not w.startswith("poorly")] + [
                        w for w in again.warnings if w not in result.warnings],
                    unidentifiable={n: result.unidentifiable.get(n, why)
                                    for n, why in again.unidentifiable.items()},
                    notes=("the measured point lies off the last joint axis: identified also "
                           + ", ".join(added),),
                    structure=fitted, first=result.identified)
            else:
                result = replace(result, notes=result.notes + (
                    "the measured point lies off the last joint axis, but " + ", ".join(added)
                    + " would not lower the residuals significantly (F-test, 1%): held",))
    if drop_outliers:
        # refit without the flagged rows, with the plain least squares that is efficient on
        # the Gaussian rest, until no further row is flagged (three rounds at most)
        dropped = np.array([], dtype=int)
        for _ in range(3):
            new = np.setdiff1d((rows if result.used_rows is None else result.used_rows)[result.outliers], dropped)
            if not len(new):
                break
            dropped = np.union1d(dropped, new)
            keep = np.setdiff1d(rows, dropped)
            structure, notes, first = result.structure, result.notes, result.first
            result = _solve(nominal, start, data.subset(keep), candidates, held_given,
                            "lm" if method == "lm" else method, "linear", prior_sigma_length,
                            prior_sigma_angle, max_iterations, outlier_quantile,
                            structure=structure, admit_tol=SECOND_LOOK_TOL, first=first)
            result = replace(result, structure=structure, notes=notes, first=first, used_rows=keep)
        if len(dropped):
            result = replace(result, outliers=dropped)
    calibrated = result.robot
    ea, aa = row_errors(calibrated, data)
    check_improvement(data, eb, ea, ab, aa, result.used_rows, method)  # worse is no calibration
    x_all = calibrated.params
    corrections = dict(zip(names, x_all - nominal.params))
    fixed = tuple(n for n in names if n not in result.identified)
    unid = dict(result.unidentifiable)
    for n in names:
        if n not in result.identified and n not in unid:
            unid.setdefault(n, "held by the user" if n in held_given else "not a candidate")
    warns = list(result.warnings)
    if len(result.outliers):
        warns.append(f"{len(result.outliers)} rows look like outliers (0-based: "
                     f"{', '.join(map(str, result.outliers[:10]))}{'...' if len(result.outliers) > 10 else ''})"
                     + ("" if drop_outliers or loss != "linear" else "; consider --loss huber or --drop-outliers"))
    return CalibrationResult(
        x=result.x, cost=result.cost, status=result.status, message=result.message,
        success=result.success, nfev=result.nfev, njev=result.njev, robot=calibrated,
        nominal=nominal, identified=tuple(result.identified), fixed=fixed, unidentifiable=unid,
        corrections=corrections, std_errors=result.std_errors, covariance=result.covariance,
        correlation=result.correlation, rank=result.rank, condition_number=result.cond,
        singular_values=result.singular_values, sigma=result.sigma, errors_before=eb,
        errors_after=ea, angle_errors_before=ab, angle_errors_after=aa,
        outliers=tuple(int(i) for i in result.outliers), method=method, loss=loss,
        warnings=tuple(warns), weak_directions=result.weak, registration=registration,
        notes=tuple(result.notes),
        elapsed_s=time.perf_counter() - t0, used_rows=result.used_rows, dof=result.dof,
        held_joints={int(j): float(data.q[0, j]) for j in np.flatnonzero(np.ptp(data.q, axis=0) < CONSTANT_JOINT)})


def _gauss_newton(fun, jac, x, max_iter, tol=1e-13):
    """The seed's iteration ``x <- x - J^+ r`` until the step falls below ``tol (1 + |x|)``.

    Returns
    -------
    x, iterations, converged
    """
    for it in range(1, max_iter + 1):
        dx = -np.linalg.pinv(jac(x)) @ fun(x)
        x = x + dx
        if np.linalg.norm(dx) <= tol * (1.0 + np.linalg.norm(x)):
            return x, it, True
    return x, max_iter, False


def _significant(small, big, data, level=0.01):
    """Nested-model F-test: does the larger identified set lower the residuals significantly?"""
    from scipy.stats import f as f_dist
    m = 3 * len(data) + 3 * data.n_rotation
    p1, p2 = len(small.identified), len(big.identified)
    rss1, rss2 = 2.0 * small.cost, 2.0 * big.cost
    if p2 <= p1 or m <= p2:
        return False
    if rss2 <= 0.0:
        return rss1 > 0.0
    F = ((rss1 - rss2) / (p2 - p1)) / (rss2 / (m - p2))
    return bool(F > f_dist.ppf(1.0 - level, p2 - p1, m - p2))


def _prior_rows(robot, idx, x0, s_len, s_ang):
    if s_len is None and s_ang is None:
        return None
    names = robot.param_names
    is_ang = robot.is_angle
    w = np.zeros(len(idx))
    for k, i in enumerate(idx):
        if names[i].startswith(("base.", "tool.")):
            continue
        s = s_ang if is_ang[i] else s_len
        if s is not None:
            if not s > 0:
                raise InputError("prior sigmas must be positive")
            w[k] = 1.0 / s
    return w


def _column_equivalent(J):
    """A square matrix with the same column inner products as ``J`` (shape (N, p)): its
    QR factor ``R`` (``J = Q R``, ``Q^T Q = I``) where ``N > 4 p``, else ``J``.

    Column norms, projections, least-squares coefficients and singular values, all that
    :func:`identifiability` reads, are the same for ``R`` as for ``J``; the ordered
    Gram-Schmidt then works on ``p`` rows instead of ``N`` (3 per measurement).
    """
    if J.shape[0] <= 4 * J.shape[1]:  # few rows: the factorisation would not pay
        return J
    return np.linalg.qr(J, mode="r")


@dataclass(frozen=True, eq=False)
class _Fit:
    """One least-squares identification (:func:`_solve`), before :func:`calibrate` makes a
    :class:`CalibrationResult` of it; a refit (second look, outliers dropped) is a new one."""

    x: np.ndarray                   # the identified parameters' values (SI)
    cost: float                     # half the sum of squared weighted residuals
    status: int
    message: str
    success: bool
    nfev: int
    njev: int
    robot: Robot                    # the calibrated model
    identified: tuple
    unidentifiable: dict            # name -> why it is held
    std_errors: dict                # name -> standard error
    covariance: np.ndarray
    correlation: np.ndarray
    rank: int
    cond: float
    singular_values: np.ndarray
    sigma: float
    outliers: np.ndarray            # rows (into the rows fitted) flagged as outliers
    warnings: list
    weak: list                      # weak directions of the identifiability
    dof: int
    notes: tuple = ()
    structure: Robot | None = None  # the model the identifiable set was judged at, when not nominal
    first: tuple = ()               # names admitted first there
    used_rows: np.ndarray | None = None  # the rows fitted, when outliers were dropped


def _solve(nominal, start, data, candidates, held_given, method, loss, s_len, s_ang, max_iter,
           outlier_quantile, structure=None, admit_tol=DEPENDENCY_TOL, first=(), ident=None):
    names = list(nominal.param_names)
    # the structure (which parameters the pose set can tell apart) is a property of the
    # nominal model, not of the values a registration or a fit moves it to: a measured point
    # registered a few mm off the last axis must not make joint 5's a and theta separable
    if structure is None:
        ident = identifiability(nominal, data, candidates, J=_column_factor(nominal, data))
    elif ident is None:  # a second look at a fitted model: admit only what is clearly separable there
        ident = identifiability(structure, data, candidates, J=_column_factor(structure, data),
                                tol=admit_tol, first=first)
    if structure is None:
        data_warns, lost = excitation_report(nominal, data, candidates, ident)
    else:  # a second look at a fit whose data were judged already
        data_warns, lost = [], {}
    if not ident.identified:
        raise InputError(f"{data.source}: the data identify no parameter "
                         f"({len(data)} rows; {len(candidates)} candidates)")
    idx = np.array([names.index(n) for n in ident.identified])
    x_start = start.params
    held = np.setdiff1d(np.arange(len(names)), idx)
    x_start[held] = nominal.params[held]  # held at their given values, not where a registration put them
    prior_center = nominal.params[idx]
    pw = _prior_rows(nominal, idx, x_start, s_len, s_ang)
    n_rows = 3 * len(data) + 3 * data.n_rotation
    if n_rows <= len(idx):
        raise InputError(f"{data.source}: {len(data)} rows give {n_rows} equations for "
                         f"{len(idx)} identifiable parameters; a fit needs more equations than "
                         "parameters (measure more poses or --fix more)")
    dof = n_rows - len(idx)  # residual degrees of freedom
    # a fit's residuals are smaller than the noise by sqrt((m - p) / m): scales undo that
    inflate = np.sqrt(n_rows / dof)

    def values(xs):
        x = x_start.copy()
        x[idx] = xs
        return x

    def model(xs):
        return start.with_params(values(xs))

    last = {"asked": True}

    def evaluate(xs, jacobian):
        # the inner loop evaluates the chain at new values (rebind), no new Robot. The solver
        # asks for the Jacobian where it accepted a step, after the residuals there: while it
        # accepts its steps, one walk of the chain gives both; after a rejected step (no
        # Jacobian asked), the next point's residuals come alone
        key = xs.tobytes()
        if last.get("key") != key:
            chain = rebind(start, values(xs))
            r, J = residuals(chain, data, jacobian=jacobian or last["asked"], columns=idx)
            last.update(key=key, chain=chain, r=r, J=J, asked=jacobian)
        elif jacobian:
            last["asked"] = True
            if last["J"] is None:
                last["r"], last["J"] = residuals(last["chain"], data, columns=idx)
        return last["r"], last["J"]

    def fun(xs):
        r = evaluate(xs, False)[0].copy()
        if pw is not None:
            r = np.concatenate([r, pw * (xs - prior_center)])
        return r

    def jac(xs):
        J = evaluate(xs, True)[1].copy()  # the identified parameters' columns only
        if pw is not None:
            J = np.vstack([J, np.diag(pw)])
        return J

    # The linear loss: Levenberg-Marquardt's and Gauss-Newton's steps, predicted reductions and
    # gradients read the Jacobian only through J^T J and J^T r, and the residuals only through
    # |r|. The solver is given the compact problem of p + 1 rows with the same steps
    # (_blockwise.compact_problem): |r| from the residuals alone, the factor of [J r]
    # accumulated block by block. Memory does not grow with the rows (the robust losses weigh
    # each residual, and keep the whole problem: fun and jac above)
    here = {}

    def fun_compact(xs):
        key = xs.tobytes()
        if here.get("key") != key:
            chain = rebind(start, values(xs))
            ss = sum(float(np.sum(residuals(chain, part, jacobian=False)[0] ** 2))
                     for _, part in data_blocks(data))
            if pw is not None:
                ss += float(np.sum((pw * (xs - prior_center)) ** 2))
            here.update(key=key, chain=chain, norm=np.sqrt(ss), F=None)
        f = np.zeros(len(xs) + 1)
        f[-1] = here["norm"]
        return f

    def jac_compact(xs):
        fun_compact(xs)  # the chain at xs
        if here["F"] is None:
            if not np.isfinite(here["norm"]):  # a diverged step: no factorisation of infinities
                here["F"] = np.full((len(xs) + 1, len(xs)), np.nan)
            else:
                prior = None if pw is None else np.column_stack([np.diag(pw), pw * (xs - prior_center)])
                here["F"] = compact_problem(_triangular_factor(here["chain"], data, idx,
                                                               with_residuals=True, extra=prior))
        return here["F"].copy()

    xs0 = x_start[idx]
    nfev = njev = 0
    status, message, success = 0, "", False
    if method == "lm" or loss != "linear":
        def solve(loss_, f_scale):
            f, j = (fun_compact, jac_compact) if loss_ == "linear" else (fun, jac)
            m = "lm" if loss_ == "linear" and len(f(xs0)) >= len(xs0) else "trf"
            with _warnings.catch_warnings():
                _warnings.simplefilter("ignore", RuntimeWarning)
                if m == "lm":  # scipy's method, without importing scipy.optimize (_lm)
                    return levenberg_marquardt(f, j, xs0, ftol=1e-15, xtol=1e-15, gtol=1e-15,
                                               max_nfev=max_iter * (len(xs0) + 1))
                from scipy.optimize import least_squares  # robust losses: its trust region
                return least_squares(f, xs0 if loss_ == "linear" else sol.x, jac=j, method=m,
                                     x_scale="jac", loss=loss_, f_scale=f_scale,
                                     ftol=1e-15, xtol=1e-15, gtol=1e-15,
                                     max_nfev=max_iter * (len(xs0) + 1) if m == "lm" else max_iter)
        sol = None
        sol = solve("linear", 1.0)
        nfev, njev = sol.nfev, (sol.njev or 0)
        if loss != "linear":
            # the scale of the first (plain) fit's residuals is pulled up by the outliers:
            # re-estimated from each robust fit's residuals until it settles
            # (the plain fit ran on the compact problem: its residuals come from the model)
            scale = robust_sigma(residual_vector(rebind(start, values(sol.x)), data), data) * inflate
            for _ in range(ROBUST_ITERATIONS):
                f_scale = ROBUST_TUNING[loss] * scale
                sol = solve(loss, f_scale)
                nfev += sol.nfev
                njev += sol.njev or 0
                new = robust_sigma(sol.fun[:n_rows], data) * inflate
                settled = abs(new - scale) <= ROBUST_SCALE_TOL * scale
                scale = new
                if settled:
                    break
        xs = sol.x
        status, message = int(sol.status), str(sol.message)
        success = sol.status > 0
        if not success and loss == "linear":
            # LM can crawl along a flat valley until its evaluation limit; the seed's
            # pseudo-inverse steps finish such a fit, or the failure stands
            xs_gn, it, done = _gauss_newton(fun_compact, jac_compact, xs, 20)
            nfev += it
            njev += it
            if done:
                xs, status, success = xs_gn, 2, True
                message = f"{message}; Gauss-Newton finished in {it} iterations"
    else:
        xs, it, done = _gauss_newton(fun_compact, jac_compact, xs0, max_iter)
        nfev, njev = it, it
        status, success = (2, True) if done else (0, False)
        message = (f"the step fell below 1e-13 after {it} iterations" if done
                   else "the maximum number of iterations was reached")
    if not np.all(np.isfinite(xs)):
        raise ComputationError(f"{method}: the solution diverged (non-finite parameters); "
                               "try --loss huber or a better starting model")
    if not success:  # what was tried, and where it stopped
        rms0 = float(np.sqrt(np.mean(residual_vector(nominal, data)[:3 * len(data)] ** 2)))
        rms1 = float(np.sqrt(np.mean(residual_vector(rebind(start, values(xs)), data)[:3 * len(data)] ** 2)))
        raise ComputationError(f"{data.source}: {method} ({loss} loss) did not converge after {nfev} "
                               f"evaluations ({message}); {len(idx)} parameters from {len(data)} rows, "
                               f"weighted rms {rms0:.4g} at the nominal model, {rms1:.4g} at the stop; "
                               "try " + ("--method lm, " if method != "lm" else "")
                               + ("--loss huber, " if loss == "linear" else "--loss linear, ")
                               + "--drop-outliers or a starting robot closer to the real one; "
                               "nothing was written")
    calibrated = model(xs)
    check_fit(calibrated, data, method, nfev, nominal)
    r = residual_vector(calibrated, data)
    sigma_ls = float(np.sqrt(np.sum(r ** 2) / dof))
    # Each block (positions, orientations) is judged at its own scale: the sigmas given for
    # the two may be off by different factors (a pendant's rounding, a --sigma-mm too small)
    blocks = np.split(r, [3 * len(data)])
    scaled = []
    for b in blocks:
        if not len(b):
            continue
        s_b = robust_sigma(b, data) * inflate
        if loss == "linear":
            s_b = min(s_b, float(np.sqrt(np.mean(b ** 2))) * inflate)
        scaled.append(b / max(s_b, OUTLIER_SCALE_FLOOR))
    outliers = (flag_outliers(np.concatenate(scaled), data, 1.0, outlier_quantile)
                if n_rows > len(idx) + 3 else np.array([], dtype=int))
    H = _gram(calibrated, data, idx)  # J.T @ J, by blocks
    if pw is not None:
        H = H + np.diag(pw ** 2)
    if loss != "linear":
        # an M-estimator's covariance (Huber 1981, sec. 7.6): K^2 [sum psi^2 / (m - p)] /
        # [mean psi']^2 (J^T J)^-1, psi the loss's influence at the fit's residuals and scale
        psi, dpsi = influence(r, loss, f_scale)
        mean_d = max(float(np.mean(dpsi)), 1e-12)
        K = 1.0 + len(idx) / n_rows * float(np.var(dpsi)) / mean_d ** 2
        var_scale = K ** 2 * float(np.sum(psi ** 2)) / dof / mean_d ** 2
        sigma = scale  # the robust scale of the residuals: the noise the inliers show
    else:
        sigma = sigma_ls
        var_scale = sigma ** 2
    cov = var_scale * np.linalg.pinv(H)
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    warns = list(data_warns)
    few = equations_warning(n_rows, len(idx), 6 if data.n_rotation else 3)
    if few:
        warns.append(f"{data.source}: {few}")
    if ident.weak_directions:
        dirs = "; ".join(" + ".join(f"{v:+.2f} {k}" for k, v in d.items()) for d in ident.weak_directions[:3])
        warns.append(f"poorly conditioned (condition number {ident.condition_number:.3g}): weak directions {dirs}")

    cost = 0.5 * float(np.sum(r ** 2))
    return _Fit(x=xs, cost=cost, status=status, message=message, success=success,
                nfev=nfev, njev=njev, robot=calibrated, identified=ident.identified,
                unidentifiable={n: (f"{lost[n]} ({why})" if n in lost else why)
                                for n, why in ident.unidentifiable.items()},
                std_errors=dict(zip(ident.identified, se)), covariance=cov, correlation=corr,
                rank=ident.rank, cond=ident.condition_number, singular_values=ident.singular_values,
                sigma=sigma, outliers=outliers, warnings=warns, weak=ident.weak_directions, dof=dof)
