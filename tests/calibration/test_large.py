"""A large measurement file: 100,000 rows read, and calibrated, within memory limits.

Calibrating all 100,000 rows takes 25-90 s on the 2-core CI machine (the identification
Jacobian, shape (100000, 6, 42), is evaluated about 20 times), too slow for the suite: the
test reads all 100,000 rows and calibrates the first CALIBRATED of them, in one process whose
peak memory it checks. `benchmarks/scaling_reliability.py --large` calibrates all 100,000
and records time and memory in docs/reliability.md."""

import json
import os
import subprocess
import sys
import time

import numpy as np

import kinecal
from kinecal.formats._data import write_measurements

SEED = 23
ROWS = 100_000
NOISE = 20e-6
CALIBRATED = 25_000
PEAK_MB = 600    # resident memory limit (measured: about 360 MB) of the process that reads and calibrates

CHILD = r"""
import json, sys, time, warnings
import numpy as np
import kinecal
from kinecal.formats._data import read_measurements
warnings.simplefilter("ignore")
robot = kinecal.load_robot("ur5")
t0 = time.perf_counter()
data = read_measurements(sys.argv[1], robot)
t1 = time.perf_counter()
res = kinecal.calibrate(robot, data.subset(np.arange(int(sys.argv[3]))))
t2 = time.perf_counter()
kinecal.save_robot(res.robot, sys.argv[2])
print(json.dumps({"n": len(data), "read_s": t1 - t0, "calibrate_s": t2 - t1, "rms_mm": res.rms_mm,
                  "identified": list(res.identified)}))
"""


def test_100k_rows_read_and_25k_calibrated_within_memory(tmp_path):
    robot = kinecal.load_robot("ur5")
    truth = kinecal.random_robot(robot, SEED, base_length_sigma=1e-2, base_angle_sigma=1e-2)
    q = kinecal.random_configurations(robot, ROWS, SEED + 1)
    csv, out = tmp_path / "big.csv", tmp_path / "calibrated.yaml"
    write_measurements(csv, kinecal.simulate_measurements(truth, q, SEED + 2, noise=NOISE))
    assert csv.stat().st_size > 15e6
    t = time.perf_counter()
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(csv), str(out), str(CALIBRATED)],
                             stdout=subprocess.PIPE)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - t
    assert status == 0
    got = json.loads(child.stdout.read())
    peak_mb = usage.ru_maxrss / 1024
    print(f"\n{ROWS} rows: read {got['read_s']:.2f} s; {CALIBRATED} calibrated in {got['calibrate_s']:.2f} s; "
          f"process {wall:.1f} s, peak memory {peak_mb:.0f} MB")
    assert got["n"] == ROWS
    assert got["read_s"] < 20.0
    assert peak_mb < PEAK_MB
    # correct: the fit's rms is the noise's, and the model is the truth at fresh poses
    assert abs(got["rms_mm"] - np.sqrt(3) * NOISE * 1e3) < 0.02 * np.sqrt(3) * NOISE * 1e3
    calibrated = kinecal.load_robot(out)
    qh = kinecal.random_configurations(robot, 500, SEED + 3)
    err = np.linalg.norm(kinecal.forward_kinematics(calibrated, qh)[:, :3, 3]
                         - kinecal.forward_kinematics(truth, qh)[:, :3, 3], axis=1)
    assert err.max() < 5e-6  # 5 um, from 20 um noise per row
