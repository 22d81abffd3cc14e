"""Simulated laser-tracker calibration of a UR10e-like arm (issue 4), over seeds.

Tracker frame 2 m away and turned, known to 1 cm / 2 deg; reflector 12 cm off the flange,
known to 5 mm; axes 2-3-4 off parallel by about 0.01 deg; 120 poses, 0.025 mm noise.
Prints held-out mean position errors (mm, 500 random poses, against the noise-free truth)
of kinecal's options beside an oracle (Levenberg-Marquardt over the same identifiable set,
without the bad rows, started at the truth).

    .venv/bin/python benchmarks/shopfloor.py [--seeds 10]
"""

import argparse
import time

import numpy as np

from kinecal.calibration import tracker_trial

CASES = [
    ("no outliers, default options", dict(outliers=0)),
    ("3% outliers, default (linear)", dict(outliers=4)),
    ("3% outliers, --loss huber", dict(outliers=4, loss="huber")),
    ("3% outliers, --loss soft_l1", dict(outliers=4, loss="soft_l1")),
    ("3% outliers, --drop-outliers", dict(outliers=4, drop_outliers=True)),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args()
    seeds = range(args.seeds)
    print(f"seeds 0..{args.seeds - 1}; 120 poses, noise 0.025 mm, 4 rows off by 3 mm where outliers")
    print(f"{'case':34s} {'given':>8s} {'ours':>8s} {'oracle':>8s} {'ratio':>6s} {'bad rows found':>15s} {'s/fit':>6s}")
    for name, opts in CASES:
        rows = []
        t0 = time.perf_counter()
        for s in seeds:
            rows.append(tracker_trial(s, **opts))
        dt = (time.perf_counter() - t0) / len(rows) / 2
        g = np.mean([r["given_mm"] for r in rows])
        o = np.mean([r["ours_mm"] for r in rows])
        f = np.mean([r["oracle_mm"] for r in rows])
        ratio = np.mean([r["ours_mm"] / r["oracle_mm"] for r in rows])
        found = sum(sorted(r["flagged"]) == r["bad_rows"] for r in rows)
        print(f"{name:34s} {g:8.3f} {o:8.4f} {f:8.4f} {ratio:6.3f} {found:>9d}/{len(rows):<5d} {dt:6.2f}")


if __name__ == "__main__":
    main()
