"""Exceptions that the command line turns into one line and an exit status."""


class KinecalError(Exception):
    """Base class of kinecal's own errors."""

    exit_status = 1


class InputError(KinecalError, ValueError):
    """Bad input or usage: a file, row, key or argument is wrong (exit status 2)."""

    exit_status = 2


class ComputationError(KinecalError, RuntimeError):
    """The computation failed (no convergence, say) (exit status 1)."""

    exit_status = 1
