"""A whole calibration, kinecal against FIGAROH, on the same TIAGo data, with the held-out
accuracy of each beside its time.

The robot: the shared TIAGo URDF (``tiago_48_schunk.urdf``), chain to ``wrist_ft_tool_link``,
the point ``x1, y1, z1`` of the hand rigid body (the published protocol's). Both tools
estimate the base (6) and the tool point (3) with the joint parameters of an error model:

| level | kinecal (``calibrate(free=candidate_parameters(robot, level))``) | FIGAROH |
|---|---|---|
| registration | ``registration``: base and tool only | ``joint_offset`` with every joint parameter dropped |
| joint offsets | ``joint-offsets`` | ``joint_offset`` |
| full | ``full`` (every parameter; the unidentifiable held) | ``full_params`` |

FIGAROH is run the way its TIAGo example runs it: a ``BaseCalibration`` whose cost is the
measured minus the modelled point (``calc_updated_fkm``), base and tip frames unknown,
``initialize()`` then ``solve()`` with its defaults (LM, outlier rounds). Its config (the
unified format) is written by this script; meshes are stripped from the URDF (Pinocchio's
loader in FIGAROH needs them otherwise, and they play no part).

Timed, for each tool, from the CSV file on disk to the calibrated parameters, the robot
model already loaded: kinecal ``read_measurements`` + ``calibrate``; FIGAROH config +
``initialize`` + ``solve`` (its printed report sent to a buffer). Best of several runs.

1. The real sessions: training 2021-11-30 (37 rows), held out 2021-11-26 (62 rows, another
   day, same frames: nothing is re-estimated on it).
2. Simulated sessions of 200; 2,000; 20,000 poses of a perturbed TIAGo (joint parameters
   1 mm / 0.1 deg, base as registered on the real training session, tool point 5 cm),
   random joint values within the URDF limits, noise 0.2 mm per axis; held-out error: the
   distance of each model's point to the true one at 2,000 other random poses.

    .venv/bin/python benchmarks/perf_calibrate.py             # the tables in docs/performance.md
    .venv/bin/python benchmarks/perf_calibrate.py --sizes 200 --figaroh-max 200
"""

from __future__ import annotations

import argparse
import contextlib
import io
import logging
import tempfile
import time
from pathlib import Path

import numpy as np

import _bench as B
import kinecal
from kinecal.calibration import candidate_parameters
from kinecal.formats import load_urdf

SEED = 20261217
NOISE = 2e-4
HELDOUT_POSES = 2000
LEVELS = (("registration", "registration", "joint_offset", True),
          ("joint offsets", "joint-offsets", "joint_offset", False),
          ("full", "full", "full_params", False))

CONFIG = """\
_metadata: {{schema_version: "2.0", config_type: "robot_configuration"}}
robot:
  name: "tiago"
  properties:
    joints:
      active_joints: {joints}
tasks:
  calibration:
    enabled: true
    parameters: {{calibration_level: "{level}", include_non_geometric: false}}
    kinematics: {{base_frame: "universe", tool_frame: "{tip}"}}
    measurements:
      markers:
        - {{name: "hand", reference_joint: "arm_7_joint", measurable_dof: [true, true, true, false, false, false]}}
      poses: {{base_pose: [0, 0, 0, 0, 0, 0], tool_pose: [0, 0, 0, 0, 0, 0]}}
    data: {{source_file: "{data}", number_of_samples: {n}}}
"""


# -- kinecal ------------------------------------------------------------------------------------
def kinecal_fit(robot, path, level):
    data = kinecal.read_measurements(path, robot, columns=B.MARKER)
    return kinecal.calibrate(robot, data, free=candidate_parameters(robot, level))


def kinecal_heldout_mm(model, q, truth):
    """RMS distance (mm) of the model's point to ``truth`` (shape (M, 3)) at joints ``q``."""
    return float(np.sqrt(np.mean(np.sum((kinecal.forward_kinematics(model, q)[:, :3, 3] - truth) ** 2, 1))) * 1e3)


