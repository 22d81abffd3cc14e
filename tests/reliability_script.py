"""scripts/reliability_table.py as a module, for the tests that run its cases and files."""

import importlib.util
import sys
from pathlib import Path

PATH = Path(__file__).resolve().parents[1] / "scripts" / "reliability_table.py"


def load():
    if "reliability_table" not in sys.modules:
        spec = importlib.util.spec_from_file_location("reliability_table", PATH)
        mod = importlib.util.module_from_spec(spec)
        sys.modules["reliability_table"] = mod
        spec.loader.exec_module(mod)
    return sys.modules["reliability_table"]
