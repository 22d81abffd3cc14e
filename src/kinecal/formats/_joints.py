"""Joint files: CSV tables of configurations with the robot's joint columns (``q1..qn``)."""

from __future__ import annotations

import io
import os
from typing import TYPE_CHECKING

import numpy as np

from ._data import read_joint_table
from ._io import write_atomic
from ._messages import warn
from ._validate import joint_warnings

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..model._model import Robot


def read_joints(path: str | os.PathLike, robot: Robot, *, joint_unit: str = "rad") -> np.ndarray:
    """Joint configurations from a CSV file with the robot's joint columns (``q1..qn``);
    other columns (a measurement file's ``x, y, z``) are ignored. Validated where every CSV
    is (:func:`kinecal.formats._data.read_joint_table`, docs/reliability.md); joints outside the
    limits, or in a unit that looks wrong (degrees read as radians), give a
    :class:`~kinecal.KinecalWarning`, as in a measurement file.

    Returns
    -------
    q : array, shape (M, n), SI units
    """
    q, lines = read_joint_table(path, robot, joint_unit=joint_unit)
    for w in joint_warnings(path, robot, q, lines, joint_unit=joint_unit):
        warn(w)
    return q


def write_joints(path: str | os.PathLike, robot: Robot, q: ArrayLike) -> None:
    """Write configurations as CSV with the robot's joint columns, SI units, atomically."""
    buf = io.StringIO()
    buf.write(",".join(robot.joint_names) + "\n")
    for row in np.asarray(q, dtype=float):
        buf.write(",".join(repr(float(v)) for v in row) + "\n")
    write_atomic(path, buf.getvalue())
