"""Several markers of one rigid body (issue 17): simulated and on TIAGo's real sessions.

    .venv/bin/python benchmarks/markers.py [--reps 10] [--no-real] [--markdown]

Simulated (``kinecal.calibration.marker_trial``, seeds 100, 101, ...): a UR5 with
random joint and frame errors carrying four markers 50-100 mm apart, 30 random poses, 0.05 mm
noise per axis; calibrated on every marker and on marker 1's readings alone (the same rows).
Printed: the rms error of the calibrated tool point against the noise-free truth at 300
held-out poses, its prediction from the covariance, and the ratio of the two fits.

Real (TIAGo, ``shared/data/real/tiago-mocap``): FIGAROH's three error models fitted on the
training session (2021-11-30) alone, on marker 1 (``x1,y1,z1``, FIGAROH's protocol) and on all
four markers, each with kinecal's default sigma (0.1 mm per axis) and with the row's
``marker_std_mm`` as ``sigma_p``; evaluated on the held-out session of another day
(2021-11-26) as it is (base and markers are fixed on the robot: nothing is re-estimated).
The held-out figure is marker 1's, FIGAROH's measure; the other markers' held-out errors are
beside it for the fits that estimated their places. Nothing is chosen on the held-out day.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import kinecal
from kinecal.calibration import candidate_parameters
from kinecal.calibration import fitted_markers, marker_trial

sys.path.insert(0, str(Path(__file__).resolve().parent))
import real_data  # noqa: E402  (the shared data's paths, the URDF loader and FIGAROH's figures)

SEED0 = 100
TRAIN = "qualisys_2021-11-30_static_postures.csv"
HELD = "qualisys_2021-11-26_static_postures.csv"
MODELS = ("registration", "joint-offsets", "full")


def simulated(reps):
    trials = [marker_trial(SEED0 + i) for i in range(reps)]

    def rms(kind, key):
        return float(np.sqrt(np.mean([t[kind][key] ** 2 for t in trials])))
    out = {k: {"real_mm": rms(k, "real_mm"), "predicted_mm": rms(k, "predicted_mm"),
               "rank": trials[0][k]["result"].rank} for k in ("all", "one")}
    out["ratio"] = out["all"]["real_mm"] / out["one"]["real_mm"]
    out["seeds"] = [t["seed"] for t in trials]
    return out


def marker_std(path):
    """The file's per-row ``marker_std_mm`` in metres."""
    with open(path, newline="") as fh:
        return np.array([float(r["marker_std_mm"]) for r in csv.DictReader(fh)]) * 1e-3


def tiago():
    """The TIAGo fits: one row per error model and data variant."""
    folder = real_data.REAL / "tiago-mocap"
    robot = real_data.load(folder / "tiago_48_schunk.urdf", "wrist_ft_tool_link")
    with warnings.catch_warnings():  # the torso read 0.15 mm above its upper limit
        warnings.simplefilter("ignore")
        every = kinecal.read_measurements(folder / TRAIN, robot)
        one = kinecal.read_measurements(folder / TRAIN, robot, columns=real_data.XYZ)
        held = kinecal.read_measurements(folder / HELD, robot)
    sigma = marker_std(folder / TRAIN)
    variants = (("marker 1", one), ("marker 1, per-row sigma", one.with_sigmas(sigma_p=sigma)),
                ("4 markers", every), ("4 markers, per-row sigma", every.with_sigmas(sigma_p=sigma)))
    rows = []
    for model in MODELS:
        for name, data in variants:
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = kinecal.calibrate(robot, data, free=candidate_parameters(robot, model))
            cal = fitted_markers(res.robot, res.block_params, data)
            ev = kinecal.evaluate(cal, held)
            rows.append({"model": model, "data": name, "params": len(res.identified), "rank": res.rank,
                         "train_mm": kinecal.evaluate(cal, every)["rms_mm"], "held_mm": ev["rms_mm"],
                         "held_markers_mm": [m["rms_mm"] for m in ev.get("markers", []) if m["offset"] == "robot"],
                         "outliers": len(res.outliers), "figaroh": real_data.FIGAROH["TIAGo"][model],
                         "seconds": time.perf_counter() - t0})
            r = rows[-1]
            print(f"# {model:14s} {name:25s} {r['params']:3d} params  train {r['train_mm']:.3f}  held-out "
                  f"{r['held_mm']:.3f} mm ({r['seconds']:.1f} s)", file=sys.stderr)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=10)
    ap.add_argument("--no-real", action="store_true")
    args = ap.parse_args(argv)
    s = simulated(args.reps)
    print(f"simulated UR5, 4 markers vs marker 1 alone, {args.reps} replicates (seeds {s['seeds'][0]}.."
          f"{s['seeds'][-1]}), held-out tool-point rms against the truth:")
    for k, label in (("all", "4 markers"), ("one", "marker 1")):
        v = s[k]
        print(f"  {label:10s} rank {v['rank']:3d}  real {v['real_mm']:.4f} mm  predicted {v['predicted_mm']:.4f} mm  "
              f"(predicted / real {v['predicted_mm'] / v['real_mm']:.2f})")
    print(f"  ratio 4 markers / marker 1: {s['ratio']:.3f} (1/2 is what 4x the equations give)")
    if args.no_real:
        return 0
    rows = tiago()
    print("\n| TIAGo error model | fitted on | params identified | training RMSE marker 1 mm | "
          "held-out RMSE marker 1 mm (FIGAROH) | held-out markers 2-4 rms mm |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['model']} | {r['data']} | {r['params']} | {r['train_mm']:.3f} | {r['held_mm']:.3f} "
              f"({r['figaroh'][1]:.2f}) | {' / '.join(f'{v:.2f}' for v in r['held_markers_mm']) or '-'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
