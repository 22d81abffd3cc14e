"""URDF robots: the chain, its forward kinematics against independent implementations,
the reported tags, bad input, and the calibrated chain written back (YAML and URDF)."""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import kinecal
from kinecal import InputError
from kinecal.model._kinematics import identification_jacobian
from kinecal.formats._urdf import load_urdf, rpy_exact, urdf_text, write_urdf
from kinecal.formats._messages import KinecalWarning

from conftest import REAL

URDFS = [
    ("tiago-mocap/tiago_48_schunk.urdf", "wrist_ft_tool_link", 8),
    ("talos-left-arm/talos_full_v2.urdf", "gripper_left_base_link", 9),
    ("ur10-handeye/ur10_robot.urdf", "wrist_3_link", 6),
]
needs_data = pytest.mark.usefixtures("real_data")  # fails, not skips, without ../shared


def load(path, tip, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KinecalWarning)
        return load_urdf(path, tip=tip, **kw)


def configs(robot, m, seed):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.limits[:, 0]), robot.limits[:, 0], -np.pi)
    hi = np.where(np.isfinite(robot.limits[:, 1]), robot.limits[:, 1], np.pi)
    return rng.uniform(lo, hi, (m, robot.n_joints))


# -- an independent forward kinematics: the XML read here, 4x4 products with scipy -----------
def reference_fk(path, tip, values):
    """Explicit product of every joint's ``origin`` and motion from the URDF's root to ``tip``
    (fixed joints included as they are), for one configuration ``values`` {joint: value}."""
    root = ET.parse(path).getroot()
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
    chain, link = [], tip
    while link in by_child:
        chain.append(by_child[link])
        link = by_child[link].find("parent").get("link")
    T = np.eye(4)
    for j in reversed(chain):
        o = j.find("origin")
        xyz = np.array([float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])
        rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
        A = np.eye(4)
        A[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()  # extrinsic x, y, z: Rz Ry Rx
        A[:3, 3] = xyz
        T = T @ A
        if j.get("type") == "fixed":
            continue
        ax = j.find("axis")
        u = np.array([float(v) for v in (ax.get("xyz") if ax is not None else "1 0 0").split()])
        u = u / np.linalg.norm(u)
        M = np.eye(4)
        q = values[j.get("name")]
        if j.get("type") == "prismatic":
            M[:3, 3] = u * q
        else:
            M[:3, :3] = Rotation.from_rotvec(u * q).as_matrix()
        T = T @ M
    return T


@needs_data
@pytest.mark.parametrize("rel,tip,n", URDFS)
def test_fk_equals_explicit_products_of_the_xml(rel, tip, n):
    robot = load(REAL / rel, tip)
    assert robot.n_joints == n
    Q = configs(robot, 25, seed=1)
    T = kinecal.forward_kinematics(robot, Q)
    for q, Tk in zip(Q, T):
        ref = reference_fk(REAL / rel, tip, dict(zip(robot.joint_names, q)))
        np.testing.assert_allclose(Tk, ref, atol=1e-12, rtol=0)


@needs_data
@pytest.mark.parametrize("rel,tip,n", URDFS)
def test_fk_equals_pinocchio(rel, tip, n):
    pin = pytest.importorskip("pinocchio", reason="Pinocchio (`pip install pin`, the bench extra) "
                                                  "is not installed")
    robot = load(REAL / rel, tip)
    model = pin.buildModelFromUrdf(str(REAL / rel))
    data = model.createData()
    fid = model.getFrameId(tip)
    Q = configs(robot, 25, seed=2)
    T = kinecal.forward_kinematics(robot, Q)
    for q, Tk in zip(Q, T):
        qp = pin.neutral(model)
        for name, v in zip(robot.joint_names, q):
            qp[model.joints[model.getJointId(name)].idx_q] = v
        pin.framesForwardKinematics(model, data, qp)
        np.testing.assert_allclose(Tk, data.oMf[fid].homogeneous, atol=1e-12, rtol=0)


@needs_data
def test_tiago_chain_names_types_limits_and_calibration_warning():
    with pytest.warns(KinecalWarning, match=r"torso_lift_joint.*<calibration rising=\"0.0\"/>"):
        robot = kinecal.load_robot(REAL / "tiago-mocap/tiago_48_schunk.urdf", tip="wrist_ft_tool_link")
    assert robot.convention is kinecal.Convention.CHAIN
    assert robot.joint_names == ("torso_lift_joint",) + tuple(f"arm_{i}_joint" for i in range(1, 8))
    assert robot.joint_types[0] is kinecal.JointType.PRISMATIC
    assert all(t is kinecal.JointType.REVOLUTE for t in robot.joint_types[1:])
    np.testing.assert_allclose(robot.limits[0], [0.0, 0.35])
    np.testing.assert_allclose(robot.limits[1], [0.0, 2.74889357189])
    names = robot.param_names
    assert names[:6] == tuple(f"base.{k}" for k in ("x", "y", "z", "yaw", "pitch", "roll"))
    assert names[6:15] == tuple(f"torso_lift_joint.{k}" for k in
                                ("x", "y", "z", "yaw", "pitch", "roll", "tilt1", "tilt2", "offset"))
    assert len(names) == 6 + 9 * 8 + 6
    # the two fixed joints before the torso are folded into its origin (translations only)
    assert robot.param("torso_lift_joint.z") == pytest.approx(0.0985 + 0.193 + 0.597, abs=1e-15)
    assert robot.param("torso_lift_joint.x") == pytest.approx(-0.062, abs=1e-15)
    # zeros are kept as parameters
    assert robot.param("arm_7_joint.x") == 0.0
    assert "warnings" in robot.meta and "calibration" in robot.meta["warnings"][0]


def test_small_urdf_axes_continuous_and_tilts(tmp_path):
    p = tmp_path / "r.urdf"
    p.write_text("""<robot name="r">
      <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
      <joint name="j1" type="continuous"><parent link="a"/><child link="b"/>
        <origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/><axis xyz="0 2 0"/></joint>
      <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/>
        <axis xyz="1 1 0"/><limit lower="-0.1" upper="0.2" effort="1" velocity="1"/></joint>
      <joint name="f" type="fixed"><parent link="c"/><child link="d"/>
        <origin xyz="0.5 0 0" rpy="0 0 1"/></joint>
    </robot>""")
    robot = load_urdf(p)  # the only end link: d
    assert robot.meta["tip"] == "d" and robot.meta["root"] == "a"
    assert robot.joint_names == ("j1", "j2")
    assert np.all(np.isinf(robot.limits[0])) and list(robot.limits[1]) == [-0.1, 0.2]
    e = {el.name: el for el in robot.elements}
    np.testing.assert_allclose(e["j1.offset"].axis, [0, 1, 0])  # normalised
    np.testing.assert_allclose(e["j2.offset"].axis, np.array([1, 1, 0]) / np.sqrt(2))
    for j in ("j1", "j2"):
        u = np.array(e[f"{j}.offset"].axis)
        a, b = (np.array(e[f"{j}.tilt{i}"].axis) for i in (1, 2))
        assert abs(a @ u) < 1e-15 and abs(b @ u) < 1e-15 and abs(a @ b) < 1e-15
    np.testing.assert_allclose(robot.frame("tool")[:3, 3], [0.5, 0, 0])
    q = np.array([[0.3, 0.05], [-1.0, -0.02]])
    for qi, T in zip(q, kinecal.forward_kinematics(robot, q)):
        np.testing.assert_allclose(T, reference_fk(p, "d", {"j1": qi[0], "j2": qi[1]}), atol=1e-14)


def test_jacobian_of_a_urdf_chain_matches_central_differences(tmp_path):
    p = tmp_path / "r.urdf"
    p.write_text("""<robot name="r"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="0 0.1 0.2" rpy="0.3 1.5707963267948966 -0.2"/><axis xyz="1 0 0"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="j2" type="prismatic"><parent link="b"/><child link="c"/>
        <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>
      <joint name="j3" type="revolute"><parent link="c"/><child link="d"/>
        <origin xyz="0 0 0.25" rpy="0 0.4 0"/><axis xyz="0 0 -1"/>
        <limit lower="-2" upper="2" effort="1" velocity="1"/></joint></robot>""")
    robot = load_urdf(p).with_frame("tool", np.array([[1, 0, 0, 0.05], [0, 1, 0, 0.02],
                                                      [0, 0, 1, 0.1], [0, 0, 0, 1.0]]))
    q = configs(robot, 6, seed=3)
    T, J = identification_jacobian(robot, q)
    x0 = robot.params
    h = 1e-6
    for k in range(len(x0)):
        dx = np.zeros_like(x0)
        dx[k] = h
        Tp = kinecal.forward_kinematics(robot.with_params(x0 + dx), q)
        Tm = kinecal.forward_kinematics(robot.with_params(x0 - dx), q)
        dp = (Tp[:, :3, 3] - Tm[:, :3, 3]) / (2 * h)
        dR = (Tp[:, :3, :3] - Tm[:, :3, :3]) / (2 * h) @ np.swapaxes(T[:, :3, :3], 1, 2)
        dphi = np.stack([dR[:, 2, 1], dR[:, 0, 2], dR[:, 1, 0]], axis=1)
        np.testing.assert_allclose(J[:, :3, k], dp, atol=1e-8)
        np.testing.assert_allclose(J[:, 3:, k], dphi, atol=1e-8)


def test_rpy_exact_at_and_near_gimbal_lock():
    rng = np.random.default_rng(4)
    for pitch in (np.pi / 2, -np.pi / 2, 1.57079632679, -1.5707963, 0.3):
        for _ in range(5):
            roll, yaw = rng.uniform(-np.pi, np.pi, 2)
            R = Rotation.from_euler("xyz", [roll, pitch, yaw]).as_matrix()
            back = Rotation.from_euler("xyz", rpy_exact(R)).as_matrix()
            np.testing.assert_allclose(back, R, atol=2e-16 * 8)


URDF_HEAD = '<robot name="r"><link name="a"/><link name="b"/>'


@pytest.mark.parametrize("body,kw,match", [
    ('<joint name="j" type="revolute"><parent link="a"/><child link="b"/><mimic joint="k"/>'
     '<axis xyz="0 0 1"/></joint>', {}, r"joint 'j' mimics joint 'k'"),
    ('<joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>', {}, "floating"),
    ('<joint name="j" type="hinge"><parent link="a"/><child link="b"/></joint>', {}, "unknown joint type 'hinge'"),
    ('<joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0"/></joint>', {},
     r"joint 'j': origin xyz: expected 3 numbers"),
    ('<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/></joint>', {},
     "axis is the zero vector"),
    ('<joint name="j" type="revolute"><parent link="a"/></joint>', {}, "missing <child"),
    ('<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>'
     '<link name="c"/><joint name="k" type="revolute"><parent link="a"/><child link="c"/></joint>', {},
     "2 end links"),
    ('<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>', {"tip": "bb"},
     "no link 'bb'.*did you mean 'b'"),
    ('<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint>'
     '<link name="c"/><joint name="k" type="revolute"><parent link="a"/><child link="c"/></joint>',
     {"tip": "b", "root": "c"},
     "'c' .* is not on the path"),
    ('<joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint>', {}, "no movable joint"),
])
def test_bad_urdf_is_an_input_error_naming_the_place(tmp_path, body, kw, match):
    p = tmp_path / "bad.urdf"
    p.write_text(URDF_HEAD + body + "</robot>")
    with pytest.raises(InputError, match=match):
        load_urdf(p, **kw)


def test_not_xml_and_not_a_robot(tmp_path):
    p = tmp_path / "x.urdf"
    p.write_text("<robot><link></robot>")
    with pytest.raises(InputError, match=r"x.urdf: not valid XML"):
        load_urdf(p)
    p.write_text("<sdf/>")
    with pytest.raises(InputError, match=r"not a URDF \(the top element is <sdf>"):
        load_urdf(p)


# -- output: YAML and URDF ----------------------------------------------------------------------
def perturbed(robot, seed, scale=0.01):
    rng = np.random.default_rng(seed)
    return robot.with_params(robot.params + rng.normal(0, scale, len(robot.params)))


@needs_data
@pytest.mark.parametrize("rel,tip,n", URDFS)
def test_write_urdf_reads_back_with_the_same_fk(tmp_path, rel, tip, n):
    robot = perturbed(load(REAL / rel, tip), seed=5)
    q = configs(robot, 20, seed=6)
    T = kinecal.forward_kinematics(robot, q)
    out = tmp_path / "calibrated.urdf"
    write_urdf(robot, out)  # the original URDF as template: every link and branch kept
    text = out.read_text()
    assert text.count("<link ") >= ET.parse(REAL / rel).getroot().findall("link").__len__()
    back = load(out, None)  # root and tip: the kinecal frames it wrote
    assert back.joint_names == robot.joint_names
    np.testing.assert_allclose(kinecal.forward_kinematics(back, q), T, atol=1e-12, rtol=0)
    np.testing.assert_allclose(back.frame("base"), robot.frame("base"), atol=1e-15)
    # the original tip is still there: the chain without the tool frame
    plain = load(out, tip, root="kinecal_measurement_frame")
    T0 = kinecal.forward_kinematics(robot.with_frame("tool", np.eye(4)), q)
    np.testing.assert_allclose(kinecal.forward_kinematics(plain, q),
                               T0 @ load(REAL / rel, tip).frame("tool"), atol=1e-12)
    # written again from what was read: still the same
    out2 = tmp_path / "again.urdf"
    write_urdf(back, out2)
    np.testing.assert_allclose(kinecal.forward_kinematics(load(out2, None), q), T, atol=1e-12, rtol=0)


@needs_data
def test_write_urdf_with_a_root_inside_the_tree(tmp_path):
    rel = REAL / "talos-left-arm/talos_full_v2.urdf"
    robot = perturbed(load(rel, "gripper_left_base_link", root="torso_2_link"), seed=7)
    out = tmp_path / "arm.urdf"
    write_urdf(robot, out)
    back = load(out, None, root="torso_2_link")
    q = configs(robot, 10, seed=8)
    np.testing.assert_allclose(kinecal.forward_kinematics(back, q), kinecal.forward_kinematics(robot, q),
                               atol=1e-12)


def test_minimal_urdf_of_a_dh_robot(tmp_path):
    robot = perturbed(kinecal.load_robot("ur5"), seed=9, scale=0.005)
    out = tmp_path / "ur5.urdf"
    write_urdf(robot, out)
    back = load_urdf(out)
    assert back.joint_names == robot.joint_names
    q = configs(robot, 20, seed=10)
    np.testing.assert_allclose(kinecal.forward_kinematics(back, q), kinecal.forward_kinematics(robot, q),
                               atol=1e-12)
    np.testing.assert_allclose(back.limits, robot.limits)


@needs_data
def test_calibrated_chain_yaml_round_trip(tmp_path):
    robot = perturbed(load(REAL / "tiago-mocap/tiago_48_schunk.urdf", "wrist_ft_tool_link"), seed=11)
    path = tmp_path / "tiago.yaml"
    kinecal.save_robot(robot, path)
    assert "convention: chain" in path.read_text()
    back = kinecal.load_robot(path)
    assert back.convention is kinecal.Convention.CHAIN
    assert back.param_names == robot.param_names
    np.testing.assert_allclose(back.params[6:-6], robot.params[6:-6], atol=0)  # the joints exactly
    for frame in ("base", "tool"):  # frames as transforms (their rpy may be another equal triple)
        np.testing.assert_allclose(back.frame(frame), robot.frame(frame), atol=1e-15)
    np.testing.assert_allclose(back.limits, robot.limits)
    q = configs(robot, 10, seed=12)
    np.testing.assert_allclose(kinecal.forward_kinematics(back, q), kinecal.forward_kinematics(robot, q),
                               atol=1e-12)
    # and a URDF from the YAML robot (no template: minimal chain) reads back the same
    out = tmp_path / "tiago.urdf"
    write_urdf(back, out)
    np.testing.assert_allclose(kinecal.forward_kinematics(load_urdf(out), q),
                               kinecal.forward_kinematics(robot, q), atol=1e-12)


def test_urdf_text_rejects_a_template_with_other_joints(tmp_path):
    p = tmp_path / "r.urdf"
    p.write_text(URDF_HEAD + '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                 '<axis xyz="0 0 1"/></joint></robot>')
    robot = kinecal.load_robot("ur5")
    with pytest.raises(InputError, match=r"its chain's joints \['j'\] are not the robot's"):
        urdf_text(robot.__class__(**{**robot.__dict__, "meta": {"tip": "b"}}), template=p)


# -- properties: random URDF chains -------------------------------------------------------------
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_num = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
_joint = st.tuples(st.sampled_from(["revolute", "continuous", "prismatic", "fixed"]),
                   st.lists(_num, min_size=3, max_size=3), st.lists(_num, min_size=3, max_size=3),
                   st.sampled_from([(0, 0, 1), (1, 0, 0), (0, -1, 0), (1, 1, 0), (0.3, -0.2, 0.9)]))


def _urdf_of(joints):
    parts = ['<robot name="h">'] + [f'<link name="l{i}"/>' for i in range(len(joints) + 1)]
    for i, (jt, xyz, rpy, axis) in enumerate(joints):
        lim = '<limit lower="-1" upper="1" effort="1" velocity="1"/>' if jt in ("revolute", "prismatic") else ""
        parts.append(f'<joint name="j{i}" type="{jt}"><parent link="l{i}"/><child link="l{i + 1}"/>'
                     f'<origin xyz="{" ".join(map(repr, xyz))}" rpy="{" ".join(map(repr, rpy))}"/>'
                     f'<axis xyz="{" ".join(map(str, axis))}"/>{lim}</joint>')
    return "".join(parts) + "</robot>"


@settings(max_examples=30, deadline=None)
@given(st.lists(_joint, min_size=1, max_size=6).filter(lambda js: any(j[0] != "fixed" for j in js)),
       st.integers(0, 2**31 - 1))
def test_random_chains_fk_and_urdf_round_trip(tmp_path_factory, joints, seed):
    d = tmp_path_factory.mktemp("h")
    p = d / "h.urdf"
    p.write_text(_urdf_of(joints))
    robot = load_urdf(p)
    movable = [f"j{i}" for i, j in enumerate(joints) if j[0] != "fixed"]
    assert list(robot.joint_names) == movable
    q = np.random.default_rng(seed).uniform(-1, 1, (4, robot.n_joints))
    T = kinecal.forward_kinematics(robot, q)
    for qi, Ti in zip(q, T):
        np.testing.assert_allclose(Ti, reference_fk(p, f"l{len(joints)}", dict(zip(movable, qi))),
                                   atol=1e-12)
    changed = perturbed(robot, seed, scale=0.05)
    write_urdf(changed, d / "out.urdf")
    np.testing.assert_allclose(kinecal.forward_kinematics(load_urdf(d / "out.urdf"), q),
                               kinecal.forward_kinematics(changed, q), atol=1e-12)


@needs_data
def test_cli_calibrates_a_urdf_robot_with_a_report(tmp_path, capsys):
    from kinecal.cli._cli import main
    src = REAL / "talos-left-arm/talos_left_arm_02_10_contact.csv"
    lines = src.read_text().splitlines()
    csv = tmp_path / "talos.csv"  # the canonical point columns (the file names them x1, y1, z1)
    csv.write_text("\n".join([lines[0].replace("x1,y1,z1", "x,y,z")] + lines[1:]) + "\n")
    urdf = REAL / "talos-left-arm/talos_full_v2.urdf"
    out, html = tmp_path / "cal.yaml", tmp_path / "report.html"
    code = main(["calibrate", str(csv), "--robot", str(urdf), "--tip", "gripper_left_base_link",
                 "--model", "joint-offsets", "--out", str(out), "--report", str(html), "--json"])
    assert code == 0
    import json
    summary = json.loads(capsys.readouterr().out)
    assert summary["rank"] == 16 and summary["rms_mm"] == pytest.approx(1.430, abs=1e-3)
    text = html.read_text()
    assert "arm_left_4_joint.offset" in text and "<html" in text.lower()
    assert kinecal.load_robot(out).joint_names[0] == "torso_1_joint"
    assert main(["evaluate", str(out), str(csv), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["rms_mm"] == pytest.approx(1.430, abs=1e-3)
