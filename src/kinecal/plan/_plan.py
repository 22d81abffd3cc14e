"""Pose planning: choose the configurations at which to measure (docs/planning.md).

The design criterion is computed on the identification Jacobian over the parameters that
the candidate set can identify, weighted by the measurement noise and column-scaled::

    U_i = diag(1/sigma) J_i[:, free] / s          rows of pose i (3, or 6 with orientation)
    s_k = sqrt(mean_c |J_c[:, k] / sigma|^2)       RMS column norm over the candidates c
    M   = sum_i U_i^T U_i                          the (scaled) information matrix
    D   = log det M                                (D-optimality, maximised)

Adding a pose changes ``log det M`` by ``log det(I + U A U^T)`` with ``A = M^-1``
(matrix determinant lemma) and ``A`` by Woodbury (three Sherman-Morrison steps), so a
greedy step scores every candidate at once; DETMAX-style exchanges (add the best candidate,
drop the least useful pose) then improve the design until no exchange helps.

The predicted held-out error of the calibrated model at a configuration ``h`` is
``sqrt(trace(J_p(h) C J_p(h)^T))`` with ``C = (J_w^T J_w)^-1`` the covariance of the
identified parameters (``J_w`` the noise-weighted Jacobian of the pose set).
"""

from __future__ import annotations

import io
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._errors import InputError
from ..calibration._identify import identifiability
from ..model._kinematics import (forward_kinematics, identification_jacobian, joint_columns,
                                 joint_frames, random_configurations)
from .._progress import converged_fraction, report, span
from ..formats._data import read_joint_table
from ..formats._validate import joint_warnings, warn
from ..formats._io import write_atomic

DEFAULT_SIGMA_P = 2.5e-5            # m per axis: a laser tracker
DEFAULT_SIGMA_R = math.radians(0.01)  # rad per axis: a 6-D tracker probe
CRITERIA = ("D", "A", "I")
RIDGE = 1e-6                        # start of the greedy search: M = RIDGE * I (scaled units)
CHI3_MEAN = 2.0 * math.sqrt(2.0 / math.pi)  # E|z| for z ~ N(0, I_3)
_TOL = 1e-9


