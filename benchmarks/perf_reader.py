"""The CSV reader against ``np.loadtxt`` on the same file, side by side in one process.

The files: ``ur5-seed`` measurements written by ``write_measurements`` (joints and positions,
and with rotation vectors), 2,000 and 20,000 rows. ``np.loadtxt`` only parses the numbers;
``read_measurements`` also reads the header (names, units, the robot's joint columns),
checks every cell and the joint values, converts units and builds the rotations. Both are
timed as CPU time of the calling process, best of several runs.

    .venv/bin/python benchmarks/perf_reader.py         # the table in docs/performance.md
"""

from __future__ import annotations

import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

import _bench as B
import kinecal

SEED = 20261218


def cpu_best(f, repeat=7):
    out = []
    for _ in range(repeat):
        t0 = time.process_time()
        f()
        out.append(time.process_time() - t0)
    return min(out)


def main():
    B.header("CSV reader against np.loadtxt, the same file")
    robot = kinecal.load_robot("ur5-seed")
    rows = []
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for n in (2_000, 20_000):
            for orientation in (False, True):
                q = kinecal.random_configurations(robot, n, SEED)
                data = kinecal.simulate_measurements(robot, q, SEED + 1, noise=5e-5, orientation=orientation)
                path = Path(tmp) / f"m{n}{orientation}.csv"
                kinecal.write_measurements(path, data)
                t_np = cpu_best(lambda: np.loadtxt(path, delimiter=",", skiprows=1))
                t_k = cpu_best(lambda: kinecal.read_measurements(path, robot))
                same = np.array_equal(kinecal.read_measurements(path, robot).q,
                                      np.loadtxt(path, delimiter=",", skiprows=1)[:, :6])
                B.progress(rows, [f"{n:,}", "joints, position, rotation" if orientation else "joints, position",
                                  f"{path.stat().st_size / 2**20:.1f} MiB", B.fmt_time(t_np), B.fmt_time(t_k),
                                  f"{t_k / t_np:.2f}", "yes" if same else "NO"])
    B.finish(["rows", "columns", "file", "np.loadtxt", "read_measurements", "read_measurements / loadtxt",
              "same joint values"], rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
