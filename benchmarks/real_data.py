"""kinecal on the peer's real data (FIGAROH's TIAGo, TALOS and UR10 examples), beside its
published figures.

    .venv/bin/python benchmarks/real_data.py [--markdown]

For each data set and error model: the number of parameters identified, the training
position RMSE and, for TIAGo, the RMSE on the held-out session of another day (the model
fitted on 2021-11-30 predicting 2021-11-26 as it is: base and marker frames are fixed on
the robot, so nothing is re-estimated). FIGAROH's figures are those of
``shared/data/real/README.md`` (position RMSE of the measured point, mm).

Set-up, like FIGAROH's (examples/tiago/heldout_protocol.py and the TALOS and UR10
configurations): the chain from the URDF's root to the named tool link; base frame 6
parameters and the measured point 3 (the tool translation) estimated with the joints;
TIAGo's torso lift joint is part of the chain; the measured point is marker ``x1,y1,z1``.
UR10 measures a 6-D pose (``x1,y1,z1`` and roll-pitch-yaw ``phix1,phiy1,phiz1``), so its
tool frame has 6 parameters; position and orientation are weighted with kinecal's default
sigmas (0.1 mm, 1 mrad). Nothing is tuned to the held-out data.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import kinecal
from kinecal._errormodels import candidate_parameters, dh_from_chain
from kinecal._transforms import matrix_from_rpy

ROOT = Path(__file__).resolve().parents[1]
REAL = ROOT.parent / "shared" / "data" / "real"
XYZ = {"x": "x1", "y": "y1", "z": "z1"}
MODELS = ("registration", "joint-offsets", "full", "full, DH/Hayati")

# FIGAROH, shared/data/real/README.md: {data set: {model: (training, held-out)}}
FIGAROH = {
    "TIAGo": {"registration": (3.37, 4.87), "joint-offsets": (2.88, 4.23), "full": (1.68, 3.22)},
    "TALOS left arm": {"registration": (5.16, None), "joint-offsets": (1.43, None), "full": (0.51, None)},
    "UR10 hand-eye": {"registration": (3.46, None), "joint-offsets": (3.22, None), "full": (2.71, None)},
}
# FIGAROH's parameter counts where its protocol states them (TIAGo, Linux)
FIGAROH_PARAMS = {"TIAGo": {"registration": 9, "joint-offsets": 14, "full": 30}}


def load(urdf, tip):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # TIAGo's <calibration> tag: reported by load_urdf
        return kinecal.load_robot(urdf, tip=tip)


def ur10_data(robot, path):
    """UR10's 6-D poses: positions and roll-pitch-yaw ``R = Rz Ry Rx`` as rotations."""
    import csv
    base = kinecal.read_measurements(path, robot, columns=XYZ)
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    rpy = np.array([[float(r["phix1"]), float(r["phiy1"]), float(r["phiz1"])] for r in rows])
    return kinecal.Measurements(base.q, base.position, matrix_from_rpy(rpy), None, rows=base.rows,
                                source=str(path), joint_names=robot.joint_names)


def data_sets():
    tiago = load(REAL / "tiago-mocap/tiago_48_schunk.urdf", "wrist_ft_tool_link")
    talos = load(REAL / "talos-left-arm/talos_full_v2.urdf", "gripper_left_base_link")
    ur10 = load(REAL / "ur10-handeye/ur10_robot.urdf", "wrist_3_link")
    tdir = REAL / "tiago-mocap"
    return [
        ("TIAGo", tiago,
         kinecal.read_measurements(tdir / "qualisys_2021-11-30_static_postures.csv", tiago, columns=XYZ),
         kinecal.read_measurements(tdir / "qualisys_2021-11-26_static_postures.csv", tiago, columns=XYZ)),
        ("TALOS left arm", talos,
         kinecal.read_measurements(REAL / "talos-left-arm/talos_left_arm_02_10_contact.csv", talos,
                                   columns=XYZ), None),
        ("UR10 hand-eye", ur10, ur10_data(ur10, REAL / "ur10-handeye/calibration.csv"), None),
    ]


def rms_mm(robot, data):
    return kinecal.evaluate(robot, data)["rms_mm"]


