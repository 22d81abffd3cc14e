"""Property tests: parsers never fail but with InputError, models round-trip, noise-free
identification recovers any perturbation within bounds (docs/reliability.md)."""

import contextlib
import io
import math
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import kinecal
from kinecal.cli._cli import main
from kinecal.formats._data import read_measurements
from kinecal.formats._robotfile import robot_from_dict

from recovery import noise_free_recovery
from reliability_script import load

# KINECAL_HYPOTHESIS_EXAMPLES=2000 for a long hunt; 20 keeps the suite fast
SETTINGS = dict(max_examples=int(os.environ.get("KINECAL_HYPOTHESIS_EXAMPLES", 20)), deadline=None, suppress_health_check=[HealthCheck.too_slow])
SEED = 11
UR5 = kinecal.load_robot("ur5")


def _good_csv(rows=12):
    """Joints, points, and a rotation vector on every other row (the rest position-only)."""
    q = kinecal.random_configurations(UR5, rows, SEED)
    p = kinecal.forward_kinematics(UR5, q)[:, :3, 3]
    lines = ["q1,q2,q3,q4,q5,q6,x,y,z,rx,ry,rz"]
    for i, r in enumerate(np.hstack([q, p])):
        lines.append(",".join(f"{v:.6f}" for v in r) + (",0.1,-0.2,0.3" if i % 2 == 0 else ",,,"))
    return "\n".join(lines) + "\n"


GOOD_CSV = _good_csv()
GOOD_YAML = kinecal.dumps_robot(UR5)
TOKENS = [",", "\n", '"', " ", "a", "-", ".", "e", "1", "0", "nan", "inf", ";", "\t", "\x00", "\xe9",
          "\r\n", "#", "x", "q7", "(mm)", "(°)", "1e999", "_", "\ufeff"]
YAML_TOKENS = [":", "-", "[", "]", "{", "}", " ", "\n", "  ", "a", "1", ".", "#", "&x", "*x", "!!python/object:os.system",
               "'", '"', ",", ".nan", ".inf", "null", "~", "joints", "theta", "limits", "\t", "%YAML 1.1\n---\n"]


@st.composite
def mutated(draw, text, tokens, max_edits=4):
    """``text`` with a few random edits: a token inserted, a span deleted, a line doubled or cut."""
    for _ in range(draw(st.integers(1, max_edits))):
        kind = draw(st.sampled_from(["insert", "delete", "dupline", "dropline", "truncate", "replace"]))
        i = draw(st.integers(0, max(len(text) - 1, 0)))
        if kind == "insert":
            text = text[:i] + draw(st.sampled_from(tokens)) + text[i:]
        elif kind == "delete":
            text = text[:i] + text[i + draw(st.integers(1, 8)):]
        elif kind == "replace":
            text = text[:i] + draw(st.sampled_from(tokens)) + text[i + 1:]
        elif kind == "truncate":
            text = text[:i]
        else:
            lines = text.split("\n")
            k = draw(st.integers(0, len(lines) - 1))
            lines = lines[:k] + ([lines[k]] * 2 if kind == "dupline" else []) + lines[k + 1:]
            text = "\n".join(lines)
    return text


_DIR = tempfile.TemporaryDirectory(prefix="kinecal-hyp-")


@pytest.fixture(scope="module", autouse=True)
def _cleanup():
    yield
    _DIR.cleanup()


def _file(content, suffix):
    p = Path(_DIR.name) / f"f{suffix}"
    p.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8", "surrogatepass"))
    return p


def _cli(argv):
    """Exit status and stderr lines of one in-process run."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = main(argv)
    return status, [ln for ln in err.getvalue().splitlines() if ln.strip()]


def _check_cli(status, lines):
    assert status in (0, 2), lines
    errors = [ln for ln in lines if ln.startswith("error: ")]
    assert len(errors) == (1 if status == 2 else 0), lines
    assert all(ln.startswith(("error: ", "warning: ")) for ln in lines), lines
    assert all(len(ln) <= 420 for ln in lines), lines  # one short line (long values cut)
    if status == 2:
        assert lines[-1].startswith("error: ")


def _api(fn):
    """Run ``fn``; any exception but InputError fails the test."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return fn()
        except kinecal.InputError as exc:
            assert str(exc) and "\n" not in str(exc)
            return None