# -- constraints -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Constraints:
    """What a planned configuration must satisfy (SI units).

    Attributes
    ----------
    limits : array, shape (n, 2), or None for the robot's joint limits
    box : array, shape (6,), ``xmin, xmax, ymin, ymax, zmin, zmax`` of the measured point in
        the measurement frame, or None
    tracker : array, shape (3,), the tracker's position in the measurement frame, or None
    tracker_axis : array, shape (3,), the direction the tracker looks along
    cone : float, maximum angle (rad) between ``tracker_axis`` and the line of sight from the
        tracker to the measured point
    min_distance, max_distance : float, range of the tracker-to-point distance (m)
    max_incidence : float, maximum angle (rad) between the tool's z axis and the direction
        from the point back to the tracker (a reflector's acceptance angle)
    floor_z : float, minimum height of the measured point in the robot's base frame (the
        frame joint 1 moves in, z up from the mounting)
    floor_frames : bool, also the origin of every joint frame that the joints move (after
        each joint's motion, :func:`moving_frames`) above ``floor_z``
    min_singular : float, minimum smallest singular value of the geometric joint Jacobian
        of the measured frame, rows ``[J_v / singular_length; J_w]``
    min_manipulability : float, minimum ``sqrt(det(J J^T))`` of that same matrix
    singular_length : float, metres that make the translation rows unit-free (default 1)
    """

    limits: np.ndarray = None
    box: np.ndarray = None
    tracker: np.ndarray = None
    tracker_axis: np.ndarray = None
    cone: float = None
    min_distance: float = None
    max_distance: float = None
    max_incidence: float = None
    floor_z: float = None
    floor_frames: bool = False
    min_singular: float = None
    min_manipulability: float = None
    singular_length: float = 1.0

    def __post_init__(self):
        def vec(name, n):
            v = getattr(self, name)
            if v is None:
                return
            a = np.asarray(v, dtype=float).reshape(-1)
            if a.shape != (n,) or not np.all(np.isfinite(a)):
                raise InputError(f"{name}: expected {n} finite numbers, got {v!r}")
            object.__setattr__(self, name, a)

        vec("box", 6)
        vec("tracker", 3)
        vec("tracker_axis", 3)
        if self.box is not None and np.any(self.box[0::2] > self.box[1::2]):
            raise InputError(f"box: each minimum must be at most its maximum, got {self.box.tolist()}")
        if self.limits is not None:
            lim = np.asarray(self.limits, dtype=float)
            if lim.ndim != 2 or lim.shape[1] != 2 or np.any(np.isnan(lim)) or np.any(lim[:, 0] > lim[:, 1]):
                raise InputError(f"limits: expected rows [lower, upper] with lower <= upper, got {lim.tolist()}")
            object.__setattr__(self, "limits", lim)
        if self.tracker_axis is not None:
            nrm = np.linalg.norm(self.tracker_axis)
            if nrm == 0:
                raise InputError("tracker axis: must not be zero")
            object.__setattr__(self, "tracker_axis", self.tracker_axis / nrm)
        needs_tracker = {"cone": self.cone, "min_distance": self.min_distance,
                         "max_distance": self.max_distance, "max_incidence": self.max_incidence}
        for k, v in needs_tracker.items():
            if v is not None and self.tracker is None:
                raise InputError(f"{k}: needs the tracker's position")
        if self.cone is not None and self.tracker_axis is None:
            raise InputError("cone: needs the tracker's axis")
        for k in ("cone", "max_incidence"):
            v = getattr(self, k)
            if v is not None and not 0 < v <= math.pi:
                raise InputError(f"{k}: the angle must be in (0, 180] degrees, got {math.degrees(v):g}")
        for k in ("min_distance", "max_distance", "min_singular", "min_manipulability"):
            v = getattr(self, k)
            if v is not None and not (math.isfinite(v) and v >= 0):
                raise InputError(f"{k}: must be a non-negative number, got {v!r}")
        if not (self.singular_length > 0 and math.isfinite(self.singular_length)):
            raise InputError(f"singular_length: must be positive, got {self.singular_length!r}")
        if self.floor_z is not None and not math.isfinite(self.floor_z):
            raise InputError(f"floor_z: must be finite, got {self.floor_z!r}")

    def joint_limits(self, robot) -> np.ndarray:
        """The limits in force, shape (n, 2)."""
        lim = robot.limits if self.limits is None else self.limits
        if lim.shape != (robot.n_joints, 2):
            raise InputError(f"limits: robot {robot.name!r} has {robot.n_joints} joints, "
                             f"the limits give {lim.shape[0]}")
        return lim

    @property
    def needs_jacobian(self) -> bool:
        return self.min_singular is not None or self.min_manipulability is not None

    def masks(self, robot, q, T=None, J=None) -> dict:
        """Which configurations satisfy each constraint.

        Parameters
        ----------
        q : array, shape (M, n)
        T : array, shape (M, 4, 4), optional, the measured poses at ``q``
        J : array, shape (M, 6, E), optional, the identification Jacobian with orientation

        Returns
        -------
        dict constraint name -> bool array, shape (M,)
        """
        q = np.asarray(q, dtype=float)
        lim = self.joint_limits(robot)
        out = {"limits": np.all((q >= lim[:, 0] - _TOL) & (q <= lim[:, 1] + _TOL), axis=1)}
        if T is None or (J is None and self.needs_jacobian):
            T, J = identification_jacobian(robot, q, orientation=True) if self.needs_jacobian \
                else (_fk(robot, q), None)
        p = T[:, :3, 3]
        if self.box is not None:
            b = self.box
            out["box"] = np.all((p >= b[0::2] - _TOL) & (p <= b[1::2] + _TOL), axis=1)
        if self.tracker is not None:
            sight = p - self.tracker
            dist = np.linalg.norm(sight, axis=1)
            if self.cone is not None:
                cosang = (sight @ self.tracker_axis) / np.maximum(dist, 1e-300)
                out["cone"] = cosang >= math.cos(self.cone) - _TOL
            if self.min_distance is not None or self.max_distance is not None:
                lo = self.min_distance or 0.0
                hi = np.inf if self.max_distance is None else self.max_distance
                out["distance"] = (dist >= lo - _TOL) & (dist <= hi + _TOL)
            if self.max_incidence is not None:
                cosang = -np.einsum("mi,mi->m", T[:, :3, 2], sight) / np.maximum(dist, 1e-300)
                out["incidence"] = cosang >= math.cos(self.max_incidence) - _TOL
        if self.floor_z is not None:
            out["floor"] = np.all(base_heights(robot, q, T, self.floor_frames) >= self.floor_z - _TOL, axis=1)
        if self.needs_jacobian:
            Jg = joint_columns(robot, J, self.singular_length)
            sv = np.linalg.svd(Jg, compute_uv=False)
            ok = np.ones(len(q), dtype=bool)
            if self.min_singular is not None:
                ok &= sv[:, -1] >= self.min_singular
            if self.min_manipulability is not None:
                ok &= np.prod(sv, axis=1) >= self.min_manipulability
            out["singularity"] = ok
        return out

    def feasible(self, robot, q, T=None, J=None) -> np.ndarray:
        """Shape (M,): the configurations that satisfy every constraint."""
        m = self.masks(robot, q, T, J)
        return np.logical_and.reduce(list(m.values()))


def _fk(robot, q):
    return forward_kinematics(robot, q)


def base_heights(robot, q, T=None, frames=False):
    """Height (z) in the robot's base frame of the measured point (and of the joint frames).

    Returns
    -------
    z : array, shape (M, 1), or (M, k + 1) with ``frames``: the origins of the k joint frames
        that the joints move (:func:`moving_frames`), then the measured point
    """
    B = robot.frame("base")
    if frames:
        F = joint_frames(robot, q)[:, 1:]  # after each joint, then the measured frame
        pts = F[:, moving_frames(robot) + [robot.n_joints]][:, :, :3, 3]
    else:
        pts = (_fk(robot, q) if T is None else T)[:, None, :3, 3]
    return (pts - B[:3, 3]) @ B[:3, 2]


def moving_frames(robot) -> list:
    """Indices (0-based, into the frames after each joint) of the joint frames whose origin
    the joints move; a frame on the first joint's axis (DH's frame after joint 1) is not."""
    i = np.arange(robot.n_joints)
    probe = np.vstack([np.zeros(robot.n_joints), 0.9 + 0.2 * i, -0.7 + 0.3 * (-1.0) ** i, 0.4 * (-1.0) ** i])
    F = joint_frames(robot, probe)[:, 1:-1, :3, 3]  # (4, n, 3)
    return [s for s in range(robot.n_joints) if np.ptp(F[:, s], axis=0).max() > 1e-12]


# -- the design's numbers ----------------------------------------------------------------------
def weighted_jacobian(robot, q, names, *, sigma_p=DEFAULT_SIGMA_P, sigma_r=DEFAULT_SIGMA_R,
                      orientation=False, J=None):
    """The noise-weighted identification Jacobian over ``names``.

    Returns
    -------
    Jw : array, shape (M, 3, p) or (M, 6, p) with orientation: position rows over
        ``sigma_p``, orientation rows over ``sigma_r``
    """
    if J is None:
        _, J = identification_jacobian(robot, q, orientation=orientation)
    all_names = robot.param_names
    idx = [all_names.index(n) for n in names]
    Jw = J[:, : 6 if orientation else 3][:, :, idx].copy()
    Jw[:, :3] /= sigma_p
    if orientation:
        Jw[:, 3:] /= sigma_r
    return Jw


