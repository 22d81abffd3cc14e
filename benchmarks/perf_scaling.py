"""How time and memory grow with the number of poses (up to 100,000) and of joints.

1. Poses: the built-in ``ur5-seed`` (6 joints, 42 parameters), a perturbed copy measured at
   M random configurations (noise 0.05 mm per axis), full error model: forward kinematics,
   the identification Jacobian and a whole ``kinecal.calibrate`` at each M. The last column,
   the time per pose relative to the first row, stays flat where the work is linear in M.
2. Joints: random standard-DH chains of n revolute joints (seeded), 2,000 poses, the same
   calibration.

Time: best of the runs (one run for the largest cases), with one OpenBLAS thread (set here
unless ``OPENBLAS_NUM_THREADS`` is set): on a machine whose CPUs are busy with other work
OpenBLAS's default threads make single calls many times slower (the last table, which runs
one QR both ways in new processes). Memory: the peak of Python's allocations during one
calibration (``tracemalloc``, which counts numpy's arrays), taken in a separate run from the
timed ones.

    .venv/bin/python benchmarks/perf_scaling.py               # the tables in docs/performance.md
    .venv/bin/python benchmarks/perf_scaling.py --poses 1000,3000 --joints 3,6
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy: see the docstring

import argparse  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402

import numpy as np  # noqa: E402

import _bench as B  # noqa: E402
import kinecal  # noqa: E402

SEED = 20261218
NOISE = 5e-5


def session(robot, M, seed):
    true = kinecal.random_robot(robot, seed)
    q = kinecal.random_configurations(robot, M, seed + 1)
    return kinecal.simulate_measurements(true, q, seed + 2, noise=NOISE)


def peak_mb(f):
    tracemalloc.start()
    try:
        f()
        return tracemalloc.get_traced_memory()[1] / 2 ** 20
    finally:
        tracemalloc.stop()


def chain(n, seed):
    """A random standard-DH chain of ``n`` revolute joints, links 0.05 .. 0.4 m."""
    rng = np.random.default_rng(seed)
    rows = [dict(theta=float(rng.uniform(-np.pi, np.pi)), d=float(rng.uniform(0.05, 0.4)),
                 a=float(rng.uniform(0.05, 0.4)), alpha=float(rng.choice([-np.pi / 2, np.pi / 2, 0.3])))
            for _ in range(n)]
    return kinecal.dh_robot(rows, name=f"chain-{n}", limits=[[-np.pi, np.pi]] * n)


def timed_calibration(robot, data, runs):
    best, res = np.inf, None
    for _ in range(runs):
        t0 = time.perf_counter()
        res = kinecal.calibrate(robot, data)
        best = min(best, time.perf_counter() - t0)
    return best, res


def by_poses(sizes, runs):
    robot = kinecal.load_robot("ur5-seed")
    rows, base = [], None
    for M in sizes:
        data = session(robot, M, SEED + M)
        q = np.asarray(data.q)
        r = runs if M <= 10000 else 1
        t_fk = B.best(lambda: kinecal.forward_kinematics(robot, q), repeat=r)
        t_j = B.best(lambda: kinecal.identification_jacobian(robot, q), repeat=r)
        t_c, res = timed_calibration(robot, data, r)
        mem = peak_mb(lambda: kinecal.calibrate(robot, data))
        per = t_c / M
        base = base or per
        B.progress(rows, [f"{M:,}", B.fmt_time(t_fk), B.fmt_time(t_j), B.fmt_time(t_c), str(res.nfev),
                     f"{mem:,.0f}", f"{res.rms_mm:.4f}", f"{per * 1e6:.1f} µs", f"{per / base:.2f}"])
    return rows


def by_joints(joints, M, runs):
    rows = []
    for n in joints:
        robot = chain(n, SEED + n)
        data = session(robot, M, SEED + 100 + n)
        t_c, res = timed_calibration(robot, data, runs)
        mem = peak_mb(lambda: kinecal.calibrate(robot, data))
        B.progress(rows, [str(n), str(len(robot.params)), str(res.rank), B.fmt_time(t_c), str(res.nfev),
                     f"{mem:,.0f}", f"{res.rms_mm:.4f}"])
    return rows


BLAS_CASE = """
import time, numpy as np
J = np.random.default_rng(1).normal(size=(3000, 42))  # the Jacobian of 1,000 poses, 42 parameters
t = []
for _ in range(30):
    t0 = time.perf_counter(); np.linalg.qr(J, mode="r"); t.append(time.perf_counter() - t0)
t.sort(); print(t[0], t[15], t[-1])
"""


def blas_threads():
    """The QR of a 3,000 x 42 matrix (identifiability at 1,000 poses), 30 times, in a new
    process with OpenBLAS's default threads and with one."""
    import subprocess
    import sys
    rows = []
    for label, threads in (("default", None), ("OPENBLAS_NUM_THREADS=1", "1")):
        env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
        if threads:
            env["OPENBLAS_NUM_THREADS"] = threads
        out = subprocess.run([sys.executable, "-c", BLAS_CASE], capture_output=True, text=True,
                             env=env, timeout=300).stdout.split()
        lo, med, hi = (float(x) for x in out)
        B.progress(rows, [label, B.fmt_time(lo), B.fmt_time(med), B.fmt_time(hi)])
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", default="1000,3000,10000,30000,100000")
    ap.add_argument("--joints", default="3,6,12,24")
    ap.add_argument("--joint-poses", type=int, default=2000)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args(argv)
    B.quiet()
    B.header("Scaling of kinecal with poses and joints")
    sizes = [int(s) for s in args.poses.split(",") if s]
    warm = kinecal.load_robot("ur5-seed")  # first use: imports (scipy) and compilation, untimed
    kinecal.calibrate(warm, session(warm, 50, SEED))
    print(f"## Poses: ur5-seed, full model, noise {NOISE * 1e3:.2f} mm per axis\n")
    B.finish(["poses", "forward kinematics", "identification Jacobian", "calibrate", "evaluations",
              "peak memory MiB", "fit rms mm", "calibrate per pose", "per pose / first row"],
             by_poses(sizes, args.runs))
    joints = [int(s) for s in args.joints.split(",") if s]
    print(f"\n## Joints: random standard-DH chains, {args.joint_poses:,} poses\n")
    B.finish(["joints", "parameters", "identified", "calibrate", "evaluations", "peak memory MiB",
              "fit rms mm"], by_joints(joints, args.joint_poses, args.runs))
    print("\n## BLAS threads: one QR factorisation of a 3,000 x 42 matrix, 30 calls\n")
    B.finish(["OpenBLAS threads", "best", "median", "worst"], blas_threads())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
