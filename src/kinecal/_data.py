"""Measurements: joint readings with measured points or frames, and their CSV files."""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass, field

import numpy as np

from ._errors import InputError
from ._model import JointType, _suggest
from ._transforms import matrix_from_rotvec
from ._validate import column_numbers

LENGTH_UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0, "°": math.pi / 180.0}
# the Universal Robots pendant's column names (joint readings) and their joint numbers
UR_PENDANT_JOINTS = {"base": 1, "shoulder": 2, "elbow": 3, "wrist 1": 4, "wrist 2": 5, "wrist 3": 6}


@dataclass(frozen=True, eq=False)
class Measurements:
    """A set of M measurements of one robot.

    Attributes
    ----------
    q : array, shape (M, n), joint values (rad, m)
    position : array, shape (M, 3), measured point in the measurement frame (m)
    rotation : array, shape (M, 3, 3), measured frame orientation (identity where none)
    has_rotation : array, shape (M,), bool: the row is a full-pose measurement
    sigma_p : array, shape (M,), position standard deviation per axis (m)
    sigma_r : array, shape (M,), orientation standard deviation per axis (rad)
    rows : array, shape (M,), the data row of each measurement (1-based, after the header)
    source : str
    """

    q: np.ndarray
    position: np.ndarray
    rotation: np.ndarray = None
    has_rotation: np.ndarray = None
    sigma_p: np.ndarray = None
    sigma_r: np.ndarray = None
    rows: np.ndarray = None
    source: str = "measurements"
    joint_names: tuple = ()
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        q = np.atleast_2d(np.asarray(self.q, dtype=float))
        M = q.shape[0]
        p = np.asarray(self.position, dtype=float)
        if p.shape != (M, 3):
            raise InputError(f"{self.source}: positions must have shape ({M}, 3), got {p.shape}")
        rot = self.rotation
        has = self.has_rotation
        if rot is None:
            rot = np.broadcast_to(np.eye(3), (M, 3, 3)).copy()
            has = np.zeros(M, dtype=bool) if has is None else np.asarray(has, dtype=bool)
        else:
            rot = np.asarray(rot, dtype=float)
            if rot.shape != (M, 3, 3):
                raise InputError(f"{self.source}: rotations must have shape ({M}, 3, 3), got {rot.shape}")
            has = np.ones(M, dtype=bool) if has is None else np.asarray(has, dtype=bool)
        for name, arr in (("joints", q), ("positions", p), ("rotations", rot)):
            if not np.all(np.isfinite(arr)):
                bad = int(np.argwhere(~np.isfinite(arr.reshape(M, -1)))[0, 0])
                raise InputError(f"{self.source}: row {bad + 1}: {name} not finite")
        sp = np.broadcast_to(np.asarray(1e-4 if self.sigma_p is None else self.sigma_p, dtype=float), (M,)).copy()
        sr = np.broadcast_to(np.asarray(1e-3 if self.sigma_r is None else self.sigma_r, dtype=float), (M,)).copy()
        if np.any(~(sp > 0)) or np.any(~(sr > 0)):
            raise InputError(f"{self.source}: sigmas must be positive and finite")
        rows = np.arange(1, M + 1) if self.rows is None else np.asarray(self.rows)
        for k, v in (("q", q), ("position", p), ("rotation", rot), ("has_rotation", has),
                     ("sigma_p", sp), ("sigma_r", sr), ("rows", rows)):
            v = np.array(v)
            v.setflags(write=False)
            object.__setattr__(self, k, v)

    def __len__(self):
        return self.q.shape[0]

    @property
    def n_rotation(self) -> int:
        return int(self.has_rotation.sum())

    def subset(self, index) -> "Measurements":
        """The measurements at ``index`` (indices or a boolean mask)."""
        index = np.asarray(index)
        if index.dtype == bool:
            index = np.flatnonzero(index)
        return Measurements(self.q[index], self.position[index], self.rotation[index],
                            self.has_rotation[index], self.sigma_p[index], self.sigma_r[index],
                            self.rows[index], self.source, self.joint_names, dict(self.meta))

    def with_sigmas(self, sigma_p=None, sigma_r=None) -> "Measurements":
        return Measurements(self.q, self.position, self.rotation, self.has_rotation,
                            self.sigma_p if sigma_p is None else sigma_p,
                            self.sigma_r if sigma_r is None else sigma_r,
                            self.rows, self.source, self.joint_names, dict(self.meta))


