"""The real UR5e of shared/data/real/ur5e-pendant: controller model, nominal, and calibration.

Prints (docs/ur.md quotes these numbers):
- the pendant readings against the nominal DH (builtin ``ur5e``) and against ``import-ur``'s
  model (controller nominal + factory deltas, re-expressed with Hayati's beta);
- leave-one-out prediction errors of a full-pose calibration of the nominal ``ur5e`` from
  the 18 readings (each row predicted by a model fitted to the other 17), with the base and
  tool held (the readings are the flange in the controller's base frame), and, for
  comparison, with the tool held only and with nothing held.
Weights: ``pendant_sigmas`` (the display resolution, propagated through the Jacobian).

Run: ``.venv/bin/python benchmarks/ur5e_pendant.py [PATH/TO/ur5e-pendant]``
"""

import sys
import time
import warnings
from pathlib import Path

import numpy as np

import kinecal
from kinecal.formats import pendant_sigmas, ur_robot


def leave_one_out(nominal, data, fix):
    pos, ang = [], []
    for k in range(len(data)):
        train = np.setdiff1d(np.arange(len(data)), [k])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = kinecal.calibrate(nominal, data.subset(train), fix=fix)
        e, a = kinecal.row_errors(res.robot, data.subset([k]))
        pos.append(e[0])
        ang.append(a[0])
    return np.array(pos), np.array(ang), res.rank


def main(folder):
    folder = Path(folder)
    nominal = kinecal.load_robot("ur5e")
    controller = ur_robot(folder / "urcontrol.conf", folder / "calibration.conf")
    data = kinecal.read_measurements(folder / "joint-eef-data.csv", nominal)
    for name, robot in (("nominal ur5e DH", nominal), ("import-ur (controller)", controller)):
        e = kinecal.evaluate(robot, data)
        print(f"{name:24s} mean {e['mean_mm']:.4f} mm  max {e['max_mm']:.4f} mm  "
              f"mean {e['mean_deg']:.4f} deg  max {e['max_deg']:.4f} deg")
    print(f"largest |d| written by import-ur: {max(abs(r['d']) for r in kinecal.dh_rows(controller)):.4f} m")
    sp, sr = pendant_sigmas(nominal, data.q)
    data = data.with_sigmas(sp, sr)
    print(f"weights: sigma_p {sp.min() * 1e3:.4f}..{sp.max() * 1e3:.4f} mm, sigma_r {sr.max() * 1e3:.4f} mrad")
    for label, fix in (("base and tool held", ["base", "tool"]), ("tool held", ["tool"]),
                       ("nothing held", [])):
        t0 = time.perf_counter()
        pos, ang, rank = leave_one_out(nominal, data, fix)
        print(f"leave-one-out, {label:18s}: mean {pos.mean() * 1e3:.4f} mm  max {pos.max() * 1e3:.4f} mm  "
              f"mean {np.degrees(ang.mean()):.4f} deg  (rank {rank}, {time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    default = Path(__file__).resolve().parents[2] / "shared" / "data" / "real" / "ur5e-pendant"
    main(sys.argv[1] if len(sys.argv) > 1 else default)