def observability_indices(U, n_poses) -> dict:
    """The observability indices O1-O5 of a column-scaled pose-set Jacobian.

    With ``s_1 >= ... >= s_p`` the singular values of ``U`` (all rows of ``n_poses`` poses,
    ``p`` parameters) (Sun and Hollerbach 2008)::

        O1 = (s_1 ... s_p)^(1/p) / sqrt(n_poses)    (Borm and Menq)
        O2 = s_p / s_1                              (Driels and Pathre)
        O3 = s_p                                    (Nahvi et al.)
        O4 = s_p^2 / s_1                            (Nahvi and Hollerbach)
        O5 = 1 / (1/s_1 + ... + 1/s_p)              (Sun and Hollerbach)

    Parameters
    ----------
    U : array, shape (rows, p)
    """
    s = np.linalg.svd(U, compute_uv=False)
    if len(s) == 0 or s[-1] <= 0:
        return {"O1": 0.0, "O2": 0.0, "O3": 0.0, "O4": 0.0, "O5": 0.0}
    return {"O1": float(np.exp(np.mean(np.log(s))) / math.sqrt(n_poses)),
            "O2": float(s[-1] / s[0]), "O3": float(s[-1]), "O4": float(s[-1] ** 2 / s[0]),
            "O5": float(1.0 / np.sum(1.0 / s))}


def _sphere_points(k=400):
    """``k`` nearly uniform unit vectors (Fibonacci lattice), shape (k, 3)."""
    i = np.arange(k) + 0.5
    z = 1.0 - 2.0 * i / k
    phi = math.pi * (1.0 + math.sqrt(5.0)) * i
    r = np.sqrt(1.0 - z ** 2)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def mean_norm(cov):
    """``E|e|`` for ``e ~ N(0, cov)`` in 3-D: ``E chi_3 * E_u sqrt(u^T cov u)`` over the sphere.

    Parameters
    ----------
    cov : array, shape (M, 3, 3)

    Returns
    -------
    array, shape (M,)
    """
    lam = np.clip(np.linalg.eigvalsh(cov), 0, None)  # (M, 3)
    u2 = _sphere_points() ** 2                        # (K, 3)
    return CHI3_MEAN * np.mean(np.sqrt(lam @ u2.T), axis=1)


@dataclass(frozen=True)
class Accuracy:
    """Predicted held-out position error of the calibrated model.

    Attributes
    ----------
    rms : float, m: ``sqrt(mean_h trace(J_p(h) C J_p(h)^T))``
    mean : float, m: ``mean_h E|e_h|`` with ``e_h ~ N(0, J_p(h) C J_p(h)^T)``
    std : array, shape (H,), m: ``sqrt(trace(J_p(h) C J_p(h)^T))`` per held-out configuration
    identified : tuple of str, the parameters the pose set identifies
    unidentifiable : dict name -> reason
    log_det : float, ``log det M`` of the pose set, columns scaled by their RMS norm over
        the held-out configurations
    observability : dict O1..O5 (:func:`observability_indices`), with the same scaling
    rms_floor : float or None, m, with ``candidates``: no set of as many poses from those
        candidates (and these) predicts a held-out rms below it (:func:`design_bound`)
    n_candidates : int, the feasible candidates the floor is over (fewer than asked where
        the constraints leave fewer in the draws)
    """

    rms: float
    mean: float
    std: np.ndarray
    identified: tuple
    unidentifiable: dict = field(default_factory=dict)
    log_det: float = float("nan")
    observability: dict = field(default_factory=dict)
    rms_floor: float = None
    n_candidates: int = 0


def _accuracy(Jw_design, Jp_holdout):
    """Predicted errors from the weighted design Jacobian ``(N, r, p)`` and the held-out
    position Jacobian ``(H, 3, p)`` (same parameters, physical units)."""
    A = Jw_design.reshape(-1, Jw_design.shape[-1])
    s = np.linalg.norm(A, axis=0)
    s[s == 0] = 1.0
    C = np.linalg.pinv((A / s).T @ (A / s)) / np.outer(s, s)
    cov = np.einsum("hip,pq,hjq->hij", Jp_holdout, C, Jp_holdout)  # (H, 3, 3)
    var = np.clip(np.trace(cov, axis1=1, axis2=2), 0, None)
    return float(np.sqrt(np.mean(var))), float(np.mean(mean_norm(cov))), np.sqrt(var)


