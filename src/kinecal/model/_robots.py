"""Built-in robots, each with its source.

Controller axes (``kinecal.model._axes``): the KUKA, ABB and Fanuc arms carry the map from their
controller's axes to the DH joints, derived (``tests/model/test_shop_axes.py`` checks it) by
matching the DH chain's forward kinematics to the ROS-Industrial support package's URDF of
the arm, whose joint values are the controller's axes (A1..A6 of a KRC, the IRC5's axes 1-6;
for a Fanuc, the URDF's third joint is the driver's ``J3 + J23_factor * J2`` with
``J23_factor = 1``, ``fanuc_driver`` ``linkage_transform``).

Universal Robots: the vendor's published DH parameters ("DH parameters for calculations of
kinematics and dynamics", universal-robots.com), which `ur_description`'s
`config/<type>/default_kinematics.yaml` encodes in another layout (checked in the tests
against `shared/data/real/ur-description-kinematics/`). Joint limits +-2 pi (UR software
limits; the elbow is mechanically +-pi on most arms, taken as such here).
"""

from __future__ import annotations

import difflib
import functools
import math
import re
from collections.abc import Callable

import numpy as np

from ._axes import AxisMap, with_axis_map
from ._model import Robot, dh_robot

PI = math.pi
H = PI / 2
UR_ALPHA = [H, 0.0, 0.0, H, -H, 0.0]

# (d1, a2, a3, d4, d5, d6) of the vendor's table
_UR = {
    "ur3": (0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819),
    "ur5": (0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823),
    "ur10": (0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922),
    "ur3e": (0.15185, -0.24355, -0.2132, 0.13105, 0.08535, 0.0921),
    "ur5e": (0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996),
    "ur10e": (0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655),
    "ur16e": (0.1807, -0.4784, -0.36, 0.17415, 0.11985, 0.11655),
    "ur20": (0.2363, -0.862, -0.7287, 0.201, 0.1593, 0.1543),
    "ur30": (0.2363, -0.637, -0.5037, 0.201, 0.1593, 0.1543),
}
_UR_SOURCE = "Universal Robots, published DH parameters (ur_description default_kinematics)"


def _ur(name):
    d1, a2, a3, d4, d5, d6 = _UR[name]
    d = [d1, 0, 0, d4, d5, d6]
    a = [0, a2, a3, 0, 0, 0]
    rows = [dict(theta=0.0, d=d[i], a=a[i], alpha=UR_ALPHA[i]) for i in range(6)]
    lim = [[-2 * PI, 2 * PI]] * 2 + [[-PI, PI]] + [[-2 * PI, 2 * PI]] * 3
    return dh_robot(rows, name=name, limits=lim, meta={"source": _UR_SOURCE})


# The seed's simulation (shared/seed): reference and "actual" DH (d, a, alpha; theta = 0)
SEED_REF = [(0.08946, 0.0, H), (0.0, -0.425, 0.0), (0.0, -0.3922, 0.0),
            (0.1091, 0.0, H), (0.09465, 0.0, -H), (0.0823, 0.0, 0.0)]
SEED_ACT = [(0.09, 0.0, 1.727876), (0.0, -0.43, 0.0), (0.0, -0.40, 0.0),
            (0.10, 0.0, 1.413717), (0.10, 0.0, -1.413717), (0.10, 0.0, 0.0)]
_SEED_SOURCE = "kinecal seed specification, 'Simulation' (UR5-like reference and actual DH)"


def _seed(table, name):
    rows = [dict(theta=0.0, d=d, a=a, alpha=al) for d, a, al in table]
    return dh_robot(rows, name=name, limits=[[-PI, PI]] * 6, meta={"source": _SEED_SOURCE})


def _table(name, a, d, alpha, theta, limits_deg, source):
    """A standard-DH built-in from its columns (m, rad) and joint limits (deg)."""
    rows = [dict(theta=theta[i], d=d[i], a=a[i], alpha=alpha[i]) for i in range(len(a))]
    return dh_robot(rows, name=name, limits=np.radians(limits_deg), meta={"source": source})


