"""Every public function carries type hints (issue 15; docs/architecture.md, `make lint`).

Public: each name in the ``__all__`` of ``kinecal`` and of its subpackages that is a function,
and the public methods (properties, class and static methods included) of each class there.
Every parameter but ``self``/``cls`` and the return need an annotation; mypy (``make lint``)
checks that the annotations are right, this test that none is missing. Each ``__init__``
names its exports twice, for the lazy import at run time and under ``if TYPE_CHECKING:`` for
type checkers (so that ``kinecal.forward_kinematics`` is typed for a user's mypy, ``py.typed``):
the two lists must agree.
"""

from __future__ import annotations

import ast
import importlib
import inspect
from pathlib import Path

LAYERS = ["model", "formats", "calibration", "plan", "compensation", "report", "cli"]
# subpackages first: a name is reported by the subpackage it lives in (kinecal.model.Robot)
PACKAGES = [f"kinecal.{layer}" for layer in LAYERS] + ["kinecal"]

# Public functions allowed without full hints, and packages without typed exports: none (a
# name here that is annotated now fails the test, so the lists cannot go stale)
NOT_YET_ANNOTATED: set = set()
NO_TYPED_EXPORTS_YET: set = set()


def _methods(cls):
    """``(name, function, bound?)`` of the public methods ``cls`` defines itself."""
    for name, value in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(value, staticmethod):
            yield name, value.__func__, False
        elif isinstance(value, classmethod):
            yield name, value.__func__, True
        elif isinstance(value, property) and value.fget is not None:
            yield name, value.fget, True
        elif inspect.isfunction(value):
            yield name, value, True


def public_functions():
    """``{public name: (function, bound?)}``, each function once, under its first public name."""
    out, seen = {}, set()
    for package in PACKAGES:
        module = importlib.import_module(package)
        for name in module.__all__:
            obj = getattr(module, name)
            if id(obj) in seen:
                continue
            seen.add(id(obj))
            if inspect.isfunction(obj):
                out[f"{package}.{name}"] = (obj, False)
            elif inspect.isclass(obj) and obj.__module__.startswith("kinecal"):
                for meth, fn, bound in _methods(obj):
                    out[f"{package}.{name}.{meth}"] = (fn, bound)
    return out


def missing_annotations(fn, bound=False):
    """The parameters of ``fn`` (``return`` for its result) that have no annotation."""
    sig = inspect.signature(fn)
    params = list(sig.parameters.values())[1 if bound else 0:]
    out = [p.name for p in params if p.annotation is inspect.Parameter.empty]
    if sig.return_annotation is inspect.Signature.empty:
        out.append("return")
    return out


def test_missing_annotations_sees_parameters_and_return():
    def bare(a, *args, b: int = 1, **kw) -> None: ...

    def full(self, x: float) -> int: ...

    assert missing_annotations(bare) == ["a", "args", "kw"]
    assert missing_annotations(lambda: None) == ["return"]
    assert missing_annotations(full, bound=True) == []
    assert missing_annotations(full) == ["self"]


def test_public_functions_cover_every_layer_and_class_methods():
    names = public_functions()
    assert {"kinecal.model.forward_kinematics", "kinecal.formats.load_robot", "kinecal.cli.main",
            "kinecal.calibration.calibrate", "kinecal.builtin_names", "kinecal.model.Robot.with_params",
            "kinecal.calibration.CalibrationResult.rms_mm"} <= set(names)
    assert all(n.startswith("kinecal.") for n in names)


def test_every_public_function_is_annotated():
    offenders = {name: missing for name, (fn, bound) in public_functions().items()
                 if (missing := missing_annotations(fn, bound))}
    new = {n: m for n, m in offenders.items() if n not in NOT_YET_ANNOTATED}
    assert not new, "public functions without type hints (parameters, or the return):\n" + "\n".join(
        f"  {n}: {', '.join(m)}" for n, m in sorted(new.items()))
    done = sorted(NOT_YET_ANNOTATED - set(offenders))
    assert not done, f"annotated now, or gone: remove from NOT_YET_ANNOTATED: {', '.join(done)}"



def lazy_and_typed_exports(package):
    """``(lazy, typed)``: the ``(module, name)`` pairs that ``package``'s ``__init__`` exports
    through ``lazy_exports`` and those it imports under ``if TYPE_CHECKING:``."""
    tree = ast.parse(Path(importlib.import_module(package).__file__).read_text(encoding="utf-8"))
    call = next(n for n in ast.walk(tree) if isinstance(n, ast.Call)
                and getattr(n.func, "id", None) == "lazy_exports")
    lazy = {(module, name) for module, names in ast.literal_eval(call.args[1]).items() for name in names}
    typed = {("." * node.level + (node.module or ""), alias.name)
             for block in tree.body if isinstance(block, ast.If) and getattr(block.test, "id", None) == "TYPE_CHECKING"
             for node in block.body if isinstance(node, ast.ImportFrom) for alias in node.names}
    return lazy, typed


def test_type_checkers_see_the_names_the_package_exports():
    wrong = []
    for package in PACKAGES:
        lazy, typed = lazy_and_typed_exports(package)
        if package in NO_TYPED_EXPORTS_YET:
            assert not typed, f"{package} has its TYPE_CHECKING block: remove it from NO_TYPED_EXPORTS_YET"
            continue
        wrong += [f"{package}: lazy only: from {m} import {n}" for m, n in sorted(lazy - typed)]
        wrong += [f"{package}: TYPE_CHECKING only: from {m} import {n}" for m, n in sorted(typed - lazy)]
    assert not wrong, "\n".join(wrong)
