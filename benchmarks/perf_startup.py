"""Cold start: ``kinecal --help`` and ``kinecal calibrate`` on a small file, against
``import pinocchio`` and ``import figaroh``, each a new process.

Each command runs ``--runs`` times in a fresh interpreter of this venv (after one run that
is not counted, so that every timed run finds the files in the page cache: "cold" means a
new process, not an empty disk cache); the table gives the best and the median wall time.
The small file: 30 poses of the built-in ``ur5-seed`` simulated with a perturbed model
(seed below), positions only.

    .venv/bin/python benchmarks/perf_startup.py            # the table in docs/performance.md

CPU time (user + system of the child, ``resource.getrusage``) is given beside the wall time:
on a shared machine it moves less. ``--baseline REV`` runs every kinecal command also on the
source of commit ``REV`` (``git archive`` into a temporary folder, on ``PYTHONPATH``), in
turn with this checkout's (A B A B ...), and gives the CPU ratio of the medians: a before /
after in one run.

    .venv/bin/python benchmarks/perf_startup.py --baseline f9067dd
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import _bench as B

SEED = 20261216
POSES = 30


def small_file(path: Path, poses: int) -> Path:
    import kinecal
    robot = kinecal.load_robot("ur5-seed")
    true = kinecal.random_robot(robot, SEED)
    data = kinecal.simulate_measurements(true, kinecal.random_configurations(robot, poses, SEED + 1),
                                         SEED + 2, noise=5e-5)
    kinecal.write_measurements(path, data)
    return path


def _child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_once(cmd, env=None):
    """Wall and CPU seconds of one run of ``cmd``, and its failure (or "")."""
    c0, t0 = _child_cpu(), time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    wall, cpu = time.perf_counter() - t0, _child_cpu() - c0
    why = "" if out.returncode == 0 else (out.stderr.strip().splitlines()[-1] if out.stderr.strip()
                                          else f"exit {out.returncode}")
    return wall, cpu, why


def run_times(cmds, runs):
    """``runs`` runs of each ``(cmd, env)`` in ``cmds``, in turn, after one untimed run each:
    per command the wall and CPU times, or None and why it failed."""
    for cmd, env in cmds:
        subprocess.run(cmd, capture_output=True, check=False, timeout=600, env=env)
    out = [([], []) for _ in cmds]
    for _ in range(runs):
        for (cmd, env), (walls, cpus) in zip(cmds, out):
            wall, cpu, why = run_once(cmd, env)
            if why:
                return None, why
            walls.append(wall)
            cpus.append(cpu)
    return out, ""


def baseline_source(rev, tmp: Path):
    """The ``src`` folder of commit ``rev``, unpacked into ``tmp``."""
    archive = subprocess.run(["git", "archive", rev, "src"], cwd=B.ROOT, capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", str(tmp)], input=archive.stdout, check=True)
    return tmp / "src"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--baseline", help="a commit to run the kinecal commands on as well, in turn")
    args = ap.parse_args(argv)
    py = sys.executable
    # the same entry for this checkout (kinecal.cli.main) and for a baseline from before the
    # layers, whose command line was the flat private module kinecal._cli (no public name then;
    # tests/test_public_names.py lists this line as the one exception of its kind)
    kinecal_cli = [py, "-c", "import importlib, importlib.util, sys; "
                   "m = 'kinecal.cli' if importlib.util.find_spec('kinecal.cli') else 'kinecal._cli'; "
                   "sys.exit(importlib.import_module(m).main())"]
    B.header("Cold start, a new process each")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        data = small_file(tmp / "small.csv", POSES)
        data200 = small_file(tmp / "p200.csv", 200)
        out = tmp / "calibrated.yaml"
        base_env = None
        if args.baseline:
            (tmp / "base").mkdir()
            base_env = dict(os.environ, PYTHONPATH=str(baseline_source(args.baseline, tmp / "base")))
            print(f"baseline: {args.baseline} (its src/ on PYTHONPATH), run in turn with this checkout\n")
        cases = [
            ("python -c pass (the interpreter alone)", [py, "-c", "pass"], False),
            ("kinecal --help", kinecal_cli + ["--help"], True),
            ("python -c 'import kinecal'", [py, "-c", "import kinecal"], False),
            (f"kinecal calibrate small.csv ({POSES} poses) --robot ur5-seed --out ...",
             kinecal_cli + ["calibrate", str(data), "--robot", "ur5-seed", "--out", str(out)], True),
            ("kinecal calibrate p200.csv (200 poses) --robot ur5-seed --out ...",
             kinecal_cli + ["calibrate", str(data200), "--robot", "ur5-seed", "--out", str(out)], True),
            ("kinecal demo --out ...", kinecal_cli + ["demo", "--out", str(tmp / "demo")], True),
            ("python -c 'import pinocchio'", [py, "-c", "import pinocchio"], False),
            ("python -c 'import figaroh'", [py, "-c", "import figaroh"], False),
            ("python -c 'from figaroh.calibration.base_calibration import BaseCalibration'",
             [py, "-c", "from figaroh.calibration.base_calibration import BaseCalibration"], False),
            ("python -c 'import roboticstoolbox'", [py, "-c", "import roboticstoolbox"], False),
        ]
        rows, best = [], {}
        for label, cmd, ours in cases:
            cmds = [(cmd, None)] + ([(cmd, base_env)] if ours and base_env else [])
            times, why = run_times(cmds, args.runs)
            if times is None:
                B.progress(rows, [label, "-", "-", "-", "-", "-", f"failed: {why}"])
                continue
            (walls, cpus) = times[0]
            best[label] = min(walls)
            row = [label, B.fmt_time(min(walls)), B.fmt_time(statistics.median(walls)),
                   B.fmt_time(statistics.median(cpus))]
            if len(times) > 1:
                base_cpu = statistics.median(times[1][1])
                row += [B.fmt_time(base_cpu), B.ratio(base_cpu / statistics.median(cpus))]
            else:
                row += ["-", "-"]
            B.progress(rows, row + [""])
    B.finish(["command", "best", "median", "CPU median", "baseline CPU median", "baseline / this",
              "note"], rows)
    fig = best.get("python -c 'import figaroh'")
    helpt = best.get("kinecal --help")
    if fig and helpt:
        print(f"\nkinecal --help / import figaroh = {helpt / fig:.3f} (must be < 1/3)")
        return 0 if helpt < fig / 3 else 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
