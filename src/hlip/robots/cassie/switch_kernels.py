"""Compiled lift-off bookkeeping of the Cassie controller (:meth:`CassieController._start_ssp`).

At a lift-off (DSP -> SSP) the controller measures both legs (hip-pitch joint to foot centre),
the swing foot's height over the stance foot and the toes' step vector, zeroes the step rate and,
with ``step_rate_model="previous"``, closes the ended SSP's late-drift window (the median of the
last ``late_drift_history`` windows' rates; docs/cassie.md, *Speed*). In Python that is ~100 us in
the loop (once per step, on a cold cache: the first numpy ``d @ d`` of the step alone ~50 us) for
~40 floating-point operations. :func:`liftoff` does the same operations in the same order on floats
(tests/test_switch_kernels.py: the Python methods ``_leg_length_m`` / ``_late_drift_close`` stay
the reference): the legs' squared length by numpy's own BLAS ``ddot`` called by address
(:func:`hlip.planner.compensation_kernel.numpy_blas`; its fused multiply-adds are the Python
path's ``d @ d``), the history and its medians by the touchdown kernel's rings
(:func:`hlip.planner.compensation_kernel.ring_push`, ``ring_median``).

Arrays: ``rows`` (int64) the toe, heel and hip rows of the points of the left then the right leg,
then the ddot address and the BLAS operands n = 3, inc = 1; ``hist`` (float64, (4 H,)) the
late-drift rates per stance, stance-major slots of (x, y), with ``hist_n`` (int64: both stances'
counts, then their oldest slots); ``out`` the swing
leg's and the stance leg's length [m] and the swing foot's height over the stance foot [m]; the
drift array is :mod:`hlip.robots.cassie.ssp_setup`'s (``DR_*``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.numba_ccall import call_d_p5
from hlip.planner.compensation_kernel import ring_median, ring_push
from hlip.robots.cassie import ssp_setup

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = ["N_ROWS", "ROW_DOT", "cached_on_disk", "liftoff"]

ROW_DOT, ROW_N, ROW_INC = 6, 7, 8  # rows[0:6]: (toe, heel, hip) left, right
N_ROWS = 9
_F, _LA, _ST, _RATE = ssp_setup.DR_FIRST, ssp_setup.DR_LAST, ssp_setup.DR_STANCE, ssp_setup.DR_RATE


def cached_on_disk() -> bool | None:
    """Whether numba's on-disk cache holds :func:`liftoff` for this source, numba and CPU."""
    return numba_cache.cached_on_disk((liftoff,))


@njit(cache=True)
def _leg(P: NDArray[np.float64], rows: NDArray[np.int64], side: int, d: NDArray[np.float64]) -> float:
    """``CassieController._leg_length_m``: ``d = 0.5 (toe + heel) - hip`` per coordinate, then
    ``sqrt(d @ d)`` with numpy's ``ddot``."""
    t, h, p = rows[3 * side], rows[3 * side + 1], rows[3 * side + 2]
    for k in range(3):
        d[k] = 0.5 * (P[t, k] + P[h, k]) - P[p, k]
    r = rows.ctypes.data
    a = d.ctypes.data
    return math.sqrt(call_d_p5(rows[ROW_DOT], r + 8 * ROW_N, a, r + 8 * ROW_INC, a, r + 8 * ROW_INC))


@njit(cache=True)
def liftoff(P: NDArray[np.float64], rows: NDArray[np.int64], stance: int, late: bool, min_span_s: float,
            drift: NDArray[np.float64], hist: NDArray[np.float64], hist_n: NDArray[np.int64],
            plan_rate: NDArray[np.float64], step0: NDArray[np.float64],
            out: NDArray[np.float64]) -> None:  # fmt: skip
    """``CassieController._start_ssp``'s floats after the command for the SSP of ``stance`` (0
    left, 1 right): the rate zeroed, the late drift closed (``late``: ``step_rate_model=
    "previous"``; ``_late_drift_close``), the legs' lengths and the swing foot's height into
    ``out``, the toes' step vector into ``step0``."""
    plan_rate[0] = 0.0
    plan_rate[1] = 0.0
    if late:
        if drift[_F] != 0.0 and drift[_LA] != 0.0:
            span = drift[_LA + 1] - drift[_F + 1]
            if span > min_span_s:
                st = int(drift[_ST])
                n_h = hist.shape[0] // 4
                r0 = (drift[_LA + 2] - drift[_F + 2]) / span
                r1 = (drift[_LA + 3] - drift[_F + 3]) / span
                ring_push(hist, hist_n, 0, 2, n_h, st, 0, 2, r0, r1, 0.0, 0.0)
                if hist_n[st] == n_h:
                    v, head = np.empty(n_h), hist_n[2 + st]
                    for k in range(2):
                        drift[_RATE + 2 * st + k] = ring_median(hist, 0, 2, n_h, st, n_h, head, k, v)
        drift[_F] = 0.0
        drift[_LA] = 0.0
    sw = 1 - stance
    d = np.empty(3)
    out[0] = _leg(P, rows, sw, d)
    out[1] = _leg(P, rows, stance, d)
    it, ih, jt, jh = rows[3 * stance], rows[3 * stance + 1], rows[3 * sw], rows[3 * sw + 1]
    out[2] = 0.5 * (P[jt, 2] + P[jh, 2]) - 0.5 * (P[it, 2] + P[ih, 2])
    step0[0] = P[jt, 0] - P[it, 0]
    step0[1] = P[jt, 1] - P[it, 1]