_UNIT_RE = re.compile(r"^(?P<name>.*?)\s*[\(\[](?P<unit>[^\)\]]*)[\)\]]\s*$")


def _split_unit(header):
    """``"X (mm)" -> ("x", "mm")``; ``"q1" -> ("q1", None)``."""
    h = header.strip()
    m = _UNIT_RE.match(h)
    if m:
        unit = m.group("unit").strip().lower()
        unit = {"°": "deg", "degree": "deg", "degrees": "deg", "radian": "rad"}.get(unit, unit)
        return m.group("name").strip(), unit
    return h, None


def _text_lines(text):
    """The lines of ``text`` with their ends, ``\r\n`` and ``\r`` read as ``\n`` (what
    ``io.StringIO(text, newline=None)`` gives, without its copy of four bytes a character)."""
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    start, n = 0, len(text)
    while start < n:
        end = text.find("\n", start) + 1 or n
        yield text[start:end]
        start = end


CHUNK_ROWS = 10000  # data rows read as one chunk (see _Chunk)


class _Chunk:
    """Consecutive data rows of a table, by column: a column's cells as numbers where they all
    read as numbers (:func:`~kinecal._validate.column_numbers`, plain ASCII), else as the
    strings themselves. A million rows of strings would take a kilobyte a row; as numbers,
    eight bytes a cell.

    Attributes
    ----------
    lines : array, shape (k,), the file line of each row
    columns : list, per column an array of shape (k,) or a list of k strings
    """

    __slots__ = ("lines", "columns")

    def __init__(self, path, header, lines, rows):
        self.lines = np.array(lines)
        self.columns = []
        for c, name in enumerate(header):
            cells = [row[c] for row in rows]
            try:  # a cell that is not plain ASCII is judged by column_numbers with its whole column
                numbers = column_numbers(cells, path, name.strip(), self.lines) if "".join(cells).isascii() else None
            except InputError:  # judged, with its message, if and when the column is read
                numbers = None
            self.columns.append(cells if numbers is None else numbers)


def _read_table(path, text):
    """The header cells and the data rows of a CSV text, rectangular, as :class:`_Chunk`."""
    reader = csv.reader(_text_lines(text))  # \n, \r\n and \r line ends
    try:
        header = next(reader)
        if header and len(header) <= 2 and header[0].strip().lower().startswith("sep="):
            header = next(reader)  # Excel's "sep=," hint line
    except StopIteration:
        raise InputError(f"{path}: the file is empty") from None
    except csv.Error as exc:
        raise InputError(f"{path}: line 1: not valid CSV ({exc})") from None
    if not any(h.strip() for h in header):
        raise InputError(f"{path}: line 1: the header row is empty")
    if len(header) == 1:
        for sep, what in ((";", "semicolons"), ("\t", "tabs"), ("|", "bars")):
            if sep in header[0]:
                raise InputError(f"{path}: line 1: one column only; the file looks separated by {what}, "
                                 "kinecal reads comma-separated files")
    if all(_looks_numeric(h) for h in header):
        raise InputError(f"{path}: line 1: no header row (the first row is numbers); "
                         "the first row must name the columns (q1 ... qn, x, y, z)")
    width = len(header)
    chunks, lines, rows = [], [], []
    line = reader.line_num
    try:
        for row in reader:
            line = reader.line_num
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != width:
                raise InputError(f"{path}: line {line}: {len(row)} cells, the header has {width}")
            lines.append(line)
            rows.append(row)
            if len(rows) == CHUNK_ROWS:
                chunks.append(_Chunk(path, header, lines, rows))
                lines, rows = [], []
    except csv.Error as exc:
        raise InputError(f"{path}: line {line + 1}: not valid CSV ({exc})") from None
    if rows:
        chunks.append(_Chunk(path, header, lines, rows))
    if not chunks:
        raise InputError(f"{path}: no data rows after the header")
    return header, chunks


