"""kinecal's Levenberg-Marquardt (``_lm``) reaches the minimum scipy's MINPACK ``lm`` reaches,
the chi-square quantile (``_chi2``) equals scipy's, and a default calibration imports neither
``scipy.optimize`` nor ``scipy.special``."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
from scipy.optimize import least_squares

import kinecal
from kinecal.calibration._lm import levenberg_marquardt


def _problems():
    t = np.linspace(0.0, 4.0, 40)
    y = 2.5 * np.exp(-1.3 * t) + 0.4 * np.sin(2.0 * t) + np.random.default_rng(0).normal(0, 1e-3, 40)
    yield ("exp-sine", lambda x: x[0] * np.exp(-x[1] * t) + x[2] * np.sin(x[3] * t) - y,
           lambda x: np.column_stack([np.exp(-x[1] * t), -x[0] * t * np.exp(-x[1] * t),
                                      np.sin(x[3] * t), x[2] * t * np.cos(x[3] * t)]),
           np.array([1.0, 1.0, 0.1, 1.9]))
    # Rosenbrock as residuals, badly scaled start
    yield ("rosenbrock", lambda x: np.array([10.0 * (x[1] - x[0] ** 2), 1.0 - x[0]]),
           lambda x: np.array([[-20.0 * x[0], 10.0], [-1.0, 0.0]]), np.array([-1.2, 1.0]))
    # a calibration-shaped problem: linear in parameters of very different scales
    rng = np.random.default_rng(1)
    A = rng.normal(size=(300, 12)) * np.logspace(-3, 2, 12)
    x_true = rng.normal(size=12)
    b = A @ x_true + rng.normal(0, 1e-4, 300)
    yield ("scaled-linear", lambda x: A @ x - b, lambda x: A, np.zeros(12))


def test_same_minimum_as_minpack():
    for name, f, J, x0 in _problems():
        ours = levenberg_marquardt(f, J, x0)
        ref = least_squares(f, x0, jac=J, method="lm", x_scale="jac", ftol=1e-15, xtol=1e-15, gtol=1e-15)
        assert ours.success, (name, ours.message)
        assert ours.cost <= ref.cost * (1 + 1e-9) + 1e-28, (name, ours.cost, ref.cost)
        np.testing.assert_allclose(ours.x, ref.x, rtol=1e-7, atol=1e-9, err_msg=name)
        assert ours.nfev <= 100 * (len(x0) + 1)


def test_evaluation_limit_is_reported():
    name, f, J, x0 = next(iter(_problems()))
    out = levenberg_marquardt(f, J, x0, max_nfev=3)
    assert out.status == 0 and not out.success and out.nfev <= 3 + 1
    assert "maximum number of function evaluations" in out.message


def test_jacobian_asked_only_where_the_last_residuals_were():
    name, f, J, x0 = list(_problems())[1]
    last = {}

    def fun(x):
        last["x"] = x.copy()
        return f(x)

    def jac(x):
        assert np.array_equal(x, last["x"])
        return J(x)
    assert levenberg_marquardt(fun, jac, x0).success


def test_a_default_calibration_does_not_import_scipy_optimize(tmp_path):
    robot = kinecal.load_robot("ur5-seed")
    data = kinecal.simulate_measurements(kinecal.random_robot(robot, 3),
                                         kinecal.random_configurations(robot, 40, 4), 5, noise=5e-5)
    path = tmp_path / "m.csv"
    kinecal.write_measurements(path, data)
    code = ("import sys, kinecal; r = kinecal.load_robot('ur5-seed'); "
            f"d = kinecal.read_measurements({str(path)!r}, r); res = kinecal.calibrate(r, d); "
            "assert res.success; print('scipy.optimize' in sys.modules, 'scipy.special' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False False"


def test_chi_square_quantile_equals_scipys():
    from scipy.special import chdtri

    from kinecal.calibration._chi2 import chi2_isf, chi2_sf
    for k in range(1, 13):
        for q in (0.5, 0.05, 1e-4, 1e-8, 1e-12):
            x = chi2_isf(q, k)
            assert abs(x - chdtri(k, q)) <= 1e-12 * x, (k, q)
            assert abs(chi2_sf(x, k) - q) <= 1e-12 * q
    np.testing.assert_array_equal(chi2_isf(1e-4, np.array([3, 6, 3])),
                                  [chi2_isf(1e-4, 3), chi2_isf(1e-4, 6), chi2_isf(1e-4, 3)])
