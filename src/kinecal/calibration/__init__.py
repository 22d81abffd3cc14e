"""Identification: residuals, identifiability, the solver, evaluation, error models, simulation and trust."""

from .._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    '._identify': ('CalibrationResult', 'Identifiability', 'calibrate', 'identifiability', 'register_frames', 'residuals', 'row_errors'),
    '._evaluate': ('cross_validate', 'evaluate', 'split_holdout'),
    '._prediction': ('predicted_position_std', 'predicted_workspace_error'),
    '._errormodels': ('candidate_parameters', 'dh_from_chain', 'select_by_press'),
    '._simulate': ('random_robot', 'simulate_measurements'),
    '..model._kinematics': ('random_configurations',),
})
