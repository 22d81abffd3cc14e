"""Several markers of one rigid body per pose (issue 17, markers): reading ``x1..zK``, the
robot file's ``markers:``, the marker block (Jacobian against central differences, exact
noise-free fit), ``evaluate`` per marker, ``simulate --markers`` and bad input."""

import json
import warnings
from dataclasses import replace

import numpy as np
import pytest

import kinecal
from kinecal.calibration import block_residuals, blocks_for, candidate_parameters, parameter_names
from kinecal.calibration._markers import MarkerBlock, add_markers, fitted_markers, random_layout
from kinecal.calibration._trials import marker_trial
from kinecal.cli import main
from kinecal.formats import read_measurements
from kinecal.formats._data import write_measurements
from kinecal.formats._robotfile import dumps_robot, robot_from_dict, parse_yaml

HEAD = "q1,q2,q3,q4,q5,q6,x1,y1,z1,x2,y2,z2,x3,y3,z3\n"
ROW = "0.1,0.2,0.3,0.4,0.5,0.6,"


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def marker_data(robot, n=30, K=4, seed=7, noise=0.0, dropout=0.0, size=0.1):
    """Seeded measurements of ``robot`` carrying K - 1 random markers, and that robot."""
    rng = np.random.default_rng(seed)
    real = robot.with_markers(random_layout(K - 1, rng, size))
    q = kinecal.calibration.random_configurations(robot, n, rng)
    d = kinecal.calibration.simulate_measurements(real, q, rng, noise=noise)
    return real, add_markers(real, d, rng, noise=noise, dropout=dropout)


# -- reading -----------------------------------------------------------------------------------
def test_numbered_columns_are_markers_with_empty_cells_unseen(tmp_path, ur5):
    f = tmp_path / "m.csv"
    f.write_text(HEAD + ROW + "1,2,3,4,5,6,7,8,9\n" + ROW + ",,,4,5,6,7,8,9\n" + ROW + "1,2,3,,,,7,8,9\n")
    d = read_measurements(f, ur5)
    assert d.n_markers == 3
    assert d.has_position.tolist() == [True, False, True]
    assert np.isnan(d.position[1]).all() and np.isnan(d.markers[2, 0]).all()
    np.testing.assert_array_equal(d.markers[0], [[4, 5, 6], [7, 8, 9]])
    assert [b.kind for b in blocks_for(d)] == ["position", "marker 2 position", "marker 3 position"]
    # --columns x=x1,y=y1,z=z1 still selects one point, and mm are read as mm
    one = read_measurements(f, ur5, columns={"x": "x3", "y": "y3", "z": "z3"}, length_unit="mm")
    assert one.n_markers == 1 and np.allclose(one.position, [7e-3, 8e-3, 9e-3])


def test_markers_round_trip_through_the_writer(tmp_path, ur5):
    _, d = marker_data(ur5, n=12, dropout=0.3)
    write_measurements(tmp_path / "w.csv", d)
    back = read_measurements(tmp_path / "w.csv", ur5)
    np.testing.assert_array_equal(back.has_position, d.has_position)
    np.testing.assert_allclose(back.markers, d.markers, rtol=0, atol=0, equal_nan=True)


@pytest.mark.parametrize("body, line, words", [
    (HEAD + ROW + "1,2,3,4,5,,7,8,9\n", "line 2", "marker 2: x2, y2, z2 must be given together"),
    (HEAD + ROW + "1,2,3,,,,7,8,9\n" + ROW + "1,2,3,,,,7,8,9\n", None, "marker 2 (x2, y2, z2) is never seen"),
    (HEAD + ROW + "1,2,3,4,5,6,7,8,9\n" + ROW + ",,,,,,,,\n", "line 3", "no marker seen"),
    ("q1,q2,q3,q4,q5,q6,x,y,z,x1,y1,z1\n" + ROW + "1,2,3,4,5,6\n", "line 1", "mixes the point x, y, z with the numbered markers"),
    ("q1,q2,q3,q4,q5,q6,x1,y1,z1,x2,z2\n" + ROW + "1,2,3,4,5\n", "line 1", "missing column y2"),
])
def test_bad_marker_files_exit_2_with_the_row_and_the_reason(capsys, tmp_path, body, line, words):
    f = tmp_path / "bad.csv"
    f.write_text(body)
    rc, out, err = run(capsys, "evaluate", "ur5", f)
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {f}") and words in lines[0], err
    assert line is None or line in lines[0]


