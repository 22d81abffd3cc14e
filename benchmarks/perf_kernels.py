"""The compiled kernels: what they cost (install, import, first-call compilation, cache
load), what they give (numpy path against compiled, side by side in one process), and how far
they are from the machine's limit (flops and memory bandwidth, measured here).

- costs: the installed size of numba and llvmlite; ``import numba`` in a new process; the
  first call of each kernel in a new process with an empty numba cache (compilation) and
  again with the cache filled (loading), ``KINECAL_KERNEL=numba``;
- the two paths: forward kinematics of one configuration per call and of 100,000, the
  identification Jacobian at 20,000 configurations, ``rebind`` (the solver's new parameter
  vector), and a whole calibration of TALOS's left arm (the shared data, full model);
- the limit: this machine's one-core double-precision rate (a large matrix product, one
  OpenBLAS thread) and memory bandwidth (a large copy), a sine-cosine pair in numpy and in the
  kernels; the kernels' flops (the sine-cosine polynomial included) and bytes per
  configuration counted from the chain; the time the limit allows next to the time taken, for
  forward kinematics on one thread and on two (``_threads.py``, alternating with one).

    .venv/bin/python benchmarks/perf_kernels.py        # the tables in docs/performance.md
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core: the kernels use one

import argparse  # noqa: E402
import importlib.util  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import _bench as B  # noqa: E402
import _threads  # noqa: E402
import kinecal  # noqa: E402
from kinecal.model import kernels, preferring, rebind  # noqa: E402
from kinecal.model import _kernels  # noqa: E402  (the sine-cosine polynomial, timed alone)

try:  # optional: without it the script says so and stops (main)
    import numba
except ImportError:
    numba = None

SEED = 20261217
FIRST_CALL = ("import time, kinecal; r = kinecal.load_robot('ur5e'); t = time.perf_counter(); "
              "kinecal.forward_kinematics(r, [0.1] * 6); kinecal.identification_jacobian(r, [[0.1] * 6]); "
              "print(time.perf_counter() - t)")


def dir_size(module):
    spec = importlib.util.find_spec(module)
    if spec is None or not spec.submodule_search_locations:
        return float("nan")
    root = Path(list(spec.submodule_search_locations)[0])
    return sum(f.stat().st_size for f in root.rglob("*") if f.is_file())


def in_new_process(code, env, runs=3):
    out = []
    for _ in range(runs):
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                           timeout=600)
        if r.returncode != 0:
            raise RuntimeError(r.stderr)
        out.append(float(r.stdout.strip().splitlines()[-1]))
    return out


def costs():
    rows = [["numba + llvmlite installed", f"{(dir_size('numba') + dir_size('llvmlite')) / 2**20:.0f} MiB"]]
    env = dict(os.environ, KINECAL_KERNEL="numba")
    imp = in_new_process("import time; t = time.perf_counter(); import numba; print(time.perf_counter() - t)", env)
    rows.append(["import numba (new process, median of 3)", B.fmt_time(statistics.median(imp))])
    with tempfile.TemporaryDirectory() as cache:
        env = dict(env, NUMBA_CACHE_DIR=cache)
        cold = in_new_process(FIRST_CALL, env, runs=1)[0]
        warm = statistics.median(in_new_process(FIRST_CALL, env))
    rows.append(["first FK + Jacobian call, empty cache (compiles the three kernels)", B.fmt_time(cold)])
    rows.append(["first FK + Jacobian call, cache filled (loads them; median of 3)", B.fmt_time(warm)])
    return rows


def both(f, **kw):
    """Best seconds per call of ``f`` on the compiled path and on the numpy path."""
    with preferring("numba"):
        a = B.best(f, **kw)
    with preferring("numpy"):
        b = B.best(f, **kw)
    return a, b


def talos():
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import real_data
    from kinecal.calibration import candidate_parameters
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        name, robot, train, _ = real_data.data_sets()[1]
    free = candidate_parameters(robot, "full")
    return name, lambda: kinecal.calibrate(robot, train, free=free), len(train)


def paths():
    ur5e = kinecal.load_robot("ur5e")
    q1 = kinecal.random_configurations(ur5e, 1, SEED)[0]
    Q = kinecal.random_configurations(ur5e, 100_000, SEED + 1)
    Q20 = Q[:20_000]
    x = ur5e.params + np.random.default_rng(SEED).normal(0, 1e-3, len(ur5e.params))
    name, fit, rows_talos = talos()
    cases = [
        ("FK, 1 configuration per call (ur5e)", lambda: kinecal.forward_kinematics(ur5e, q1), {}),
        ("FK, 100,000 configurations (ur5e)", lambda: kinecal.forward_kinematics(ur5e, Q), {"repeat": 3}),
        ("Jacobian 6 x 42, 20,000 configurations (ur5e)",
         lambda: kinecal.identification_jacobian(ur5e, Q20), {"repeat": 3}),
        ("rebind (ur5e, 42 parameters)", lambda: rebind(ur5e, x), {}),
        (f"calibrate {name}, full model ({rows_talos} rows)", fit, {"repeat": 3, "min_time": 0}),
    ]
    rows, got = [], {}
    for label, f, kw in cases:
        a, b = both(f, **kw)
        got[label] = a
        B.progress(rows, [label, B.fmt_time(a), B.fmt_time(b), B.ratio(b / a)])
    return rows, got


def machine_limits():
    """One core's double-precision rate (flop/s), the memory bandwidth (byte/s), and the time
    of a sine-cosine pair: numpy's (scalar libm) and the compiled kernels' (vectorised)."""
    A = np.random.default_rng(0).normal(size=(1500, 1500))
    t = B.best(lambda: A @ A, repeat=3)
    flops = 2 * 1500 ** 3 / t
    big = np.ones(2 ** 25)  # 256 MiB
    dst = np.empty_like(big)
    t = B.best(lambda: np.copyto(dst, big), repeat=5)
    bw = 2 * big.nbytes / t  # read + write
    v = np.random.default_rng(1).uniform(-3, 3, 1_000_000)
    t_sc = B.best(lambda: (np.sin(v), np.cos(v)), repeat=5) / len(v)
    sn, cs = np.empty_like(v), np.empty_like(v)
    t_vec = B.best(lambda: _sincos_loop()(v, sn, cs), repeat=5) / len(v)
    return flops, bw, t_sc, t_vec


def _sincos_loop():
    """The kernels' sine and cosine over an array (compiled once)."""
    if "f" not in _SINCOS:
        near = _kernels._sincos_near

        @numba.njit(nogil=True, error_model="numpy")
        def loop(v, sn, cs):
            for i in range(v.shape[0]):
                sn[i], cs[i] = near(v[i])
        _SINCOS["f"] = loop
    return _SINCOS["f"]


