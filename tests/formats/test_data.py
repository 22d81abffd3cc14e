"""Measurement and joint tables (``kinecal.formats._data``): units in the headers, comment lines,
the columns a mapping selects, sigma columns, the file line named in every message, and the
round trip write -> read. (The reader's two paths, numpy's and row by row, are compared in
tests/formats/test_data_fastpath.py.)"""
import math
import warnings

import numpy as np
import pytest

import kinecal
from kinecal import InputError
from kinecal.formats._data import read_joint_table
from kinecal.model._transforms import rotvec_from_matrix
from tables import csv_text

JOINTS = "q1,q2,q3,q4,q5,q6"


@pytest.fixture(scope="module")
def sim(ur5):
    """Twelve simulated full-pose rows of the built-in UR5 (seeded)."""
    q = kinecal.random_configurations(ur5, 12, rng=7)
    return kinecal.simulate_measurements(ur5, q, rng=8, orientation=True)


def _read(ur5, text, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # none of these files is doubtful
        return kinecal.read_measurements("t.csv", ur5, text=text, **kw)


def test_units_in_the_header_give_si(ur5, sim):
    si = _read(ur5, csv_text(JOINTS + ",x,y,z", np.hstack([sim.q, sim.position])))
    header = ",".join(f"q{j} (deg)" for j in range(1, 7)) + ",X (mm),y [cm],z (m)"
    scaled = np.hstack([np.degrees(sim.q), sim.position * [1e3, 1e2, 1.0]])
    other = _read(ur5, csv_text(header, scaled))
    assert np.allclose(other.q, si.q, rtol=1e-12, atol=1e-15)
    assert np.allclose(other.position, si.position, rtol=1e-12, atol=1e-15)
    # the options name the unit of columns whose header has none; a header's unit wins
    opts = _read(ur5, csv_text(JOINTS + ",x,y,z (m)", np.hstack([np.degrees(sim.q), sim.position * [1e3, 1e3, 1]])),
                 length_unit="mm", joint_unit="deg")
    assert np.allclose(opts.q, si.q, rtol=1e-12) and np.allclose(opts.position, si.position, rtol=1e-12)


def test_degree_sign_and_pendant_joint_names(ur5, sim):
    header = "Base (°),Shoulder (°),Elbow (°),Wrist 1 (°),Wrist 2 (°),Wrist 3 (°),x,y,z"
    data = _read(ur5, csv_text(header, np.hstack([np.degrees(sim.q), sim.position])))
    assert np.allclose(data.q, sim.q, rtol=1e-12, atol=1e-15)


def test_rotation_vector_unit_in_the_header(ur5, sim):
    from_si = _read(ur5, csv_text(JOINTS + ",x,y,z,rx,ry,rz", _rows(sim)))
    deg = _rows(sim)
    deg[:, 9:] = np.degrees(deg[:, 9:])
    from_deg = _read(ur5, csv_text(JOINTS + ",x,y,z,rx (deg),ry (deg),rz (deg)", deg))
    assert np.allclose(from_deg.rotation, from_si.rotation, atol=1e-12)
    assert from_si.n_rotation == len(sim)


def _rows(data):
    """The table ``write_measurements`` writes: q, x, y, z, rx, ry, rz (SI)."""
    return np.hstack([data.q, data.position, rotvec_from_matrix(data.rotation)])


@pytest.mark.parametrize("header, problem", [
    ("x (inch)", "column 'x (inch)': unknown length unit 'inch'"),
    ("q1 (grad)", "column 'q1 (grad)': unknown angle unit 'grad'"),
])
def test_an_unknown_unit_names_the_header_line_and_column(ur5, sim, header, problem):
    names = (JOINTS + ",x,y,z").split(",")
    names[names.index(header.split()[0])] = header
    text = "# exported by hand\n" + csv_text(",".join(names), np.hstack([sim.q, sim.position]))
    with pytest.raises(InputError) as err:
        _read(ur5, text)
    assert str(err.value) == f"t.csv: line 2: {problem}"


def test_unknown_unit_options_are_refused(ur5, sim):
    text = csv_text(JOINTS + ",x,y,z", np.hstack([sim.q, sim.position]))
    with pytest.raises(InputError, match="unknown length unit 'ft'"):
        _read(ur5, text, length_unit="ft")
    with pytest.raises(InputError, match="unknown joint unit 'grad'"):
        _read(ur5, text, joint_unit="grad")


def test_comment_and_blank_lines_are_skipped_and_rows_keep_their_file_lines(ur5, sim):
    body = csv_text(JOINTS + ",x,y,z", np.hstack([sim.q[:4], sim.position[:4]])).splitlines()
    # file lines: 1 comment, 2 blank, 3 header, 4 row, 5 comment, 6 row, 7 blank, 8 row, 9 row
    lines = ["# tracker export, 2026-12-17", "", body[0], body[1], "# paused", body[2], "", body[3], body[4]]
    data = _read(ur5, "\n".join(lines) + "\n")
    plain = _read(ur5, "\n".join(body) + "\n")
    assert np.array_equal(data.q, plain.q) and np.array_equal(data.position, plain.position)
    assert list(data.rows + 1) == [4, 6, 8, 9]  # rows + 1 is the file line, as every message says
    bad = list(lines)
    bad[7] = bad[7].replace(bad[7].split(",")[7], "abc")  # the y cell of file line 8
    with pytest.raises(InputError) as err:
        _read(ur5, "\n".join(bad) + "\n")
    assert str(err.value) == "t.csv: line 8: column 'y': 'abc' is not a number"


@pytest.mark.parametrize("row, cell, text, problem", [
    (0, 0, "", "column 'q1': is empty"),
    (3, 6, "nan", "column 'x': nan is not finite (not a number)"),
    (5, 8, "1_000", "column 'z': '1_000' is not a number"),
    (11, 2, "1e999", "column 'q3': 1e999 is out of range"),
])
def test_a_bad_cell_names_its_file_line_and_column(ur5, sim, row, cell, text, problem):
    table = [[repr(float(v)) for v in r] for r in np.hstack([sim.q, sim.position])]
    table[row][cell] = text
    csv = JOINTS + ",x,y,z\n" + "\n".join(",".join(r) for r in table) + "\n"
    with pytest.raises(InputError) as err:
        _read(ur5, csv)
    assert str(err.value) == f"t.csv: line {row + 2}: {problem}"


def test_a_row_of_another_width_names_its_line(ur5, sim):
    text = csv_text(JOINTS + ",x,y,z", np.hstack([sim.q[:3], sim.position[:3]]))
    lines = text.splitlines()
    lines[2] += ",0.5"
    with pytest.raises(InputError) as err:
        _read(ur5, "\n".join(lines) + "\n")
    assert str(err.value) == "t.csv: line 3: 10 cells, the header has 9"


def test_columns_select_other_names_and_other_columns_are_ignored(ur5, sim):
    header = "time,J1,J2,J3,J4,J5,J6,X_tracker,Y_tracker,Z_tracker,temperature"
    rows = np.hstack([np.arange(len(sim))[:, None], sim.q, sim.position, np.full((len(sim), 1), 21.5)])
    columns = {f"q{j}": f"J{j}" for j in range(1, 7)} | {"x": "X_tracker", "y": "Y_tracker", "z": "Z_tracker"}
    data = _read(ur5, csv_text(header, rows), columns=columns)
    assert np.array_equal(data.q, np.asarray(sim.q)) and np.array_equal(data.position, np.asarray(sim.position))


def test_a_missing_column_is_named_with_the_header_line(ur5, sim):
    text = "# comment\n" + csv_text(JOINTS + ",x,y", np.hstack([sim.q, sim.position[:, :2]]))
    with pytest.raises(InputError) as err:
        _read(ur5, text)
    assert str(err.value).startswith("t.csv: line 2: missing column 'z'")


def test_two_columns_giving_one_quantity_are_refused(ur5, sim):
    text = csv_text(JOINTS + ",x,y,z,X", np.hstack([sim.q, sim.position, sim.position[:, :1]]))
    with pytest.raises(InputError) as err:
        _read(ur5, text)
    assert str(err.value) == "t.csv: line 1: columns 7, 10 ('x', 'X') all give 'x'"


def test_a_column_mapped_to_two_quantities_is_refused(ur5, sim):
    text = csv_text(JOINTS + ",x,y,z", np.hstack([sim.q, sim.position]))
    with pytest.raises(InputError) as err:
        _read(ur5, text, columns={"y": "x"})
    assert str(err.value) == "t.csv: line 1: column 'x' is mapped to two quantities"


def test_sigma_columns_per_row_in_their_units(ur5, sim):
    n = len(sim)
    sp_mm = np.linspace(0.01, 0.12, n)
    sr_deg = np.linspace(0.01, 0.05, n)
    rows = np.hstack([_rows(sim), sp_mm[:, None], sr_deg[:, None]])
    data = _read(ur5, csv_text(JOINTS + ",x,y,z,rx,ry,rz,sigma_p (mm),sigma_r (deg)", rows))
    assert np.allclose(data.sigma_p, sp_mm * 1e-3, rtol=1e-12)
    assert np.allclose(data.sigma_r, np.radians(sr_deg), rtol=1e-12)
    default = _read(ur5, csv_text(JOINTS + ",x,y,z", np.hstack([sim.q, sim.position])))
    assert np.all(default.sigma_p == 1e-4) and np.all(default.sigma_r == 1e-3)  # INTERFACE.md's defaults


@pytest.mark.parametrize("value", [0.0, -0.02])
def test_a_sigma_that_is_not_positive_names_its_line(ur5, sim, value):
    sp = np.full(len(sim), 0.05)
    sp[4] = value
    text = csv_text(JOINTS + ",x,y,z,sigma_p (mm)", np.hstack([sim.q, sim.position, sp[:, None]]))
    with pytest.raises(InputError) as err:
        _read(ur5, text)
    assert str(err.value) == "t.csv: line 6: column 'sigma_p (mm)': sigma_p must be positive"


def test_position_only_rows_among_full_poses(ur5, sim):
    table = [[repr(float(v)) for v in r] for r in _rows(sim)]
    for r in (2, 5):
        table[r][9:] = ["", "", ""]
    text = JOINTS + ",x,y,z,rx,ry,rz\n" + "\n".join(",".join(r) for r in table) + "\n"
    data = _read(ur5, text)
    assert list(np.flatnonzero(~data.has_rotation)) == [2, 5]
    assert np.allclose(data.rotation[~data.has_rotation], np.eye(3), atol=0.0)
    table[7][10] = ""  # rx and rz given, ry blank
    with pytest.raises(InputError) as err:
        _read(ur5, JOINTS + ",x,y,z,rx,ry,rz\n" + "\n".join(",".join(r) for r in table) + "\n")
    assert str(err.value).startswith("t.csv: line 9: rx, ry and rz must be given together")


def test_orientation_needs_all_three_columns(ur5, sim):
    with pytest.raises(InputError) as err:
        _read(ur5, csv_text(JOINTS + ",x,y,z,rx,ry", _rows(sim)[:, :11]))
    assert str(err.value) == "t.csv: line 1: orientation needs rx, ry and rz; missing rz"


@pytest.mark.parametrize("text, problem", [
    ("", "the file is empty"),
    ("# only a comment\n\n", "the file is only comment lines, no header row"),
    (JOINTS + ",x,y,z\n# nothing else\n", "no data rows after the header"),
    ("q1;q2;q3;q4;q5;q6;x;y;z\n0;0;0;0;0;0;0;0;0\n", "line 1: one column only; the file looks separated by semicolons"),
])
def test_files_without_a_table_say_what_they_hold(ur5, text, problem):
    with pytest.raises(InputError) as err:
        _read(ur5, text)
    assert str(err.value).startswith(f"t.csv: {problem}")


def test_write_then_read_gives_the_same_measurements(tmp_path, ur5, sim):
    path = tmp_path / "m.csv"
    kinecal.write_measurements(path, sim)
    back = _read(ur5, path.read_text())
    # repr() of a float reads back as the same float: joints and points exactly
    assert np.array_equal(back.q, np.asarray(sim.q)) and np.array_equal(back.position, np.asarray(sim.position))
    assert np.allclose(back.rotation, sim.rotation, atol=1e-12)
    assert np.array_equal(back.has_rotation, np.asarray(sim.has_rotation))
    assert path.read_text().splitlines()[0] == JOINTS + ",x,y,z,rx,ry,rz"
    positions = kinecal.Measurements(sim.q, sim.position, joint_names=ur5.joint_names)
    kinecal.write_measurements(path, positions)
    assert path.read_text().splitlines()[0] == JOINTS + ",x,y,z"  # no orientation: no rx, ry, rz
    assert _read(ur5, path.read_text()).n_rotation == 0


def test_write_with_extra_columns_reads_back_ignoring_them(tmp_path, ur5, sim):
    path = tmp_path / "m.csv"
    kinecal.write_measurements(path, sim, extra={"temperature": np.full(len(sim), 21.5)})
    assert path.read_text().splitlines()[0].endswith(",temperature")
    assert np.array_equal(_read(ur5, path.read_text()).q, np.asarray(sim.q))


def test_joint_table_reads_the_joint_columns_and_their_lines(ur5, sim):
    text = "# planned\nq1,q2,q3 (deg),q4,q5,q6,comment\n" + "\n".join(
        ",".join([*(repr(float(v)) for v in r[:2]), repr(math.degrees(r[2])), *(repr(float(v)) for v in r[3:]), "ok"])
        for r in sim.q) + "\n"
    q, lines = read_joint_table("j.csv", ur5, text=text)
    assert q.shape == (len(sim), 6) and np.allclose(q, sim.q, rtol=1e-12, atol=1e-15)
    assert list(lines) == list(range(3, 3 + len(sim)))
    with pytest.raises(InputError) as err:
        read_joint_table("j.csv", ur5, text="q1,q2,q3,q4,q5\n0,0,0,0,0\n")
    assert str(err.value) == ("j.csv: line 1: the robot 'ur5' has 6 joints (q1, q2, q3, q4, q5, q6) but the "
                              "file has joint columns q1, q2, q3, q4, q5")
