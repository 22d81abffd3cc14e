"""Mixed files (issue 17, item 4): rows of several markers, rows of one measured point and touch
rows in one file, one calibration, each row with its own sigma."""

import csv

import numpy as np

import kinecal
from kinecal.calibration import random_robot  # noqa: E402
from kinecal.calibration import add_markers, fitted_markers, random_layout
from kinecal.compensation import simulate_touches
from kinecal.formats import read_measurements, write_measurements
from kinecal.calibration import random_configurations

SEED = 23


def _csv_text(tmp_path, name, data):
    p = tmp_path / name
    write_measurements(p, data)
    return list(csv.reader(p.read_text().splitlines()))


def _mixed_file(tmp_path, noise=0.0, dropout=0.0):
    """40 rows of three markers (marker 1 dropped in some), then 5 places touched 6 times, of
    one perturbed UR5 (0.5 mm / 0.1 deg), joined in one CSV: header q1..q6, x1..z3, point, sigma_p."""
    rng = np.random.default_rng(SEED)
    nominal = kinecal.load_robot("ur5")
    truth = random_robot(nominal, rng, length_sigma=0.5e-3, angle_sigma=np.radians(0.1))
    truth = truth.with_markers(random_layout(2, rng, 0.1))
    q = random_configurations(truth, 40, rng)
    pts = kinecal.simulate_measurements(truth, q, rng, noise=noise)
    marked = add_markers(truth, pts, rng, noise=noise, dropout=dropout)
    touches = simulate_touches(truth, 5, 6, rng, noise=noise)
    a = _csv_text(tmp_path, "m.csv", marked)
    b = _csv_text(tmp_path, "t.csv", touches)
    head = a[0] + ["point", "sigma_p"]
    rows = [r + ["", "1e-5"] for r in a[1:]]
    tb = b[0]
    for r in b[1:]:
        d = dict(zip(tb, r))
        rows.append([d[c] if c.startswith("q") else "" for c in a[0]] + [d["point"], "2e-5"])
    p = tmp_path / "mixed.csv"
    with p.open("w", newline="") as fh:
        csv.writer(fh).writerows([head] + rows)
    return nominal, truth, p


def test_markers_and_touches_in_one_file_are_read_as_their_kinds(tmp_path):
    nominal, truth, path = _mixed_file(tmp_path, dropout=0.1)
    data = read_measurements(path, nominal)
    assert len(data) == 70 and data.n_markers == 3
    touch = data.point >= 0
    assert touch.sum() == 30 and not data.has_position[touch].any()
    assert np.isnan(data.markers[touch]).all()
    np.testing.assert_array_equal(np.unique(data.sigma_p), [1e-5, 2e-5])
    kinds = [b.kind for b in kinecal.calibration.blocks_for(data)]
    assert kinds[0] == "position" and "touch point" in kinds and sum("marker" in k for k in kinds) == 2


def test_a_mixed_calibration_without_noise_is_exact_and_finds_markers_and_places(tmp_path):
    nominal, truth, path = _mixed_file(tmp_path)
    data = read_measurements(path, nominal)
    res = kinecal.calibrate(nominal, data)
    assert res.success
    assert np.nanmax(res.errors_after) < 1e-9  # every kind fitted to machine precision
    # the markers where the truth has them, at poses not measured (the tool frame's turn is
    # not seen by points, so their offsets in it are those of an equivalent frame)
    fitted = fitted_markers(res.robot, res.block_params, data)
    qh = random_configurations(truth, 50, np.random.default_rng(SEED + 2))

    def world(robot):
        T = kinecal.forward_kinematics(robot, qh)
        return T[:, None, :3, :3] @ np.asarray(robot.markers)[None, :, :, None] + T[:, None, :3, 3:]
    np.testing.assert_allclose(world(fitted), world(truth), rtol=0, atol=1e-8)
    # the touched places are where the true tool was, in the (measured) base frame
    places = [n for n in res.block_params if n.startswith("point.")]
    assert len(places) == 15
    # measured points give the frame and the scale: the base is identified, no length held
    assert {"base.x", "base.y", "base.z"} <= set(res.identified)
    assert not any("length scale" in why for why in res.unidentifiable.values())


def test_a_mixed_calibration_with_noise_weighs_each_row_by_its_sigma(tmp_path):
    nominal, truth, path = _mixed_file(tmp_path, noise=1e-5, dropout=0.1)
    data = read_measurements(path, nominal)
    res = kinecal.calibrate(nominal, data)
    assert res.success
    # the a-posteriori scale near 1: the per-row sigmas are right (touch rows' sigma is 2e-5,
    # twice their noise: the pooled scale lies between 0.5 and 1.5 on this seed's 210 equations)
    assert 0.5 < res.sigma < 1.5
    rng = np.random.default_rng(SEED + 1)
    qh = random_configurations(truth, 500, rng)
    e = np.linalg.norm(kinecal.forward_kinematics(res.robot, qh)[:, :3, 3]
                       - kinecal.forward_kinematics(truth, qh)[:, :3, 3], axis=1)
    e0 = np.linalg.norm(kinecal.forward_kinematics(nominal, qh)[:, :3, 3]
                        - kinecal.forward_kinematics(truth, qh)[:, :3, 3], axis=1)
    assert np.sqrt(np.mean(e ** 2)) < 0.05 * np.sqrt(np.mean(e0 ** 2))
