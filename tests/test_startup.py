"""Fixed costs: `kinecal --help` loads no numpy, and the command line runs on one OpenBLAS
thread unless told otherwise (docs/performance.md)."""

from __future__ import annotations

import os
import subprocess
import sys


def _run(code, env=None):
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env=env)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def _help_loads(module):
    code = ("import sys, contextlib, io\nfrom kinecal.cli._cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n    rc = main(['--help'])\n"
            f"print(rc, {module!r} in sys.modules)")
    return _run(code) == "0 True"


def test_help_loads_no_numpy():
    assert not _help_loads("numpy")


def test_help_loads_no_typing():
    """The type hints cost start-up nothing: annotations are strings (``from __future__ import
    annotations``) and the modules ``--help`` loads import the names they use under
    ``if TYPE_CHECKING:`` only (importing ``typing`` after argparse took 8 to 15 ms here, on
    a loaded machine)."""
    assert not _help_loads("typing")
    assert _help_loads("argparse")  # the check sees what --help does load


def test_command_line_sets_one_blas_thread_unless_set():
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    code = "import os, kinecal.cli._cli; print(os.environ['OPENBLAS_NUM_THREADS'])"
    assert _run(code, env) == "1"
    assert _run(code, dict(env, OPENBLAS_NUM_THREADS="2")) == "2"
