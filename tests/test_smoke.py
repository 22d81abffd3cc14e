import numpy as np

import kinecal


def test_load_and_fk_shapes():
    robot = kinecal.load_robot("ur5-seed")
    assert kinecal.forward_kinematics(robot, np.zeros(6)).shape == (4, 4)
    assert kinecal.forward_kinematics(robot, np.zeros((3, 6))).shape == (3, 4, 4)
