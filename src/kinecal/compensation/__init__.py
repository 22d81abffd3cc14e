"""Compensation: corrected joint targets from a calibrated model, and fitting a controller's format."""

from .._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    '._compensate': ('Compensation', 'compensate'),
})