def test_a_row_with_only_its_orientation_is_allowed(tmp_path, ur5):
    f = tmp_path / "o.csv"
    f.write_text("q1,q2,q3,q4,q5,q6,x1,y1,z1,x2,y2,z2,rx,ry,rz\n" + ROW + "1,2,3,4,5,6,0,0,0\n"
                 + ROW + ",,,,,,0.1,0,0\n")
    d = read_measurements(f, ur5)
    assert d.has_position.tolist() == [True, False] and d.n_rotation == 2


# -- robot file --------------------------------------------------------------------------------
def test_robot_file_markers_read_write_round_trip(ur5):
    r = ur5.with_markers([[0.05, 0.0, 0.01], [0.0, -0.04, 0.02]])
    text = dumps_robot(r)
    assert "markers:" in text
    back = robot_from_dict(parse_yaml("r.yaml", text), "r.yaml")
    assert back.markers == r.markers
    assert robot_from_dict(parse_yaml("r.yaml", dumps_robot(ur5)), "r.yaml").markers == ()


@pytest.mark.parametrize("markers, words", [
    ("{xyz: [1, 2, 3]}", "markers: expected a list"),
    ("[{xyz: [1, 2]}]", "markers[0] (marker 2).xyz: expected a list of 3 numbers"),
    ("[{xzy: [1, 2, 3]}]", "markers[0] (marker 2): unknown key 'xzy'"),
    ("[{xyz: [0, 0, 0]}, {}]", "markers[1] (marker 3): missing key 'xyz'"),
    ("[{xyz: [0, 0, .nan]}]", "markers[0] (marker 2).xyz[2]"),
])
def test_bad_robot_file_markers_name_the_key(capsys, tmp_path, ur5, markers, words):
    f = tmp_path / "r.yaml"
    f.write_text(dumps_robot(ur5) + f"markers: {markers}\n")
    rc, out, err = run(capsys, "show", f)
    assert rc == 2 and words in err and len(err.strip().splitlines()) == 1, err


# -- the block ---------------------------------------------------------------------------------
def test_marker_block_jacobian_matches_central_differences(ur5):
    real, d = marker_data(kinecal.calibration.random_robot(ur5, np.random.default_rng(2)), n=10, dropout=0.2)
    bl = blocks_for(d)
    assert sum(isinstance(b, MarkerBlock) for b in bl) == 3
    own = np.concatenate([b.start(ur5, d) for b in bl if b.names]) + 1e-3
    rs, Js = block_residuals(ur5, d, bl, own)
    J = np.vstack(Js)
    E = len(ur5.param_names)
    x0 = np.concatenate([ur5.params, own])
    h = 1e-6
    cols = []
    for i in range(len(x0)):
        rr = []
        for s in (h, -h):
            x = x0.copy()
            x[i] += s
            r, _ = block_residuals(ur5.with_params(x[:E]), d, bl, x[E:], jacobian=False)
            rr.append(np.concatenate([a.ravel() for a in r]))
        cols.append((rr[0] - rr[1]) / (2 * h))
    Jfd = np.column_stack(cols)
    assert J.shape == Jfd.shape == (sum(r.size for r in rs), len(parameter_names(ur5, bl)))
    assert np.all(np.abs(J - Jfd).max(axis=0) <= 1e-5 * (np.abs(Jfd).max(axis=0) + 1.0))


def test_noise_free_markers_are_fitted_exactly(ur5):
    actual = kinecal.calibration.random_robot(ur5, np.random.default_rng(11))
    real, d = marker_data(actual, n=30, dropout=0.1)
    res = kinecal.calibrate(ur5, d)
    assert res.success
    assert np.sqrt(np.mean(res.errors_after ** 2)) < 1e-9  # metres: machine precision, not noise
    # the tool's rotation is the markers' frame: held, and said why
    assert {"tool.roll", "tool.pitch", "tool.yaw"} <= set(res.unidentifiable)
    assert "markers' offsets are in the tool frame" in res.unidentifiable["tool.yaw"]
    # the fitted layout is the true one seen from the (held, nominal) tool frame: distances agree
    fitted = np.array([[res.block_params[f"marker{k}.{a}"] for a in "xyz"] for k in (2, 3, 4)])
    true = np.array(real.markers)
    np.testing.assert_allclose(np.linalg.norm(fitted, axis=1), np.linalg.norm(true, axis=1), atol=1e-9)
    np.testing.assert_allclose(fitted @ fitted.T, true @ true.T, atol=1e-9)


def test_start_is_the_robot_files_markers_where_given(ur5):
    real, d = marker_data(ur5, n=8)
    b = MarkerBlock(3)
    np.testing.assert_array_equal(b.start(real, d), real.markers[1])
    # closed form from the rows: exact for the true model on noise-free data
    np.testing.assert_allclose(b.start(ur5, d), real.markers[1], atol=1e-12)


