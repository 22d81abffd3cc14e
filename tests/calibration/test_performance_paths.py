"""The fast paths give what the plain ones give (correctness only; timing is in benchmarks/).

- the chain compiled once per structure and re-evaluated at new values (``rebind``, the
  solver's inner loop) equals a new ``Robot`` from ``with_params``, and both equal the plain
  product of every element's 4x4 matrix;
- the identification Jacobian (column blocks, hand-written cross products) against central
  differences, every column, and the Jacobian of some columns against those of the whole;
- the identifiability on the QR factor of a tall Jacobian equals the one on the Jacobian;
- the registration that iterates numbers equals the one that built robots each iteration;
- a calibration through ``rebind`` equals one that rebuilds a ``Robot`` per evaluation;
- ``import kinecal`` is lazy (no numpy) and every public name still resolves;
- the walk's sines and cosines (from the half-angle tangent) equal numpy's to 5e-16.
"""

from __future__ import annotations

import numpy as np
import pytest

import kinecal
from kinecal.calibration import _identify
from kinecal.model import _kinematics
from kinecal.model._model import FRAME_PARAMS, element_matrix
from kinecal.model._transforms import rotvec_from_matrix

ROBOTS = ["ur5-seed", "puma560"]


def _robots():
    out = [kinecal.load_robot(n) for n in ROBOTS]
    rows = [dict(theta=0.1, d=0.3, a=0.0, alpha=np.pi / 2), dict(theta=0.0, d=0.2, a=0.4, alpha=0.0),
            dict(theta=0.0, d=0.0, a=0.3, alpha=-np.pi / 2)]
    out.append(kinecal.dh_robot(rows, "modified", name="mod-rpr",
                                joint_types=["revolute", "prismatic", "revolute"]))
    out.append(kinecal.dh_robot(rows, "standard", name="std-prr",
                                joint_types=["prismatic", "revolute", "revolute"]))
    return out


def _product_fk(robot, q):
    """Forward kinematics the plain way: the product of every element's matrix, per row."""
    out = []
    for qi in q:
        T = np.eye(4)
        for e in robot.elements:
            T = T @ element_matrix(e, e.value + (qi[e.joint] if e.joint >= 0 else 0.0))
        out.append(T)
    return np.array(out)


@pytest.fixture(scope="module")
def robots():
    return _robots()


def test_compiled_chain_equals_the_product_of_elements(robots):
    for i, robot in enumerate(robots):
        rng = np.random.default_rng(i)
        x = robot.params + rng.normal(0.0, 0.05, len(robot.params))
        q = kinecal.random_configurations(robot, 20, rng)
        ref = _product_fk(robot.with_params(x), q)
        np.testing.assert_allclose(kinecal.forward_kinematics(robot.with_params(x), q), ref,
                                   rtol=0, atol=1e-12, err_msg=robot.name)


def test_rebind_equals_with_params_exactly(robots):
    for i, robot in enumerate(robots):
        rng = np.random.default_rng(10 + i)
        x = robot.params + rng.normal(0.0, 0.05, len(robot.params))
        q = kinecal.random_configurations(robot, 50, rng)
        fast = _kinematics.rebind(robot, x)
        slow = robot.with_params(x)
        assert np.array_equal(kinecal.forward_kinematics(fast, q), kinecal.forward_kinematics(slow, q))
        Tf, Jf = kinecal.identification_jacobian(fast, q)
        Ts, Js = kinecal.identification_jacobian(slow, q)
        assert np.array_equal(Tf, Ts) and np.array_equal(Jf, Js)
        # the rebound chain keeps the robot's structure cache: a second robot of the same
        # structure but other values must not see the first one's values
        other = _kinematics.rebind(robot, robot.params)
        assert np.array_equal(kinecal.forward_kinematics(other, q), kinecal.forward_kinematics(robot, q))


