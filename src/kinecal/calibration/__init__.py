"""Identification: residuals, identifiability, the solver, evaluation, error models, simulation and trust."""

from .._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    '._identify': ('CalibrationResult', 'calibrate', 'register_frames'),
    '._identifiability': ('Identifiability', 'identifiability', 'residuals', 'row_errors'),
    '._blocks': ('BLOCK_KINDS', 'Block', 'OrientationBlock', 'PointBlock', 'block_residuals', 'blocks_for',
                 'parameter_names'),
    '._markers': ('MarkerBlock',),
    '._evaluate': ('cross_validate', 'evaluate', 'split_holdout'),
    '._prediction': ('predicted_position_std', 'predicted_workspace_error'),
    '._errormodels': ('candidate_parameters', 'dh_from_chain', 'select_by_press'),
    '._simulate': ('random_configurations', 'random_robot', 'simulate_measurements'),
})
