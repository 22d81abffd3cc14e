"""Files in and out: measurement tables, robot YAML, URDF, UR files, joint programs, safe writes and input validation."""

from .._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    '._data': ('Measurements', 'read_measurements', 'write_measurements'),
    '._robotfile': ('dumps_robot', 'load_robot', 'save_robot'),
    '._urdf': ('load_urdf', 'write_urdf'),
    '._messages': ('KinecalWarning',),
    '._ur': ('hayati_from_dh', 'ur_robot'),
    '._export': ('export_text',),
    '._points': ('Points', 'read_points'),
    '._joints': ('read_joints', 'write_joints'),
})