def predict_accuracy(robot, q, *, holdout=None, n_holdout=2000, rng=None, free=None, fix=(),
                     sigma_p=DEFAULT_SIGMA_P, sigma_r=DEFAULT_SIGMA_R, orientation=False,
                     constraints=None, candidates=None) -> Accuracy:
    """Predicted held-out position error of a model calibrated from measurements at ``q``.

    The pose set identifies what :func:`kinecal.identifiability` finds among ``free`` (every
    parameter by default, minus ``fix``), as ``calibrate`` would; the covariance of those is
    ``C = (J_w^T J_w)^-1`` with the noise-weighted Jacobian ``J_w``.

    Parameters
    ----------
    q : array-like, shape (N, n), the pose set
    holdout : array-like, shape (H, n), optional, where to predict; by default ``n_holdout``
        random configurations within the limits that satisfy ``constraints``
    rng : numpy Generator, int seed or None, for the held-out draw (and the candidates)
    candidates : int, optional, also bound what any set of as many poses could predict: draw
        that many feasible configurations and give the ``rms_floor``
    """
    q = np.asarray(q, dtype=float)
    constraints = constraints or Constraints()
    _check_noise(sigma_p, sigma_r, n_holdout)
    if candidates is not None and not (isinstance(candidates, (int, np.integer)) and candidates >= 0):
        raise InputError(f"candidates: expected a whole number, zero or more, got {candidates!r}")
    gen = np.random.default_rng(rng)
    if holdout is None:
        holdout, drawn = feasible_configurations(robot, n_holdout, gen, constraints)
        if not len(holdout):
            raise InputError(f"no configuration in {drawn} random draws within the joint limits "
                             "meets the constraints: nowhere to predict the error")
    _, J = identification_jacobian(robot, q, orientation=orientation)
    names = _candidates(robot, free, fix)
    Jall = weighted_jacobian(robot, q, robot.param_names, sigma_p=sigma_p, sigma_r=sigma_r,
                             orientation=orientation, J=J)
    ident = identifiability(robot, None, names, J=_compress(Jall))
    Jw = weighted_jacobian(robot, q, ident.identified, sigma_p=sigma_p, sigma_r=sigma_r,
                           orientation=orientation, J=J)
    _, Jh = identification_jacobian(robot, holdout, orientation=orientation)
    idx = [robot.param_names.index(n) for n in ident.identified]
    rms, mean, std = _accuracy(Jw, Jh[:, :3, idx])
    Wh = weighted_jacobian(robot, holdout, ident.identified, sigma_p=sigma_p, sigma_r=sigma_r,
                           orientation=orientation, J=Jh)
    scale = np.sqrt(np.mean(np.sum(Wh ** 2, axis=1), axis=0))
    Ws = Jw / scale
    U = Ws.reshape(-1, len(idx))
    M = U.T @ U
    floor, Qc = None, ()
    if candidates:
        Qc, _ = feasible_configurations(robot, candidates, gen, constraints)
        Uc = weighted_jacobian(robot, Qc, ident.identified, sigma_p=sigma_p, sigma_r=sigma_r,
                               orientation=orientation) / scale
        Js = Jh[:, :3, idx] / scale
        H = np.einsum("hri,hrj->ij", Js, Js) / len(holdout)
        floor = _rms_floor(np.concatenate([Uc, Ws]), len(q), None, H)[1]
    return Accuracy(rms, mean, std, ident.identified, dict(ident.unidentifiable),
                    _criterion_value(M, "D", None), observability_indices(U, len(q)), floor, len(Qc))


def _rms_floor(U, n, U_keep, H):
    """The I bound over the candidate rows ``U`` for ``n`` poses, and it as an rms (m)."""
    b = design_bound(U, n, U_keep=U_keep, criterion="I", H=H)
    return b, math.sqrt(max(b.bound, 0.0))


def _check_noise(sigma_p, sigma_r, n_holdout):
    for k, v in (("sigma_p", sigma_p), ("sigma_r", sigma_r)):
        if not (v > 0 and math.isfinite(v)):
            raise InputError(f"{k}: the noise must be positive, got {v!r}")
    if not (isinstance(n_holdout, (int, np.integer)) and n_holdout >= 1):
        raise InputError(f"holdout: expected a positive whole number of configurations, got {n_holdout!r}")


def _compress(J):
    """``R`` of ``J = Q R`` for a stacked ``J (M, r, E)``: the same column norms and inner
    products (so the same identifiability) in ``E`` rows instead of ``M r``."""
    A = J.reshape(-1, J.shape[-1])
    return np.linalg.qr(np.asfortranarray(A), mode="r") if A.shape[0] > A.shape[1] else A


def _candidates(robot, free, fix):
    names = list(robot.param_names) if free is None else robot.select(free)
    held = set(robot.select(fix)) if fix else set()
    out = [n for n in names if n not in held]
    if not out:
        raise InputError("no parameter left to identify (all are fixed)")
    return out


def feasible_configurations(robot, n, rng, constraints, *, max_draws=None, batch=None):
    """``n`` random configurations within the limits that satisfy ``constraints``.

    Draws uniform configurations in batches and keeps the feasible ones, up to
    ``max_draws`` (default ``50 n``) draws.

    Returns
    -------
    q : array, shape (k, n_joints), k <= n (fewer only where the draws ran out)
    drawn : int, how many configurations were drawn
    """
    lim = constraints.joint_limits(robot)
    max_draws = max_draws or 50 * n
    batch = batch or max(n, 1000)
    kept, have, drawn = [], 0, 0
    while have < n and drawn < max_draws:
        q = random_configurations(robot, batch, rng, limits=lim)
        drawn += batch
        ok = constraints.feasible(robot, q)
        kept.append(q[ok])
        have += int(ok.sum())
    q = np.concatenate(kept)[:n] if kept else np.zeros((0, robot.n_joints))
    return q, drawn


# -- the search --------------------------------------------------------------------------------
def _det3(S):
    """Determinants of a batch of 3x3 matrices, shape (N,)."""
    return (S[:, 0, 0] * (S[:, 1, 1] * S[:, 2, 2] - S[:, 1, 2] * S[:, 2, 1])
            - S[:, 0, 1] * (S[:, 1, 0] * S[:, 2, 2] - S[:, 1, 2] * S[:, 2, 0])
            + S[:, 0, 2] * (S[:, 1, 0] * S[:, 2, 1] - S[:, 1, 1] * S[:, 2, 0]))