def _looks_numeric(cell):
    try:
        float(cell)
    except ValueError:
        return False
    return True


_QUANTITIES = ("x", "y", "z", "rx", "ry", "rz", "sigma_p", "sigma_r")  # the non-joint columns


class _Table:
    """A validated CSV table: header names and units, column lookup, columns as numbers."""

    def __init__(self, path, text, robot, columns, length_unit, joint_unit):
        from ._io import read_text
        if length_unit not in LENGTH_UNITS:
            raise InputError(f"unknown length unit {length_unit!r} (m, mm or cm)")
        if joint_unit not in ("rad", "deg"):
            raise InputError(f"unknown joint unit {joint_unit!r} (rad or deg)")
        self.path, self.robot = path, robot
        self.length_unit, self.joint_unit = length_unit, joint_unit
        self.rotation_unit = "rad"  # rotation-vector columns without a unit in their header
        self.header, self.chunks = _read_table(path, read_text(path) if text is None else text)
        self.names, self.units = map(list, zip(*(_split_unit(h) for h in self.header)))
        self.lines = np.concatenate([ch.lines for ch in self.chunks])
        self.columns = dict(columns or {})
        # where a joint's own column is absent: q1..qn stand for a URDF robot's named joints,
        # and the UR pendant's joint names (Base, Shoulder, ...) for a 6-joint robot's
        self.aliases = {}
        lowered = {nm.lower() for nm in self.names}
        for j, jn in enumerate(robot.joint_names):
            if jn.lower() not in lowered:
                self.aliases[jn] = [f"q{j + 1}"] if jn != f"q{j + 1}" else []
        if robot.n_joints == 6:
            for urname, j in UR_PENDANT_JOINTS.items():
                self.aliases.get(robot.joint_names[j - 1], []).append(urname)

    def col(self, key, required=True):
        """The index of the column giving ``key``; InputError when missing or given twice."""
        names, target = self.names, str(self.columns.get(key, key))
        hits = [i for i, nm in enumerate(names) if nm.lower() == target.lower()]
        if len(hits) > 1 and sum(names[i] == target for i in hits) == 1 and target in self.columns.values():
            hits = [i for i in hits if names[i] == target]  # an explicit mapping is exact
        for alias in self.aliases.get(key, []) if not hits else []:
            hits = hits or [i for i, nm in enumerate(names) if nm.lower() == alias]
        if len(hits) > 1:
            raise InputError(f"{self.path}: line 1: columns {', '.join(str(i + 1) for i in hits)} "
                             f"({', '.join(repr(self.header[i].strip()) for i in hits)}) all give {target!r}")
        if hits:
            return hits[0]
        if required:
            raise InputError(f"{self.path}: line 1: missing column {target!r}{_suggest(target, names)}")
        return None

    def joint_cols(self):
        """The robot's joint columns, with a message naming both joint sets on a mismatch."""
        robot, names, n = self.robot, self.names, self.robot.n_joints
        present = [nm for nm in names if re.fullmatch(r"q\d+", nm)]
        jcols = []
        for jn in robot.joint_names:
            try:
                jcols.append(self.col(jn))
            except InputError:
                if present and jn not in names and jn not in self.columns and not _suggest(jn, names):
                    known = {k.lower() for k in robot.joint_names} | set(_QUANTITIES)
                    others = [nm for nm in names if nm and nm.lower() not in known
                              and not re.fullmatch(r"q\d+", nm)]
                    raise InputError(f"{self.path}: line 1: the robot {robot.name!r} has {n} joints "
                                     f"({', '.join(robot.joint_names)}) but the file has joint columns "
                                     f"{', '.join(present)}"
                                     + (f"; other columns: {', '.join(others[:6])}" if others else "")) from None
                raise
        extra_q = [nm for nm in present if int(nm[1:]) > n]
        if extra_q and all(re.fullmatch(r"q\d+", jn) for jn in robot.joint_names):
            raise InputError(f"{self.path}: line 1: the robot {robot.name!r} has {n} joints but the "
                             f"file has joint columns up to {extra_q[-1]}")
        return jcols

    def scale(self, i, kind):
        """SI factor of column ``i`` holding a ``length``, ``joint`` or ``rotation`` value."""
        unit = self.units[i]
        where = f"{self.path}: line 1: column {self.header[i]!r}"
        if kind == "length":
            unit = unit or self.length_unit
            if unit not in LENGTH_UNITS:
                raise InputError(f"{where}: unknown length unit {unit!r}")
            return LENGTH_UNITS[unit]
        unit = unit or (self.joint_unit if kind == "joint" else self.rotation_unit)
        if unit not in ANGLE_UNITS:
            raise InputError(f"{where}: unknown angle unit {unit!r}")
        return ANGLE_UNITS[unit]

    def values(self, c, kind, mask=None):
        """Column ``c`` as SI numbers, shape (M,) (or the rows of ``mask``)."""
        parts, start = [], 0
        for ch in self.chunks:
            v, ln = ch.columns[c], ch.lines
            m = None if mask is None else mask[start:start + len(ln)]
            start += len(ln)
            if isinstance(v, np.ndarray):
                parts.append(v if m is None else v[m])
                continue
            if m is not None:  # strings: judged here, the first bad cell of the column named
                v, ln = [cell for cell, keep in zip(v, m) if keep], ln[m]
            parts.append(column_numbers(v, self.path, self.header[c].strip(), ln))
        return np.concatenate(parts) * self.scale(c, kind)

    def filled(self, c):
        """Whether each cell of column ``c`` holds more than white space, shape (M,)."""
        return np.concatenate([np.ones(len(ch.lines), bool) if isinstance(ch.columns[c], np.ndarray)
                               else np.array([bool(cell.strip()) for cell in ch.columns[c]], dtype=bool)
                               for ch in self.chunks])

    def joints(self, jcols):
        """The joint columns as an array, shape (M, n), SI."""
        kinds = ["joint" if t is JointType.REVOLUTE else "length" for t in self.robot.joint_types]
        return np.column_stack([self.values(c, k) for c, k in zip(jcols, kinds)])


