"""How reading and showing a URDF grows with its number of joints (up to 5,000).

A serial chain of n revolute joints (a fixed, seeded standard-DH table), written as a URDF by
``kinecal.formats.urdf_text``; then, in this process: ``kinecal.load_robot`` of the file (XML,
chain finding, the robot and its compiled chain), ``robot_table`` (what ``kinecal show``
prints) and the two together. The last column, the time per joint relative to the first row,
stays flat where the work is linear in n (a quadratic step makes it grow with n).

Time: best of ``--repeat`` runs. To measure another kinecal source (an older commit, say),
put its ``src`` first on ``PYTHONPATH`` and name it in ``KINECAL_REVISION``.

    .venv/bin/python benchmarks/perf_urdf.py                    # the table in docs/performance.md
    .venv/bin/python benchmarks/perf_urdf.py --joints 400,2000 --repeat 1
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import _bench as B
import kinecal
from kinecal.cli import robot_table
from kinecal.model import dh_robot
from kinecal.formats import urdf_text

SEED = 20261217


def chain_urdf(n: int, seed=SEED) -> str:
    """The URDF text of a seeded n-joint revolute chain (joint limits +-pi)."""
    rng = np.random.default_rng(seed)
    rows = [{"theta": 0.0, "d": float(d), "a": float(a), "alpha": float(al)}
            for d, a, al in zip(rng.uniform(0, 0.1, n), rng.uniform(0, 0.1, n),
                                rng.choice([-np.pi / 2, 0.0, np.pi / 2], n))]
    robot = dh_robot(rows, name=f"chain{n}", limits=np.tile([-np.pi, np.pi], (n, 1)))
    return urdf_text(robot)


def timed(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--joints", default="400,1000,2000,5000", help="comma-separated chain sizes")
    ap.add_argument("--repeat", type=int, default=3, help="runs per size (the best is shown)")
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.joints.split(",")]
    B.header(f"URDF chains: load and show, seed {SEED}")
    headers = ["joints", "parameters", "load_robot", "robot_table", "show (both)", "per joint",
               "per joint / first row"]
    rows, first = [], None
    with tempfile.TemporaryDirectory() as d:
        for n in sizes:
            path = Path(d) / f"chain{n}.urdf"
            path.write_text(chain_urdf(n))
            t_load, robot = timed(lambda: kinecal.load_robot(path), args.repeat)
            t_show, _ = timed(lambda: robot_table(robot), args.repeat)
            t_both, _ = timed(lambda: robot_table(kinecal.load_robot(path)), args.repeat)
            per = t_both / n
            first = first or per
            B.progress(rows, [f"{n:,}", f"{len(robot.elements):,}", B.fmt_time(t_load), B.fmt_time(t_show),
                              B.fmt_time(t_both), B.fmt_time(per), f"{per / first:.2f}"])
    B.finish(headers, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