# -- commands ----------------------------------------------------------------------------------
def test_simulate_calibrate_evaluate_with_markers(capsys, tmp_path):
    data, cal, act = tmp_path / "m.csv", tmp_path / "cal.yaml", tmp_path / "act.yaml"
    rc, out, err = run(capsys, "simulate", "--robot", "ur5", "--perturb-mm", "0.5", "--poses", "40",
                       "--markers", "3", "--marker-dropout", "0.2", "--noise-mm", "0.02", "--seed", "4",
                       "--out", data, "--save-actual", act)
    assert rc == 0 and "seed 4" in out
    assert data.read_text().splitlines()[0].endswith("x1,y1,z1,x2,y2,z2,x3,y3,z3")
    assert len(kinecal.load_robot(str(act)).markers) == 2
    rc, out, err = run(capsys, "calibrate", data, "--robot", "ur5", "--out", cal, "--json")
    assert rc == 0
    s = json.loads(out)
    assert [m["marker"] for m in s["markers"]] == [2, 3]
    fitted = kinecal.load_robot(str(cal))
    assert len(fitted.markers) == 2  # the calibrated model carries the fitted markers
    rc, out, err = run(capsys, "evaluate", cal, data, "--json")
    ev = json.loads(out)
    assert rc == 0 and [m["marker"] for m in ev["markers"]] == [2, 3]
    assert all(m["offset"] == "robot" for m in ev["markers"])
    # every error at the noise level (0.02 mm per axis: about 0.035 mm rms in 3-D)
    assert ev["rms_mm"] < 0.1 and all(m["rms_mm"] < 0.1 for m in ev["markers"])
    d = read_measurements(data, fitted)
    assert ev["n"] == int(d.has_position.sum())  # marker 1's figures: the rows that saw it
    rc, out, err = run(capsys, "evaluate", cal, data)
    assert rc == 0 and "marker 3" in out
    # a plain x,y,z file is evaluated against marker 1
    plain = tmp_path / "plain.csv"
    rc, *_ = run(capsys, "simulate", "--robot", act, "--poses", "10", "--seed", "1", "--noise-mm", "0",
                 "--out", plain)
    rc, out, err = run(capsys, "evaluate", act, plain, "--json")
    assert rc == 0 and "markers" not in json.loads(out) and json.loads(out)["max_mm"] < 1e-6


@pytest.mark.parametrize("argv, words", [
    (["--markers", "0"], "--markers 0: must be at least 1"),
    (["--markers", "3", "--marker-dropout", "1"], "--marker-dropout 1.0: must be at least 0 and below 1"),
])
def test_simulate_marker_options_are_checked(capsys, tmp_path, argv, words):
    rc, out, err = run(capsys, "simulate", "--robot", "ur5", "--poses", "5", "--out", tmp_path / "s.csv", *argv)
    assert rc == 2 and words in err and not (tmp_path / "s.csv").exists()


# -- accuracy, outliers, identifiability -------------------------------------------------------
MC_SEEDS = range(100, 110)  # 10 seeded replicates (kinecal.calibration._trials.marker_trial)


@pytest.fixture(scope="module")
def marker_trials():
    return [marker_trial(s) for s in MC_SEEDS]


def _rms(trials, kind, key):
    return float(np.sqrt(np.mean([t[kind][key] ** 2 for t in trials])))


def test_four_markers_halve_the_held_out_tool_point_error(marker_trials):
    # 4x the equations: about half the error of marker 1 alone (sqrt(1/4)), not just better
    ratio = _rms(marker_trials, "all", "real_mm") / _rms(marker_trials, "one", "real_mm")
    assert ratio < 0.65, (ratio, [t["seed"] for t in marker_trials])
    # and never worse in any replicate
    assert all(t["all"]["real_mm"] < t["one"]["real_mm"] for t in marker_trials)


@pytest.mark.parametrize("kind", ["all", "one"])
def test_marker_standard_errors_predict_the_real_error(marker_trials, kind):
    pred_real = _rms(marker_trials, kind, "predicted_mm") / _rms(marker_trials, kind, "real_mm")
    assert 0.75 <= pred_real <= 1.33, pred_real


def test_a_bad_marker_reading_is_flagged_by_its_row(ur5):
    real, d = marker_data(kinecal.calibration.random_robot(ur5, np.random.default_rng(3)), n=40, noise=2e-5)
    mk = np.array(d.markers)
    mk[17, 1] += [3e-3, 0.0, 0.0]  # marker 3 of row 17 is 3 mm off
    bad = replace(d, markers=mk, sigma_p=2e-5)
    res = kinecal.calibrate(ur5, bad)
    assert list(res.outliers) == [17]


