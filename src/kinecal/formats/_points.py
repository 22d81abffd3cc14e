"""Points from an instrument's software in their own file, joined to a joint log.

A tracker's or a CMM's software exports the measured points as a label and ``x y z`` per
line, separated by commas, semicolons, tabs or spaces, with or without a header row, in the
unit its header names (``X [mm]``, ``Y (mm)``) or one given (``--length-unit``). A semicolon-,
tab- or space-separated file may write decimal commas (``1023,45``). :func:`read_points`
reads such a file; :func:`joined_text` pairs it with a joint log (CSV), by label (the log's
``label``, ``name`` or ``id`` column) or by row order, into the text of one measurement file
(INTERFACE.md) whose lines are the log's, so that every later message names the log's lines.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass

import numpy as np

from ._data import LENGTH_UNITS, _read_table, _split_unit
from .._errors import InputError
from ._io import read_text

DELIMITERS = {"comma": ",", "semicolon": ";", "tab": "\t", "space": None}
LABEL_NAMES = ("label", "name", "id", "point name", "pointname", "point_name", "point id", "point")
LOG_LABEL_NAMES = ("label", "name", "id")  # a log's `point` column means a fixed place (INTERFACE.md)
JOINS = ("label", "order")


@dataclass(frozen=True)
class Points:
    """Labelled points of an instrument's file.

    Attributes
    ----------
    labels : tuple of str, length K
    xyz : array, shape (K, 3), metres
    lines : array, shape (K,), the file line of each point
    source : str
    """

    labels: tuple
    xyz: np.ndarray
    lines: np.ndarray
    source: str


def _delimiter(path, first, delimiter):
    if delimiter is not None:
        if delimiter not in DELIMITERS:
            raise InputError(f"--delimiter {delimiter!r}: expected one of {', '.join(DELIMITERS)}")
        return DELIMITERS[delimiter]
    for sep in ("\t", ";", ","):
        if sep in first:
            return sep
    if len(first.split()) >= 4:
        return None
    raise InputError(f"{path}: line 1: cannot tell how the columns are separated; give --delimiter "
                     f"({', '.join(DELIMITERS)})")


def _cells(line, sep):
    if sep is None:
        return line.split()
    return [c.strip() for c in next(csv.reader([line], delimiter=sep))]


def _number(cell, decimal_comma):
    text = cell.strip()
    if decimal_comma and "," in text and "." not in text:
        text = text.replace(",", ".")
    v = float(text)
    if not math.isfinite(v):
        raise ValueError(text)
    return v


def read_points(path: str | os.PathLike[str], *, delimiter: str | None = None, length_unit: str = "m",
                text: str | None = None) -> Points:
    """Labelled points from an instrument's file (see the module's docstring).

    Parameters
    ----------
    path : path-like, the file (named in every message)
    delimiter : "comma" | "semicolon" | "tab" | "space" | None (sniffed from the first line)
    length_unit : "m" | "mm" | "cm", for a file whose header names no unit (or that has none)
    text : str, optional, the file's content
    """
    if length_unit not in LENGTH_UNITS:
        raise InputError(f"unknown length unit {length_unit!r} (m, mm or cm)")
    text = read_text(path) if text is None else text
    rows = [(i, ln) for i, ln in enumerate(text.splitlines(), start=1)
            if ln.strip() and not ln.lstrip().startswith(("#", "//"))]
    if not rows:
        raise InputError(f"{path}: no points in the file")
    sep = _delimiter(path, rows[0][1], delimiter)
    decimal_comma = sep != ","
    first = _cells(rows[0][1], sep)
    try:
        [_number(c, decimal_comma) for c in first[1:4]]
        has_header = len(first) < 4
    except ValueError:
        has_header = True
    unit = length_unit
    if has_header:
        names, units = zip(*(_split_unit(h) for h in first))
        low = [n.strip().casefold() for n in names]
        cols = []
        for k in ("x", "y", "z"):
            if k not in low:
                raise InputError(f"{path}: line {rows[0][0]}: no column {k!r} in the header {first!r}"
                                 + ("" if sep is not None else "; give --delimiter if it is not space-separated"))
            cols.append(low.index(k))
        label = next((low.index(n) for n in LABEL_NAMES if n in low), None)
        if label is None:
            label = next((i for i in range(len(low)) if i not in cols), None)
        if label is None:
            raise InputError(f"{path}: line {rows[0][0]}: no label column (label, name, point ...) in the header")
        found = {units[c] for c in cols} - {None}
        if len(found) > 1:
            raise InputError(f"{path}: line {rows[0][0]}: x, y, z have different units {sorted(found)}")
        if found:
            unit = found.pop()
            if unit not in LENGTH_UNITS:
                raise InputError(f"{path}: line {rows[0][0]}: unknown length unit {unit!r} (m, mm or cm)")
        rows = rows[1:]
    else:
        label, cols = 0, [1, 2, 3]
    if not rows:
        raise InputError(f"{path}: no points after the header")
    width = max(cols + [label]) + 1
    labels, xyz, lines = [], [], []
    seen: dict[str, int] = {}
    for line, raw in rows:
        cells = _cells(raw, sep)
        if len(cells) < width:
            raise InputError(f"{path}: line {line}: {len(cells)} cells, expected a label and x, y, z "
                             f"({width} columns)")
        name = cells[label].strip()
        if not name:
            raise InputError(f"{path}: line {line}: the label is empty")
        if name in seen:
            raise InputError(f"{path}: line {line}: label {name!r} is also on line {seen[name]}")
        seen[name] = line
        vals = []
        for k, c in zip("xyz", cols):
            try:
                vals.append(_number(cells[c], decimal_comma))
            except ValueError:
                raise InputError(f"{path}: line {line}: {k} = {cells[c]!r} is not a number") from None
        labels.append(name)
        xyz.append(vals)
        lines.append(line)
    return Points(tuple(labels), np.array(xyz) * LENGTH_UNITS[unit], np.array(lines), str(path))


def _pairs(log_path, header, body, points: Points, join: str):
    """For each data row of the log, the index of its point."""
    if join == "order":
        if len(body) != len(points.labels):
            raise InputError(f"--join order: {log_path} has {len(body)} rows and {points.source} "
                             f"{len(points.labels)} points; they must pair up one to one (or --join label)")
        return list(range(len(body)))
    if join != "label":
        raise InputError(f"--join {join!r}: expected label or order")
    low = [_split_unit(h)[0].strip().casefold() for h in header]
    col = next((low.index(n) for n in LOG_LABEL_NAMES if n in low), None)
    if col is None:
        raise InputError(f"{log_path}: line 1: --join label needs a label column ({', '.join(LOG_LABEL_NAMES)}) "
                         "naming each row's point (or --join order)")
    index = {lb: i for i, lb in enumerate(points.labels)}
    out: list[int] = []
    missing = []
    for line, row in body:
        lb = row[col].strip()
        if lb not in index:
            missing.append((line, lb))
            continue
        out.append(index[lb])
    if missing:
        line, lb = missing[0]
        raise InputError(f"{log_path}: line {line}: label {lb!r} has no point in {points.source}"
                         + (f" ({len(missing)} rows in all)" if len(missing) > 1 else ""))
    used = {i for i in out}
    if len(used) != len(out):
        dup = next(lb for lb in (points.labels[i] for i in out) if [points.labels[j] for j in out].count(lb) > 1)
        raise InputError(f"{log_path}: label {dup!r} names more than one row; each point pairs with one row")
    return out


def joined_text(log_path, points: Points, join: str) -> tuple:
    """The text of the measurement file that joins the joint log at ``log_path`` with
    ``points``, with the log's line numbers, and the labels of the points left unpaired.

    Returns
    -------
    text : str, CSV: the log's columns, then ``x (m), y (m), z (m)``
    unused : list of str, labels of points no row pairs with
    """
    raw = read_text(log_path)
    header, header_line, body, _, _ = _read_table(log_path, raw, fast=False)
    names = {_split_unit(h)[0].strip().casefold() for h in header}
    clash = sorted(names & {"x", "y", "z", "x1"})
    if clash:
        raise InputError(f"{log_path}: line {header_line}: the log has its own {', '.join(clash)} column; "
                         "--points would give the points twice")
    pairs = _pairs(log_path, header, body, points, join)
    lines = [""] * max([header_line] + [ln for ln, _ in body])  # comments and blanks stay empty
    first = raw.splitlines()[0] if raw.splitlines() else ""
    if first.strip().lower().startswith("sep="):
        lines[0] = first

    def csv_line(cells):
        buf = io.StringIO()
        csv.writer(buf, lineterminator="").writerow(cells)
        return buf.getvalue()
    lines[header_line - 1] = csv_line(list(header) + ["x (m)", "y (m)", "z (m)"])
    for (line, row), k in zip(body, pairs):
        lines[line - 1] = csv_line(list(row) + [repr(float(v)) for v in points.xyz[k]])
    unused = [lb for i, lb in enumerate(points.labels) if i not in set(pairs)]
    return "\n".join(lines) + "\n", unused