def test_jacobian_against_central_differences_every_column(robots):
    h = 1e-6
    for i, robot in enumerate(robots):
        rng = np.random.default_rng(20 + i)
        x = robot.params + rng.normal(0.0, 0.02, len(robot.params))
        q = kinecal.random_configurations(robot, 8, rng)
        T, J = kinecal.identification_jacobian(_kinematics.rebind(robot, x), q)
        assert J.shape == (8, 6, len(x))
        for k in range(len(x)):
            xp, xm = x.copy(), x.copy()
            xp[k] += h
            xm[k] -= h
            Tp = kinecal.forward_kinematics(_kinematics.rebind(robot, xp), q)
            Tm = kinecal.forward_kinematics(_kinematics.rebind(robot, xm), q)
            dp = (Tp[:, :3, 3] - Tm[:, :3, 3]) / (2 * h)
            dphi = rotvec_from_matrix(Tp[:, :3, :3] @ np.swapaxes(Tm[:, :3, :3], 1, 2)) / (2 * h)
            np.testing.assert_allclose(J[:, :3, k], dp, atol=1e-8, err_msg=f"{robot.name} {k}")
            np.testing.assert_allclose(J[:, 3:, k], dphi, atol=1e-8, err_msg=f"{robot.name} {k}")
        _, Jp = kinecal.identification_jacobian(_kinematics.rebind(robot, x), q, orientation=False)
        assert np.array_equal(Jp, J[:, :3])


def test_identifiability_on_the_qr_factor_equals_on_the_jacobian():
    robot = kinecal.load_robot("ur5-seed")
    q = kinecal.random_configurations(robot, 300, 5)
    for orientation in (False, True):
        data = kinecal.simulate_measurements(robot, q, 6, orientation=orientation)
        _, J = kinecal.residuals(robot, data)
        R = _identify._column_equivalent(J)
        assert R.shape == (J.shape[1], J.shape[1])
        a = kinecal.identifiability(robot, data, J=J)
        b = kinecal.identifiability(robot, data, J=R)
        assert a.identified == b.identified
        assert a.unidentifiable == b.unidentifiable
        np.testing.assert_allclose(a.singular_values, b.singular_values, rtol=1e-9)
    small = J[:40]
    assert _identify._column_equivalent(small) is small


def test_identifiability_names_the_partners_by_least_squares():
    """The held parameters' partners, from the running QR factor, are the ones plain least
    squares on the admitted columns gives."""
    robot = kinecal.load_robot("ur5-seed")
    data = kinecal.simulate_measurements(robot, kinecal.random_configurations(robot, 30, 7), 8)
    _, J = kinecal.residuals(robot, data)
    ident = kinecal.identifiability(robot, data, J=J)
    names = list(robot.param_names)
    A = np.column_stack([J[:, names.index(n)] / np.linalg.norm(J[:, names.index(n)])
                         for n in ident.identified])
    checked = 0
    for n, why in ident.unidentifiable.items():
        if not why.startswith("indistinguishable from "):
            continue
        v = J[:, names.index(n)] / np.linalg.norm(J[:, names.index(n)])
        coef = np.linalg.lstsq(A, v, rcond=None)[0]
        assert np.linalg.norm(A @ coef - v) < 1e-8
        top = ident.identified[int(np.argmax(np.abs(coef)))]
        assert why.split("from ")[1].split(", ")[0] == top, (n, why, top)
        checked += 1
    assert checked >= 3


def _register_by_robots(robot, data, estimate_tool=True, iterations=20):
    """The registration as first written: a new robot per step (the reference)."""
    r = robot
    for _ in range(iterations):
        flange = kinecal.forward_kinematics(r.with_frame("base", np.eye(4)).with_frame("tool", np.eye(4)), data.q)
        t = r.frame("tool")[:3, 3]
        B = _identify._kabsch(flange[:, :3, :3] @ t + flange[:, :3, 3], data.position)
        r_new = r.with_frame("base", B)
        if estimate_tool:
            A = (B[:3, :3] @ flange[:, :3, :3]).reshape(-1, 3)
            b = (data.position - B[:3, 3] - flange[:, :3, 3] @ B[:3, :3].T).ravel()
            Tt = r.frame("tool")
            Tt[:3, 3] = np.linalg.lstsq(A, b, rcond=None)[0]
            r_new = r_new.with_frame("tool", Tt)
        done = np.allclose(r_new.params, r.params, atol=1e-12)
        r = r_new
        if done:
            break
    return r


