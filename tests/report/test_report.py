"""The HTML calibration report and its pictures."""

import base64
import io
import math
import os
import re
import sys

import numpy as np
import pytest

import kinecal
from kinecal.report import _plot, _report
from kinecal.model._model import AXES, Convention, Element, JointType, Motion, Robot, frame_elements
from kinecal.report._report import error_stats, render_report, write_report

SECTIONS = ("summary", "pictures", "parameters", "dh", "residuals", "identifiability", "outliers",
            "provenance")
DATA_URI = re.compile(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"')


@pytest.fixture(scope="module")
def seed_case():
    """The seed's simulation, small: 40 seeded poses of the actual UR5, 30 % held out."""
    rng = np.random.default_rng(20261214)
    nominal = kinecal.load_robot("ur5-seed")
    actual = kinecal.load_robot("ur5-seed-actual")
    q = kinecal.random_configurations(nominal, 40, rng)
    data = kinecal.simulate_measurements(actual, q, rng, noise=2e-5)
    fit, held = kinecal.split_holdout(len(data), 0.3, rng)
    fit_data, held_data = data.subset(fit), data.subset(held)
    result = kinecal.calibrate(nominal, fit_data, method="gauss-newton")
    return result, fit_data, held_data


@pytest.fixture(scope="module")
def seed_html(seed_case):
    result, fit_data, held_data = seed_case
    return render_report(result, holdout=held_data, data=fit_data,
                         provenance={"seed": 20261214, "command": ["kinecal", "demo"]})


def _chain_robot():
    """A 3-joint general chain (URDF-like element list), not a DH table."""
    z, x, y = (tuple(AXES[k]) for k in "zxy")
    T, R = Motion.TRANSLATION, Motion.ROTATION
    joints = [Element("shoulder.z", T, z, 0.30), Element("shoulder", R, z, 0.0, 0),
              Element("upper.x", T, x, 0.05), Element("upper.roll", R, x, math.pi / 2),
              Element("elbow", R, z, 0.0, 1), Element("fore.x", T, x, 0.40), Element("fore.pitch", R, y, 0.0),
              Element("wrist", R, z, 0.0, 2), Element("hand.x", T, x, 0.30), Element("hand.y", T, y, 0.02)]
    elements = frame_elements("base") + joints + frame_elements("tool", (0.0, 0.0, 0.1))
    return Robot("arm3-chain", Convention.CHAIN, tuple(elements), ("shoulder", "elbow", "wrist"),
                 (JointType.REVOLUTE,) * 3, np.array([[-3.0, 3.0]] * 3))


@pytest.fixture(scope="module")
def chain_case():
    """A general chain measured in full pose, with two gross outliers."""
    rng = np.random.default_rng(7)
    nominal = _chain_robot()
    actual = kinecal.random_robot(nominal, rng, length_sigma=1e-3, angle_sigma=np.radians(0.2))
    q = kinecal.random_configurations(nominal, 30, rng)
    data = kinecal.simulate_measurements(actual, q, rng, noise=2e-5, angle_noise=1e-4, orientation=True,
                                         outliers=2, outlier_size=5e-3)
    keep = np.arange(2, 30)  # drop two rows so that data rows are not index + 1
    data = data.subset(keep)
    result = kinecal.calibrate(nominal, data, method="gauss-newton", max_iterations=30)
    return result, data


def _images(text):
    return [base64.b64decode(m) for m in DATA_URI.findall(text)]


def _section(text, name):
    m = re.search(rf'<section id="{name}"[^>]*>(.*?)</section>', text, re.S)
    assert m, f"no section {name}"
    return m.group(1)


def test_report_has_every_section_and_held_out_numbers(seed_case, seed_html):
    result, fit_data, held_data = seed_case
    for name in SECTIONS:
        assert f'<section id="{name}"' in seed_html
    summary = _section(seed_html, "summary")
    fit = error_stats(result.errors_after)
    held = kinecal.evaluate(result.robot, held_data)
    assert f"{fit['mean'] * 1e3:.4f}" in summary
    assert f"{held['mean_mm']:.4f}" in summary and f"{held['max_mm']:.4f}" in summary
    before = kinecal.evaluate(result.nominal, held_data)
    assert f"{before['mean_mm']:.4f}" in summary
    assert "held out poses, position (mm)" in summary
    assert f">{len(held_data)}<" in summary


def test_embedded_images_are_png(seed_html):
    from PIL import Image
    images = _images(seed_html)
    assert len(images) == 5  # errors, histogram, position residuals, singular values, correlation
    for png in images:
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        with Image.open(io.BytesIO(png)) as im:
            im.load()
            assert im.size == (560, 340)
            assert len(np.unique(np.asarray(im.convert("L")))) > 10  # something was drawn


def test_parameter_table_lists_every_parameter(seed_case, seed_html):
    result = seed_case[0]
    table = _section(seed_html, "parameters")
    rows = re.findall(r"<tr(?: class=\"held\")?><td><code>([^<]+)</code></td>(.*?)</tr>", table)
    assert [name for name, _ in rows] == list(result.robot.param_names)
    for name, cells in rows:
        status = re.findall(r"<td>(.*?)</td>", cells)[-1]
        if name in result.identified:
            assert status == "identified"
        else:
            assert status.startswith("held: ") and result.unidentifiable[name] in status
    # units: lengths in mm, angles in degrees
    d1 = dict(rows)["d1"]
    assert "<td>mm</td><td>89.4600</td>" in d1
    assert "<td>deg</td><td>90.0000</td>" in dict(rows)["alpha1"]
    se = result.std_errors["a2"] * 1e3
    assert _report._num(se) in dict(rows)["a2"]


def test_dh_tables_and_residuals(seed_case, seed_html):
    result, fit_data, _ = seed_case
    dh = _section(seed_html, "dh")
    assert "<h3>nominal</h3>" in dh and "<h3>identified</h3>" in dh and "-425.0000" in dh
    res = _section(seed_html, "residuals")
    dz = (kinecal.forward_kinematics(result.robot, fit_data.q)[:, 2, 3] - fit_data.position[:, 2]) * 1e3
    assert _report._num(np.sqrt(np.mean(dz ** 2))) in res
    assert "rx (deg)" not in res  # no orientation measured


def test_no_external_references(seed_html):
    assert "http://" not in seed_html and "https://" not in seed_html
    assert "<script" not in seed_html and "<link" not in seed_html
    for src in re.findall(r'(?:src|href)="([^"]*)"', seed_html):
        assert src.startswith("data:image/png;base64,")


def test_provenance_files_and_hashes(seed_case, tmp_path):
    result, fit_data, held_data = seed_case
    f = tmp_path / "poses.csv"
    f.write_text("q1,q2\n0,1\n")
    import hashlib
    digest = hashlib.sha256(f.read_bytes()).hexdigest()
    text = render_report(result, holdout=held_data, data=fit_data,
                         provenance={"files": {"measurements": str(f)}, "seed": 42,
                                     "command": "kinecal calibrate poses.csv", "operator": "a&b"})
    prov = _section(text, "provenance")
    assert digest in prov and str(f) in prov
    assert "<dt>seed</dt><dd>42</dd>" in prov
    assert "kinecal calibrate poses.csv" in prov and "a&amp;b" in prov
    assert kinecal.__version__ in prov
    assert _report.model_hash(result.robot)[:16] in prov
    assert _report.model_hash(result.robot) != _report.model_hash(result.nominal)


def test_provenance_in_the_command_line_layout(seed_case):
    result, fit_data, held_data = seed_case
    prov = {"kinecal_version": "9.9.9", "command": "kinecal calibrate d.csv --robot ur5-seed",
            "seed": 5, "created_utc": "2026-01-02T03:04:05Z", "python": "3.x", "numpy": "2.x",
            "scipy": "1.x", "files": [{"role": "robot", "builtin": "ur5-seed"},
                                      {"role": "data", "path": "d.csv", "sha256": "ab" * 32}]}
    prov_html = _section(render_report(result, data=fit_data, provenance=prov), "provenance")
    assert "<dd>9.9.9</dd>" in prov_html and "<dd>2026-01-02T03:04:05Z</dd>" in prov_html
    assert "ur5-seed (built-in)" in prov_html and "ab" * 32 in prov_html
    assert "Python 3.x, numpy 2.x, scipy 1.x" in prov_html
    assert "kinecal_version" not in prov_html and "created_utc" not in prov_html


def test_write_report_file(seed_case, tmp_path):
    result, fit_data, held_data = seed_case
    path = tmp_path / "report.html"
    write_report(path, result, holdout=held_data, data=fit_data)
    text = path.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    assert len(_images(text)) == 5
    assert os.listdir(tmp_path) == ["report.html"]


def test_without_matplotlib_the_numbers_remain(seed_case, tmp_path, monkeypatch):
    result, fit_data, held_data = seed_case
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # `import matplotlib` now fails
    with pytest.raises(ImportError):
        _plot.plot_errors(result)
    path = tmp_path / "report.html"
    write_report(path, result, holdout=held_data, data=fit_data)
    text = path.read_text(encoding="utf-8")
    assert "<img" not in text
    assert "The pictures could not be drawn" in text and "numeric results below are complete" in text
    for name in SECTIONS:
        assert f'<section id="{name}"' in text
    assert f"{error_stats(result.errors_after)['mean'] * 1e3:.4f}" in _section(text, "summary")


def test_a_failing_picture_leaves_the_others(seed_case, monkeypatch):
    result, fit_data, held_data = seed_case

    def broken(*args, **kwargs):
        raise RuntimeError("no ink")

    monkeypatch.setattr(_plot, "plot_histogram", broken)
    text = render_report(result, holdout=held_data, data=fit_data)
    assert len(_images(text)) == 4
    warnings = _section(text, "warnings")
    assert "Error histogram" in warnings and "no ink" in warnings


def test_failed_write_leaves_the_old_file(seed_case, tmp_path, monkeypatch):
    result, fit_data, held_data = seed_case
    path = tmp_path / "report.html"
    path.write_text("old report")

    def full_disk(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", full_disk)
    with pytest.raises((OSError, kinecal.KinecalError), match="No space"):
        write_report(path, result, holdout=held_data, data=fit_data)
    assert path.read_text() == "old report"
    assert os.listdir(tmp_path) == ["report.html"]


def test_bad_input_writes_nothing(seed_case, tmp_path):
    result, fit_data, held_data = seed_case
    path = tmp_path / "report.html"
    with pytest.raises(kinecal.InputError, match="rows"):
        write_report(path, result, data=held_data)  # not the rows the result was fitted on
    with pytest.raises(kinecal.InputError, match="does not exist"):
        write_report(tmp_path / "missing" / "report.html", result, data=fit_data)
    assert os.listdir(tmp_path) == []


def test_general_chain_full_pose_with_outliers(chain_case, tmp_path):
    result, data = chain_case
    assert len(result.outliers) >= 1
    path = tmp_path / "chain.html"
    write_report(path, result, data=data)
    text = path.read_text(encoding="utf-8")
    assert '<section id="dh"' not in text  # a general chain has no DH table
    assert len(_images(text)) == 6  # errors, histogram, position and orientation residuals, sv, correlation
    assert "fit poses, orientation (deg)" in _section(text, "summary")
    res = _section(text, "residuals")
    assert "rx (deg)" in res and "rz (deg)" in res
    params = _section(text, "parameters")
    for name in result.robot.param_names:
        assert f"<code>{name}</code>" in params
    out = _section(text, "outliers")
    for i in result.outliers:
        assert f"<td>{i}</td><td>{int(data.rows[i])}</td>" in out
    assert int(data.rows[0]) == 3


def test_plot_functions_return_their_axes(seed_case):
    from matplotlib.figure import Figure
    result, fit_data, held_data = seed_case
    ax = Figure().add_subplot()
    assert _plot.plot_errors(result, held_data, ax=ax) is ax
    assert ax.get_yscale() == "log"
    assert len(ax.lines[0].get_xdata()) == len(fit_data)
    ax2 = _plot.plot_histogram(result, held_data)
    assert ax2.get_xscale() == "log" and len(ax2.patches) == 3
    ax3 = _plot.plot_residuals(result, fit_data, held_data)
    assert len(ax3.lines) == 7  # x, y, z for fit and held-out, and the zero line
    ax4 = _plot.plot_singular_values(result)
    assert np.allclose(ax4.lines[0].get_ydata(), result.singular_values)


def test_report_leaves_pyplot_alone(seed_case):
    import matplotlib.pyplot as plt
    result, fit_data, held_data = seed_case
    before = plt.get_fignums()
    text = render_report(result, holdout=held_data, data=fit_data)
    assert len(_images(text)) == 5
    assert plt.get_fignums() == before
    ax = _plot.plot_errors(result)  # pyplot in use: a pyplot figure, shown in the user's backend
    assert ax.figure.number in plt.get_fignums()
    plt.close(ax.figure)


def test_a_held_parameter_moved_by_the_registration_says_so(seed_case):
    import dataclasses
    result, fit_data, _ = seed_case
    held = next(n for n in result.robot.param_names if n not in result.identified)
    moved = dataclasses.replace(result, corrections={**result.corrections, held: 0.25},
                                registration="base and tool point from closed-form registration")
    rows = dict(re.findall(r"<td><code>([^<]+)</code></td>(.*?)</tr>", _section(render_report(moved), "parameters")))
    assert "value set by the starting registration" in rows[held]
    assert not any("registration" in rows[n] for n in result.identified)
