"""Touch data: rows labelled with a touched place (``point``) or a touched plane (``plane``)
instead of a measured point, and the artifact file that gives the places' layout.

INTERFACE.md, "More than one point per pose, and data without an instrument": a row with a
``point`` label had the tool point at one fixed, unknown place shared by every row of that
label; a row with a ``plane`` label had it on one unknown plane. Such rows leave ``x, y, z``
blank; a file may mix them with rows that measured a point. An artifact file (a sphere
plate, a datum cube, as a CMM measured it) gives the places in the artifact's own frame,
rows ``point,x,y,z`` or ``plane,nx,ny,nz,offset`` (``n . p = offset``, ``n`` normalised).
"""

from __future__ import annotations

from typing import Any

import csv
import io
from dataclasses import dataclass, replace

import numpy as np

from .._errors import InputError
from ._io import read_text

LABEL_KINDS = ("point", "plane")
MIN_ROWS = {"point": 2, "plane": 3}  # distinct poses a label needs: a place touched twice, a plane at three points


def touch_columns(t) -> dict:
    """The label columns of a measurement table (``_Table``): kind -> column index, for the
    kinds the header has (empty for a file of measured points)."""
    return {k: c for k in LABEL_KINDS if (c := t.col(k, required=False)) is not None}


def touch_rows(t, pcols, touch, markers=False) -> tuple:
    """The measured points and the label columns of a table with ``point``/``plane`` columns.

    Parameters
    ----------
    t : the table (``formats._data._Table``)
    pcols : list of 3 column indices (``x, y, z``), or of None where the file has none
    touch : dict kind -> column index, from :func:`touch_columns`
    markers : bool, ``pcols`` are the markers' ``x1 .. zK`` (read by ``formats._data``): the
        rows without a label are checked and read there (a marker may be unseen), here only
        that a labelled row leaves them blank

    Returns
    -------
    P : array, shape (M, 3), the measured points (m), NaN on labelled rows
    extra : dict of ``Measurements`` fields: ``has_position``, ``point``, ``plane``, ``labels``

    Raises InputError, naming the file line, for a row that gives a label and x, y, z, a row
    with two labels or neither a label nor a point, a point label with one row, and a plane
    label with fewer than three distinct poses.
    """
    path, lines = t.path, t.lines
    M = len(lines)
    cells = {k: [s.strip() for s in t.cells(c)] for k, c in touch.items()}
    labelled = {k: np.array([bool(s) for s in v]) for k, v in cells.items()}
    any_label = np.zeros(M, dtype=bool)
    for k, lab in labelled.items():
        both = np.flatnonzero(any_label & lab)
        if len(both):
            raise InputError(f"{path}: line {lines[both[0]]}: a row has both a point and a plane label "
                             f"({cells['point'][both[0]]!r}, {cells['plane'][both[0]]!r}): one or the other")
        any_label |= lab
    have = [c for c in pcols if c is not None]
    filled = t.filled(have) if have else np.zeros((M, 0), dtype=bool)
    clash = np.flatnonzero(any_label & filled.any(axis=1))
    if len(clash):
        i = clash[0]
        what = ", ".join(f"{k} {cells[k][i]!r}" for k in cells if cells[k][i])
        raise InputError(f"{path}: line {lines[i]}: the row gives {what} and x, y, z values: a touch row "
                         "leaves x, y, z blank (the place is unknown), a measured row has no label")
    has = ~any_label
    if markers:
        return None, {"has_position": has, **_labels(path, lines, t, cells, M)}
    if len(have) < 3 and has.any():
        missing = [k for k, c in zip("xyz", pcols) if c is None]
        raise InputError(f"{path}: line {lines[np.flatnonzero(has)[0]]}: the row has no point or plane "
                         f"label and the file has no column {', '.join(missing)} for a measured point")
    partial = np.flatnonzero(has & ~filled.all(axis=1)) if have else np.array([], dtype=int)
    if len(partial):
        i = partial[0]
        what = "x, y and z must be given together" if filled[i].any() else "no measured point and no label"
        raise InputError(f"{path}: line {lines[i]}: {what} (a row has x, y, z or a point or plane label)")
    P = np.full((M, 3), np.nan)
    if has.any():
        P[has] = np.column_stack([t.values(c, "length", has) for c in pcols])
    return P, {"has_position": has, **_labels(path, lines, t, cells, M)}


