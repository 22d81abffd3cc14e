"""Write each subpackage's ``if TYPE_CHECKING:`` imports from its ``lazy_exports`` map.

The map in each ``__init__.py`` is the one list of a layer's public names; type checkers
cannot read it, so the same names are imported under ``if TYPE_CHECKING:``, which this
script writes (``--check``: exit 1 where a block differs; ``tests/test_public_api.py``
checks the two agree).

    .venv/bin/python scripts/typed_exports.py --write
"""

from __future__ import annotations

import argparse
import ast
import sys
import textwrap
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "kinecal"
HEAD = "if TYPE_CHECKING:  # the same names for type checkers (tests/test_public_api.py checks they agree)\n"


def lazy_map(tree: ast.Module) -> dict:
    call = next(n for n in ast.walk(tree) if isinstance(n, ast.Call)
                and getattr(n.func, "id", "") == "lazy_exports")
    return ast.literal_eval(call.args[1])


def block(mapping: dict) -> str:
    lines = [HEAD]
    for module, names in mapping.items():
        text = f"from {module} import " + ", ".join(sorted(names))
        if len(text) <= 96:
            lines.append("    " + text + "\n")
            continue
        wrapped = textwrap.wrap(", ".join(sorted(names)), 96 - len(f"from {module} import ("))
        pad = " " * len(f"    from {module} import (")
        lines.append(f"    from {module} import ({wrapped[0]}\n"
                     + "".join(f"{pad}{w}\n" for w in wrapped[1:-1] if w)
                     + (f"{pad}{wrapped[-1]})\n" if len(wrapped) > 1 else ""))
        if len(wrapped) == 1:
            lines[-1] = lines[-1].rstrip("\n") + ")\n"
    return "".join(lines)


def rewritten(path: Path) -> str:
    text = path.read_text(encoding="utf-8")
    tree = ast.parse(text)
    start = text.index(HEAD.split("  #")[0])
    end = start + len(text[start:].split("\n\n", 1)[0]) + 1
    return text[:start] + block(lazy_map(tree)) + text[end:]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="rewrite the blocks (default: check)")
    args = ap.parse_args(argv)
    bad = []
    for init in sorted(SRC.glob("*/__init__.py")) + [SRC / "__init__.py"]:
        text = init.read_text(encoding="utf-8")
        if "lazy_exports(" not in text or "if TYPE_CHECKING:" not in text:
            continue
        new = rewritten(init)
        if new != text:
            bad.append(str(init.relative_to(SRC.parent)))
            if args.write:
                init.write_text(new, encoding="utf-8")
    if bad:
        print(("rewrote: " if args.write else "differs: ") + ", ".join(bad))
    return 0 if args.write or not bad else 1


if __name__ == "__main__":
    sys.exit(main())