_SINCOS = {}
# flops of one sine-cosine pair in ``_kernels._sincos_near``: the reduction 8, the square 1,
# the sine 13, the cosine 15, the quadrant (floors, products, compares, selects) 10
SINCOS_FLOPS = 47


def chain_counts(robot, columns):
    """Flops and bytes per configuration of the kernels (``_kernels``): each segment constant
    after the base a 3x4 by 4x4 product (36 multiplications, 27 additions), each joint value
    one addition (the offset), a revolute joint's rotation 12 and 6 and its sine-cosine pair
    (``SINCOS_FLOPS``), a prismatic joint 3 and 3; the Jacobian adds per column the world axis
    and origin (15 + 18), ``p - o`` (3) and a cross product (9). Bytes: the joints read, the
    pose (and the Jacobian's rows) written."""
    n = robot.n_joints
    rev = int(np.sum(robot._compiled.joint_rot))
    fk = 63 * n + n + (18 + SINCOS_FLOPS) * rev + 6 * (n - rev)
    out = {"FK": (fk, 8 * n + 128, rev)}
    out["Jacobian"] = (fk + 45 * columns, 8 * n + 128 + 8 * 6 * columns, rev)
    return out


def ns(t):
    return f"{t * 1e9:,.0f} ns"


def limits(got):
    flops, bw, t_sc, t_vec = machine_limits()
    ur5e = kinecal.load_robot("ur5e")
    counts = chain_counts(ur5e, len(ur5e.params))
    rows = []
    for what, label, m, cores in (("FK", "FK, 100,000 configurations (ur5e)", 100_000, 1),
                                  ("FK", "FK, 100,000 configurations, 2 threads (ur5e)", 100_000, 2),
                                  ("Jacobian", "Jacobian 6 x 42, 20,000 configurations (ur5e)", 20_000, 1)):
        if label not in got:
            continue
        f, b, sc = counts[what]
        t_flops, t_bytes = f / flops / cores, b / bw
        limit = max(t_flops, t_bytes)
        per = got[label] / m
        rows.append([f"{what}, {cores} thread{'s' if cores > 1 else ''}", f"{f:,}",
                     f"{sc} ({sc * SINCOS_FLOPS:,} flops)", f"{b:,}", ns(t_flops), ns(t_bytes),
                     ns(limit), ns(per), f"{per / limit:.1f}x", f"{f / per / 1e9:.2f}",
                     f"{b / per / 1e9:.2f}"])
    return rows, flops, bw, t_sc, t_vec


