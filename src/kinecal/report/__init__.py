"""The calibration report (HTML) and its pictures."""

from .._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    '._report': ('render_report', 'write_report'),
})
