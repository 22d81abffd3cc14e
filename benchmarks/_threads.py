"""Forward kinematics on more than one thread, for the benchmarks only.

The library's kernel (``kinecal.model._kernels.fk_kernel``) runs on the calling thread. To
measure what the machine's second core would add, this module compiles a driver that hands
the same block kernel (``_fk_block``, ``_put_block``: the same operations, the same bits) to
numba's threads, one block of ``_LANES`` configurations per task (``prange``). The tail of
fewer than ``_LANES`` configurations runs in ``_fk_one`` on the calling thread, as in the
library.
"""

from __future__ import annotations

import numpy as np

from kinecal.model import _kernels

LANES = _kernels._LANES  # configurations per block of the library's kernel

try:  # optional: fk_threads says so where it is missing
    import numba
except ImportError:
    numba = None

_DRIVER = {}


def fk_threads(robot, q, threads):
    """Poses ``(M, 4, 4)`` of ``q (M, n)`` on ``threads`` numba threads (``q`` finite)."""
    _compiled_driver()
    numba.set_num_threads(threads)
    comp = robot._compiled
    q = np.ascontiguousarray(q, dtype=float)
    out = np.empty((q.shape[0], 4, 4))
    _DRIVER["fk"](comp.layout(_kernels.kernels())[0], comp.joint_rot, comp.joint_offset, q, out)
    return out


def max_threads():
    """The threads numba can run here (its default: the CPUs)."""
    _compiled_driver()
    return numba.config.NUMBA_NUM_THREADS


def _compiled_driver():
    if "fk" not in _DRIVER:
        if numba is None or _kernels.kernels() is None:
            raise RuntimeError("numba is not installed: pip install -e '.[fast]'")
        block, put, one, L = _kernels._fk_block, _kernels._put_block, _kernels._fk_one, _kernels._LANES

        @numba.njit(parallel=True, nogil=True, error_model="numpy")
        def fk(consts, jrot, joff, q, out):
            M = q.shape[0]
            blocks = M // L
            for i in numba.prange(blocks):
                W = np.empty(15 * L)
                block(consts, jrot, joff, q, i * L, W)
                put(W, out, i * L)
            for m in range(blocks * L, M):
                one(consts, jrot, joff, q, m, out)
        _DRIVER["fk"] = fk