def two_threads(got):
    """FK of 100,000 configurations on two numba threads (``_threads.py``), beside one."""
    ur5e = kinecal.load_robot("ur5e")
    Q = kinecal.random_configurations(ur5e, 100_000, SEED + 1)
    if _threads.max_threads() < 2:
        return
    t = B.alternating({"1": lambda: kinecal.forward_kinematics(ur5e, Q),
                       "2": lambda: _threads.fk_threads(ur5e, Q, 2)}, rounds=5)
    got["FK, 100,000 configurations, 2 threads (ur5e)"] = min(t["2"])
    print(f"FK of 100,000 configurations (ur5e), min / median of 5 alternating rounds: one thread "
          f"{B.fmt_time(min(t['1']))} / {B.fmt_time(float(np.median(t['1'])))}, two threads "
          f"{B.fmt_time(min(t['2']))} / {B.fmt_time(float(np.median(t['2'])))} (benchmark driver, "
          "`benchmarks/_threads.py`; the library runs one)\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.parse_args(argv)
    B.quiet()
    B.header("Compiled kernels: costs, the two paths, the machine's limit")
    if kernels() is None:
        print("numba is not installed: pip install -e '.[fast]'")
        return 1
    print(f"kinecal {kinecal.__version__}; numba {B.version('numba')}; llvmlite {B.version('llvmlite')}\n")
    print("### What the compiled path costs\n")
    print(B.table(["what", "cost"], costs()) + "\n")
    print("### The two paths, side by side in this process\n")
    rows, got = paths()
    print()
    print(B.table(["case", "compiled (numba)", "numpy", "numpy / compiled"], rows) + "\n")
    print("### The machine's limit, per configuration\n")
    two_threads(got)
    rows, flops, bw, t_sc, t_vec = limits(got)
    print(f"this machine, one core: {flops / 1e9:.1f} GFLOP/s (1500 x 1500 matrix product, one OpenBLAS "
          f"thread), {bw / 1e9:.1f} GB/s (256 MiB copy, read + write); a sine-cosine pair "
          f"{t_sc * 1e9:.1f} ns in numpy (scalar libm), {t_vec * 1e9:.1f} ns in the kernels' vectorised "
          "`_sincos_near`\n")
    print(B.table(["kernel", "flops", "sine-cosine pairs (their flops)", "bytes", "flop time", "byte time",
                   "limit (max of flop, byte)", "kinecal", "kinecal / limit", "kinecal GFLOP/s",
                   "kinecal GB/s"], rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