def _scores(Ainv, U, criterion, H, sign):
    """Change of the criterion (to maximise) for adding (sign +1) or removing (-1) each pose.

    With ``W_i = U_i A`` and ``S_i = I +- U_i A U_i^T`` (``U_i`` the pose's rows, shape
    (N, r, p)): D: ``log det M`` changes by ``log det S_i`` (matrix determinant lemma);
    A and I: ``trace(A H)`` changes by ``-+ trace(S_i^-1 W_i H W_i^T)`` (Woodbury), ``H = I``
    for A.
    """
    N, r, p = U.shape
    W = (U.reshape(-1, p) @ Ainv).reshape(N, r, p)
    S = sign * np.matmul(W, np.swapaxes(U, 1, 2))
    S += np.eye(r)
    if criterion == "D":
        det = _det3(S) if r == 3 else np.linalg.det(S)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(det > 0, np.log(np.where(det > 0, det, 1.0)), -np.inf)
    WH = W if H is None else (W.reshape(-1, p) @ H).reshape(N, r, p)
    X = np.matmul(WH, np.swapaxes(W, 1, 2))
    return sign * np.einsum("nij,nji->n", np.linalg.inv(S), X)


def _rank_update(Ainv, Ui, sign):
    """``(M +- U_i^T U_i)^-1`` from ``A = M^-1`` (Woodbury)."""
    W = Ui @ Ainv
    S = np.eye(Ui.shape[0]) + sign * (W @ Ui.T)
    return Ainv - sign * W.T @ np.linalg.solve(S, W)


def _criterion_value(M, criterion, H):
    if criterion == "D":
        return float(np.linalg.slogdet(M)[1])
    Minv = np.linalg.inv(M)
    return float(np.trace(Minv if H is None else Minv @ H))


def _information(U_keep, U, p):
    M = RIDGE * np.eye(p)
    for block in (U_keep, U):
        if block is not None and len(block):
            M = M + np.einsum("kri,krj->ij", block, block)
    return M


def _tolerance(M, criterion, Hc):
    """What an exchange must gain to count: 1e-9 of the criterion's scale."""
    if criterion == "D":
        return 1e-9
    return 1e-9 * abs(_criterion_value(M, criterion, Hc))


def _exchange_scores(Ainv, Ui, U_cand, criterion, Hc):
    """Swapping the design pose with rows ``Ui`` (r, p) for each candidate of ``U_cand``.

    Returns
    -------
    gain : array, shape (N,), change of the criterion (to maximise) for each swap
    A_minus : array, shape (p, p), the inverse information without the pose
    """
    loss = _scores(Ainv, Ui[None], criterion, Hc, -1)[0]
    A_minus = _rank_update(Ainv, Ui, -1)
    return _scores(A_minus, U_cand, criterion, Hc, +1) + loss, A_minus


def design_search(U, n, *, U_keep=None, criterion="D", H=None, max_sweeps=3):
    """Choose ``n`` of the candidate poses ``U (N, r, p)``: greedy, then Fedorov exchanges.

    The greedy pass adds, one at a time, the candidate that improves the criterion most
    (from ``M = RIDGE * I`` plus the kept poses). Each exchange sweep then takes every
    chosen pose in turn, scores swapping it for each candidate, and makes the best swap
    where it improves the criterion; sweeps stop when one makes no swap.

    Parameters
    ----------
    U : array, shape (N, r, p), column-scaled weighted Jacobians of the candidates
    n : int, poses to choose
    U_keep : array, shape (K, r, p), optional, poses already in the design (never removed)
    criterion : "D" (max log det M), "A" (min trace M^-1) or "I" (min trace M^-1 H)
    H : array, shape (p, p), the held-out moment matrix for "I"

    Returns
    -------
    chosen : array of int, shape (n,), indices into ``U``
    exchanges : int, how many swaps improved the design
    """
    N, r, p = U.shape
    Hc = _normalised(H, criterion)
    Ainv = np.linalg.inv(_information(U_keep, None, p))
    chosen = []
    free = np.ones(N, dtype=bool)
    for _ in range(n):
        g = _scores(Ainv, U, criterion, Hc, +1)
        g[~free] = -np.inf
        j = int(np.argmax(g))
        chosen.append(j)
        free[j] = False
        Ainv = _rank_update(Ainv, U[j], +1)
        report(0.5 * len(chosen) / n)
    exchanges = 0
    for sweep in range(max_sweeps):
        report(0.5 + 0.5 * sweep / max_sweeps)
        M = _information(U_keep, U[chosen], p)
        Ainv, tol, swaps = np.linalg.inv(M), _tolerance(M, criterion, Hc), 0
        for pos in range(n):
            g, A_minus = _exchange_scores(Ainv, U[chosen[pos]], U, criterion, Hc)
            g[~free] = -np.inf
            j = int(np.argmax(g))
            if g[j] > tol:
                free[chosen[pos]], free[j] = True, False
                chosen[pos] = j
                Ainv = _rank_update(A_minus, U[j], +1)
                swaps += 1
        exchanges += swaps
        if not swaps:
            break
    return np.array(chosen, dtype=int), exchanges


@dataclass(frozen=True)
class DesignBound:
    """What no design of ``n`` poses from the candidates can beat (:func:`design_bound`).

    Attributes
    ----------
    criterion : str, "D", "A" or "I"
    bound : float, for D an upper bound on ``log det M``, for A and I a lower bound on
        ``trace M^-1`` / ``trace M^-1 H``, over every set of ``n`` candidate poses (with the
        kept ones); certified by convexity at any iteration (the tightest seen is kept)
    approximate : float, the criterion of the approximate optimal design found (weights)
    weights : array, shape (N,), that design's weights on the candidates (sum ``n``)
    iterations : int
    """

    criterion: str
    bound: float
    approximate: float
    weights: np.ndarray
    iterations: int

    def efficiency(self, value: float, p: int) -> float:
        """A lower bound on a design's efficiency (1 = as good as any ``n``-pose design can be):
        D: ``exp((log det M - bound) / p)``, the ratio of geometric-mean eigenvalues; A, I:
        ``bound / value``, the ratio of the (predicted mean squared) errors."""
        if self.criterion == "D":
            return float(math.exp((value - self.bound) / p))
        return float(self.bound / value)


