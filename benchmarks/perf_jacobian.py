"""The identification Jacobian (6 rows x every parameter) for 1,000 configurations: kinecal's
analytic one against central differences and against Pinocchio's joint Jacobians.

- kinecal: ``identification_jacobian(robot, q)``, shape ``(M, 6, E)``, one batched call;
- central differences: ``2 E`` batched forward kinematics of kinecal (step 1e-6), the
  orientation rows through the SO(3) log; the largest difference is reported;
- Pinocchio: ``computeFrameJacobian`` (``LOCAL_WORLD_ALIGNED``, the measured frame) per
  configuration. It differentiates by the ``n`` joint values only; kinecal's columns of the
  joint-driven parameters (``<joint>.offset``, ``theta_i``) are the same derivatives, and are
  compared to it. Pinocchio has no derivative by the other ``E - n`` constant parameters.

    .venv/bin/python benchmarks/perf_jacobian.py         # the table in docs/performance.md

``--regressor 20000`` (the default; 0 leaves it out): a second table at that many
configurations, kinecal's whole identification Jacobian (6 x E, compiled and numpy paths)
against Pinocchio's kinematic regressor (``computeFrameKinematicRegressor`` after
``forwardKinematics``, per configuration: the derivative of the frame's placement by every
joint placement, 6 x 6n), its counterpart for calibration.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

import _bench as B
import kinecal
from kinecal.model import preferring, rebind, rotvec_from_matrix
from perf_fk import cases, pinocchio_chain

SEED = 20261215
STEP = 1e-6


def central_differences(robot, q):
    x = robot.params
    E = len(x)
    J = np.empty((len(q), 6, E))
    for k in range(E):
        xp, xm = x.copy(), x.copy()
        xp[k] += STEP
        xm[k] -= STEP
        Tp = kinecal.forward_kinematics(rebind(robot, xp), q)
        Tm = kinecal.forward_kinematics(rebind(robot, xm), q)
        J[:, :3, k] = (Tp[:, :3, 3] - Tm[:, :3, 3]) / (2 * STEP)
        J[:, 3:, k] = rotvec_from_matrix(Tp[:, :3, :3] @ np.swapaxes(Tm[:, :3, :3], 1, 2)) / (2 * STEP)
    return J


def pinocchio_jacobians(pin, model, fid):
    data = model.createData()
    frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def jac(q):
        out = np.empty((len(q), 6, model.nv))
        for i, qi in enumerate(q):
            out[i] = pin.computeFrameJacobian(model, data, qi, fid, frame)
        return out
    return jac


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=1000)
    ap.add_argument("--regressor", type=int, default=20000)
    args = ap.parse_args(argv)
    B.quiet()
    pin, pin_why = B.peer("pinocchio")
    B.header(f"Identification Jacobian, {args.poses:,} configurations")
    print(f"kinecal {kinecal.__version__}; pinocchio {B.version('pin') if pin else pin_why}\n")
    rows = []
    ok = True
    with tempfile.TemporaryDirectory() as tmpdir:
        for name, robot, urdf, tip, _ in cases(Path(tmpdir)):
            q = kinecal.random_configurations(robot, args.poses, SEED)
            E = len(robot.params)
            t_k = B.best(lambda: kinecal.identification_jacobian(robot, q), repeat=5)
            _, J = kinecal.identification_jacobian(robot, q)
            t_cd = B.best(lambda: central_differences(robot, q), repeat=3)
            d_cd = float(np.abs(central_differences(robot, q) - J).max())
            ok &= d_cd < 1e-7
            row = [name, f"6 x {E}", B.fmt_time(t_k), B.fmt_time(t_cd), B.ratio(t_cd / t_k), f"{d_cd:.1e}"]
            if pin:
                model, fid = pinocchio_chain(pin, urdf, robot.joint_names, tip)
                jac = pinocchio_jacobians(pin, model, fid)
                t_p = B.best(lambda: jac(q), repeat=5)
                offsets = [k for k, e in enumerate(robot.elements) if e.joint >= 0]
                d_p = float(np.abs(jac(q) - J[:, :, offsets]).max())
                ok &= d_p < 1e-12
                row += [f"6 x {model.nv}", B.fmt_time(t_p), B.ratio(t_p / t_k),
                        B.fmt_time(t_p / model.nv), B.fmt_time(t_k / E), f"{d_p:.1e}"]
            else:
                row += ["-"] * 6
            B.progress(rows, row)
    B.finish(["robot", "kinecal shape", "kinecal analytic", "central differences", "CD / kinecal",
              "max abs diff (CD)", "Pinocchio shape", "Pinocchio loop", "Pinocchio / kinecal",
              "Pinocchio per column", "kinecal per column", "max abs diff (pin, joint columns)"],
             rows, [("Pinocchio", "" if pin else pin_why)])
    if args.regressor:
        ok &= regressor_table(pin, pin_why, args.regressor)
    return 0 if ok else 1


def pinocchio_regressor(pin, model, fid):
    data = model.createData()
    frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def reg(q):
        out = np.empty((len(q), 6, 6 * (model.njoints - 1)))
        for i, qi in enumerate(q):
            pin.forwardKinematics(model, data, qi)
            pin.updateFramePlacement(model, data, fid)
            out[i] = pin.computeFrameKinematicRegressor(model, data, fid, frame)
        return out
    return reg


def regressor_table(pin, pin_why, poses):
    print(f"\n### {poses:,} configurations: kinecal's Jacobian against Pinocchio's kinematic regressor\n")
    rows, ok = [], True
    with tempfile.TemporaryDirectory() as tmpdir:
        for name, robot, urdf, tip, _ in cases(Path(tmpdir)):
            q = kinecal.random_configurations(robot, poses, SEED + 1)
            E = len(robot.params)
            with preferring("numba"):
                t_k = B.best(lambda: kinecal.identification_jacobian(robot, q), repeat=3)
                J = kinecal.identification_jacobian(robot, q)[1]
            with preferring("numpy"):
                t_n = B.best(lambda: kinecal.identification_jacobian(robot, q), repeat=3)
                d = float(np.abs(kinecal.identification_jacobian(robot, q)[1] - J).max())
            ok &= d <= 1e-12
            row = [name, f"6 x {E}", B.fmt_time(t_k), B.fmt_time(t_n), f"{d:.1e}"]
            if pin:
                model, fid = pinocchio_chain(pin, urdf, robot.joint_names, tip)
                reg = pinocchio_regressor(pin, model, fid)
                t_p = B.best(lambda: reg(q), repeat=3)
                row += [f"6 x {6 * (model.njoints - 1)}", B.fmt_time(t_p), B.ratio(t_p / t_k)]
            else:
                row += ["-"] * 3
            B.progress(rows, row)
    B.finish(["robot", "kinecal shape", "kinecal (compiled)", "kinecal numpy path",
              "max abs diff (paths)", "Pinocchio regressor shape", "Pinocchio regressor loop",
              "Pinocchio / kinecal"], rows, [("Pinocchio", "" if pin else pin_why)])
    return ok


if __name__ == "__main__":
    raise SystemExit(main())
