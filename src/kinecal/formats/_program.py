"""Joint configurations as a program the controller runs: URScript, KUKA KRL, ABB RAPID.

One joint move per configuration, in order, each an exact stop followed by a settle wait
(the arm still while the instrument measures):

- ``urscript``: ``movej([q1, ..., q6], a=A, v=V)`` in radians, then ``sleep(S)``, inside
  ``def NAME(): ... end`` (a Universal Robots controller's joints are the model's);
- ``krl``: ``PTP {A1 .., A6 ..}`` in degrees of the KRC's axes (exact stop: no ``C_PTP``),
  then ``WAIT SEC S``, inside ``DEF NAME( ) ... END`` (KRL wants the file named NAME.src);
- ``rapid``: ``MoveAbsJ [[j1, ..., j6], [9E9, ...]], v100, fine, tool0;`` in degrees of the
  controller's axes (``fine``: a stop point), then ``WaitTime S;``, in ``MODULE NAME``'s
  ``PROC main()``.

Values are the controller's axes (:mod:`kinecal.model._axes`); :func:`program_joints` reads them
back from a program's text.
"""

from __future__ import annotations

import math
import re

import numpy as np

from .._errors import InputError

FORMATS = ("urscript", "krl", "rapid")
SUFFIX = {"urscript": ".script", "krl": ".src", "rapid": ".mod"}
UR_ACCELERATION = 1.0   # rad/s^2
UR_VELOCITY = 0.5       # rad/s
KRL_AXIS_PERCENT = 20   # $VEL_AXIS, $ACC_AXIS
RAPID_SPEED = "v100"
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,23}")


def check_program_name(name: str, fmt: str) -> str:
    """``name`` if the controller takes it as a program (module) name, else InputError."""
    if not _NAME.fullmatch(name):
        raise InputError(f"{fmt} program name {name!r} (the --out file's name without its suffix): "
                         "must be a letter then letters, digits or _ (24 at most), as the controller "
                         "needs the file named as the program")
    return name


def check_settle(settle: float) -> float:
    """``settle`` if it is a time to wait (zero or more seconds), else InputError."""
    if not (math.isfinite(settle) and settle >= 0):
        raise InputError(f"--settle {settle:g}: must be zero or more seconds")
    return settle


def _deg(v) -> str:
    return f"{math.degrees(v) + 0.0:.10f}"  # + 0.0: no -0.0


def program_text(c, fmt: str, *, name: str, settle: float, comment="") -> str:
    """The program of controller readings ``c`` (shape (M, 6), rad) in ``fmt``.

    Parameters
    ----------
    c : array-like, shape (M, 6), the controller's axis values in radians, one move per row
    fmt : one of :data:`FORMATS`
    name : the program's name (see :func:`check_program_name`)
    settle : seconds to wait after each move
    comment : one line said at the top (source, robot, joint space)
    """
    c = np.asarray(c, dtype=float)
    if c.ndim != 2 or c.shape[1] != 6:
        raise InputError(f"{fmt}: a program needs six axes, got configurations of shape {c.shape}")
    check_settle(settle)
    check_program_name(name, fmt)
    head = f"written by kinecal: {len(c)} joint moves, each stopped and held {settle:g} s" + (
        f"; {comment}" if comment else "")
    if fmt == "urscript":
        lines = [f"def {name}():", f"  # {head}"]
        for row in c:
            lines.append(f"  movej([{', '.join(repr(float(v)) for v in row)}], a={UR_ACCELERATION}, v={UR_VELOCITY})")
            lines.append(f"  sleep({settle:g})")
        return "\n".join(lines + ["end", ""])
    if fmt == "krl":
        lines = [f"DEF {name}( )", f"  ; {head}", "  BAS(#INITMOV, 0)"]
        lines += [f"  $VEL_AXIS[{i}]={KRL_AXIS_PERCENT}" for i in range(1, 7)]
        lines += [f"  $ACC_AXIS[{i}]={KRL_AXIS_PERCENT}" for i in range(1, 7)]
        for row in c:
            lines.append("  PTP {" + ", ".join(f"A{i} {_deg(v)}" for i, v in enumerate(row, start=1)) + "}")
            lines.append(f"  WAIT SEC {settle:g}")
        return "\n".join(lines + ["END", ""])
    if fmt == "rapid":
        lines = [f"MODULE {name}", f"  ! {head}", "  PROC main()"]
        for row in c:
            lines.append(f"    MoveAbsJ [[{', '.join(_deg(v) for v in row)}], [9E9, 9E9, 9E9, 9E9, 9E9, 9E9]], "
                         f"{RAPID_SPEED}, fine, tool0;")
            lines.append(f"    WaitTime {settle:g};")
        return "\n".join(lines + ["  ENDPROC", "ENDMODULE", ""])
    raise InputError(f"unknown program format {fmt!r} ({', '.join(FORMATS)})")


_NUM = r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?"
_MOVES = {
    "urscript": (re.compile(r"movej\(\[([^\]]*)\]"), 1.0),
    "krl": (re.compile(r"PTP \{([^}]*)\}"), math.pi / 180),
    "rapid": (re.compile(r"MoveAbsJ \[\[([^\]]*)\]"), math.pi / 180),
}


def program_joints(text: str, fmt: str) -> np.ndarray:
    """The controller readings (rad, shape (M, 6)) of a program's moves, in order."""
    pattern, scale = _MOVES[fmt]
    rows = []
    for m in pattern.finditer(text):
        body = re.sub(r"A\d\s+", "", m.group(1)) if fmt == "krl" else m.group(1)
        rows.append([float(v) * scale for v in re.findall(_NUM, body)])
    return np.array(rows, dtype=float).reshape(len(rows), 6)