def _labels(path, lines, t, cells, M) -> dict:
    """The ``point``, ``plane`` and ``labels`` fields of the label cells, each label checked."""
    extra: dict[str, Any] = {"labels": {}}
    for kind in LABEL_KINDS:
        index, names = _label_index(cells.get(kind, [""] * M))
        _check_label_rows(path, lines, t, kind, index, names)
        extra[kind] = index
        extra["labels"][kind] = names
    return extra


def _label_index(cells) -> tuple:
    """Labels as indices into the labels in order of first appearance (-1 where blank)."""
    names: dict = {}
    index = np.full(len(cells), -1, dtype=np.int64)
    for i, s in enumerate(cells):
        if s:
            index[i] = names.setdefault(s, len(names))
    return index, tuple(names)


def _check_label_rows(path, lines, t, kind, index, names):
    """Every label has the distinct poses its kind needs (:data:`MIN_ROWS`)."""
    need = MIN_ROWS[kind]
    if not len(names):
        return
    q = t.joints(t.joint_cols())
    for j, name in enumerate(names):
        rows = np.flatnonzero(index == j)
        distinct = len(np.unique(np.round(q[rows], 12), axis=0))
        if distinct < need:
            lns = ", ".join(str(ln) for ln in lines[rows])
            what = ("a touched place needs at least two touches" if kind == "point"
                    else "a plane needs at least three distinct points")
            rows_txt = f"{len(rows)} row{'s' if len(rows) != 1 else ''}"
            poses = f" at {distinct} distinct pose{'s' if distinct != 1 else ''}" if distinct != len(rows) else ""
            raise InputError(f"{path}: line {lines[rows[0]]}: {kind} {name!r} has {rows_txt}{poses} "
                             f"(line{'s' if len(rows) != 1 else ''} {lns}): {what}")


# -- artifacts ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Artifact:
    """The layout of a touched artifact in its own frame, as a CMM measured it.

    Attributes
    ----------
    kind : ``"point"`` (places, a sphere plate) or ``"plane"`` (faces, a datum cube)
    labels : tuple of str, in the file's order
    points : array, shape (L, 3), the places (m); for planes, the unit normals
    offsets : array, shape (L,), the planes' offsets (m): ``n . p = offset``; zeros for points
    source : str, the file
    """

    kind: str
    labels: tuple
    points: np.ndarray
    offsets: np.ndarray
    source: str = "artifact"

    def index(self, label) -> int:
        return self.labels.index(label)


_ARTIFACT_COLUMNS = {"point": ("point", "x", "y", "z"), "plane": ("plane", "nx", "ny", "nz", "offset")}
_LENGTH = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}


