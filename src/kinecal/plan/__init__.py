"""Planning: pose constraints, design algebra, accuracy prediction, joint files."""

from .._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    '._plan': ('Accuracy', 'Constraints', 'PlanResult', 'plan_poses', 'predict_accuracy', 'read_joints', 'write_joints', 'feasible_configurations'),
})