def _puma560():
    return _table("puma560", a=[0, 0.4318, 0.0203, 0, 0, 0], d=[0, 0, 0.15005, 0.4318, 0, 0],
                  alpha=[H, 0, -H, H, -H, 0], theta=[0] * 6,
                  limits_deg=[[-160, 160], [-110, 110], [-135, 135], [-266, 266], [-100, 100], [-266, 266]],
                  source="Corke, Robotics Toolbox Puma560 (standard DH); Armstrong et al. 1986")


def _kuka_kr6():
    # KUKA KR 6 R900 sixx (KR AGILUS): d1 0.400, a1 0.025, a2 0.455, a3 0.035, d4 0.420, d6 0.080.
    # Joint limits: the data sheet's axis ranges (A1 +-170, A2 -190..45, A3 -120..156, A4 +-185,
    # A5 +-120, A6 +-350 deg) through the controller map below.
    amap = AxisMap(("A1", "A2", "A3", "A4", "A5", "A6"), np.array([-1, 1, 1, -1, 1, -1]), np.array([0, H, -H, 0, 0, 0]),
                   np.eye(6),
                   "ROS-Industrial kuka_experimental, kuka_kr6_support/urdf/kr6r900sixx_macro.xacro "
                   "(joint_a1..a6 = the KRC's A1..A6)")
    axis_deg = np.array([[-170, 170], [-190, 45], [-120, 156], [-185, 185], [-120, 120], [-350, 350]])
    robot = _table("kuka-kr6-r900", a=[0.025, 0.455, 0.035, 0, 0, 0], d=[0.400, 0, 0, 0.420, 0, 0.080],
                   alpha=[-H, 0, -H, H, -H, 0], theta=[0, -H, 0, 0, 0, 0],
                   limits_deg=_model_limits_deg(amap, axis_deg),
                   source="KUKA KR 6 R900 sixx data sheet dimensions, standard DH")
    return with_axis_map(robot, amap)


def _model_limits_deg(amap, axis_deg):
    """Model joint limits (deg) of an uncoupled map from the controller's axis ranges (deg)."""
    ends = np.degrees(amap.model_from_controller(np.radians(np.asarray(axis_deg, dtype=float)).T)).T
    return np.sort(ends, axis=1)


def _kuka_iiwa14():
    # KUKA LBR iiwa 14 R820: d1 0.36, d3 0.42, d5 0.40, d7 0.126 (flange), alternating +-pi/2
    return _table("kuka-iiwa14", a=[0] * 7, d=[0.36, 0, 0.42, 0, 0.40, 0, 0.126],
                  alpha=[-H, H, H, -H, -H, H, 0], theta=[0] * 7,
                  limits_deg=[[-170, 170], [-120, 120], [-170, 170], [-120, 120], [-170, 170], [-120, 120],
                              [-175, 175]],
                  source="KUKA LBR iiwa 14 R820 specification, standard DH")


def _abb_irb140():
    amap = AxisMap(tuple(f"J{i}" for i in range(1, 7)), np.ones(6), np.zeros(6), np.eye(6),
                   "ABB axes 1-6 as joint_1..joint_6 of a ROS-Industrial-layout abb_irb140_support "
                   "irb140_macro.xacro (github.com/Yifei1988/abb_ros-i_integration; axes z, y, y, x, y, x): "
                   "the DH joints are the controller's")
    robot = _table("abb-irb140", a=[0.070, 0.360, 0, 0, 0, 0], d=[0.352, 0, 0, 0.380, 0, 0.065],
                   alpha=[-H, 0, -H, H, -H, 0], theta=[0, -H, 0, 0, 0, PI],
                   limits_deg=[[-180, 180], [-90, 110], [-230, 50], [-200, 200], [-115, 115], [-400, 400]],
                   source="ABB IRB 140 product specification; Corke, Robotics Toolbox IRB140")
    return with_axis_map(robot, amap)