@pytest.mark.parametrize("layout", [[[0, 0, 0.08]], [[0.03, 0.02, 0.01], [0.06, 0.04, 0.02]]])
def test_markers_on_one_line_fit_but_leave_the_rotation_about_it_to_the_model(ur5, layout):
    """One extra marker, or markers on one line through marker 1, fit their places and the
    robot's parameters (the tool's rotation held as theirs); the body's rotation about the
    line is what they cannot measure: a rotation of the measured frame about that line moves
    no marker."""
    rng = np.random.default_rng(8)
    actual = kinecal.calibration.random_robot(ur5, rng).with_markers(layout)
    q = kinecal.calibration.random_configurations(ur5, 30, rng)
    d = add_markers(actual, kinecal.calibration.simulate_measurements(actual, q, rng), rng)
    res = kinecal.calibrate(ur5, d)
    assert np.sqrt(np.mean(res.errors_after ** 2)) < 1e-9 and not res.block_unidentifiable
    # the marker block's derivative by a rotation of the frame about the line is zero
    axis = np.array(layout[0]) / np.linalg.norm(layout[0])
    T = kinecal.forward_kinematics(actual, q)
    J = np.zeros((len(q), 6, 1))
    J[:, 3:, 0] = T[:, :3, :3] @ axis  # the rotation rows: about the line, in the measurement frame
    for b in (b for b in blocks_for(d) if isinstance(b, MarkerBlock)):
        _, dx, _ = b.errors(d, T, J, np.array(actual.markers[b.k - 2]))
        assert np.abs(dx).max() < 1e-15


# -- real data: TIAGo's four markers (docs/real-data.md; benchmarks/markers.py prints the table)
def test_tiago_four_marker_fit_is_not_worse_than_marker_one_alone(real_data):
    """Fitted on the training session only, the joint-offsets model on all four markers
    predicts marker 1 on the held-out day within 10 % of the same model fitted on marker 1
    alone (measured: 4.12 against 4.23 mm; on TIAGo the markers do not halve the error, see
    docs/real-data.md), and the held-out day's markers 2-4 at the fitted places err by mm,
    not by the body's size."""
    folder = real_data / "tiago-mocap"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the URDF's <calibration> tag; the torso 0.15 mm above its limit
        robot = kinecal.load_robot(str(folder / "tiago_48_schunk.urdf"), tip="wrist_ft_tool_link")
        train = read_measurements(folder / "qualisys_2021-11-30_static_postures.csv", robot)
        held = read_measurements(folder / "qualisys_2021-11-26_static_postures.csv", robot)
        one = read_measurements(folder / "qualisys_2021-11-30_static_postures.csv", robot,
                                columns={"x": "x1", "y": "y1", "z": "z1"})
        free = candidate_parameters(robot, "joint-offsets")
        every = kinecal.calibrate(robot, train, free=free)
        alone = kinecal.calibrate(robot, one, free=free)
    assert train.n_markers == 4 and every.success and alone.success
    cal = fitted_markers(every.robot, every.block_params, train)
    assert len(cal.markers) == 3
    ev = kinecal.evaluate(cal, held)
    assert ev["rms_mm"] <= 1.10 * kinecal.evaluate(alone.robot, held)["rms_mm"]
    assert [m["offset"] for m in ev["markers"]] == ["robot"] * 3
    assert all(1.0 < m["rms_mm"] < 10.0 for m in ev["markers"])


def test_evaluate_reports_the_bodys_orientation_from_three_markers(ur5):
    real, d = marker_data(ur5, n=15, K=3)
    assert kinecal.evaluate(real, d)["body_max_deg"] < 1e-9
    turned = real.with_params([real.param("tool.yaw") + 0.01], ["tool.yaw"])  # the body 0.01 rad off
    ev = kinecal.evaluate(turned, d)
    assert ev["body_n"] == 15
    assert ev["body_mean_deg"] == pytest.approx(np.degrees(0.01), rel=1e-9)
    assert ev["max_mm"] < 1e-9  # marker 1, at the tool point, does not see the turn
    # markers on one line through marker 1 fix no orientation: not reported
    line = ur5.with_markers([[0, 0, 0.05], [0, 0, 0.1]])
    _, dl = marker_data(line, n=5, K=1)
    dl = add_markers(line, dl, np.random.default_rng(0))
    assert "body_n" not in kinecal.evaluate(line, dl)
