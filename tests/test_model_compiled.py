"""A robot's compiled chain: a cached value built on first use, never a field set behind the
frozen dataclass's back (issue 15)."""

import dataclasses
import pickle

import numpy as np
import pytest

import kinecal
from kinecal.model import _kinematics


def fresh(name="ur5e"):
    """A robot made now, so that nothing has used it yet."""
    robot = kinecal.load_robot(name)
    return dataclasses.replace(robot)


def test_a_robot_compiles_its_chain_on_first_use_and_keeps_it():
    robot = fresh()
    assert "_compiled" not in vars(robot)
    assert "_compiled" not in {f.name for f in dataclasses.fields(robot)}
    kinecal.forward_kinematics(robot, np.zeros(6))
    comp = vars(robot)["_compiled"]
    kinecal.identification_jacobian(robot, np.zeros((2, 6)))
    assert robot._compiled is comp


def test_the_compiled_chain_cannot_be_assigned():
    robot = fresh()
    with pytest.raises(dataclasses.FrozenInstanceError):
        robot._compiled = None


def test_new_robots_compile_their_own_chain():
    robot = fresh()
    q = np.random.default_rng(3).uniform(-2, 2, (5, 6))
    T = kinecal.forward_kinematics(robot, q)
    x = robot.params + 1e-3
    moved = robot.with_params(x)
    assert "_compiled" not in vars(moved)
    Tm = kinecal.forward_kinematics(moved, q)
    assert not np.allclose(Tm, T)
    np.testing.assert_allclose(kinecal.forward_kinematics(_kinematics.rebind(robot, x), q), Tm,
                               rtol=0, atol=1e-12)
    renamed = dataclasses.replace(robot, name="other")
    np.testing.assert_allclose(kinecal.forward_kinematics(renamed, q), T, rtol=0, atol=1e-12)
    assert renamed._compiled is not robot._compiled


def test_a_robot_pickles_with_or_without_its_compiled_chain():
    q = np.full(6, 0.3)
    for used in (False, True):
        robot = fresh()
        if used:
            kinecal.forward_kinematics(robot, q)
        back = pickle.loads(pickle.dumps(robot))
        np.testing.assert_allclose(kinecal.forward_kinematics(back, q),
                                   kinecal.forward_kinematics(robot, q), rtol=0, atol=1e-12)
