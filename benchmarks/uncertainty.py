"""Monte Carlo of kinecal's uncertainty figures: are they honest, situation by situation?

Each situation is calibrated ``--reps`` times on simulated data whose truth is known
(seeds printed), and each figure kinecal gives is set against the truth:

- standard errors: mean z^2 of (estimate - truth) / std error (1 when honest) and the
  coverage of the 95 % intervals;
- predicted workspace rms / the real rms error of the model over the same configurations;
- real error: the model's rms error against the truth, over that of the clean fit;
- cross-validation (--cv) / the real held-out rms error on fresh measurements.

``--real``: the same comparison on real data, where the truth is unknown: the predicted rms
error of a held-out measurement (the model's predicted uncertainty at its configuration plus
the noise the fit's residuals show) beside the real one, for the UR5e pendant leave-one-out
(each of the 18 rows predicted by the fit of the other 17, base and tool held, pendant
weights as benchmarks/ur5e_pendant.py) and TIAGo's held-out session (fitted on 2021-11-30,
predicting 2021-11-26; full model, as benchmarks/real_data.py), and TIAGo's 5-fold
cross-validation of the training session beside the held-out session's real error.

Usage: ``.venv/bin/python benchmarks/uncertainty.py [--reps 200] [--only NAME ...] [--real]``
(docs/uncertainty.md has the tables this prints).
"""

from __future__ import annotations

import argparse
import sys
import time

import warnings

import numpy as np

import kinecal
from _bench import MARKER, SHARED, TIAGO_HELDOUT, TIAGO_TIP, TIAGO_TRAIN, TIAGO_URDF
from kinecal.calibration import candidate_parameters, format_verdict, summarise_trials, uncertainty_trial, verdict
from kinecal.formats import pendant_sigmas

# name -> (case, options of uncertainty_trial)
SITUATIONS = {
    "ur5 clean": ("ur5", {}),
    "ur10e clean": ("ur10e", {}),
    "ur5 huber 5% outliers": ("ur5", dict(outliers=3, loss="huber")),
    "ur10e huber 5% outliers": ("ur10e", dict(outliers=3, loss="huber")),
    "ur5 soft_l1 5% outliers": ("ur5", dict(outliers=3, loss="soft_l1")),
    "ur10e soft_l1 5% outliers": ("ur10e", dict(outliers=3, loss="soft_l1")),
    "ur5 drop-outliers 5%": ("ur5", dict(outliers=3, drop_outliers=True)),
    "ur10e drop-outliers 5%": ("ur10e", dict(outliers=3, drop_outliers=True)),
    "ur5 cv, 5% outliers, huber": ("ur5", dict(outliers=3, loss="huber", cv=5)),
    "ur10e cv, 5% outliers, huber": ("ur10e", dict(outliers=3, loss="huber", cv=5)),
    "ur5 joint 4 never moves": ("ur5", dict(frozen=3)),
    "ur10e joint 4 never moves": ("ur10e", dict(frozen=3)),
    "ur5 8 poses": ("ur5", dict(poses=8)),
    "ur10e 12 poses": ("ur10e", dict(poses=12)),
    "ur5 clean, cv": ("ur5", dict(cv=5)),
    "ur10e clean, cv": ("ur10e", dict(cv=5)),
}


def predicted_measurement_mm(res, data):
    """Per row of ``data``, the predicted rms length of a measurement's position error (mm):
    the model's predicted uncertainty there and the noise the fit's residuals show."""
    model = kinecal.predicted_position_std(res, data.q) ** 2
    noise = 3.0 * (res.sigma * np.asarray(data.sigma_p)) ** 2 * np.ones(len(data))
    return np.sqrt(model + noise) * 1e3, np.sqrt(model) * 1e3