def read_joint_table(path, robot, *, joint_unit="rad", length_unit="m", text=None, columns=None):
    """Joint values from a CSV file with the robot's joint columns (other columns ignored),
    validated as :func:`read_measurements` validates them; ``joint_unit`` for revolute and
    ``length_unit`` for prismatic joints without a unit in their header.

    Returns
    -------
    q : array, shape (M, n), SI units
    lines : array, shape (M,), the file line of each row
    """
    t = _Table(path, text, robot, columns, length_unit, joint_unit)
    jcols = t.joint_cols()
    _check_distinct(t, jcols)
    return t.joints(jcols), t.lines


def _check_distinct(t, used):
    used = [c for c in used if c is not None]
    if len(set(used)) != len(used):
        dup = next(c for c in used if used.count(c) > 1)
        raise InputError(f"{t.path}: line 1: column {t.header[dup].strip()!r} is mapped to two quantities")


def read_measurements(path, robot, *, length_unit="m", joint_unit="rad", columns=None,
                      text=None) -> Measurements:
    """Measurements from a CSV file (INTERFACE.md), validated.

    Parameters
    ----------
    path : path-like, the file (named in every message)
    robot : Robot, whose ``joint_names`` are the joint columns
    length_unit : "m" | "mm" | "cm", for lengths without a unit in their header
    joint_unit : "rad" | "deg", for revolute joints without a unit in their header
    columns : mapping, optional, canonical name (``x``, ``q1``, a joint name) -> file column
    text : str, optional, the file's content (read from ``path`` when None)

    A header cell may carry its unit, ``"X (mm)"`` or ``"Base (°)"``; the Universal Robots
    pendant's joint names (Base, Shoulder, Elbow, Wrist 1-3) map to the joints 1-6.

    Bad input is an InputError naming the file, the line and the column (see
    docs/reliability.md); doubtful values (outside the joint limits, units that look
    wrong) give a :class:`~kinecal._validate.KinecalWarning`, also listed in
    ``meta["warnings"]``.
    """
    from ._validate import measurement_warnings, warn
    t = _Table(path, text, robot, columns, length_unit, joint_unit)
    jcols = t.joint_cols()
    pcols = [t.col(k) for k in ("x", "y", "z")]
    rcols = [t.col(k, required=False) for k in ("rx", "ry", "rz")]
    if any(c is not None for c in rcols) and not all(c is not None for c in rcols):
        missing = [k for k, c in zip(("rx", "ry", "rz"), rcols) if c is None]
        raise InputError(f"{path}: line 1: orientation needs rx, ry and rz; missing {', '.join(missing)}")
    has_rot_cols = rcols[0] is not None
    sp_col = t.col("sigma_p", required=False)
    sr_col = t.col("sigma_r", required=False)
    _check_distinct(t, jcols + pcols + rcols + [sp_col, sr_col])
    lines = t.lines
    Q = t.joints(jcols)
    P = np.column_stack([t.values(c, "length") for c in pcols])
    M = len(lines)
    rot = has = None
    if has_rot_cols:
        filled = np.column_stack([t.filled(c) for c in rcols])
        partial = np.flatnonzero(filled.any(axis=1) & ~filled.all(axis=1))
        if len(partial):
            raise InputError(f"{path}: line {lines[partial[0]]}: rx, ry and rz must be given together "
                             "(all three, or none for a position-only row)")
        has = filled.all(axis=1)
        Rv = np.zeros((M, 3))
        if has.any():
            Rv[has] = np.column_stack([t.values(c, "rotation", has) for c in rcols])
        rot = matrix_from_rotvec(Rv)
    sig = {}
    for key, c, kind in (("sigma_p", sp_col, "length"), ("sigma_r", sr_col, "rotation")):
        if c is not None:
            v = t.values(c, kind)
            bad = np.flatnonzero(~(v > 0))
            if len(bad):
                raise InputError(f"{path}: line {lines[bad[0]]}: column {t.header[c].strip()!r}: "
                                 f"{key} must be positive")
            sig[key] = v
    meta = {"length_unit": length_unit, "joint_unit": joint_unit, "warnings": []}
    for w in measurement_warnings(path, robot, Q, P, lines, length_unit=length_unit, joint_unit=joint_unit):
        warn(w, meta["warnings"])
    return Measurements(Q, P, rot, has, sig.get("sigma_p"), sig.get("sigma_r"), lines - 1, str(path),
                        tuple(robot.joint_names), meta)


def write_measurements(path, data: Measurements, joint_names=None, extra=None) -> None:
    """Write measurements as CSV in SI units (``q..., x, y, z[, rx, ry, rz]``), atomically."""
    from ._io import write_atomic
    from ._transforms import rotvec_from_matrix
    names = list(joint_names or data.joint_names or [f"q{i + 1}" for i in range(data.q.shape[1])])
    cols = names + ["x", "y", "z"]
    blocks = [data.q, data.position]
    if data.n_rotation:
        cols += ["rx", "ry", "rz"]
        blocks.append(rotvec_from_matrix(data.rotation))
    for k, v in (extra or {}).items():
        cols.append(k)
        blocks.append(np.asarray(v, dtype=float).reshape(len(data), -1))
    table = np.hstack(blocks)
    buf = io.StringIO()
    buf.write(",".join(cols) + "\n")
    for r in table:
        buf.write(",".join(repr(float(v)) for v in r) + "\n")
    write_atomic(path, buf.getvalue())