# -- FIGAROH ------------------------------------------------------------------------------------
class Figaroh:
    """FIGAROH's calibration of the TIAGo chain, as its TIAGo example does it."""

    def __init__(self, urdf: Path, tmp: Path):
        from figaroh.calibration.base_calibration import BaseCalibration
        from figaroh.calibration.calibration_tools import calc_updated_fkm, drop_calibration_parameters
        from figaroh.tools.robot import load_robot
        logging.disable(logging.CRITICAL)
        self.calc_updated_fkm = calc_updated_fkm
        self.drop = drop_calibration_parameters
        self.tmp = tmp
        with contextlib.redirect_stdout(io.StringIO()):
            self.robot = load_robot(str(urdf), load_by_urdf=True)

        class PointCalibration(BaseCalibration):
            def cost_function(self, var):  # the measured minus the modelled point
                return self.PEE_measured - calc_updated_fkm(self.model, self.data, var,
                                                            self.q_measured, self.calib_config)
        self.cls = PointCalibration

    def fit(self, path: Path, level: str, frames_only: bool, n: int):
        cfg = self.tmp / f"figaroh_{level}_{n}.yaml"
        cfg.write_text(CONFIG.format(joints=B.TIAGO_JOINTS, level=level, tip=B.TIAGO_TIP, data=path, n=n))
        with contextlib.redirect_stdout(io.StringIO()):
            calib = self.cls(self.robot, str(cfg))
            calib.calib_config["known_baseframe"] = False
            calib.calib_config["known_tipframe"] = False
            calib.initialize()
            if frames_only:
                joints = [p for p in calib.calib_config["param_name"]
                          if not (p.startswith("base_") or "EE" in p)]
                self.drop(calib.calib_config, joints)
            calib.solve(plotting=False, enable_logging=False)
        return calib

    def points(self, calib, q_chain):
        """The calibrated model's point, shape (M, 3), at chain joints ``q_chain (M, 8)``."""
        import pinocchio as pin
        model = calib.model
        q = np.tile(pin.neutral(model), (len(q_chain), 1))
        for j, name in enumerate(B.TIAGO_JOINTS):
            q[:, model.joints[model.getJointId(name)].idx_q] = q_chain[:, j]
        cfg = dict(calib.calib_config, NbSample=len(q_chain))
        return self.calc_updated_fkm(model, calib.data, calib.LM_result.x, q, cfg).reshape(3, -1).T

    @staticmethod
    def training_rms_mm(calib):
        r = np.asarray(calib.LM_result.fun)[: 3 * calib.calib_config["NbSample"]]
        return float(np.sqrt(np.mean(np.sum(r.reshape(3, -1) ** 2, 0))) * 1e3)


def timed(f, runs):
    """(best seconds, last result) over ``runs`` calls."""
    best, out = np.inf, None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t0)
    return best, out


# -- the cases -----------------------------------------------------------------------------------
def real_sessions(robot, fig, runs):
    held = kinecal.read_measurements(B.TIAGO_HELDOUT, robot, columns=B.MARKER)
    rows = []
    for label, k_level, f_level, frames_only in LEVELS:
        t_k, res = timed(lambda: kinecal_fit(robot, B.TIAGO_TRAIN, k_level), max(runs, 5))
        h_k = kinecal.evaluate(res.robot, held)["rms_mm"]
        row = [label, str(res.rank), f"{res.rms_mm:.2f}", f"{h_k:.2f}", B.fmt_time(t_k)]
        if fig:
            t_f, cal = timed(lambda: fig.fit(B.TIAGO_TRAIN, f_level, frames_only, 37), runs)
            pts = fig.points(cal, np.asarray(held.q))
            h_f = float(np.sqrt(np.mean(np.sum((pts - held.position) ** 2, 1))) * 1e3)
            row += [str(len(cal.LM_result.x)), f"{fig.training_rms_mm(cal):.2f}", f"{h_f:.2f}",
                    B.fmt_time(t_f), B.ratio(t_f / t_k), "yes" if h_k <= h_f + 5e-3 else "no"]
        else:
            row += ["-"] * 6
        B.progress(rows, row)
    return rows


def simulated_truth(robot):
    """A perturbed TIAGo: base as registered on the real training session, tool point 5 cm."""
    train = kinecal.read_measurements(B.TIAGO_TRAIN, robot, columns=B.MARKER)
    start = kinecal.register_frames(robot, train, estimate_tool=False)
    tool = np.eye(4)
    tool[:3, 3] = [0.05, 0.0, 0.02]
    return kinecal.random_robot(start.with_frame("tool", tool), SEED)


