"""The command line, on top of every other layer (docs/cli.md)."""

from .._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    '._cli': ('main',),
    '._cmd_core': ('robot_table',),
})
