"""Rotations and rigid transforms (``kinecal.model._transforms``): rotation vector <-> matrix
round trips at every angle (near 0 and near pi included), roll-pitch-yaw, Kabsch on exact data
and its refusal of points that are not finite, the inverse left Jacobian of SO(3) against
central differences, and the batch shapes (batch axis first) each function keeps."""
import math

import numpy as np
import pytest

from kinecal.model._transforms import (invert_transform, kabsch, left_jacobian_inverse,
                                       matrix_from_axis_angle, matrix_from_rotvec, matrix_from_rpy,
                                       rotvec_from_matrix, rpy_from_matrix, skew, transform_from)

SEED = 20261217  # every draw below comes from a generator seeded here


def _unit(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _is_rotation(R, tol=1e-12):
    eye = np.broadcast_to(np.eye(3), R.shape)
    return (np.allclose(np.swapaxes(R, -1, -2) @ R, eye, atol=tol)
            and np.allclose(np.linalg.det(R), 1.0, atol=tol))


# angles (rad) that exercise each branch of the log: the series near 0, the middle, and the
# axis from the symmetric part near pi (the branch switches at pi - 1e-3)
ANGLES = [0.0, 1e-12, 1e-9, 1e-7, 1e-6, 2e-6, 1e-3, 0.5, 1.0, 2.0, 3.0,
          math.pi - 2e-3, math.pi - 1e-3, math.pi - 1e-5, math.pi - 1e-9, math.pi]


@pytest.mark.parametrize("angle", ANGLES)
def test_rotvec_matrix_round_trip_at_every_angle(angle):
    rng = np.random.default_rng([SEED, ANGLES.index(angle)])
    axes = _unit(rng, 50)
    r = axes * angle
    R = matrix_from_rotvec(r)
    assert _is_rotation(R)
    back = rotvec_from_matrix(R)
    assert np.all(np.linalg.norm(back, axis=1) <= math.pi + 1e-12)
    # the same rotation (at pi, r and -r are one rotation: compare the matrices), and the
    # same vector wherever the rotation has only one vector
    assert np.allclose(matrix_from_rotvec(back), R, atol=1e-12)
    if angle < math.pi - 1e-6:
        assert np.allclose(back, r, atol=1e-9)
    else:
        assert np.allclose(np.abs(np.sum(back * axes, axis=1)), np.linalg.norm(back, axis=1), atol=1e-6)


def test_rotvec_agrees_with_rodrigues_about_a_fixed_axis():
    rng = np.random.default_rng(SEED)
    axis = _unit(rng, 1)[0]
    angle = rng.uniform(-math.pi, math.pi, size=20)
    assert np.allclose(matrix_from_rotvec(axis * angle[:, None]), matrix_from_axis_angle(axis, angle),
                       atol=1e-14)


def test_matrix_to_rotvec_to_matrix_on_random_rotations():
    rng = np.random.default_rng(SEED + 1)
    r = _unit(rng, 200) * rng.uniform(0.0, math.pi, size=(200, 1))
    R = matrix_from_rotvec(r)
    assert np.allclose(matrix_from_rotvec(rotvec_from_matrix(R)), R, atol=1e-12)


def test_rpy_is_z_y_x_and_round_trips_away_from_gimbal_lock():
    rng = np.random.default_rng(SEED + 2)
    rpy = np.column_stack([rng.uniform(-math.pi, math.pi, 100),
                           rng.uniform(-math.pi / 2 + 1e-3, math.pi / 2 - 1e-3, 100),
                           rng.uniform(-math.pi, math.pi, 100)])
    R = matrix_from_rpy(rpy)
    assert _is_rotation(R)
    expected = (matrix_from_axis_angle([0, 0, 1], rpy[:, 2]) @ matrix_from_axis_angle([0, 1, 0], rpy[:, 1])
                @ matrix_from_axis_angle([1, 0, 0], rpy[:, 0]))
    assert np.allclose(R, expected, atol=1e-14)
    assert np.allclose(rpy_from_matrix(R), rpy, atol=1e-9)


@pytest.mark.parametrize("pitch", [math.pi / 2, -math.pi / 2])
def test_rpy_at_gimbal_lock_gives_the_same_rotation(pitch):
    R = matrix_from_rpy([0.3, pitch, -1.1])
    rpy = rpy_from_matrix(R)
    assert rpy[0] == 0.0 and abs(abs(rpy[1]) - math.pi / 2) < 1e-6
    assert np.allclose(matrix_from_rpy(rpy), R, atol=1e-9)


def test_kabsch_recovers_an_exact_rigid_transform():
    rng = np.random.default_rng(SEED + 3)
    T = transform_from(matrix_from_rotvec(_unit(rng, 1)[0] * 2.5), rng.normal(size=3))
    src = rng.normal(size=(12, 3))
    dst = src @ T[:3, :3].T + T[:3, 3]
    assert np.allclose(kabsch(src, dst), T, atol=1e-12)
    w = rng.uniform(0.5, 2.0, size=12)
    assert np.allclose(kabsch(src, dst, weights=w), T, atol=1e-12)
    assert _is_rotation(kabsch(src, dst)[:3, :3])


def test_kabsch_never_returns_a_reflection():
    rng = np.random.default_rng(SEED + 4)
    src = rng.normal(size=(10, 3))
    dst = src * np.array([1.0, 1.0, -1.0])  # the mirror image: the best rotation, not the mirror
    assert np.linalg.det(kabsch(src, dst)[:3, :3]) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan, 1e308])
