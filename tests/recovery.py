"""Noise-free recovery, shared by the tests that need it: perturb what the poses identify,
fit noise-free measurements of the perturbed arm, and measure how far the fit is off."""

import math
import warnings

import numpy as np

import kinecal


def noise_free_recovery(robot, rng, n_poses=60, n_check=20):
    """The largest position error (m) of the calibrated model against the truth at
    ``n_check`` random configurations, and the identifiability the truth was drawn from.

    The truth perturbs every parameter that ``n_poses`` random poses identify, uniformly
    within +-0.2 deg or +-2 mm; every draw comes from ``rng``.
    """
    q = kinecal.random_configurations(robot, n_poses, rng)
    ident = kinecal.identifiability(robot, kinecal.simulate_measurements(robot, q, rng))
    names = list(ident.identified)
    angle = np.array([robot.is_angle[robot.index(n)] for n in names])
    delta = rng.uniform(-1.0, 1.0, len(names)) * np.where(angle, math.radians(0.2), 2e-3)
    truth = robot.with_params(robot.params[[robot.index(n) for n in names]] + delta, names)
    data = kinecal.simulate_measurements(truth, q, rng, noise=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = kinecal.calibrate(robot, data)
    qh = kinecal.random_configurations(robot, n_check, rng)
    err = kinecal.forward_kinematics(res.robot, qh)[:, :3, 3] - kinecal.forward_kinematics(truth, qh)[:, :3, 3]
    return float(np.abs(err).max()), ident
