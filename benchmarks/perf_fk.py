"""Forward kinematics of 1, 1,000 and 100,000 configurations: kinecal against Pinocchio and
robotics-toolbox, the same robot in each, poses compared.

Robots:
- ``ur5e``: kinecal's built-in (standard DH); Pinocchio reads the URDF that kinecal writes
  for it (``kinecal.write_urdf``); robotics-toolbox builds a ``DHRobot`` from the same
  DH table (``fkine``) and its ETS (``ETS.eval``);
- ``tiago``: the shared TIAGo URDF (torso lift, prismatic, and seven arm joints), chain
  ``base_footprint`` to ``wrist_ft_tool_link``, read by ``kinecal.load_urdf`` and by
  ``pinocchio.buildModelFromUrdf`` (reduced to the eight chain joints, the rest locked at 0).

kinecal is called once on the batch ``(M, n)``, on its compiled path (numba, one thread, as
the library runs) and on its numpy path (``kinecal numpy path``), in the same process; from
``_LANES`` configurations on, also the same block kernel on two numba threads
(``benchmarks/_threads.py``, benchmark only: ``kinecal 2 threads``); Pinocchio once per
configuration on one thread (``forwardKinematics`` + ``updateFramePlacement``, results copied
into one ``(M, 4, 4)`` array, as a user would); ``ETS.eval`` on the batch; ``DHRobot.fkine`` on
the batch (it loops inside). kinecal's paths and Pinocchio take turns in ``--rounds`` rounds
(``_bench.alternating``): each time is printed as min / median over the rounds, and the
ratios as the ratio of the minima / the median of the ratios within a round. Poses: the
largest entry-wise difference to Pinocchio's over all M poses.

    .venv/bin/python benchmarks/perf_fk.py            # the table in docs/performance.md
    .venv/bin/python benchmarks/perf_fk.py --sizes 1,1000 --rounds 3
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

import _bench as B
import _threads
import kinecal
from kinecal.model import kernels, preferring
from kinecal.formats import load_urdf, write_urdf

SEED = 20261214


def pinocchio_fk(pin, model, frame_id):
    data = model.createData()

    def fk(q):
        out = np.empty((len(q), 4, 4))
        for i, qi in enumerate(q):
            pin.forwardKinematics(model, data, qi)
            out[i] = pin.updateFramePlacement(model, data, frame_id).homogeneous
        return out
    return fk


def numpy_path(robot, q):
    with preferring("numpy"):
        return kinecal.forward_kinematics(robot, q)


def spread(times):
    """``min / median`` of seconds."""
    return f"{B.fmt_time(min(times))} / {B.fmt_time(float(np.median(times)))}"


def ratios(slow, fast):
    """``a / b`` of two tools' times in the same rounds: the ratio of the minima, then the
    median of the ratios round by round."""
    paired = np.median(np.asarray(slow) / np.asarray(fast))
    return f"{B.ratio(min(slow) / min(fast))} / {B.ratio(paired)}"


def pinocchio_chain(pin, urdf, joints, tip):
    """Pinocchio's model of ``urdf`` with only ``joints`` free, and the tip frame's id."""
    model = pin.buildModelFromUrdf(str(urdf))
    lock = [model.getJointId(n) for n in model.names[1:] if n not in joints]
    if lock:
        model = pin.buildReducedModel(model, lock, pin.neutral(model))
    order = [model.names[k] for k in range(1, model.njoints)]
    if order != list(joints) or model.nq != len(joints):
        raise RuntimeError(f"pinocchio's joints {order} (nq {model.nq}) are not the chain {joints}")
    return model, model.getFrameId(tip)


def cases(tmp: Path):
    """(name, kinecal robot, URDF path, tip link, DH rows or None)."""
    ur5e = kinecal.load_robot("ur5e")
    path = tmp / "ur5e.urdf"
    write_urdf(ur5e, path)
    yield "ur5e (6R, DH)", ur5e, path, "kinecal_tool", kinecal.dh_rows(ur5e)
    tiago = load_urdf(B.TIAGO_URDF, tip=B.TIAGO_TIP)
    yield "tiago (P+7R, URDF)", tiago, B.strip_geometry(B.TIAGO_URDF, tmp / "tiago.urdf"), B.TIAGO_TIP, None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1,1000,100000")
    ap.add_argument("--rounds", type=int, default=7, help="rounds in which kinecal and Pinocchio take turns")
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]
    B.quiet()
    pin, pin_why = B.peer("pinocchio")
    rtb, rtb_why = B.peer("roboticstoolbox")
    B.header("Forward kinematics: kinecal batched vs Pinocchio per configuration vs robotics-toolbox")
    print(f"kinecal {kinecal.__version__}; pinocchio {B.version('pin') if pin else pin_why}; "
          f"roboticstoolbox-python {B.version('roboticstoolbox-python') if rtb else rtb_why}\n")
    rows = []
    worst = worst_paths = 0.0
    compiled = kernels() is not None
    if not compiled:
        print("numba is not installed: both kinecal columns are its numpy path\n")
    with tempfile.TemporaryDirectory() as tmpdir:
        for name, robot, urdf, tip, dh in cases(Path(tmpdir)):
            fk_pin = None
            if pin:
                model, fid = pinocchio_chain(pin, urdf, robot.joint_names, tip)
                fk_pin = pinocchio_fk(pin, model, fid)
            ets = fkine = None
            if rtb and dh is not None:
                links = [rtb.RevoluteDH(d=r["d"], a=r["a"], alpha=r["alpha"], offset=r["theta"]) for r in dh]
                rb = rtb.DHRobot(links, name="ur5e")
                ets = rb.ets()
                fkine = rb.fkine
            for M in sizes:
                q = kinecal.random_configurations(robot, M, SEED + M)
                qk = q[0] if M == 1 else q
                fs = {"k": lambda: kinecal.forward_kinematics(robot, qk)}
                threads = compiled and M >= _threads.LANES and _threads.max_threads() >= 2
                if threads:
                    fs["k2"] = lambda: _threads.fk_threads(robot, q, 2)
                fs["np"] = lambda: numpy_path(robot, qk)
                if fk_pin:
                    fs["pin"] = lambda: fk_pin(q)
                t = B.alternating(fs, rounds=args.rounds)
                T_k = kinecal.forward_kinematics(robot, q)
                worst_paths = max(worst_paths, float(np.abs(numpy_path(robot, q) - T_k).max()))
                if threads:
                    worst_paths = max(worst_paths, float(np.abs(_threads.fk_threads(robot, q, 2) - T_k).max()))
                row = [name, f"{M:,}", spread(t["k"]), spread(t["k2"]) if threads else "-",
                       B.fmt_time(min(t["np"]))]
                if fk_pin:
                    diff = float(np.abs(fk_pin(q) - T_k).max())
                    worst = max(worst, diff)
                    row += [spread(t["pin"]), ratios(t["pin"], t["k"]),
                            ratios(t["pin"], t["k2"]) if threads else "-", f"{diff:.1e}"]
                else:
                    row += ["-", "-", "-", "-"]
                t_k = min(t["k"])
                if ets is not None:
                    qe = q[0] if M == 1 else q
                    t_e = B.best(lambda: ets.eval(qe))
                    d_e = float(np.abs(np.reshape(ets.eval(qe), (-1, 4, 4)) - T_k).max())
                    t_f = B.best(lambda: fkine(qe), repeat=1 if M > 10000 else 3)
                    row += [B.fmt_time(t_e), B.ratio(t_e / t_k), B.fmt_time(t_f), B.ratio(t_f / t_k), f"{d_e:.1e}"]
                else:
                    row += ["-"] * 5
                B.progress(rows, row)
    B.finish(["robot", "configurations", "kinecal (1 thread) min / median", "kinecal 2 threads min / median",
              "kinecal numpy path", "Pinocchio loop (1 thread) min / median",
              "Pinocchio / kinecal (1 thread)", "Pinocchio / kinecal 2 threads", "max abs diff (pin)", "rtb ETS.eval", "rtb ETS / kinecal", "rtb fkine",
              "rtb fkine / kinecal", "max abs diff (rtb)"], rows,
             [("Pinocchio", "" if pin else pin_why), ("robotics-toolbox", "" if rtb else rtb_why)])
    print(f"\nlargest pose difference to Pinocchio: {worst:.2e} (must be <= 1e-12); "
          f"between kinecal's two paths: {worst_paths:.2e} (must be <= 1e-12)")
    return 0 if max(worst, worst_paths) <= 1e-12 else 1


if __name__ == "__main__":
    raise SystemExit(main())
