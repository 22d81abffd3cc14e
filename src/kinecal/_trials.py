"""Repeatable simulated trials of a tracker calibration (tests and benchmarks share them)."""

from __future__ import annotations

import warnings

import numpy as np

from ._identify import calibrate
from ._kinematics import forward_kinematics
from ._simulate import random_configurations, simulate_measurements, tracker_cell


def tracker_trial(seed, *, poses=120, noise=0.025e-3, outliers=0, outlier_size=3e-3, held_out=500,
                  robot="ur10e", **options):
    """One simulated tracker calibration (see :func:`kinecal._simulate.tracker_cell`).

    Calibrates with ``options`` (passed to :func:`kinecal.calibrate`) and with an oracle:
    Levenberg-Marquardt over the same identifiable subset, without the bad rows, started at
    the truth. Errors are against the noise-free truth at ``held_out`` random poses.

    Returns
    -------
    dict with held-out mean errors (mm) ``given_mm``, ``ours_mm``, ``oracle_mm``, the true
    and the flagged bad rows, the identified count and the result
    """
    rng = np.random.default_rng(seed)
    given, actual = tracker_cell(rng, robot=robot)
    q = random_configurations(given, poses, rng)
    qh = random_configurations(given, held_out, rng)
    data = simulate_measurements(actual, q, rng, noise=noise, outliers=outliers, outlier_size=outlier_size)
    truth = forward_kinematics(actual, qh)[:, :3, 3]

    def held(robot):
        return float(np.linalg.norm(forward_kinematics(robot, qh)[:, :3, 3] - truth, axis=1).mean() * 1e3)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ours = calibrate(given, data, **options)
        good = np.setdiff1d(np.arange(poses), data.meta["outliers"])
        oracle = calibrate(given, data.subset(good), free=list(ours.identified), register=False)
    return {"seed": seed, "given_mm": held(given), "ours_mm": held(ours.robot),
            "oracle_mm": held(oracle.robot), "bad_rows": [int(i) for i in data.meta["outliers"]],
            "flagged": list(ours.outliers), "identified": len(ours.identified), "result": ours,
            "given": given, "actual": actual}