def _fanuc_m10ia():
    # FANUC M-10iA: the ROS-Industrial fanuc_m10ia_support OPW parameters (a1 0.15, a2 -0.20,
    # c1 0.45, c2 0.60, c3 0.64, c4 0.10) as standard DH. The controller's J3 is read against
    # the horizon: the URDF's third joint is J3 + J2 (fanuc_driver linkage_transform, J23_factor 1
    # for the M-10iA), and the DH joints turn as the URDF's with signs (1, 1, -1, -1, -1, -1).
    sign = np.array([1, 1, -1, -1, -1, -1])
    K = np.eye(6)
    K[2, 1] = 1.0  # urdf q3 = J3 + J2
    amap = AxisMap(tuple(f"J{i}" for i in range(1, 7)), sign, np.zeros(6), np.diag(sign) @ K @ np.diag(sign),
                   "ROS-Industrial fanuc: fanuc_m10ia_support urdf/m10ia_macro.xacro and "
                   "config/opw_parameters_m10ia.yaml, J23_factor 1 (robot_interface_streaming_m10ia.launch, "
                   "fanuc_driver linkage_transform)")
    # limits of the URDF's joints (rad), with the DH signs
    urdf = np.array([[-3.14, 3.14], [-1.57, 2.79], [-3.14, 4.61], [-3.31, 3.31], [-3.31, 3.31], [-6.28, 6.28]])
    lim = np.sort(urdf * sign[:, None], axis=1)
    robot = _table("fanuc-m10ia", a=[0.15, 0.60, 0.20, 0, 0, 0], d=[0.45, 0, 0, 0.64, 0, 0.10],
                   alpha=[-H, 0, -H, H, -H, 0], theta=[0, -H, 0, 0, 0, 0], limits_deg=np.degrees(lim),
                   source="FANUC M-10iA, ROS-Industrial fanuc_m10ia_support (OPW parameters, URDF), standard DH")
    return with_axis_map(robot, amap)


# name -> a function that builds the robot
BUILTIN: dict[str, Callable[[], Robot]] = {
    "ur5-seed": lambda: _seed(SEED_REF, "ur5-seed"),
    "ur5-seed-actual": lambda: _seed(SEED_ACT, "ur5-seed-actual"),
    **{k: functools.partial(_ur, k) for k in _UR},
    "puma560": _puma560,
    "kuka-kr6-r900": _kuka_kr6,
    "kuka-iiwa14": _kuka_iiwa14,
    "abb-irb140": _abb_irb140,
    "fanuc-m10ia": _fanuc_m10ia,
}


def _folded(name: str) -> str:
    """A name without regard to case: ``UR5e``, ``ur5E`` and ``ur5e`` fold to one."""
    return name.casefold()


def _bare(name: str) -> str:
    """A name without case or punctuation: ``KUKA_KR6 R900`` and ``kuka-kr6-r900`` agree."""
    return re.sub(r"[^0-9a-z]", "", name.casefold())


def builtin_name(name: str):
    """The built-in robot that ``name`` names without regard to case, or None."""
    if name in BUILTIN:
        return name
    hits = [k for k in BUILTIN if _folded(k) == _folded(name)]
    return hits[0] if len(hits) == 1 else None


def unknown_builtin_hint(name: str) -> str:
    """What to say of a name that is no built-in robot (text to follow "not a built-in robot").

    A spelling of a built-in that differs only in punctuation is the same robot, offered as
    "did you mean"; names merely close to it are *other* models and are listed as such,
    never offered as if they were the one meant (``ur12e`` is not ``ur10e``).
    """
    same = [k for k in BUILTIN if _bare(k) == _bare(name)]
    if same:
        return f" (did you mean {same[0]!r}?)"
    close = difflib.get_close_matches(_folded(name), [_folded(k) for k in BUILTIN], n=3, cutoff=0.6)
    if not close:
        return ""
    names = ", ".join(k for c in close for k in BUILTIN if _folded(k) == c)
    return f"; other models with close names, not the same robot: {names}"


def builtin_robot(name):
    """A built-in robot by name, without regard to case (``kinecal robots`` lists them)."""
    key = builtin_name(name)
    if key is None:
        raise KeyError(name)
    return BUILTIN[key]()