def design_bound(U, n, *, U_keep=None, criterion="D", H=None, rtol=5e-3, max_iter=2000):
    """The approximate optimal design over the candidates, and the bound it certifies.

    Weights ``w_c >= 0`` with ``sum w_c = n`` relax the choice of ``n`` candidates, so the best
    weighted design is at least as good as the best exact one. The multiplicative algorithm
    finds it: with ``A = M(w)^-1`` and ``d_c = trace(U_c A U_c^T)`` (D) or
    ``trace(U_c A H A U_c^T)`` (A: ``H = I``; I), ``w_c <- w_c d_c / mean`` (D) or
    ``w_c sqrt(d_c) / mean`` (A, I). The criterion is convex in ``M``, so its tangent at any
    ``M(w)`` bounds it for every design ``M'`` of ``n`` poses:
    ``log det M' <= log det M + n max_c d_c - sum_c w_c d_c`` (D) and
    ``trace M'^-1 H >= trace M^-1 H + sum_c w_c d_c - n max_c d_c`` (A, I). Iterations stop when
    the bound is within ``rtol`` of the weighted design's value (D: ``rtol * p`` in log det).

    Parameters
    ----------
    U : array, shape (N, r, p), column-scaled weighted Jacobians of the candidates
    n : int, poses of the design
    U_keep : array, shape (K, r, p), optional, poses in every design
    criterion : "D", "A" or "I"; H : array (p, p), for "I"

    Returns
    -------
    DesignBound
    """
    N, r, p = U.shape
    Hc = np.eye(p) if criterion == "A" else H
    M0 = _information(U_keep, None, p)
    flat = U.reshape(N * r, p)
    # full-pose rows: each pose's information U_c^T U_c, (N, p*p), halves the time per
    # iteration (measured; for 3 rows the two are alike), kept while under 128 MiB
    G = np.einsum("nri,nrj->nij", U, U).reshape(N, p * p) if r > 3 and N * p * p <= 2 ** 24 else None
    w = np.full(N, n / N)
    best = None  # the tightest bound seen: every iteration's is valid
    for it in range(1, max_iter + 1):
        if G is None:
            M = M0 + (flat * np.repeat(w, r)[:, None]).T @ flat
        else:
            M = M0 + (w @ G).reshape(p, p)
        A = np.linalg.inv(M)
        B = A if criterion == "D" else A @ Hc @ A
        if G is None:
            d = np.einsum("ni,ni->n", flat @ B, flat).reshape(N, r).sum(axis=1)
        else:
            d = G @ B.reshape(-1)
        if criterion == "D":
            value = float(np.linalg.slogdet(M)[1])
            bound = value + n * d.max() - w @ d
            best = bound if best is None else min(best, bound)
            gap = (best - value) / p
            step = d
        else:
            value = float(np.trace(A @ Hc))
            bound = value + w @ d - n * d.max()
            best = bound if best is None else max(best, bound)
            gap = (value - best) / value
            step = np.sqrt(d)
        report(converged_fraction(gap, rtol, it, max_iter))
        if gap <= rtol or it == max_iter:
            break
        w = w * step
        w *= n / w.sum()
    return DesignBound(criterion=criterion, bound=float(best), approximate=value, weights=w,
                       iterations=it)


def _normalised(H, criterion):
    """The I-criterion's ``H`` scaled to trace ``p`` (values of the order of A's); None for A."""
    if criterion == "A" or H is None:
        return None
    return H * (H.shape[0] / np.trace(H))


def refine_design(robot, q, U_of, constraints, rng, *, U_keep=None, criterion="D", H=None,
                  sweeps=6, cloud=64, step=0.02):
    """Move each planned pose a little where that improves the criterion (local exchanges).

    For every pose in turn, ``cloud`` configurations are drawn around it (normal, sigma
    ``step`` times the joint range, halved each sweep), the feasible ones scored as swaps
    for it, and the best swap made where it improves the criterion.

    Parameters
    ----------
    q : array, shape (n, n_joints), the design
    U_of : callable, configurations (M, n_joints) -> column-scaled weighted Jacobians (M, r, p)
    constraints : Constraints, every configuration it moves to satisfies them
    rng : numpy Generator

    Returns
    -------
    q : array, shape (n, n_joints); moves : int, how many moves improved the design
    """
    q = np.array(q, dtype=float)
    lim = constraints.joint_limits(robot)
    lo = np.where(np.isfinite(lim[:, 0]), lim[:, 0], -np.pi)
    hi = np.where(np.isfinite(lim[:, 1]), lim[:, 1], np.pi)
    Ud = U_of(q)
    p = Ud.shape[2]
    Hc = _normalised(H, criterion)
    moves = 0
    for sweep in range(sweeps):
        M = _information(U_keep, Ud, p)
        Ainv, tol = np.linalg.inv(M), _tolerance(M, criterion, Hc)
        sd = step * 0.5 ** sweep * (hi - lo)
        for i in range(len(q)):
            cand = np.clip(q[i] + sd * rng.standard_normal((cloud, q.shape[1])), lo, hi)
            cand = cand[constraints.feasible(robot, cand)]
            if not len(cand):
                continue
            Uc = U_of(cand)
            g, A_minus = _exchange_scores(Ainv, Ud[i], Uc, criterion, Hc)
            j = int(np.argmax(g))
            if g[j] > tol:
                q[i], Ud[i] = cand[j], Uc[j]
                Ainv = _rank_update(A_minus, Uc[j], +1)
                moves += 1
    return q, moves


