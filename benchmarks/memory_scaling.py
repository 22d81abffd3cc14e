"""Peak memory and time of `kinecal calibrate` against the number of poses, in a new process each.

    .venv/bin/python benchmarks/memory_scaling.py                          # 100k, 300k poses
    .venv/bin/python benchmarks/memory_scaling.py --poses 100000,300000,1000000
    .venv/bin/python benchmarks/memory_scaling.py --before OLD/src         # and another source tree, side by side

Each size: `kinecal simulate --robot ur5 --perturb-mm 1 --poses N --seed S` writes the CSV
(a UR5 whose joint parameters carry 1 mm / 1 mrad errors, 20 um noise per axis, random
poses within the limits), then `kinecal calibrate CSV --robot ur5 --out ... --json` runs in a
new process, whose peak resident memory (``ru_maxrss`` of that child alone, ``os.wait4``)
and wall time are recorded: the whole command, reading the CSV, the calibration, the
predicted workspace error and the writing of the robot file. ``--before DIR`` runs the same
command on the kinecal package in ``DIR`` (``PYTHONPATH=DIR``, e.g. a snapshot of an older
commit: ``git archive REV src | tar -x -C /tmp/old``) right after, on the same file.

Beside the peak, "data" is what the measurements themselves take in memory (the arrays of
``Measurements``: joints, points, rotations, sigmas, rows) and "interpreter" the peak of the
same command on 100 poses (Python, numpy, scipy and kinecal loaded): what the rows cost
beyond those is the peak minus the two.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import _bench as B

SEED = 13
CLI = "import sys; from kinecal.cli import main; sys.exit(main())"
DATA_BYTES_PER_POSE = 8 * (6 + 3 + 9 + 2 + 1) + 1  # q, position, rotation, sigma_p, sigma_r, rows; has_rotation


def run(args, src=None):
    """Run the CLI with ``args`` in a new process; (wall s, peak RSS MB, stdout)."""
    env = dict(os.environ)
    if src:
        env["PYTHONPATH"] = str(Path(src).resolve())
    t = time.perf_counter()
    child = subprocess.Popen([sys.executable, "-c", CLI, *args], stdout=subprocess.PIPE,
                             stderr=subprocess.DEVNULL, env=env)
    out = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - t
    if status != 0:
        raise RuntimeError(f"kinecal {' '.join(args[:2])} failed (status {status})")
    return wall, usage.ru_maxrss / 1024.0, out


def simulate(n, folder) -> Path:
    csv = Path(folder) / f"poses{n}.csv"
    run(["simulate", "--robot", "ur5", "--perturb-mm", "1", "--poses", str(n), "--seed", str(SEED),
         "--out", str(csv)])
    return csv


def calibrate(csv, folder, src=None) -> dict:
    wall, peak, out = run(["calibrate", str(csv), "--robot", "ur5", "--out", str(Path(folder) / "out.yaml"),
                           "--json"], src)
    s = json.loads(out)
    return {"wall_s": wall, "peak_mb": peak, "calibrate_s": s["elapsed_s"], "rms_mm": s["rms_mm"],
            "rank": s["rank"], "nfev": s["nfev"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", default="100000,300000")
    ap.add_argument("--before", metavar="DIR", help="also run the kinecal package in DIR (PYTHONPATH)")
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.poses.split(",") if s]
    B.header("Peak memory of kinecal calibrate against poses")
    print(f"OPENBLAS_NUM_THREADS: {os.environ.get('OPENBLAS_NUM_THREADS', 'not set')}\n")
    labels = [("this", None)] + ([("before", args.before)] if args.before else [])
    rows = []
    with tempfile.TemporaryDirectory() as d:
        small = simulate(100, d)
        base = {label: calibrate(small, d, src)["peak_mb"] for label, src in labels}
        first = {}
        for n in sizes:
            csv = simulate(n, d)
            for label, src in labels:
                r = calibrate(csv, d, src)
                per = r["wall_s"] / n
                first.setdefault(label, per)
                data_mb = n * DATA_BYTES_PER_POSE / 2 ** 20
                beyond = (r["peak_mb"] - base[label] - data_mb) * 2 ** 20 / n
                B.progress(rows, [f"{n:,}", label, f"{r['peak_mb']:,.0f}", f"{base[label]:,.0f}",
                                  f"{data_mb:,.0f}", f"{beyond:,.0f}", f"{r['wall_s']:.1f} s",
                                  f"{r['calibrate_s']:.1f} s", f"{per * 1e6:.0f} µs",
                                  f"{per / first[label]:.2f}", str(r["rank"]), str(r["nfev"]),
                                  f"{r['rms_mm']:.5f}"])
            csv.unlink()
    print()
    B.finish(["poses", "kinecal", "peak RSS MB", "interpreter MB", "data MB", "beyond B / pose",
              "wall time", "calibrate()", "wall per pose", "per pose / first row", "rank", "nfev",
              "fit rms mm"], rows)
    print(f"\nload average at the end: {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
