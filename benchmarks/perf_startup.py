"""Cold start: ``kinecal --help`` and ``kinecal calibrate`` on a small file, against
``import pinocchio`` and ``import figaroh``, each a new process.

Each command runs ``--runs`` times in a fresh interpreter of this venv (after one run that
is not counted, so that every timed run finds the files in the page cache: "cold" means a
new process, not an empty disk cache); the table gives the best and the median wall time.
The small file: 30 poses of the built-in ``ur5-seed`` simulated with a perturbed model
(seed below), positions only.

    .venv/bin/python benchmarks/perf_startup.py            # the table in docs/performance.md
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import _bench as B

SEED = 20261216
POSES = 30


def small_file(path: Path) -> Path:
    import kinecal
    robot = kinecal.load_robot("ur5-seed")
    true = kinecal.random_robot(robot, SEED)
    data = kinecal.simulate_measurements(true, kinecal.random_configurations(robot, POSES, SEED + 1),
                                         SEED + 2, noise=5e-5)
    kinecal.write_measurements(path, data)
    return path


def run_times(cmd, runs):
    subprocess.run(cmd, capture_output=True, check=False, timeout=600)
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        times.append(time.perf_counter() - t0)
        if out.returncode != 0:
            return None, out.stderr.strip().splitlines()[-1] if out.stderr.strip() else f"exit {out.returncode}"
    return times, ""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    args = ap.parse_args(argv)
    py = sys.executable
    kinecal_cli = str(Path(py).with_name("kinecal"))
    B.header("Cold start, a new process each")
    with tempfile.TemporaryDirectory() as tmp:
        data = small_file(Path(tmp) / "small.csv")
        out = Path(tmp) / "calibrated.yaml"
        cases = [
            ("python -c pass (the interpreter alone)", [py, "-c", "pass"]),
            ("kinecal --help", [kinecal_cli, "--help"]),
            ("python -c 'import kinecal'", [py, "-c", "import kinecal"]),
            (f"kinecal calibrate small.csv ({POSES} poses) --robot ur5-seed --out ...",
             [kinecal_cli, "calibrate", str(data), "--robot", "ur5-seed", "--out", str(out)]),
            ("python -c 'import pinocchio'", [py, "-c", "import pinocchio"]),
            ("python -c 'import figaroh'", [py, "-c", "import figaroh"]),
            ("python -c 'from figaroh.calibration.base_calibration import BaseCalibration'",
             [py, "-c", "from figaroh.calibration.base_calibration import BaseCalibration"]),
            ("python -c 'import roboticstoolbox'", [py, "-c", "import roboticstoolbox"]),
        ]
        rows, best = [], {}
        for label, cmd in cases:
            times, why = run_times(cmd, args.runs)
            if times is None:
                B.progress(rows, [label, "-", "-", f"failed: {why}"])
            else:
                best[label] = min(times)
                B.progress(rows, [label, B.fmt_time(min(times)), B.fmt_time(statistics.median(times)), ""])
    B.finish(["command", "best", "median", "note"], rows)
    fig = best.get("python -c 'import figaroh'")
    helpt = best.get("kinecal --help")
    if fig and helpt:
        print(f"\nkinecal --help / import figaroh = {helpt / fig:.3f} (must be < 1/3)")
        return 0 if helpt < fig / 3 else 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
