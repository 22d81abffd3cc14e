"""Identification: residuals, identifiability, the solver, evaluation, error models, simulation and trust."""

from typing import TYPE_CHECKING

from .._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    '._identify': ('CalibrationResult', 'Identifiability', 'calibrate', 'identifiability', 'register_frames', 'residuals', 'row_errors'),
    '._evaluate': ('cross_validate', 'evaluate', 'split_holdout'),
    '._prediction': ('predicted_position_std', 'predicted_workspace_error'),
    '._errormodels': ('candidate_parameters', 'dh_from_chain', 'select_by_press'),
    '._simulate': ('random_configurations', 'random_robot', 'simulate_measurements'),
})

if TYPE_CHECKING:  # the same names for type checkers (tests/test_public_api.py checks they agree)
    from ._identify import (CalibrationResult, Identifiability, calibrate, identifiability,
                            register_frames, residuals, row_errors)
    from ._evaluate import cross_validate, evaluate, split_holdout
    from ._prediction import predicted_position_std, predicted_workspace_error
    from ._errormodels import candidate_parameters, dh_from_chain, select_by_press
    from ._simulate import random_configurations, random_robot, simulate_measurements