def real_data() -> None:
    print("| data | rows fitted | parameters | a-posteriori sigma | predicted model rms (mm) | "
          "predicted held-out rms (mm) | real held-out rms (mm) | real / predicted |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")

    def row(label, n, res, pred, model, real):
        p, m, r = (float(np.sqrt(np.mean(np.square(v)))) for v in (pred, model, real))
        print(f"| {label} | {n} | {len(res.identified)} | {res.sigma:.3g} | {m:.4f} | {p:.4f} | {r:.4f} | {r / p:.2f} |")

    nominal = kinecal.load_robot("ur5e")
    data = kinecal.read_measurements(SHARED / "ur5e-pendant" / "joint-eef-data.csv", nominal)
    data = data.with_sigmas(*pendant_sigmas(nominal, data.q))
    for label, fix in (("UR5e pendant, leave-one-out, base and tool held", ["base", "tool"]),
                       ("UR5e pendant, leave-one-out, nothing held", [])):
        pred, model, real = [], [], []
        for k in range(len(data)):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = kinecal.calibrate(nominal, data.subset(np.setdiff1d(np.arange(len(data)), [k])), fix=fix)
            one = data.subset([k])
            p, m = predicted_measurement_mm(res, one)
            pred.append(p[0])
            model.append(m[0])
            real.append(kinecal.row_errors(res.robot, one)[0][0] * 1e3)
        row(label, len(data) - 1, res, pred, model, real)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = kinecal.load_robot(TIAGO_URDF, tip=TIAGO_TIP)
    train = kinecal.read_measurements(TIAGO_TRAIN, robot, columns=MARKER)
    held = kinecal.read_measurements(TIAGO_HELDOUT, robot, columns=MARKER)
    free = candidate_parameters(robot, "full")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = kinecal.calibrate(robot, train, free=free)
        cv = kinecal.cross_validate(robot, train, k=5, rng=0, flagged=res.outliers, free=free)
    p, m = predicted_measurement_mm(res, held)
    real = kinecal.row_errors(res.robot, held)[0] * 1e3
    row("TIAGo, fitted on 2021-11-30, held-out 2021-11-26", len(train), res, p, m, real)
    r = float(np.sqrt(np.mean(real ** 2)))
    print(f"\nTIAGo 5-fold cross-validation of the training session (seed 0): rms {cv['rms_mm']:.4f} mm "
          f"({cv['flagged']} rows flagged; all rows {cv['all']['rms_mm']:.4f} mm); the held-out session's "
          f"real rms {r:.4f} mm: real / cross-validated {r / cv['rms_mm']:.2f}; verdict of the fit: "
          f"{format_verdict(*verdict(res, cv))}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--reps", type=int, default=200, help="replicates per situation (default 200)")
    p.add_argument("--seed", type=int, default=0, help="first seed; replicate i uses seed + i (default 0)")
    p.add_argument("--only", nargs="*", help="situations whose name contains any of these words")
    p.add_argument("--real", action="store_true", help="the real-data comparison instead")
    args = p.parse_args(argv)
    if args.real:
        real_data()
        return 0
    seeds = range(args.seed, args.seed + args.reps)
    print(f"seeds {seeds.start}..{seeds.stop - 1} ({args.reps} replicates per situation)")
    names = [n for n in SITUATIONS if not args.only or any(w in n for w in args.only)]
    clean = {}
    cols = [("mean z^2", "z2"), ("cover t", "cover"), ("cover normal", "cover_normal"),
            ("pred/real", "pred_real"), ("real/clean", "real_clean"), ("cv/held", "cv_held"),
            ("cv all/held", "cv_all_held")]
    print("| situation | " + " | ".join(c for c, _ in cols) + " | time (s) |")
    print("|---|" + "---:|" * (len(cols) + 1))
    for name in names:
        case, opts = SITUATIONS[name]
        t0 = time.perf_counter()
        trials = [uncertainty_trial(s, case=case, **opts) for s in seeds]
        if name.endswith(" clean"):
            clean[case] = np.sqrt(np.mean([t["real_mm"] ** 2 for t in trials]))
        # the model's real error beside the clean fit's, where the two are comparable
        comparable = not opts.get("poses") and opts.get("frozen") is None
        s = summarise_trials(trials, clean.get(case) if comparable else None)
        cells = [f"{s[k]:.3f}" if k in s else "" for _, k in cols]
        print(f"| {name} | " + " | ".join(cells) + f" | {time.perf_counter() - t0:.0f} |")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