def write_session(path, robot, data):
    """A CSV that both tools read: joint columns by URDF name, ``x1, y1, z1``."""
    cols = list(robot.joint_names) + ["x1", "y1", "z1"]
    arr = np.column_stack([data.q, data.position])
    np.savetxt(path, arr, delimiter=",", header=",".join(cols), comments="", fmt="%.12g")


def simulated_sessions(robot, fig, sizes, figaroh_max, runs, tmp):
    truth = simulated_truth(robot)
    qh = kinecal.random_configurations(robot, HELDOUT_POSES, SEED + 1)
    ph = kinecal.forward_kinematics(truth, qh)[:, :3, 3]
    rows = []
    for M in sizes:
        q = kinecal.random_configurations(robot, M, SEED + 2 + M)
        data = kinecal.simulate_measurements(truth, q, SEED + 3 + M, noise=NOISE)
        path = tmp / f"tiago_sim_{M}.csv"
        write_session(path, robot, data)
        for label, k_level, f_level, frames_only in LEVELS[1:]:
            t_k, res = timed(lambda: kinecal_fit(robot, path, k_level), runs if M < 20000 else 1)
            h_k = kinecal_heldout_mm(res.robot, qh, ph)
            row = [f"{M:,}", label, str(res.rank), f"{res.rms_mm:.3f}", f"{h_k:.3f}", B.fmt_time(t_k)]
            if fig and M <= figaroh_max:
                t_f, cal = timed(lambda: fig.fit(path, f_level, frames_only, M), runs if M <= 200 else 1)
                h_f = float(np.sqrt(np.mean(np.sum((fig.points(cal, qh) - ph) ** 2, 1))) * 1e3)
                row += [str(len(cal.LM_result.x)), f"{fig.training_rms_mm(cal):.3f}", f"{h_f:.3f}",
                        B.fmt_time(t_f), B.ratio(t_f / t_k)]
            else:
                row += ["-"] * 4 + ["not run" if fig else "-"]
            B.progress(rows, row)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="200,2000,20000")
    ap.add_argument("--figaroh-max", type=int, default=20000,
                    help="largest simulated session FIGAROH is run on")
    ap.add_argument("--runs", type=int, default=3, help="runs per case (best taken)")
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",") if s]
    B.quiet()
    figaroh, why = B.peer("figaroh")
    B.header("Whole calibration: kinecal vs FIGAROH on the TIAGo data")
    print(f"kinecal {kinecal.__version__}; figaroh {B.version('figaroh') if figaroh else why}; "
          f"pinocchio {B.version('pin')}\n")
    t0 = time.perf_counter()
    robot = load_urdf(B.TIAGO_URDF, tip=B.TIAGO_TIP)
    print(f"kinecal load_urdf: {B.fmt_time(time.perf_counter() - t0)} "
          f"({robot.n_joints} joints, {len(robot.params)} parameters)")
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        fig = None
        if figaroh:
            t0 = time.perf_counter()
            fig = Figaroh(B.strip_geometry(B.TIAGO_URDF, tmp / "tiago.urdf"), tmp)
            print(f"FIGAROH load_robot: {B.fmt_time(time.perf_counter() - t0)}")
        print("\n## The real sessions: training 2021-11-30 (37 rows), held out 2021-11-26 (62 rows)\n")
        real = real_sessions(robot, fig, args.runs)
        print()
        print(B.table(["level", "kinecal parameters", "kinecal training rms mm", "kinecal held-out rms mm",
                       "kinecal time", "FIGAROH parameters", "FIGAROH training rms mm",
                       "FIGAROH held-out rms mm", "FIGAROH time", "FIGAROH / kinecal",
                       "kinecal held-out <= FIGAROH"], real))
        if sizes:
            print(f"\n## Simulated sessions (noise {NOISE * 1e3:.1f} mm per axis; held-out: "
                  f"{HELDOUT_POSES:,} other poses, distance to the true point)\n")
            sim = simulated_sessions(robot, fig, sizes, args.figaroh_max, args.runs, tmp)
            print()
            print(B.table(["poses", "level", "kinecal parameters", "kinecal training rms mm",
                           "kinecal held-out rms mm", "kinecal time", "FIGAROH parameters",
                           "FIGAROH training rms mm", "FIGAROH held-out rms mm", "FIGAROH time",
                           "FIGAROH / kinecal"], sim))
    if not figaroh:
        print(f"\nFIGAROH not run: {why}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
