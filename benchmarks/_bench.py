"""What the perf_* benchmarks share: the machine, timing, peers, tables.

Timing is the best (minimum) of several repeats of wall-clock time, each repeat long enough
to be measured (``best``): on a shared machine the minimum is the estimate least disturbed
by other work. Every run prints the machine it ran on first.
"""

from __future__ import annotations

import importlib
import os
import platform
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# the shared data folder beside the checkout (../shared), or the one KINECAL_SHARED names
SHARED = Path(os.environ.get("KINECAL_SHARED") or ROOT.parent / "shared") / "data" / "real"
TIAGO = SHARED / "tiago-mocap"
TIAGO_URDF = TIAGO / "tiago_48_schunk.urdf"
TIAGO_TRAIN = TIAGO / "qualisys_2021-11-30_static_postures.csv"
TIAGO_HELDOUT = TIAGO / "qualisys_2021-11-26_static_postures.csv"
TIAGO_TIP = "wrist_ft_tool_link"
TIAGO_JOINTS = ["torso_lift_joint"] + [f"arm_{i}_joint" for i in range(1, 8)]
MARKER = {"x": "x1", "y": "y1", "z": "z1"}  # the point the published protocol uses


def machine() -> str:
    """One line naming the machine: CPU model and cores, OS, Python, numpy."""
    cpu = platform.processor() or platform.machine()
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout
        fields = dict(line.split(":", 1) for line in out.splitlines() if ":" in line)
        cpu = f"{fields.get('Model name', cpu).strip()}, {fields.get('CPU(s)', '?').strip()} CPUs"
    except (OSError, subprocess.SubprocessError, ValueError):
        pass
    return (f"{cpu}; {platform.system()} {platform.release()}; Python {platform.python_version()}; "
            f"numpy {np.__version__}")


def revision() -> str:
    """The kinecal source measured: ``KINECAL_REVISION`` when set (a snapshot of a commit),
    else the repository's commit, marked ``+changes`` where ``src/`` differs from it."""
    if os.environ.get("KINECAL_REVISION"):
        return os.environ["KINECAL_REVISION"]
    try:
        run = dict(capture_output=True, text=True, timeout=10, cwd=ROOT)
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], **run).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "src"], **run).stdout.strip()
        return (head + (" +changes" if dirty else "")) or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def header(title: str) -> None:
    print(f"# {title}\n")
    print(f"machine: {machine()}")
    print(f"kinecal source: {revision()}")
    print(f"date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}\n")


def best(f, *, repeat=5, min_time=0.05, max_number=10000) -> float:
    """Best seconds per call of ``f()`` over ``repeat`` repeats of ``number`` calls each,
    ``number`` chosen so that one repeat lasts about ``min_time`` (at least one call)."""
    return min(spread(f, repeat=repeat, min_time=min_time, max_number=max_number))


def spread(f, *, repeat=5, min_time=0.05, max_number=10000) -> list:
    """Seconds per call of ``f()`` in each of ``repeat`` repeats (as :func:`best`)."""
    t0 = time.perf_counter()
    f()
    once = time.perf_counter() - t0
    number = int(min(max_number, max(1, min_time / max(once, 1e-9))))
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            f()
        times.append((time.perf_counter() - t0) / number)
    return times


def alternating(fs: dict, rounds=5, **kw) -> dict:
    """Seconds per call of each ``fs[name]()`` in each of ``rounds`` rounds, the functions
    taking turns within a round (one repeat of :func:`spread` each), so that a change in the
    machine's load falls on all of them: paired ratios round by round."""
    out = {name: [] for name in fs}
    for _ in range(rounds):
        for name, f in fs.items():
            out[name] += spread(f, repeat=1, **kw)
    return out


def peer(module: str):
    """The imported peer module, or ``(None, reason)`` when it cannot be imported."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return importlib.import_module(module), ""
    except Exception as exc:  # any import failure is reported, not raised
        return None, f"{module} cannot be imported: {type(exc).__name__}: {exc}"


def version(module: str) -> str:
    try:
        from importlib.metadata import version as v
        return v(module)
    except Exception:
        return "?"


def fmt_time(s: float) -> str:
    if s != s:  # nan
        return "-"
    if s < 1e-3:
        return f"{s * 1e6:.1f} µs"
    if s < 1.0:
        return f"{s * 1e3:.2f} ms"
    return f"{s:.2f} s"


def ratio(x: float) -> str:
    """A speed ratio: ``8.5x``, ``0.31x``, ``0.031x``."""
    return f"{x:.1f}x" if x >= 1 else f"{x:.2g}x"


def table(headers, rows) -> str:
    """A Markdown table."""
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def progress(rows, row) -> None:
    """Add a finished row to ``rows`` and print it as it comes (long runs show that they run)."""
    rows.append(row)
    print("  " + " | ".join(str(c) for c in row), flush=True)


def finish(headers, rows, not_run=()) -> None:
    """The table of all rows, then why each peer in ``not_run`` (name, reason) did not run."""
    print()
    print(table(headers, rows))
    for name, why in not_run:
        if why:
            print(f"\n{name} not run: {why}")


def strip_geometry(urdf: Path, out: Path) -> Path:
    """A copy of a URDF without ``<visual>`` and ``<collision>`` (peers that load meshes
    fail on package:// paths that are not installed; kinematics is all that is compared)."""
    import xml.etree.ElementTree as ET
    tree = ET.parse(urdf)
    for link in tree.getroot().iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    tree.write(out)
    return out


def quiet():
    """Silence warnings from the peers (deprecations, converters registered twice)."""
    warnings.simplefilter("ignore")
    sys.stderr.flush()
