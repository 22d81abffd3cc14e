"""Error models by name: which parameters are candidates for identification.

- ``full``: every parameter (base, tool, every joint parameter); the identifiability
  analysis then holds the ones the data cannot tell apart.
- ``joint-offsets``: base, tool and one offset per joint (the joint-driven parameter).
- ``registration``: base and tool only (the nominal chain is trusted).
"""

from __future__ import annotations

from ._errors import InputError

ERROR_MODELS = ("full", "joint-offsets", "registration")


def candidate_parameters(robot, model="full"):
    """Candidate parameter names of ``robot`` under the error model ``model``."""
    names = list(robot.param_names)
    frames = [n for n in names if n.startswith(("base.", "tool."))]
    if model == "full":
        return names
    if model == "joint-offsets":
        offsets = [e.name for e in robot.elements if e.joint >= 0]
        return [n for n in names if n in frames or n in offsets]
    if model == "registration":
        return frames
    raise InputError(f"unknown error model {model!r} ({', '.join(ERROR_MODELS)})")
