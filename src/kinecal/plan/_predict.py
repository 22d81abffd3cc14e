"""Accuracy prediction: the noise-weighted Jacobian of a pose set and the held-out error it predicts.

The predicted held-out error of the calibrated model at a configuration ``h`` is
``sqrt(trace(J_p(h) C J_p(h)^T))`` with ``C = (J_w^T J_w)^-1`` the covariance of the
identified parameters (``J_w`` the noise-weighted Jacobian of the pose set).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .._errors import InputError
from ..calibration._identifiability import identifiability
from ..model._kinematics import identification_jacobian
from ._constraints import Constraints, feasible_configurations
from ._design import _criterion_value, _rms_floor, observability_indices

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..model._model import Robot

DEFAULT_SIGMA_P = 2.5e-5            # m per axis: a laser tracker
DEFAULT_SIGMA_R = math.radians(0.01)  # rad per axis: a 6-D tracker probe
CHI3_MEAN = 2.0 * math.sqrt(2.0 / math.pi)  # E|z| for z ~ N(0, I_3)


@dataclass(frozen=True)
class Noise:
    """The measurements a pose set will give: their noise per axis and what they measure.

    Attributes
    ----------
    sigma_p : float, m per position axis (default 0.025 mm: a laser tracker)
    sigma_r : float, rad per orientation axis (default 0.01 degree: a 6-D tracker probe)
    orientation : bool, full-pose measurements (position only by default)
    """

    sigma_p: float = DEFAULT_SIGMA_P
    sigma_r: float = DEFAULT_SIGMA_R
    orientation: bool = False

    def __post_init__(self):
        for k in ("sigma_p", "sigma_r"):
            v = getattr(self, k)
            if not (v > 0 and math.isfinite(v)):
                raise InputError(f"{k}: the noise must be positive, got {v!r}")

    @property
    def rows(self) -> int:
        """Equations per pose: 3 (position) or 6 (with orientation)."""
        return 6 if self.orientation else 3


def weighted_jacobian(robot, q, names, noise, *, J=None):
    """The noise-weighted identification Jacobian over ``names``.

    Parameters
    ----------
    q : array, shape (M, n_joints)
    noise : Noise
    J : array, shape (M, 6, E), optional, the identification Jacobian at ``q`` (with
        orientation rows where ``noise.orientation``)

    Returns
    -------
    Jw : array, shape (M, 3, p) or (M, 6, p) with orientation: position rows over
        ``sigma_p``, orientation rows over ``sigma_r``
    """
    if J is None:
        _, J = identification_jacobian(robot, q, orientation=noise.orientation)
    all_names = robot.param_names
    idx = [all_names.index(n) for n in names]
    Jw = J[:, :noise.rows][:, :, idx].copy()
    Jw[:, :3] /= noise.sigma_p
    if noise.orientation:
        Jw[:, 3:] /= noise.sigma_r
    return Jw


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
    rms_floor: float | None = None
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


def predict_accuracy(robot: Robot, q: ArrayLike, *, holdout: np.ndarray | None = None, n_holdout: int = 2000,
                     rng: np.random.Generator | int | None = None, free: Sequence[str] | None = None,
                     fix: Sequence[str] = (), noise: Noise | None = None, constraints: Constraints | None = None,
                     candidates: int | None = None) -> Accuracy:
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
    noise : Noise, the measurements' noise and whether they include orientation (default
        ``Noise()``: position only, 0.025 mm)
    constraints : Constraints, where the held-out configurations (and candidates) may be
    candidates : int, optional, also bound what any set of as many poses could predict: draw
        that many feasible configurations and give the ``rms_floor``
    """
    q = np.asarray(q, dtype=float)
    constraints = constraints or Constraints()
    noise = noise or Noise()
    check_holdout(n_holdout)
    if candidates is not None and not (isinstance(candidates, (int, np.integer)) and candidates >= 0):
        raise InputError(f"candidates: expected a whole number, zero or more, got {candidates!r}")
    gen = np.random.default_rng(rng)
    if holdout is None:
        holdout, drawn = feasible_configurations(robot, n_holdout, gen, constraints)
        if not len(holdout):
            raise InputError(f"no configuration in {drawn} random draws within the joint limits "
                             "meets the constraints: nowhere to predict the error")
    _, J = identification_jacobian(robot, q, orientation=noise.orientation)
    names = _candidates(robot, free, fix)
    Jall = weighted_jacobian(robot, q, robot.param_names, noise, J=J)
    ident = identifiability(robot, None, names, J=_compress(Jall))
    Jw = weighted_jacobian(robot, q, ident.identified, noise, J=J)
    _, Jh = identification_jacobian(robot, holdout, orientation=noise.orientation)
    idx = [robot.param_names.index(n) for n in ident.identified]
    rms, mean, std = _accuracy(Jw, Jh[:, :3, idx])
    Wh = weighted_jacobian(robot, holdout, ident.identified, noise, J=Jh)
    scale = np.sqrt(np.mean(np.sum(Wh ** 2, axis=1), axis=0))
    Ws = Jw / scale
    U = Ws.reshape(-1, len(idx))
    M = U.T @ U
    floor, Qc = None, ()
    if candidates:
        Qc, _ = feasible_configurations(robot, candidates, gen, constraints)
        Uc = weighted_jacobian(robot, Qc, ident.identified, noise) / scale
        Js = Jh[:, :3, idx] / scale
        H = np.einsum("hri,hrj->ij", Js, Js) / len(holdout)
        floor = _rms_floor(np.concatenate([Uc, Ws]), len(q), None, H)[1]
    return Accuracy(rms, mean, std, ident.identified, dict(ident.unidentifiable),
                    _criterion_value(M, "D", None), observability_indices(U, len(q)), floor, len(Qc))


def check_holdout(n_holdout):
    """``n_holdout``, checked: a positive whole number of held-out configurations."""
    if not (isinstance(n_holdout, (int, np.integer)) and n_holdout >= 1):
        raise InputError(f"holdout: expected a positive whole number of configurations, got {n_holdout!r}")
    return n_holdout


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
