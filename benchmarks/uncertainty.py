"""Monte Carlo of kinecal's uncertainty figures: are they honest, situation by situation?

Each situation is calibrated ``--reps`` times on simulated data whose truth is known
(seeds printed), and each figure kinecal gives is set against the truth:

- standard errors: mean z^2 of (estimate - truth) / std error (1 when honest) and the
  coverage of the 95 % intervals;
- predicted workspace rms / the real rms error of the model over the same configurations;
- real error: the model's rms error against the truth, over that of the clean fit;
- cross-validation (--cv) / the real held-out rms error on fresh measurements.

Usage: ``.venv/bin/python benchmarks/uncertainty.py [--reps 200] [--only NAME ...]``
(docs/uncertainty.md has the table this prints).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from kinecal._trials import uncertainty_trial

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


def summarise(trials, clean_real=None) -> dict:
    z = np.concatenate([t["z"] for t in trials])
    cover = np.concatenate([np.abs(t["err"]) <= t["half95"] for t in trials])
    pred = np.sqrt(np.mean([t["predicted_mm"] ** 2 for t in trials]))
    real = np.sqrt(np.mean([t["real_mm"] ** 2 for t in trials]))
    out = {"z2": float(np.mean(z ** 2)), "cover": float(np.mean(cover)), "pred_real": float(pred / real),
           "real_mm": float(real), "pred_mm": float(pred)}
    if clean_real:
        out["real_clean"] = float(real / clean_real)
    if "cv_mm" in trials[0]:
        held = np.sqrt(np.mean([t["held_mm"] ** 2 for t in trials]))
        out["cv_held"] = float(np.sqrt(np.mean([t["cv_mm"] ** 2 for t in trials])) / held)
        out["cv_all_held"] = float(np.sqrt(np.mean([t["cv_all_mm"] ** 2 for t in trials])) / held)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--reps", type=int, default=200, help="replicates per situation (default 200)")
    p.add_argument("--seed", type=int, default=0, help="first seed; replicate i uses seed + i (default 0)")
    p.add_argument("--only", nargs="*", help="situations whose name contains any of these words")
    args = p.parse_args(argv)
    seeds = range(args.seed, args.seed + args.reps)
    print(f"seeds {seeds.start}..{seeds.stop - 1} ({args.reps} replicates per situation)")
    names = [n for n in SITUATIONS if not args.only or any(w in n for w in args.only)]
    clean = {}
    head = f"{'situation':32s} {'mean z^2':>8s} {'95% cover':>9s} {'pred/real':>9s} {'real/clean':>10s} {'cv/held':>8s} {'cv all/held':>11s} {'s':>5s}"
    print(head)
    for name in names:
        case, opts = SITUATIONS[name]
        t0 = time.perf_counter()
        trials = [uncertainty_trial(s, case=case, **opts) for s in seeds]
        if "clean" in name and not opts:
            clean[case] = np.sqrt(np.mean([t["real_mm"] ** 2 for t in trials]))
        s = summarise(trials, clean.get(case) if not opts.get("poses") and not opts.get("frozen") else None)
        f = lambda k, fmt="8.3f": format(s[k], fmt) if k in s else "-".rjust(int(fmt.split(".")[0]))
        print(f"{name:32s} {f('z2')} {f('cover', '9.3f')} {f('pred_real', '9.3f')} {f('real_clean', '10.3f')} "
              f"{f('cv_held')} {f('cv_all_held', '11.3f')} {time.perf_counter() - t0:5.0f}")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
