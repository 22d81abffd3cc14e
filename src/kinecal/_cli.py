"""The command line: a thin layer over the library.

Each command lives in a module that defines ``register(subparsers)``; ``main`` turns every
kinecal error into one ``error:`` line and an exit status (INTERFACE.md), here and only here.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

# One BLAS thread, unless the environment says otherwise, set before numpy is loaded: kinecal's
# factorisations are of a few dozen columns, where OpenBLAS's threads gain nothing on an idle
# machine and make calls many times slower on a busy one (docs/performance.md)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from ._errors import KinecalError
from ._validate import one_line

# modules that register commands, in the order `kinecal --help` lists them
COMMAND_MODULES = (
    "kinecal._cmd_core",   # demo, calibrate, evaluate, simulate, robots, show
    "kinecal._cmd_plan",   # plan
    "kinecal._cmd_ur",     # import-ur, export, compensate
)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # usage errors: one line, exit status 2
        raise _UsageError(f"{self.prog}: {message}")


class _UsageError(Exception):
    pass


def build_parser() -> argparse.ArgumentParser:
    from . import __version__
    parser = _Parser(prog="kinecal", description="Kinematic calibration of serial robot arms.",
                     epilog="`kinecal COMMAND --help` describes a command; docs/cli.md all of them.")
    parser.add_argument("--version", action="version", version=f"kinecal {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:  # a command module not written yet
                continue
            raise
        module.register(sub)
    return parser


def main(argv=None) -> int:
    """Run the command line; returns the exit status (0 done, 1 failed, 2 bad input)."""
    try:
        parser = build_parser()
        argv = list(sys.argv[1:] if argv is None else argv)
        args = parser.parse_args(argv)
        args.argv = argv  # recorded in the provenance of what a command writes
        if not getattr(args, "func", None):
            print("error: no command given; `kinecal --help` lists them", file=sys.stderr)
            return 2
        from ._validate import cli_session  # warnings as `warning:` lines, inputs never written
        with cli_session():
            return int(args.func(args) or 0)
    except SystemExit as exc:  # --help and --version end here: a status, not an exception
        return exc.code if isinstance(exc.code, int) else 0
    except _UsageError as exc:
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return 2
    except KinecalError as exc:
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        print("error: interrupted; no output was written", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except MemoryError:
        print("error: out of memory", file=sys.stderr)
        return 1
    except Exception as exc:  # never a traceback to the user
        print(f"error: internal error ({type(exc).__name__}: {one_line(exc)}); please report it", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
