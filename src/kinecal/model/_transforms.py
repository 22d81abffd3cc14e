"""Rotations and rigid transforms, batched with the batch axis first.

Conventions (see docs/conventions.md):

- rotation vector ``r = axis * angle``; ``R = exp([r]x)``;
- roll-pitch-yaw ``rpy = [roll, pitch, yaw]`` means ``R = Rz(yaw) Ry(pitch) Rx(roll)``;
- a pose is a 4x4 homogeneous matrix ``[[R, p], [0, 1]]``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

_EPS = 1e-12


def skew(v):
    """Skew-symmetric matrices of vectors.

    Parameters
    ----------
    v : array-like, shape (..., 3)

    Returns
    -------
    K : array, shape (..., 3, 3) with ``K @ u == cross(v, u)``
    """
    v = np.asarray(v, dtype=float)
    K = np.zeros(v.shape[:-1] + (3, 3))
    K[..., 0, 1] = -v[..., 2]
    K[..., 0, 2] = v[..., 1]
    K[..., 1, 0] = v[..., 2]
    K[..., 1, 2] = -v[..., 0]
    K[..., 2, 0] = -v[..., 1]
    K[..., 2, 1] = v[..., 0]
    return K


def matrix_from_axis_angle(axis: ArrayLike, angle: ArrayLike) -> np.ndarray:
    """Rotation by ``angle`` about a fixed unit ``axis`` (Rodrigues).

    Parameters
    ----------
    axis : array-like, shape (3,)
    angle : array-like, shape (...)

    Returns
    -------
    R : array, shape (..., 3, 3)
    """
    angle = np.asarray(angle, dtype=float)
    K = skew(np.asarray(axis, dtype=float))
    s = np.sin(angle)[..., None, None]
    c = np.cos(angle)[..., None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def matrix_from_rotvec(r: ArrayLike) -> np.ndarray:
    """Rotation matrices from rotation vectors.

    Parameters
    ----------
    r : array-like, shape (..., 3)

    Returns
    -------
    R : array, shape (..., 3, 3)
    """
    r = np.asarray(r, dtype=float)
    theta = np.linalg.norm(r, axis=-1)
    small = theta < 1e-8
    t = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(t) / t)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(t)) / t**2)
    K = skew(r)
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def rotvec_from_matrix(R: ArrayLike) -> np.ndarray:
    """Rotation vectors (the SO(3) log) of rotation matrices, robust near pi.

    Parameters
    ----------
    R : array-like, shape (..., 3, 3)

    Returns
    -------
    r : array, shape (..., 3), ``|r| <= pi``
    """
    R = np.asarray(R, dtype=float)
    shape = R.shape[:-2]
    R = R.reshape(-1, 3, 3)
    tr = np.trace(R, axis1=1, axis2=2)
    cos = np.clip((tr - 1.0) / 2.0, -1.0, 1.0)
    theta = np.arccos(cos)
    w = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=-1)
    sin = np.sin(theta)
    out = np.empty_like(w)
    small = theta < 1e-6
    out[small] = 0.5 * w[small] * (1.0 + theta[small, None] ** 2 / 6.0)
    mid = (~small) & (theta < np.pi - 1e-3)
    out[mid] = w[mid] * (theta[mid] / (2.0 * sin[mid]))[:, None]
    big = ~(small | mid)
    if np.any(big):
        # near pi: axis from the symmetric part, sign from the skew part
        Rb = R[big]
        B = (Rb + np.swapaxes(Rb, 1, 2)) / 2.0 - cos[big, None, None] * np.eye(3)
        idx = np.argmax(np.stack([B[:, 0, 0], B[:, 1, 1], B[:, 2, 2]], axis=-1), axis=-1)
        axis = B[np.arange(len(Rb)), idx]
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        sgn = np.sign(np.sum(axis * w[big], axis=-1))
        sgn[sgn == 0] = 1.0
        out[big] = axis * (sgn * theta[big])[:, None]
    return out.reshape(shape + (3,))


def left_jacobian_inverse(r):
    """Inverse of the left Jacobian of SO(3): ``d log(exp(e) X) / de`` at ``log X = r``.

    Parameters
    ----------
    r : array-like, shape (..., 3)

    Returns
    -------
    Jinv : array, shape (..., 3, 3)
    """
    r = np.asarray(r, dtype=float)
    theta = np.linalg.norm(r, axis=-1)
    small = theta < 1e-6
    t = np.where(small, 1.0, theta)
    coef = np.where(small, 1.0 / 12.0 + theta**2 / 720.0,
                    1.0 / t**2 - (1.0 + np.cos(t)) / (2.0 * t * np.sin(t)))
    K = skew(r)
    return np.eye(3) - 0.5 * K + coef[..., None, None] * (K @ K)


def matrix_from_rpy(rpy: ArrayLike) -> np.ndarray:
    """``R = Rz(yaw) Ry(pitch) Rx(roll)`` for ``rpy = [roll, pitch, yaw]``.

    Parameters
    ----------
    rpy : array-like, shape (..., 3)

    Returns
    -------
    R : array, shape (..., 3, 3)
    """
    rpy = np.asarray(rpy, dtype=float)
    return (matrix_from_axis_angle([0, 0, 1], rpy[..., 2])
            @ matrix_from_axis_angle([0, 1, 0], rpy[..., 1])
            @ matrix_from_axis_angle([1, 0, 0], rpy[..., 0]))


def rpy_from_matrix(R):
    """Inverse of :func:`matrix_from_rpy`, pitch in ``[-pi/2, pi/2]``.

    Parameters
    ----------
    R : array-like, shape (..., 3, 3)

    Returns
    -------
    rpy : array, shape (..., 3)
    """
    R = np.asarray(R, dtype=float)
    pitch = np.arcsin(np.clip(-R[..., 2, 0], -1.0, 1.0))
    gimbal = np.abs(R[..., 2, 0]) > 1.0 - 1e-12
    roll = np.where(gimbal, 0.0, np.arctan2(R[..., 2, 1], R[..., 2, 2]))
    yaw = np.where(gimbal, np.arctan2(-R[..., 0, 1], R[..., 1, 1]),
                   np.arctan2(R[..., 1, 0], R[..., 0, 0]))
    return np.stack([roll, pitch, yaw], axis=-1)


def transform_from(R, p):
    """Homogeneous transforms from rotations and translations.

    Parameters
    ----------
    R : array-like, shape (..., 3, 3)
    p : array-like, shape (..., 3)

    Returns
    -------
    T : array, shape (..., 4, 4)
    """
    R = np.asarray(R, dtype=float)
    p = np.asarray(p, dtype=float)
    shape = np.broadcast_shapes(R.shape[:-2], p.shape[:-1])
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def invert_transform(T):
    """Inverse of rigid transforms.

    Parameters
    ----------
    T : array-like, shape (..., 4, 4)

    Returns
    -------
    Tinv : array, shape (..., 4, 4)
    """
    T = np.asarray(T, dtype=float)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    return transform_from(Rt, -(Rt @ T[..., :3, 3:4])[..., 0])


def kabsch(src, dst, weights=None):
    """Rigid transform ``T`` minimising ``sum w |T src - dst|^2`` (Kabsch/Horn).

    Parameters
    ----------
    src, dst : array-like, shape (M, 3)
    weights : array-like, shape (M,), optional

    Returns
    -------
    T : array, shape (4, 4)
    """
    src = np.asarray(src, dtype=float)
    dst = np.asarray(dst, dtype=float)
    w = np.ones(len(src)) if weights is None else np.asarray(weights, dtype=float)
    w = w / w.sum()
    cs = w @ src
    cd = w @ dst
    H = (src - cs).T @ ((dst - cd) * w[:, None])
    if not np.all(np.isfinite(H)):  # LAPACK's SVD of inf never returns, and holds Ctrl-C
        raise np.linalg.LinAlgError("kabsch: the points are not finite (overflow)")
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0])
    R = Vt.T @ D @ U.T
    return transform_from(R, cd - R @ cs)


# -- lines in space ----------------------------------------------------------------------------
COMMON_NORMAL_TOL = 1e-9  # |z_{i-1} x z_i| below this: parallel axes (no unique common normal)


def common_normal(p1, z1, p2, z2, x_prev):
    """The DH ``x`` axis from line ``(p1, z1)`` to line ``(p2, z2)`` and the foot of the
    common normal on each line (for parallel lines: the foot of the perpendicular from
    ``p1``; for coincident lines: ``x_prev`` and ``p1``)."""
    n = np.cross(z1, z2)
    s = np.linalg.norm(n)
    if s > COMMON_NORMAL_TOL:
        x = n / s
        # p1 + t z1 + a x = p2 + u z2: solve for t, a, u
        t, a, u = np.linalg.solve(np.column_stack([z1, x, -z2]), p2 - p1)
        return x, p1 + t * z1, p2 + u * z2
    w = (p2 - p1) - ((p2 - p1) @ z1) * z1
    if np.linalg.norm(w) > COMMON_NORMAL_TOL:
        return w / np.linalg.norm(w), p1, p1 + w
    return x_prev, p1, p1