def test_kabsch_refuses_points_that_are_not_finite(bad):
    """Points that are not finite, or so large that their products overflow (1e308 in both
    sets), raise at once: LAPACK's SVD of inf does not return."""
    rng = np.random.default_rng(SEED + 5)
    src = rng.normal(size=(6, 3))
    dst = src.copy()
    dst[2, 1] = bad
    if bad == 1e308:
        src[2, 1] = bad  # finite points whose cross-covariance overflows
    with np.errstate(invalid="ignore", over="ignore"), \
            pytest.raises(np.linalg.LinAlgError, match="not finite"):
        kabsch(src, dst)


def _log_of_perturbed(e, R):
    return rotvec_from_matrix(matrix_from_rotvec(e) @ R)


@pytest.mark.parametrize("angle", [0.0, 1e-7, 1e-3, 0.7, 2.0, 3.0])
def test_left_jacobian_inverse_against_central_differences(angle):
    rng = np.random.default_rng([SEED, 6, int(angle * 1000)])
    r = _unit(rng, 1)[0] * angle
    R = matrix_from_rotvec(r)
    h = 1e-6
    numeric = np.column_stack([(_log_of_perturbed(h * ei, R) - _log_of_perturbed(-h * ei, R)) / (2 * h)
                               for ei in np.eye(3)])
    assert np.allclose(left_jacobian_inverse(r), numeric, atol=1e-7)


def test_left_jacobian_inverse_is_continuous_at_the_series_switch():
    axis = np.array([0.0, 0.6, 0.8])
    below, above = left_jacobian_inverse(axis * (1e-6 * (1 - 1e-9))), left_jacobian_inverse(axis * 1e-6 * (1 + 1e-9))
    assert np.allclose(below, above, atol=1e-9)


def test_inverse_transform_composes_to_the_identity():
    rng = np.random.default_rng(SEED + 7)
    T = transform_from(matrix_from_rotvec(_unit(rng, 5) * 1.3), rng.normal(size=(5, 3)))
    assert np.allclose(T @ invert_transform(T), np.eye(4), atol=1e-12)
    assert np.allclose(invert_transform(T) @ T, np.eye(4), atol=1e-12)


def test_skew_is_the_cross_product():
    rng = np.random.default_rng(SEED + 8)
    v, u = rng.normal(size=(7, 3)), rng.normal(size=(7, 3))
    assert np.allclose((skew(v) @ u[..., None])[..., 0], np.cross(v, u), atol=1e-14)


@pytest.mark.parametrize("batch", [(), (1,), (4,), (2, 3)])
def test_batch_axis_first_shapes(batch):
    rng = np.random.default_rng(SEED + 9)
    r = rng.normal(size=batch + (3,))
    R = matrix_from_rotvec(r)
    assert R.shape == batch + (3, 3)
    assert rotvec_from_matrix(R).shape == batch + (3,)
    assert left_jacobian_inverse(r).shape == batch + (3, 3)
    assert skew(r).shape == batch + (3, 3)
    assert matrix_from_rpy(r).shape == batch + (3, 3)
    assert rpy_from_matrix(R).shape == batch + (3,)
    assert matrix_from_axis_angle([0, 0, 1], np.zeros(batch)).shape == batch + (3, 3)
    T = transform_from(R, r)
    assert T.shape == batch + (4, 4) and invert_transform(T).shape == batch + (4, 4)
    # each element of a batch is what it is alone
    flat = r.reshape(-1, 3)
    alone = np.array([matrix_from_rotvec(x) for x in flat]).reshape(batch + (3, 3))
    assert np.allclose(R, alone, rtol=0.0, atol=1e-15)