# -- measurement files -------------------------------------------------------------------------
@settings(**SETTINGS)
@given(st.binary(max_size=3000))
def test_random_bytes_are_read_or_refused(content):
    p = _file(content, ".csv")
    _api(lambda: read_measurements(p, UR5))
    _check_cli(*_cli(["evaluate", "ur5", str(p)]))


@settings(**SETTINGS)
@given(mutated(GOOD_CSV, TOKENS))
def test_mutated_csv_is_read_or_refused(text):
    p = _file(text, ".csv")
    data = _api(lambda: read_measurements(p, UR5))
    if data is not None:
        assert data.q.shape == (len(data), 6) and np.all(np.isfinite(data.q))
        assert np.all(np.isfinite(data.position)) and np.all(np.isfinite(data.rotation))
    _check_cli(*_cli(["evaluate", "ur5", str(p)]))


@settings(**{**SETTINGS, "max_examples": max(SETTINGS["max_examples"] // 2, 1)})
@given(mutated(GOOD_CSV, TOKENS))
def test_mutated_csv_through_calibrate_never_breaks(text):
    """calibrate on whatever a mutation leaves: done, bad input, or a fit that failed, each
    said in one line; never an internal error."""
    p = _file(text, ".csv")
    out = Path(_DIR.name) / "cal.yaml"
    status, lines = _cli(["calibrate", str(p), "--robot", "ur5", "--out", str(out)])
    if status == 1:
        errors = [ln for ln in lines if ln.startswith("error: ")]
        assert len(errors) == 1 and "internal error" not in errors[0], lines
        assert not out.exists()
    else:
        _check_cli(status, lines)
    if out.exists():
        out.unlink()


# -- robot files -------------------------------------------------------------------------------
@settings(**SETTINGS)
@given(mutated(GOOD_YAML, YAML_TOKENS))
def test_mutated_robot_yaml_is_read_or_refused(text):
    p = _file(text, ".yaml")
    robot = _api(lambda: kinecal.load_robot(p))
    if robot is not None:
        assert np.all(np.isfinite(robot.params))
    _check_cli(*_cli(["show", str(p)]))


ODD_VALUES = st.sampled_from([None, "x", "", [], {}, [1, 2, 3], {"a": 1}, True, -1, 0, 1e308, "nan",
                              [float("nan"), 1.0], [0, 1], [1, 0], "revolute", "prismatic", "standard"])


@st.composite
def mutated_robot_dict(draw):
    """The ur5 robot file's mapping with one to three keys or values changed."""
    data = yaml.safe_load(GOOD_YAML)
    for _ in range(draw(st.integers(1, 3))):
        where = draw(st.sampled_from(["top", "joint", "frame"]))
        if where == "top":
            target = data
        elif where == "joint" and isinstance(data.get("joints"), list) and data["joints"]:
            target = draw(st.sampled_from(data["joints"]))
            if not isinstance(target, dict):
                continue
        elif isinstance(data.get("base"), dict):
            target = data["base"]
        else:
            continue
        keys = list(target) or ["name"]
        key = draw(st.sampled_from(keys))
        action = draw(st.sampled_from(["value", "delete", "rename"]))
        if action == "value":
            target[key] = draw(ODD_VALUES)
        elif action == "delete":
            target.pop(key, None)
        else:
            target[key + draw(st.sampled_from(["s", "_", "x"]))] = target.pop(key, 0)
    return data


@settings(**SETTINGS)
@given(mutated_robot_dict())
def test_mutated_robot_mapping_is_read_or_refused(data):
    robot = _api(lambda: robot_from_dict(data, source="robot.yaml"))
    if robot is not None:
        assert np.all(np.isfinite(robot.params))
    p = _file(yaml.safe_dump(data), ".yaml")
    _check_cli(*_cli(["show", str(p)]))


# -- UR controller files and URDF ---------------------------------------------------------------
UR_CONTROL, UR_CALIBRATION = load().UR_CONTROL, load().UR_CALIBRATION  # a UR5e's, cut down
CONF_TOKENS = ["[", "]", "=", ",", "#", "\n", " ", "0x1f", "1e999", "nan", "'", '"', "(", ")", "{", "}",
               "[DH]", "[mounting]", "a", "-", ".", "\x00", "[[[[[[[[", "]]]]"]


@settings(**SETTINGS)
@given(st.sampled_from(["urcontrol", "calibration"]), mutated(UR_CONTROL + UR_CALIBRATION, CONF_TOKENS))
def test_mutated_ur_files_are_read_or_refused(which, text):
    control, calibration = (text, UR_CALIBRATION) if which == "urcontrol" else (UR_CONTROL, text)
    c = _file(control, ".conf")
    k = Path(_DIR.name) / "calibration.conf"
    k.write_text(calibration, encoding="utf-8", errors="surrogatepass")
    out = Path(_DIR.name) / "ur.yaml"
    _check_cli(*_cli(["import-ur", str(k), "--urcontrol", str(c), "--out", str(out)]))
    if out.exists():
        assert np.all(np.isfinite(kinecal.load_robot(out).params))
        out.unlink()


def _urdf():
    from kinecal.formats._urdf import urdf_text
    return urdf_text(UR5)


URDF_TOKENS = ["<", ">", "/", '"', "=", " ", "joint", "link", "axis", "origin", "xyz", "rpy", "0", "1", "-",
               ".", "nan", "<!--", "-->", "&amp;", "&bogus;", "<![CDATA[", "\x00", "type=\"prismatic\""]


@settings(**SETTINGS)
@given(mutated(_urdf(), URDF_TOKENS))
def test_mutated_urdf_is_read_or_refused(text):
    p = _file(text, ".urdf")
    robot = _api(lambda: kinecal.load_robot(p, tip="kinecal_tool"))
    if robot is not None:
        assert np.all(np.isfinite(robot.params))
    _check_cli(*_cli(["show", str(p), "--tip", "kinecal_tool"]))


# -- model round trips -------------------------------------------------------------------------
finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def dh_robots(draw, off_axis=False):
    """Random DH robots, degenerate ones (coincident axes, the measured point on an axis)
    included; ``off_axis``: the measured point 5 cm off the last joint's axis."""
    conv = draw(st.sampled_from(["standard", "modified"]))
    n = draw(st.integers(1, 7))
    rows, types, limits = [], [], []
    for _ in range(n):
        row = {"theta": draw(st.floats(-math.pi, math.pi, **finite)),
               "d": draw(st.floats(-0.9, 0.9, **finite)),
               "a": draw(st.floats(-0.9, 0.9, **finite)),
               "alpha": draw(st.floats(-math.pi, math.pi, **finite))}
        if conv == "standard":
            row["beta"] = draw(st.floats(-0.1, 0.1, **finite))
        rows.append(row)
        t = draw(st.sampled_from(["revolute", "prismatic"]))
        types.append(t)
        if draw(st.booleans()):
            lo = draw(st.floats(-3.0, 0.0, **finite))
            limits.append([lo, lo + draw(st.floats(0.01, 3.0, **finite))])
        else:
            limits.append([-np.inf, np.inf])

    def frame():
        T = np.eye(4)
        rv = np.array([draw(st.floats(-2.0, 2.0, **finite)) for _ in range(3)])
        from kinecal.model._transforms import matrix_from_rotvec
        T[:3, :3] = matrix_from_rotvec(rv)
        T[:3, 3] = [draw(st.floats(-3.0, 3.0, **finite)) for _ in range(3)]
        return T

    base, tool = frame(), frame()
    if off_axis:
        tool[:3, 3] += [0.05, 0.0, 0.0]
    return kinecal.dh_robot(rows, conv, name="random", joint_types=types, limits=limits,
                            base=base, tool=tool)


@settings(**SETTINGS)
@given(dh_robots())
def test_save_load_round_trip(robot):
    back = robot_from_dict(yaml.safe_load(kinecal.dumps_robot(robot)), source="round trip")
    assert back.convention is robot.convention
    assert back.joint_types == robot.joint_types and back.joint_names == robot.joint_names
    np.testing.assert_array_equal(back.limits, robot.limits)
    joints = [i for i, n in enumerate(robot.param_names) if not n.startswith(("base.", "tool."))]
    np.testing.assert_array_equal(back.params[joints], robot.params[joints])  # repr: exact
    for frame in ("base", "tool"):
        np.testing.assert_allclose(back.frame(frame), robot.frame(frame), atol=1e-12)
    q = kinecal.random_configurations(robot, 5, SEED)
    np.testing.assert_allclose(kinecal.forward_kinematics(back, q), kinecal.forward_kinematics(robot, q),
                               atol=1e-11)


# -- identification ----------------------------------------------------------------------------
POSES = kinecal.random_configurations(UR5, 40, SEED + 1)
NOMINAL = kinecal.simulate_measurements(UR5, POSES, SEED + 2)
IDENTIFIED = kinecal.identifiability(UR5, NOMINAL).identified


@st.composite
def perturbations(draw):
    """Errors within bounds (joint lengths 2 mm, angles 0.2 deg, base/tool 10 mm, 1 deg) on
    the parameters that the 40 poses identify at the nominal model."""
    out = {}
    for name in IDENTIFIED:
        frame = name.startswith(("base.", "tool."))
        angle = UR5.is_angle[UR5.index(name)]
        bound = (math.radians(1.0) if angle else 1e-2) if frame else (math.radians(0.2) if angle else 2e-3)
        out[name] = draw(st.floats(-bound, bound, **finite))
    return out


@settings(**SETTINGS)
@given(perturbations())
def test_noise_free_identification_recovers_any_perturbation(delta):
    names = list(delta)
    truth = UR5.with_params(UR5.params[[UR5.index(n) for n in names]] + np.array(list(delta.values())), names)
    data = kinecal.simulate_measurements(truth, POSES, SEED + 3, noise=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = kinecal.calibrate(UR5, data)
    assert set(IDENTIFIED) <= set(res.identified)
    got = np.array([res.robot.param(n) for n in names])
    want = np.array([truth.param(n) for n in names])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-8)
    assert res.rms_mm < 1e-6
    q = kinecal.random_configurations(UR5, 20, SEED + 4)
    err = kinecal.forward_kinematics(res.robot, q)[:, :3, 3] - kinecal.forward_kinematics(truth, q)[:, :3, 3]
    assert np.abs(err).max() < 1e-8


@settings(**SETTINGS)
@given(dh_robots(off_axis=True), st.integers(0, 2**31 - 1))
def test_noise_free_identification_of_random_robots(robot, seed):
    """Random standard and modified DH robots (prismatic joints, limits, frames): any bounded
    perturbation of what 60 random poses identify is recovered from noise-free data. (This
    found that parameters held as unidentifiable kept the values a closed-form registration
    gave them, not their given values: a 0.8 mm error on an R-P arm, fixed in _identify.)

    The measured point is off the last axis: where the nominal point lies on it, the
    nominal structure holds parameters that the perturbed point makes separable, and the fit
    can miss by a fraction of the perturbation (0.2 mm from 2 mm on a P-R chain; reported,
    the engine's "second look at the fitted tool point" does not admit them there)."""
    err, _ = noise_free_recovery(robot, np.random.default_rng(seed))
    assert err < 1e-8
