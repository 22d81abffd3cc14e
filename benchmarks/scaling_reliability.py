"""Large files: calibration from 2,000 to 20,000 (and 100,000) noisy poses, timed, with peak memory.

    .venv/bin/python benchmarks/scaling_reliability.py                 # 2k, 5k, 10k, 20k
    .venv/bin/python benchmarks/scaling_reliability.py --large         # and 50k, 100k
    .venv/bin/python benchmarks/scaling_reliability.py --write         # into docs/reliability.md

Each size: a UR5 whose joint parameters carry errors (1 mm, 0.1 deg) and whose base stands
off (1 cm, 0.5 deg), measured at uniformly random poses with 20 um Gaussian noise per axis;
the CSV is written, then a fresh process warms up on 60 simulated rows (imports), reads it
and calibrates (full model, LM; the least time of 3 runs up to 20,000 poses, 1 run at
100,000) while its peak resident memory is recorded (``wait4``).
"Correct" is judged against the truth, which the calibration never sees: the calibrated
model's position error at 1,000 fresh poses, and the fit's rms against the noise's
expected sqrt(3) * 20 um.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "reliability.md"
BEGIN, END = "<!-- scaling-table:begin -->", "<!-- scaling-table:end -->"
SEED = 2026
NOISE = 20e-6
SIZES = (2000, 5000, 10000, 20000)

CHILD = r"""
import json, sys, time, warnings
t0 = time.perf_counter()
import numpy as np, kinecal
from kinecal.formats import read_measurements
warnings.simplefilter("ignore")
robot = kinecal.load_robot("ur5")
warm = kinecal.simulate_measurements(robot, kinecal.random_configurations(robot, 60, 0), 0, noise=2e-5)
kinecal.calibrate(robot, warm)  # warm-up: lazy imports and first calls, not timed
t1 = time.perf_counter()
data = read_measurements(sys.argv[1], robot)
t2 = time.perf_counter()
times = []
for _ in range(int(sys.argv[3])):  # the least of several runs: the machine's other load is noise
    t = time.perf_counter()
    res = kinecal.calibrate(robot, data)
    times.append(time.perf_counter() - t)
t3 = t2 + min(times)
from kinecal.formats import save_robot
save_robot(res.robot, sys.argv[2])
print(json.dumps({"n": len(data), "import_s": t1 - t0, "read_s": t2 - t1, "calibrate_s": t3 - t2,
                  "rms_mm": res.rms_mm, "rank": res.rank, "nfev": res.nfev}))
"""


def truth_robot():
    import kinecal
    robot = kinecal.load_robot("ur5")
    return robot, kinecal.random_robot(robot, SEED, length_sigma=1e-3, angle_sigma=math.radians(0.1),
                                       base_length_sigma=1e-2, base_angle_sigma=math.radians(0.5))


def run_size(n, folder) -> dict:
    """Simulate, write, and calibrate ``n`` poses in a fresh process."""
    import kinecal
    from kinecal.formats import write_measurements
    robot, truth = truth_robot()
    q = kinecal.random_configurations(robot, n, SEED + n)
    data = kinecal.simulate_measurements(truth, q, SEED + n + 1, noise=NOISE)
    csv = Path(folder) / f"poses{n}.csv"
    out = Path(folder) / f"calibrated{n}.yaml"
    write_measurements(csv, data)
    t = time.perf_counter()
    repeat = 3 if n <= 20000 else 1
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(csv), str(out), str(repeat)],
                             stdout=subprocess.PIPE)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - t
    if status != 0:
        raise RuntimeError(f"calibration of {n} poses failed (status {status})")
    got = json.loads(child.stdout.read())
    calibrated = kinecal.load_robot(out)
    qh = kinecal.random_configurations(robot, 1000, SEED - 1)
    e = np.linalg.norm(kinecal.forward_kinematics(calibrated, qh)[:, :3, 3]
                       - kinecal.forward_kinematics(truth, qh)[:, :3, 3], axis=1)
    e0 = np.linalg.norm(kinecal.forward_kinematics(robot, qh)[:, :3, 3]
                        - kinecal.forward_kinematics(truth, qh)[:, :3, 3], axis=1)
    got.update({"wall_s": wall, "repeat": repeat, "peak_rss_mb": usage.ru_maxrss / 1024.0,
                "csv_mb": csv.stat().st_size / 1e6,
                "nominal_mean_mm": float(e0.mean() * 1e3),
                "model_mean_um": float(e.mean() * 1e6), "model_max_um": float(e.max() * 1e6),
                "expected_rms_mm": math.sqrt(3) * NOISE * 1e3})
    csv.unlink()
    return got


def table(rows) -> str:
    base = rows[0]
    lines = ["| poses | CSV MB | read s | calibrate s | time / time(2,000) | poses / 2,000 | peak memory MB | "
             "fit rms mm (noise: %.4f) | model error vs truth, mean / max um (nominal: %.3f mm) |"
             % (base["expected_rms_mm"], base["nominal_mean_mm"]),
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['n']:,} | {r['csv_mb']:.1f} | {r['read_s']:.2f} | {r['calibrate_s']:.2f} | "
                     f"{r['calibrate_s'] / base['calibrate_s']:.2f} | {r['n'] / base['n']:.1f} | "
                     f"{r['peak_rss_mb']:.0f} | {r['rms_mm']:.4f} | {r['model_mean_um']:.2f} / {r['model_max_um']:.2f} |")
    n = np.array([r["n"] for r in rows], dtype=float)
    t = np.array([r["calibrate_s"] for r in rows])

    def slope(mask):
        return float(np.polyfit(np.log(n[mask]), np.log(t[mask]), 1)[0])

    small = n <= 20000
    fits = [f"{slope(small):.2f} over {int(n[small][0]):,}-{int(n[small][-1]):,} poses"]
    if (~small).any():
        fits.append(f"{slope(n >= 20000):.2f} over 20,000-{int(n[-1]):,}")
    lines.append("")
    lines.append(f"Calibration time (the least of {rows[0]['repeat']} runs; {rows[-1]['repeat']} at "
                 f"{rows[-1]['n']:,}) grows as poses^x with x = {'; '.join(fits)} (log-log fits; "
                 f"1.00 is linear). Machine: {os.cpu_count()} cores, load average "
                 f"{os.getloadavg()[0]:.1f} at the end of the run.")
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    sizes = SIZES + ((50_000, 100_000) if "--large" in argv else ())
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for n in sizes:
            rows.append(run_size(n, d))
            print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    text = table(rows)
    print(text)
    if "--write" in argv:
        doc = DOC.read_text()
        start, stop = doc.index(BEGIN) + len(BEGIN), doc.index(END)
        DOC.write_text(doc[:start] + "\n" + text + "\n" + doc[stop:])
    return 0


if __name__ == "__main__":
    sys.exit(main())