def run():
    rows = []
    for name, robot, train, held in data_sets():
        dh = dh_from_chain(robot)  # the same kinematics as a standard-DH (Hayati) table
        for model in MODELS:
            t0 = time.perf_counter()
            r, m = (dh, "full") if model.endswith("DH/Hayati") else (robot, model)
            res = kinecal.calibrate(r, train, free=candidate_parameters(r, m))
            ev = kinecal.evaluate(res.robot, train)
            row = {"data": name, "model": model, "n": len(train), "params": res.rank,
                   "train_mm": ev["rms_mm"], "held_mm": rms_mm(res.robot, held) if held is not None else None,
                   "n_held": len(held) if held is not None else None,
                   "deg": ev.get("mean_deg"), "figaroh": FIGAROH[name][m],
                   "figaroh_params": FIGAROH_PARAMS.get(name, {}).get(m),
                   "identified": res.identified, "seconds": time.perf_counter() - t0,
                   "success": res.success}
            rows.append(row)
            print(f"# {name:15s} {model:14s} {res.rank:3d} params  train {row['train_mm']:.2f} mm"
                  + (f"  held-out {row['held_mm']:.2f} mm" if held is not None else "")
                  + f"  ({row['seconds']:.1f} s)", file=sys.stderr)
    return rows


def _f(v, digits=2):
    return "-" if v is None else f"{v:.{digits}f}"


def table(rows) -> str:
    lines = ["| data set | error model | rows | params identified (FIGAROH) | training RMSE mm (FIGAROH) "
             "| held-out RMSE mm (FIGAROH) |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        fp = r["figaroh_params"]
        lines.append(f"| {r['data']} | {r['model']} | {r['n']} | {r['params']}"
                     f" ({fp if fp is not None else '-'}) | {_f(r['train_mm'], 3)} ({_f(r['figaroh'][0])}) | "
                     + (f"{_f(r['held_mm'], 3)} ({_f(r['figaroh'][1])}), {r['n_held']} rows |"
                        if r["held_mm"] is not None else "- |"))
    return "\n".join(lines)


PRIOR_GRID_M = (5e-5, 1e-4, 2e-4, 5e-4, 1e-3)  # prior sigmas tried (lengths; angles: / 0.1 m)


def variants():
    """TIAGo's full model, three variants that were tried and are not kinecal's default:
    the identifiable set taken at the registered model instead of the nominal one, pruning
    by PRESS, and a Gaussian prior whose width is chosen by leave-one-out on the training
    session. Each is decided on the training session alone; the held-out RMSE is reported."""
    from kinecal._errormodels import select_by_press
    from kinecal._identify import register_frames
    name, robot, train, held = data_sets()[0]
    free = candidate_parameters(robot, "full")
    out = []
    reg = register_frames(robot, train)
    res = kinecal.calibrate(reg, train, free=candidate_parameters(reg, "full"))
    out.append(("structure at the registered model", res))
    res, _ = select_by_press(robot, train, "full")
    out.append(("pruned by PRESS (training leave-one-out)", res))
    loo = {}
    for s in PRIOR_GRID_M:
        kw = dict(free=free, prior_sigma_length=s, prior_sigma_angle=s / 0.1)
        loo[s] = kinecal.cross_validate(robot, train, k=len(train), rng=0, **kw)["rms_mm"]
    best = min(loo, key=loo.get)
    res = kinecal.calibrate(robot, train, free=free, prior_sigma_length=best, prior_sigma_angle=best / 0.1)
    out.append((f"prior {best * 1e3:g} mm / {best / 0.1 * 1e3:g} mrad (training leave-one-out: "
                + ", ".join(f"{k * 1e3:g} mm {v:.3f}" for k, v in loo.items()) + ")", res))
    lines = ["| TIAGo full, variant | params identified | training RMSE mm | held-out RMSE mm |",
             "|---|---|---|---|"]
    for label, res in out:
        lines.append(f"| {label} | {res.rank} | {kinecal.evaluate(res.robot, train)['rms_mm']:.3f} | "
                     f"{rms_mm(res.robot, held):.3f} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", action="store_true", help="also print the identified names")
    ap.add_argument("--variants", action="store_true",
                    help="also TIAGo's full-model variants (about a minute)")
    args = ap.parse_args(argv)
    rows = run()
    print(table(rows))
    ur = [r for r in rows if r["deg"] is not None]
    for r in ur:
        print(f"\n{r['data']} {r['model']}: mean orientation error {r['deg']:.3f} deg (training)")
    if args.variants:
        print()
        print(variants())
    if args.markdown:
        for r in rows:
            print(f"\n{r['data']}, {r['model']}: {', '.join(r['identified'])}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
