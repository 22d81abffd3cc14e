"""Compensation on a simulated UR-like arm whose axes 2, 3, 4 are off-parallel by ~0.01 deg.

The "real" arm is the nominal ``ur5e`` with Gaussian errors on every joint parameter
(0.5 mm, 0.05 deg), its links 2 and 3 tilted by 0.01 deg about x and y (``alpha``, Hayati
``beta``), and a base and tool off by 1 mm, 0.1 deg. A noise-free full-pose calibration
from 50 seeded configurations gives the calibrated model; 100 seeded joint targets away
from singularities (condition number of the scaled joint Jacobian below 30) are then
compensated, and the real arm is sent to the corrected joints.

Prints the real arm's error at the targets before and after compensation (position mm,
orientation deg), the solver's statuses and iterations, and the time for a large batch.

Run: ``.venv/bin/python benchmarks/compensation.py [SEED]``
"""

import sys
import time
import warnings

import numpy as np

import kinecal
from kinecal.compensation import compensate
from kinecal.model import joint_jacobian, rotvec_from_matrix

TILT = np.radians(0.01)


def real_arm(nominal, rng):
    arm = kinecal.random_robot(nominal, rng, length_sigma=5e-4, angle_sigma=np.radians(0.05),
                               base_length_sigma=1e-3, base_angle_sigma=np.radians(0.1))
    names = ["alpha2", "beta2", "alpha3", "beta3"]
    return arm.with_params([arm.param(n) + s * TILT for n, s in zip(names, (1, 1, -1, 1))], names)


def well_conditioned(robot, n, rng, limit=30.0, length_scale=0.1):
    q = kinecal.random_configurations(robot, 4 * n, rng)
    _, J = joint_jacobian(robot, q)
    J[:, 3:] *= length_scale
    s = np.linalg.svd(J, compute_uv=False)
    keep = q[s[:, 0] / s[:, -1] < limit]
    if len(keep) < n:
        raise RuntimeError("too few well-conditioned targets; draw more")
    return keep[:n]


def pose_errors(A, B):
    dp = np.linalg.norm(A[:, :3, 3] - B[:, :3, 3], axis=1)
    da = np.linalg.norm(rotvec_from_matrix(A[:, :3, :3] @ np.swapaxes(B[:, :3, :3], 1, 2)), axis=1)
    return dp * 1e3, np.degrees(da)


def main(seed=2026):
    rng = np.random.default_rng(seed)
    nominal = kinecal.load_robot("ur5e")
    real = real_arm(nominal, rng)
    data = kinecal.simulate_measurements(real, kinecal.random_configurations(nominal, 50, rng), orientation=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cal = kinecal.calibrate(nominal, data)
    print(f"seed {seed}: calibration rank {cal.rank}, fit max {cal.summary()['max_mm']:.2e} mm")
    targets = well_conditioned(nominal, 100, rng)
    wanted = kinecal.forward_kinematics(nominal, targets)
    before = pose_errors(kinecal.forward_kinematics(real, targets), wanted)
    t0 = time.perf_counter()
    comp = compensate(cal.robot, nominal, targets)
    dt = time.perf_counter() - t0
    after = pose_errors(kinecal.forward_kinematics(real, comp.q), wanted)
    print(f"uncompensated: mean {before[0].mean():.4f} mm  max {before[0].max():.4f} mm  "
          f"mean {before[1].mean():.5f} deg  max {before[1].max():.5f} deg")
    print(f"compensated:   mean {after[0].mean():.2e} mm  max {after[0].max():.2e} mm  "
          f"mean {after[1].mean():.2e} deg  max {after[1].max():.2e} deg")
    st = {s: int(np.sum(comp.status == s)) for s in np.unique(comp.status)}
    print(f"statuses {st}; iterations max {comp.iterations.max()}, mean {comp.iterations.mean():.2f}; "
          f"largest correction {np.degrees(np.abs(comp.q - targets).max()):.4f} deg; {dt * 1e3:.1f} ms")
    big = kinecal.random_configurations(nominal, 10000, rng)
    t0 = time.perf_counter()
    c = compensate(cal.robot, nominal, big)
    print(f"10000 random targets: {time.perf_counter() - t0:.2f} s; "
          + ", ".join(f"{s} {int(np.sum(c.status == s))}" for s in np.unique(c.status)))
    far = c.status == "out of reach"
    elbow = np.abs(np.remainder(big[far, 2] + np.pi / 2, np.pi) - np.pi / 2)  # from straight
    print(f"out of reach with the elbow within 10 deg of straight: {np.mean(elbow < np.radians(10)):.0%}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2026)
