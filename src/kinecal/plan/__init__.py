"""Planning: pose constraints, design algebra, accuracy prediction (and the joint files of formats)."""

from .._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    '._constraints': ('Constraints',),
    '._predict': ('Accuracy', 'Noise', 'predict_accuracy'),
    '._plan': ('PlanResult', 'Search', 'plan_poses'),
    '..formats._joints': ('read_joints', 'write_joints'),  # joint files are a format; kept here too
})