@pytest.mark.parametrize("estimate_tool", [True, False])
def test_registration_equals_the_robot_per_step_reference(estimate_tool):
    robot = kinecal.load_robot("ur5-seed")
    true = kinecal.random_robot(robot, 3, base_length_sigma=0.2, base_angle_sigma=0.5)
    data = kinecal.simulate_measurements(true, kinecal.random_configurations(robot, 40, 4), 5, noise=1e-4)
    fast = kinecal.register_frames(robot, data, estimate_tool=estimate_tool)
    slow = _register_by_robots(robot, data, estimate_tool)
    names = [f"{f}.{k}" for f in ("base", "tool") for k in FRAME_PARAMS]
    np.testing.assert_array_equal([fast.param(n) for n in names], [slow.param(n) for n in names])
    np.testing.assert_array_equal(fast.params, slow.params)


def test_calibration_through_rebind_equals_rebuilding_robots(monkeypatch):
    robot = kinecal.load_robot("ur5-seed")
    true = kinecal.random_robot(robot, 11)
    data = kinecal.simulate_measurements(true, kinecal.random_configurations(robot, 60, 12), 13, noise=5e-5)
    fast = kinecal.calibrate(robot, data)
    monkeypatch.setattr(_identify, "rebind", lambda r, x: r.with_params(x))
    slow = kinecal.calibrate(robot, data)
    assert fast.identified == slow.identified
    np.testing.assert_array_equal(fast.robot.params, slow.robot.params)
    assert fast.nfev == slow.nfev


def test_import_is_lazy_and_every_public_name_resolves():
    import subprocess
    import sys
    code = ("import sys, kinecal; assert 'numpy' not in sys.modules, 'numpy imported'; "
            "names = [n for n in kinecal.__all__ if getattr(kinecal, n, None) is None]; "
            "assert not names, names; assert sorted(dir(kinecal)) == dir(kinecal); print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        kinecal.not_a_name  # noqa: B018


def test_walk_sines_and_cosines_from_the_half_angle_tangent():
    v = np.concatenate([np.linspace(-4 * np.pi, 4 * np.pi, 200001),
                        [np.pi, -np.pi, 2 * np.pi, 0.0, 1e-300, -1e-12, np.pi / 2, np.nextafter(np.pi, 4.0)]])
    s, c = _kinematics._sin_cos(v)
    np.testing.assert_allclose(s, np.sin(v), rtol=0, atol=5e-16)
    np.testing.assert_allclose(c, np.cos(v), rtol=0, atol=5e-16)
    np.testing.assert_allclose(s * s + c * c, 1.0, rtol=0, atol=1e-15)


def test_jacobian_of_some_columns_equals_those_columns_of_the_whole(robots):
    for i, robot in enumerate(robots):
        rng = np.random.default_rng(40 + i)
        q = kinecal.random_configurations(robot, 30, rng)
        T, J = kinecal.identification_jacobian(robot, q)
        E = J.shape[-1]
        for cols in ([0], [E - 1, 3, 0], list(rng.permutation(E)[: E // 2]), list(range(E))):
            Tc, Jc = kinecal.identification_jacobian(robot, q, columns=cols)
            assert Jc.shape == (30, 6, len(cols)) and np.array_equal(Tc, T)
            np.testing.assert_allclose(Jc, J[:, :, cols], rtol=0, atol=1e-15)
        data = kinecal.simulate_measurements(robot, q, rng, orientation=True)
        cols = list(rng.permutation(E)[:5])
        r, Jr = kinecal.residuals(robot, data)
        rc, Jrc = kinecal.residuals(robot, data, columns=cols)
        assert np.array_equal(r, rc)
        np.testing.assert_allclose(Jrc, Jr[:, cols], rtol=0, atol=1e-9 * np.abs(Jr).max())