# -- the planner -------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class PlanResult:
    """A planned pose set.

    Attributes
    ----------
    q : array, shape (n, n_joints), the planned configurations (rad, m)
    kept : array, shape (K, n_joints), the given poses the plan extends
    criterion : str, "D", "A" or "I"
    value : float, the criterion of the whole set (kept and planned): ``log det M`` (D),
        ``trace M^-1`` (A), predicted held-out mean squared error in ``m^2`` (I)
    log_det : float, ``log det M`` of the whole set
    observability : dict O1..O5 (:func:`observability_indices`) of the whole set
    predicted_rms, predicted_mean : float, m, predicted held-out position error
    identified : tuple of str, the parameters the criterion is over
    unidentifiable : dict name -> reason, what the candidates cannot identify
    seed : int, ``plan_poses(..., rng=seed)`` repeats this plan
    n_candidates : int, feasible candidates searched; n_drawn : int, configurations drawn
    exchanges : int, improving swaps after the greedy pass; moves : int, local moves
    sigma_p, sigma_r : float; orientation : bool
    efficiency : float or None, a certified lower bound on the plan's efficiency for its
        criterion against any set of as many poses from the candidates and the planned poses
        (1: none is better; :meth:`DesignBound.efficiency`); None when not computed
        (``bound=False``)
    rms_floor : float or None, m, no such set predicts a held-out rms below this
    elapsed_s : float
    """

    q: np.ndarray
    kept: np.ndarray
    criterion: str
    value: float
    log_det: float
    observability: dict
    predicted_rms: float
    predicted_mean: float
    identified: tuple
    unidentifiable: dict
    seed: int
    n_candidates: int
    n_drawn: int
    exchanges: int
    moves: int
    sigma_p: float
    sigma_r: float
    orientation: bool
    efficiency: float = None
    rms_floor: float = None
    elapsed_s: float = 0.0

    @property
    def all_q(self) -> np.ndarray:
        """Shape (K + n, n_joints): the kept poses, then the planned ones."""
        return np.vstack([self.kept, self.q])

    def summary(self) -> dict:
        """Plain numbers (JSON-ready), lengths in mm."""
        return {"seed": self.seed, "n": int(len(self.q)), "n_kept": int(len(self.kept)),
                "criterion": self.criterion, "value": self.value, "log_det": self.log_det,
                **self.observability,
                "predicted_rms_mm": self.predicted_rms * 1e3,
                "predicted_mean_mm": self.predicted_mean * 1e3,
                "n_parameters": len(self.identified), "identified": list(self.identified),
                "unidentifiable": dict(self.unidentifiable),
                "n_candidates": self.n_candidates, "n_drawn": self.n_drawn,
                "exchanges": self.exchanges, "moves": self.moves, "noise_mm": self.sigma_p * 1e3,
                "noise_deg": math.degrees(self.sigma_r), "orientation": self.orientation,
                "efficiency": self.efficiency,
                "rms_floor_mm": None if self.rms_floor is None else self.rms_floor * 1e3,
                "elapsed_s": self.elapsed_s}


def resolve_seed(rng) -> int:
    """An int seed from an int, a Generator (one draw) or None (fresh entropy)."""
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        if rng < 0:
            raise InputError(f"seed: must be non-negative, got {rng}")
        return int(rng)
    if rng is None:
        return int(np.random.SeedSequence().generate_state(1)[0])
    if isinstance(rng, np.random.Generator):
        return int(rng.integers(2 ** 32))
    raise InputError(f"rng: expected an int seed, a numpy Generator or None, got {type(rng).__name__}")


