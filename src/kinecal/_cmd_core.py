"""Commands: calibrate, evaluate, robots, show (the first cut; see docs/cli.md)."""

from __future__ import annotations

import json
import sys

import numpy as np


def add_robot_args(p, flag="--robot", required=True):
    p.add_argument(flag, required=required, metavar="ROBOT",
                   help="built-in name (`kinecal robots`), robot YAML file or URDF file")
    p.add_argument("--tip", metavar="LINK", help="URDF: the measured link")
    p.add_argument("--root", metavar="LINK", help="URDF: the chain's root link")


def add_data_args(p):
    p.add_argument("--length-unit", choices=("m", "mm", "cm"), default="m",
                   help="unit of lengths in the CSV (default m)")
    p.add_argument("--joint-unit", choices=("rad", "deg"), default="rad",
                   help="unit of revolute joint values in the CSV (default rad)")


def load_robot_arg(args, value=None):
    from ._robotfile import load_robot
    return load_robot(value if value is not None else args.robot, tip=args.tip, root=args.root)


def load_data_arg(args, robot, path):
    from ._data import read_measurements
    return read_measurements(path, robot, length_unit=args.length_unit, joint_unit=args.joint_unit)


def print_json(obj):
    json.dump(obj, sys.stdout, indent=2, default=lambda o: o.tolist() if isinstance(o, np.ndarray) else str(o))
    sys.stdout.write("\n")


def cmd_calibrate(args):
    from ._errormodels import candidate_parameters
    from ._identify import calibrate
    from ._robotfile import save_robot
    robot = load_robot_arg(args)
    data = load_data_arg(args, robot, args.data)
    fix = [s for s in (args.fix or "").split(",") if s.strip()]
    res = calibrate(robot, data, fix=fix, free=candidate_parameters(robot, args.model),
                    method=args.method, loss=args.loss)
    summary = res.summary()
    save_robot(res.robot, args.out, calibration={k: summary[k] for k in
                                                  ("rank", "rms_mm", "mean_mm", "max_mm", "method", "loss")})
    if args.json:
        print_json(summary)
    else:
        print(f"identified {res.rank} parameters; rms {summary['rms_mm']:.4f} mm, "
              f"mean {summary['mean_mm']:.4f} mm, max {summary['max_mm']:.4f} mm; wrote {args.out}")
    return 0


def cmd_evaluate(args):
    from ._evaluate import evaluate
    robot = load_robot_arg(args, args.robot_file)
    data = load_data_arg(args, robot, args.data)
    out = evaluate(robot, data)
    out.pop("errors_m")
    out.pop("errors_rad")
    if args.json:
        print_json(out)
    else:
        print(" ".join(f"{k} {v:.4f}" if isinstance(v, float) else f"{k} {v}" for k, v in out.items()))
    return 0


def cmd_robots(args):
    from ._robots import BUILTIN
    for name in sorted(BUILTIN):
        r = BUILTIN[name]()
        print(f"{name:16s} {r.n_joints} joints  {r.meta.get('source', '')}")
    return 0


def cmd_show(args):
    from ._robotfile import dumps_robot
    print(dumps_robot(load_robot_arg(args, args.robot_file)), end="")
    return 0


def register(sub):
    p = sub.add_parser("calibrate", help="identify a robot's parameters from measurements")
    p.add_argument("data", metavar="DATA", help="measurement CSV")
    add_robot_args(p)
    p.add_argument("--out", required=True, metavar="OUT", help="calibrated robot file to write")
    p.add_argument("--fix", metavar="LIST", help="comma-separated parameters or groups to hold")
    p.add_argument("--model", default="full", choices=("full", "joint-offsets", "registration"),
                   help="error model (default full)")
    p.add_argument("--method", default="lm", choices=("lm", "gauss-newton"))
    p.add_argument("--loss", default="linear", choices=("linear", "huber", "soft_l1"))
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_data_args(p)
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("evaluate", help="errors of a model against measurements")
    p.add_argument("robot_file", metavar="ROBOT")
    p.add_argument("data", metavar="DATA")
    p.add_argument("--tip")
    p.add_argument("--root")
    p.add_argument("--json", action="store_true")
    add_data_args(p)
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("robots", help="list the built-in robots")
    p.set_defaults(func=cmd_robots)

    p = sub.add_parser("show", help="print a robot's parameters")
    p.add_argument("robot_file", metavar="ROBOT")
    p.add_argument("--tip")
    p.add_argument("--root")
    p.set_defaults(func=cmd_show)
