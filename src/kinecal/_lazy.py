"""Lazy re-exports for the package and its subpackages (PEP 562).

Each ``__init__`` names its public objects and the private module each lives in; the module is
imported on first use, so that ``import kinecal`` and ``kinecal --help`` do not load numpy,
scipy and every module (docs/performance.md). ``from kinecal.plan import X`` works as usual.
"""

import importlib


def lazy_exports(package: str, exports: dict):
    """``(__getattr__, __dir__, __all__)`` for ``package`` from ``{module: names}``.

    ``module`` is relative to ``package`` (``"._plan"``, ``".model._kinematics"``).
    """
    where = {name: module for module, names in exports.items() for name in names}
    namespace = importlib.import_module(package).__dict__

    def __getattr__(name):
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module, package), name)
        namespace[name] = value
        return value

    def __dir__():
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__, sorted(where)