def read_artifact(path, *, length_unit="m", text=None) -> Artifact:
    """An artifact file: a header ``point,x,y,z`` (places) or ``plane,nx,ny,nz,offset``
    (planes, ``n . p = offset``; ``n`` need not be unit length, it is normalised), one row a
    label, ``#`` lines comments. Lengths in ``length_unit`` unless a header cell says
    ``x (mm)``.

    Raises InputError naming the file and line: an unknown header, a cell that is not a
    finite number, a repeated or blank label, a zero normal, fewer than three rows, places
    on one line (they would not fix the artifact's placement).
    """
    text = read_text(path) if text is None else text
    rows = [(i, r) for i, r in enumerate(csv.reader(io.StringIO(text, newline=None)), start=1)
            if r and any(c.strip() for c in r) and not r[0].lstrip().startswith("#")]
    if not rows:
        raise InputError(f"{path}: the artifact file is empty")
    hl, header = rows[0]
    names, units = [], []
    for h in header:
        name, _, unit = h.strip().partition("(")
        names.append(name.strip().lower())
        units.append(unit.rstrip(") ").strip().lower() or length_unit)
    kind = next((k for k, cols in _ARTIFACT_COLUMNS.items() if names == list(cols)), None)
    if kind is None:
        raise InputError(f"{path}: line {hl}: header {','.join(h.strip() for h in header)!r}: an artifact "
                         "file has the columns point,x,y,z or plane,nx,ny,nz,offset")
    for h, u, nm in zip(header, units, names):
        if nm in ("x", "y", "z", "offset") and u not in _LENGTH:
            raise InputError(f"{path}: line {hl}: column {h.strip()!r}: unknown length unit {u!r} (m, mm or cm)")
    labels: list = []
    values: list = []
    lines: list = []
    for ln, r in rows[1:]:
        if len(r) != len(names):
            raise InputError(f"{path}: line {ln}: {len(r)} cells, the header has {len(names)}")
        label = r[0].strip()
        if not label:
            raise InputError(f"{path}: line {ln}: no {kind} label")
        if label in labels:
            raise InputError(f"{path}: line {ln}: {kind} {label!r} given twice (line {lines[labels.index(label)]})")
        v = []
        for h, cell, nm, u in zip(header[1:], r[1:], names[1:], units[1:]):
            try:
                x = float(cell)
            except ValueError:
                x = float("nan")
            if not np.isfinite(x):
                raise InputError(f"{path}: line {ln}: column {h.strip()!r}: {cell.strip()!r} is not a finite number")
            v.append(x * (_LENGTH[u] if nm in ("x", "y", "z", "offset") else 1.0))
        labels.append(label)
        values.append(v)
        lines.append(ln)
    if len(labels) < 3:
        raise InputError(f"{path}: {len(labels)} {kind}{'s' if len(labels) != 1 else ''}: an artifact needs "
                         f"at least three to fix its placement")
    table = np.array(values)
    if kind == "point":
        pts, off = table, np.zeros(len(labels))
        centred = pts - pts.mean(axis=0)
        s = np.linalg.svd(centred, compute_uv=False)
        if s[1] <= 1e-9 * max(s[0], 1e-12):
            raise InputError(f"{path}: the {len(labels)} places lie on one line: they do not fix the "
                             "artifact's placement (the rotation about the line)")
    else:
        norm = np.linalg.norm(table[:, :3], axis=1)
        bad = np.flatnonzero(norm < 1e-12)
        if len(bad):
            raise InputError(f"{path}: line {lines[bad[0]]}: the normal (nx, ny, nz) is zero")
        pts, off = table[:, :3] / norm[:, None], table[:, 3] / norm
    return Artifact(kind, tuple(labels), pts, off, str(path))


def with_artifact(data, artifact: Artifact):
    """``data`` whose touch rows of the artifact's kind are judged against ``artifact``
    (kept in ``meta["artifact"]``); InputError where a row's label is not in the artifact or
    the data have no row of its kind."""
    idx = getattr(data, artifact.kind)
    names = data.labels.get(artifact.kind, ())
    if not np.any(idx >= 0):
        raise InputError(f"{artifact.source}: an artifact of {artifact.kind}s, but {data.source} has no "
                         f"{artifact.kind} column or label")
    missing = [n for i, n in enumerate(names) if n not in artifact.labels and np.any(idx == i)]
    if missing:
        row = int(np.flatnonzero(idx == names.index(missing[0]))[0])
        raise InputError(f"{data.source}: line {int(data.rows[row]) + 1}: {artifact.kind} {missing[0]!r} is not "
                         f"in the artifact {artifact.source} ({', '.join(artifact.labels)})")
    return replace(data, meta={**data.meta, "artifact": artifact})
