"""How far a long computation has come, told to whoever listens (the command line's line).

The library's long loops call :func:`report` with the fraction done of their own work;
:func:`span` maps the fractions of a step into its share of the whole, so that a loop need
not know where it is called from. Nobody listening costs one context-variable read. The
listener lives in a :mod:`contextvars` variable: the thread (or task) that set it hears its
own work only.
"""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Callable, Iterator

Listener = Callable[[float, str], object]
# (callback, lo, hi, stage)
_state: contextvars.ContextVar[tuple[Listener, float, float, str] | None] = contextvars.ContextVar(
    "kinecal_progress", default=None)


def report(done: float, stage: str = "") -> None:
    """The fraction ``done`` (0 to 1) of the current step is finished."""
    st = _state.get()
    if st is None:
        return
    callback, lo, hi, name = st
    done = min(max(float(done), 0.0), 1.0)
    callback(lo + (hi - lo) * done, stage or name)


@contextlib.contextmanager
def span(lo: float, hi: float, stage: str = "") -> Iterator[None]:
    """Within the block, a step's fractions 0..1 are the fractions ``lo..hi`` of the enclosing one."""
    st = _state.get()
    if st is None:
        yield
        return
    callback, plo, phi, name = st
    token = _state.set((callback, plo + (phi - plo) * lo, plo + (phi - plo) * hi, stage or name))
    try:
        report(0.0)
        yield
    finally:
        _state.reset(token)
    callback(plo + (phi - plo) * hi, name)


@contextlib.contextmanager
def listening(callback: Listener) -> Iterator[None]:
    """Within the block, ``callback(fraction, stage)`` hears the progress of the work."""
    token = _state.set((callback, 0.0, 1.0, ""))
    try:
        yield
    finally:
        _state.reset(token)


def converged_fraction(gap: float, tol: float, it: int, max_iter: int) -> float:
    """How far an iteration that stops at ``gap <= tol`` (or after ``max_iter``) has come,
    for a gap that falls as ``1 / it`` (the multiplicative design algorithm's, sublinear):
    the larger of ``it / max_iter`` and ``tol / gap``."""
    return min(1.0, max(it / max_iter, tol / gap if gap > 0 else 1.0))
