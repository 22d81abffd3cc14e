import numpy as np

import kinecal


def test_load_and_fk_shapes():
    robot = kinecal.load_robot("ur5-seed")
    assert kinecal.forward_kinematics(robot, np.zeros(6)).shape == (4, 4)
    assert kinecal.forward_kinematics(robot, np.zeros((3, 6))).shape == (3, 4, 4)


def test_every_public_name_resolves():
    for name in kinecal.__all__:
        assert getattr(kinecal, name) is not None, name
    assert set(kinecal.__all__) <= set(dir(kinecal))