def plan_poses(robot, n, *, rng=None, candidates=10000, free=None, fix=(), orientation=False,
               sigma_p=DEFAULT_SIGMA_P, sigma_r=DEFAULT_SIGMA_R, criterion="D", keep=None,
               constraints=None, n_holdout=2000, refine=True, bound=True,
               **constraint_args) -> PlanResult:
    """Choose ``n`` configurations that calibrate ``robot`` best.

    Parameters
    ----------
    robot : Robot, the nominal model (its base and tool as well known as they are)
    n : int, how many poses to plan
    rng : int seed, numpy Generator or None; the seed used is in the result
    candidates : int, random feasible configurations to choose from
    free : sequence of str, optional, candidate parameters (names, groups, globs); default
        every parameter of the model, base and tool included; the criterion is over the
        ones the candidate set identifies (:func:`kinecal.identifiability`)
    fix : sequence of str, parameters held (not identified)
    orientation : bool, full-pose measurements (position only by default)
    sigma_p, sigma_r : float, measurement noise per axis (m, rad)
    criterion : "D" (default), "A" or "I" (predicted held-out error); see the module docstring
    keep : array-like, shape (K, n_joints), poses already measured or to be measured: the
        plan extends them (they count in the criterion and are never dropped)
    constraints : Constraints, or its fields as keyword arguments (``box=...``, ...)
    n_holdout : int, random feasible configurations for the predicted error (and "I")
    refine : bool, after the exchanges over the candidates, move each pose locally where
        that improves the criterion (:func:`refine_design`)
    bound : bool, also bound what any ``n`` of the candidates and planned poses could reach
        (:func:`design_bound`): the plan's ``efficiency`` and the ``rms_floor``

    Returns
    -------
    PlanResult
    """
    t0 = time.perf_counter()
    if criterion not in CRITERIA:
        raise InputError(f"criterion: unknown {criterion!r} ({', '.join(CRITERIA)})")
    if constraints is None:
        constraints = Constraints(**constraint_args)
    elif constraint_args:
        raise InputError("give either constraints= or constraint keywords, not both")
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise InputError(f"poses: expected a positive whole number, got {n!r}")
    if not (isinstance(candidates, (int, np.integer)) and candidates >= n):
        raise InputError(f"candidates: expected a whole number of at least the poses ({n}), got {candidates!r}")
    _check_noise(sigma_p, sigma_r, n_holdout)
    keep = np.zeros((0, robot.n_joints)) if keep is None else np.asarray(keep, dtype=float)
    if keep.ndim != 2 or keep.shape[1] != robot.n_joints or not np.all(np.isfinite(keep)):
        raise InputError(f"keep: expected finite joints of shape (K, {robot.n_joints}), got {keep.shape}")
    seed = resolve_seed(rng)
    gen = np.random.default_rng(seed)

    report(0.0, "candidates")
    Q, drawn = feasible_configurations(robot, candidates, gen, constraints)
    if len(Q) < n:
        probe = random_configurations(robot, 2000, gen, limits=constraints.joint_limits(robot))
        passing = ", ".join(f"{k} {100 * np.mean(v):.3g}%" for k, v in
                            constraints.masks(robot, probe).items() if k != "limits")
        raise InputError(f"the constraints leave {len(Q)} feasible configurations in {drawn} random "
                         f"draws within the joint limits; {n} poses are needed (configurations "
                         f"meeting each constraint: {passing})")
    Qh, _ = feasible_configurations(robot, n_holdout, gen, constraints)
    _, J = identification_jacobian(robot, Q, orientation=orientation)
    Jall = weighted_jacobian(robot, Q, robot.param_names, sigma_p=sigma_p, sigma_r=sigma_r,
                             orientation=orientation, J=J)
    ident = identifiability(robot, None, _candidates(robot, free, fix), J=_compress(Jall))
    names = ident.identified
    if not names:
        raise InputError("the candidate configurations identify no parameter")
    rows = 6 if orientation else 3
    if (n + len(keep)) * rows < len(names):
        raise InputError(f"{n + len(keep)} poses give {(n + len(keep)) * rows} equations for "
                         f"{len(names)} identifiable parameters; plan at least "
                         f"{-(-len(names) // rows) - len(keep)} poses")
    idx = [robot.param_names.index(nm) for nm in names]
    Jw = Jall[:, :, idx]
    scale = np.sqrt(np.mean(np.sum(Jw ** 2, axis=1), axis=0))
    U = Jw / scale
    Uk = None
    if len(keep):
        Uk = weighted_jacobian(robot, keep, names, sigma_p=sigma_p, sigma_r=sigma_r,
                               orientation=orientation) / scale
    _, Jh = identification_jacobian(robot, Qh, orientation=False)
    Jh = Jh[:, :, idx]
    Js = Jh / scale
    H = np.einsum("hri,hrj->ij", Js, Js) / len(Qh)

    with span(0.05, 0.15 if bound else 0.8, "choosing"):
        chosen, exchanges = design_search(U, n, U_keep=Uk, criterion=criterion, H=H)
    q = Q[chosen]
    moves = 0
    report(0.15 if bound else 0.8, "refining")
    if refine:
        def U_of(qc):
            return weighted_jacobian(robot, qc, names, sigma_p=sigma_p, sigma_r=sigma_r,
                                     orientation=orientation) / scale
        q, moves = refine_design(robot, q, U_of, constraints, gen, U_keep=Uk, criterion=criterion, H=H)
    Jd = weighted_jacobian(robot, np.vstack([keep, q]), names, sigma_p=sigma_p, sigma_r=sigma_r,
                           orientation=orientation)
    Ustack = (Jd / scale).reshape(-1, len(names))
    M = Ustack.T @ Ustack
    rms, mean, _ = _accuracy(Jd, Jh)
    value = _criterion_value(M, criterion, None if criterion == "A" else H)
    efficiency = rms_floor = None
    if bound:  # over the candidates and the plan's own poses (refined ones are off the grid)
        Ub = np.concatenate([U, Jd[len(keep):] / scale])
        with span(0.2, 0.6 if criterion != "I" else 1.0, "bounding"):
            floor, rms_floor = _rms_floor(Ub, n, Uk, H)
        with span(0.6, 1.0, "bounding"):
            own = floor if criterion == "I" else design_bound(Ub, n, U_keep=Uk, criterion=criterion, H=H)
        efficiency = own.efficiency(value, len(names))
    return PlanResult(q=q, kept=keep, criterion=criterion, value=value,
                      log_det=_criterion_value(M, "D", None),
                      observability=observability_indices(Ustack, len(Jd)),
                      predicted_rms=rms, predicted_mean=mean, identified=tuple(names),
                      unidentifiable=dict(ident.unidentifiable), seed=seed,
                      n_candidates=len(Q), n_drawn=drawn, exchanges=exchanges, moves=moves,
                      sigma_p=sigma_p, sigma_r=sigma_r, orientation=orientation,
                      efficiency=efficiency, rms_floor=rms_floor, elapsed_s=time.perf_counter() - t0)


# -- joint files -------------------------------------------------------------------------------
def read_joints(path, robot, *, joint_unit="rad") -> np.ndarray:
    """Joint configurations from a CSV file with the robot's joint columns (``q1..qn``);
    other columns (a measurement file's ``x, y, z``) are ignored. Validated where every CSV
    is (:func:`kinecal.formats._data.read_joint_table`, docs/reliability.md); joints outside the
    limits, or in a unit that looks wrong (degrees read as radians), give a
    :class:`~kinecal.formats._validate.KinecalWarning`, as in a measurement file.

    Returns
    -------
    q : array, shape (M, n), SI units
    """
    q, lines = read_joint_table(path, robot, joint_unit=joint_unit)
    for w in joint_warnings(path, robot, q, lines, joint_unit=joint_unit):
        warn(w)
    return q


def write_joints(path, robot, q) -> None:
    """Write configurations as CSV with the robot's joint columns, SI units, atomically."""
    buf = io.StringIO()
    buf.write(",".join(robot.joint_names) + "\n")
    for row in np.asarray(q, dtype=float):
        buf.write(",".join(repr(float(v)) for v in row) + "\n")
    write_atomic(path, buf.getvalue())
