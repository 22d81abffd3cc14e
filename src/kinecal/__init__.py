"""kinecal: kinematic calibration of serial robot arms.

    >>> import kinecal
    >>> robot = kinecal.load_robot("ur5-seed")
    >>> kinecal.forward_kinematics(robot, [0, 0, 0, 0, 0, 0]).shape
    (4, 4)
"""

from ._errors import ComputationError, InputError, KinecalError

__version__ = "0.1.0"

# The public names and the private modules they live in. They are imported on first use
# (PEP 562), so that ``import kinecal`` and ``kinecal --help`` do not load numpy, scipy and
# every module (docs/performance.md); ``from kinecal import X`` works as usual.
_EXPORTS = {
    "._data": ("Measurements", "read_measurements", "write_measurements"),
    "._evaluate": ("cross_validate", "evaluate", "predicted_position_std",
                   "predicted_workspace_error", "split_holdout"),
    "._identify": ("CalibrationResult", "Identifiability", "calibrate", "identifiability",
                   "register_frames", "residuals", "row_errors"),
    "._kinematics": ("forward_kinematics", "identification_jacobian", "joint_frames"),
    "._model": ("Convention", "Element", "JointType", "Motion", "Robot", "dh_robot", "dh_rows"),
    "._robotfile": ("dumps_robot", "load_robot", "save_robot"),
    "._report": ("write_report",),
    "._simulate": ("random_configurations", "random_robot", "simulate_measurements"),
    "._urdf": ("load_urdf", "write_urdf"),
    "._errormodels": ("candidate_parameters", "dh_from_chain"),
    "._validate": ("KinecalWarning",),
    "._compensate": ("compensate",),
    "._plan": ("plan_poses", "predict_accuracy"),
    "._ur": ("hayati_from_dh", "ur_robot"),
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}


def __getattr__(name):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'kinecal' has no attribute {name!r}")
    import importlib
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_WHERE))


def builtin_names():
    """Names of the built-in robots."""
    from ._robots import BUILTIN
    return sorted(BUILTIN)


__all__ = [
    "CalibrationResult", "ComputationError", "Convention", "Element", "Identifiability",
    "InputError", "JointType", "KinecalError", "KinecalWarning", "Measurements", "Motion", "Robot",
    "builtin_names",
    "calibrate", "cross_validate", "dh_robot", "dh_rows", "dumps_robot", "evaluate",
    "forward_kinematics", "identifiability", "identification_jacobian", "joint_frames",
    "load_robot", "predicted_position_std", "predicted_workspace_error", "random_configurations", "random_robot",
    "read_measurements", "register_frames", "residuals", "row_errors", "save_robot",
    "simulate_measurements", "write_report", "load_urdf", "write_urdf",
    "candidate_parameters", "dh_from_chain", "compensate", "plan_poses", "predict_accuracy",
    "hayati_from_dh", "ur_robot", "split_holdout", "write_measurements",
]
