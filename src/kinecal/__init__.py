"""kinecal: kinematic calibration of serial robot arms.

    >>> import kinecal
    >>> robot = kinecal.load_robot("ur5-seed")
    >>> kinecal.forward_kinematics(robot, [0, 0, 0, 0, 0, 0]).shape
    (4, 4)
"""

from ._data import Measurements, read_measurements, write_measurements
from ._errors import ComputationError, InputError, KinecalError
from ._evaluate import (cross_validate, evaluate, predicted_position_std, predicted_workspace_error,
                        split_holdout)
from ._identify import (CalibrationResult, Identifiability, calibrate, identifiability,
                        register_frames, residuals, row_errors)
from ._kinematics import forward_kinematics, identification_jacobian, joint_frames
from ._model import Convention, Element, JointType, Motion, Robot, dh_robot, dh_rows
from ._robotfile import dumps_robot, load_robot, save_robot
from ._robots import BUILTIN as _BUILTIN
from ._report import write_report
from ._urdf import load_urdf, write_urdf
from ._errormodels import candidate_parameters, dh_from_chain
from ._simulate import random_configurations, random_robot, simulate_measurements

__version__ = "0.1.0"


def builtin_names():
    """Names of the built-in robots."""
    return sorted(_BUILTIN)


__all__ = [
    "CalibrationResult", "ComputationError", "Convention", "Element", "Identifiability",
    "InputError", "JointType", "KinecalError", "Measurements", "Motion", "Robot", "builtin_names",
    "calibrate", "cross_validate", "dh_robot", "dh_rows", "dumps_robot", "evaluate",
    "forward_kinematics", "identifiability", "identification_jacobian", "joint_frames",
    "load_robot", "predicted_position_std", "predicted_workspace_error", "random_configurations", "random_robot",
    "read_measurements", "register_frames", "residuals", "row_errors", "save_robot",
    "simulate_measurements", "write_report", "load_urdf", "write_urdf",
    "candidate_parameters", "dh_from_chain", "split_holdout", "write_measurements",
]
