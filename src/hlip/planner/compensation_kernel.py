"""Compiled (numba) touchdown path of the model-error compensation (:meth:`StepPlanner.record_touchdown`).

At a touchdown the planner records the residual ``w = X_{k+1} - A X_k - B u_k`` and the placement
error ``d`` per stance, the SSP duration and the realised horizon (the window's median), then
solves the period-2 fixed-point shift of each plane (``dX_R = A dX_L + w_R``, ``dX_L = A dX_R +
w_L``, Xiong & Ames 2021; docs/cassie.md, *Model-error compensation*) and rewrites the step law's
per-stance entries (:mod:`hlip.planner.step_law`). In Python that is ~100 us hot and 400-470 us in
the loop (once per step, so on a cold cache) of small-array and attribute work around ~200
floating-point operations. :func:`touchdown` does the same operations in the same order on one
float array (the windows as ring buffers with a count), so the result is the Python path's bit for
bit (tests/test_compensation_kernel.py); the Python path stays the reference.

**The same bits**: numpy's ``A @ x`` (2x2 @ 2), ``kv @ dX`` (a 2-vector dot) and
``np.linalg.solve`` (a 4x4 LAPACK ``dgesv``) go to numpy's own OpenBLAS, whose kernels fuse the
multiply-adds (a length-2 dot is ``fma(a1, b1, a0 b0)``; plain floats differ in ~25 % of cases).
The kernel calls the same three routines of the same library (numpy's bundled
``scipy_openblas64_``: ``dgemv`` with ``trans="T"`` on the row-major matrix, ``ddot``, ``dgesv`` on
the matrix copied in column order: numpy's own calls) by address (:mod:`hlip.numba_ccall`), so the
sums are the library's, not re-derived. Where that library is not found (another numpy build) the
planner runs the Python path (:func:`numpy_blas`).

The horizon maps (``step_to_step_matrices`` at a realised horizon, :meth:`StepPlanner._map`) are
computed in Python and kept in a table of ``N_MAPS`` slots; a touchdown whose horizon is not in it
returns a miss (before changing anything, or after the residual's bookkeeping: then only the
corrections are redone), the planner adds the map and calls again.

Layouts (``TI_*``: the int64 array, ``TD_*``: the float64 array; per stance s 0 left, 1 right,
per plane p 0 sagittal, 1 coronal): see the constants below.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import math
import os
from collections import deque
from types import MappingProxyType
from typing import Any, cast

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.numba_ccall import c_address, call_d_p5, call_p8, call_p11, call_p13
from hlip.numba_entry import entry_point
from hlip.orbits import Stance

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = [
    "N_MAPS",
    "CompiledCompensation",
    "cached_on_disk",
    "median_of",
    "numpy_blas",
    "numpy_blas_routine",
    "ring_median",
    "ring_push",
    "touchdown",
]

N_MAPS = 16  # slots of the horizon-map table (slot 0: the nominal map)
# ti: flags, window lengths, ring counts / heads, the last touchdown's stance, BLAS entry points
TI_MODE, TI_MEAN, TI_LAWIN, TI_MAPNOM, TI_REAL0, TI_REAL1, TI_FOOT, TI_FPIV, TI_EARLY = range(9)
TI_N, TI_NT = 9, 10
TI_NW, TI_HW, TI_ND, TI_HD, TI_NTC, TI_HT = 11, 13, 15, 17, 19, 21  # (two each: per stance)
TI_LAST, TI_NMAPS, TI_DOT, TI_GEMV, TI_GESV = 23, 24, 25, 26, 27
TI_TWO, TI_ONE, TI_FOUR, TI_NRHS, TI_INFO, TI_TRANS, TI_PIV = 28, 29, 30, 31, 32, 33, 34  # (ipiv: 4)
TI_OW, TI_OD, TI_OT = 38, 39, 40  # the rings' offsets in td
TI_NOTRANS, TI_GEMM = 41, 42
N_TI = 43
# td: constants (set at construction / set_velocity), state, BLAS operands, scratch, rings
TD_TSSP, TD_LAM, TD_OFFD, TD_CSO, TD_KV, TD_PRE, TD_STEP, TD_PB = 0, 1, 2, 4, 6, 10, 18, 22
TD_X0, TD_U0, TD_TEND, TD_CORR, TD_SHIFT, TD_ONSET, TD_MISS = 26, 30, 32, 34, 38, 42, 44
TD_ALPHA, TD_BETA, TD_G, TD_FA, TD_Z, TD_WL, TD_WR = 45, 46, 47, 51, 67, 71, 75
TD_TDSP, TD_PHI, TD_DSP, TD_SORT = 79, 80, 84, 88


@functools.cache
def numpy_blas() -> str | None:
    """The path of numpy's bundled OpenBLAS (``numpy.libs/libscipy_openblas64_*.so``, the library
    its ``matmul``, ``dot`` and ``linalg.solve`` call) when it exports the three routines the kernel
    calls; None otherwise (another numpy build: the planner then runs the Python path). Found once
    per process (a glob and a dlopen, ~0.1 ms: every planner and controller asks)."""
    libs = os.path.join(os.path.dirname(np.__file__), os.pardir, "numpy.libs")
    for path in sorted(glob.glob(os.path.join(libs, "libscipy_openblas64_*.so"))):
        try:
            lib = ctypes.CDLL(path)
            if all(hasattr(lib, f"scipy_{f}_64_") for f in ("ddot", "dgemv", "dgemm", "dgesv")):
                return os.path.realpath(path)
        except OSError:
            continue
    return None


@functools.cache
def numpy_blas_routine(name: str) -> int:
    """The address of the routine ``name`` (``"ddot"``, ``"dgemv"``, ...: ``scipy_{name}_64_``) in
    numpy's own OpenBLAS (:func:`numpy_blas`), the one numpy's ``@`` / ``linalg`` call; 0 where that
    library is not found. Once per process and name."""
    lib = numpy_blas()
    return c_address(lib, f"scipy_{name}_64_") if lib is not None else 0


def cached_on_disk() -> bool | None:
    """Whether numba's on-disk cache holds :func:`touchdown` for this source, numba and CPU."""
    return numba_cache.cached_on_disk((touchdown,))


@njit(cache=True)
def _horizon(td: NDArray[np.float64], ti: NDArray[np.int64], s: int, p: int) -> float:
    """:meth:`StepPlanner.expected_ssp_s` of stance ``s``, plane ``p``."""
    return td[TD_TEND + s] if ti[TI_REAL0 + p] != 0 else td[TD_TSSP]


@njit(cache=True)
def _slot(td: NDArray[np.float64], ti: NDArray[np.int64], mp: NDArray[np.float64], s: int, p: int) -> int:
    """The map table's slot of :meth:`StepPlanner._map` (stance ``s``, plane ``p``): 0 the nominal
    map; -1 when the horizon's map is not in the table (its horizon into ``td[TD_MISS]``)."""
    t = _horizon(td, ti, s, p)
    if ti[TI_MAPNOM] != 0 or t == td[TD_TSSP]:
        return 0
    for k in range(1, ti[TI_NMAPS]):
        if mp[k, 0] == t:
            return k
    td[TD_MISS] = t
    return -1


@njit(cache=True)
def _gemv(td: NDArray[np.float64], ti: NDArray[np.int64], mp: NDArray[np.float64], k: int, x: int) -> None:
    """``A @ td[x:x+2]`` (A the map of slot ``k``) into ``td[TD_G:TD_G+2]``: numpy's call for a
    row-major 2x2 (``dgemv``, trans "T", of its column-major view)."""
    i, d = ti.ctypes.data, td.ctypes.data
    a = mp.ctypes.data + 8 * (k * 7 + 1)
    call_p11(
        ti[TI_GEMV], i + 8 * TI_TRANS, i + 8 * TI_TWO, i + 8 * TI_TWO, d + 8 * TD_ALPHA, a,
        i + 8 * TI_TWO, d + 8 * x, i + 8 * TI_ONE, d + 8 * TD_BETA, d + 8 * TD_G, i + 8 * TI_ONE,
    )  # fmt: skip


@njit(cache=True)
def _add_map(
    td: NDArray[np.float64], ti: NDArray[np.int64], mp: NDArray[np.float64], ch: float, sh: float
) -> None:
    """The map of the horizon ``td[TD_MISS]`` into the table (its horizon slots cleared when it is
    full): ``step_to_step_matrices`` at that T_SSP (seed Eqs. 3-4), ``A = Phi @ [[1, T_DSP], [0,
    1]]`` by numpy's call (``dgemm`` of the row-major operands, swapped), ``B = -Phi[:, 0]``, with
    ``ch``, ``sh`` numpy's cosh and sinh of lambda T (``ssp_transition_matrix``'s)."""
    k = ti[TI_NMAPS]
    if k >= N_MAPS:
        k = 1
    lam = td[TD_LAM]
    td[TD_PHI], td[TD_PHI + 1], td[TD_PHI + 2], td[TD_PHI + 3] = ch, sh / lam, lam * sh, ch
    i, d = ti.ctypes.data, td.ctypes.data
    call_p13(
        ti[TI_GEMM], i + 8 * TI_NOTRANS, i + 8 * TI_NOTRANS, i + 8 * TI_TWO, i + 8 * TI_TWO, i + 8 * TI_TWO,
        d + 8 * TD_ALPHA, d + 8 * TD_DSP, i + 8 * TI_TWO, d + 8 * TD_PHI, i + 8 * TI_TWO, d + 8 * TD_BETA,
        mp.ctypes.data + 8 * (k * 7 + 1), i + 8 * TI_TWO,
    )  # fmt: skip
    mp[k, 0] = td[TD_MISS]
    mp[k, 5] = -td[TD_PHI]
    mp[k, 6] = -td[TD_PHI + 2]
    ti[TI_NMAPS] = k + 1


@njit(cache=True)
def _dot(td: NDArray[np.float64], ti: NDArray[np.int64], a: int, b: int) -> float:
    """``td[a:a+2] @ td[b:b+2]`` by numpy's ``ddot``."""
    i, d = ti.ctypes.data, td.ctypes.data
    return call_d_p5(ti[TI_DOT], i + 8 * TI_TWO, d + 8 * a, i + 8 * TI_ONE, d + 8 * b, i + 8 * TI_ONE)


@njit(cache=True)
def median_of(v: NDArray[np.float64], n: int) -> float:
    """:func:`hlip.planner.step_planner.median_floats` of ``v[:n]`` (sorted in place, stably)."""
    for i in range(n):
        if math.isnan(v[i]):
            return math.nan
    for i in range(1, n):
        key = v[i]
        j = i
        while j > 0 and v[j - 1] > key:
            v[j] = v[j - 1]
            j -= 1
        v[j] = key
    if n % 2:
        return v[n // 2]
    return (v[n // 2 - 1] + v[n // 2]) / 2.0


@njit(cache=True)
def _average(td: NDArray[np.float64], ti: NDArray[np.int64], base: int, width: int, s: int, cnt: int,
             head: int, out: int, k: int) -> None:  # fmt: skip
    """Entry ``k`` of the window average (``_average``: median / mean over the ring of stance ``s``
    at ``base``, entries of ``width``) into ``td[out + k]``."""
    n = ti[TI_N]
    if ti[TI_MEAN] != 0:
        acc = td[base + (s * n + head) * width + k]
        for i in range(1, cnt):
            acc += td[base + (s * n + (head + i) % n) * width + k]
        td[out + k] = acc / cnt
        return
    td[out + k] = ring_median(td, base, width, n, s, cnt, head, k, td[TD_SORT:])


@njit(cache=True)
def ring_median(buf: NDArray[np.float64], base: int, width: int, n: int, s: int, cnt: int, head: int, k: int,
                scratch: NDArray[np.float64]) -> float:  # fmt: skip
    """:func:`median_of` entry ``k`` of the ``cnt`` entries (of ``width`` floats) of stance ``s``'s
    ring at ``base`` in ``buf`` (``n`` slots per stance, the oldest at ``head``), oldest first,
    gathered into ``scratch``."""
    for i in range(cnt):
        scratch[i] = buf[base + (s * n + (head + i) % n) * width + k]
    return median_of(scratch, cnt)


@njit(cache=True)
def ring_push(td: NDArray[np.float64], ti: NDArray[np.int64], base: int, width: int, n: int, s: int,
              i_cnt: int, i_head: int, a: float, b: float, c: float, d: float) -> None:  # fmt: skip
    """Append (a, b[, c, d]) to stance ``s``'s ring at ``base`` of ``td`` (a deque of ``maxlen`` n:
    its count at ``ti[i_cnt + s]``, its oldest slot at ``ti[i_head + s]``)."""
    cnt, head = ti[i_cnt + s], ti[i_head + s]
    if cnt < n:
        j = (head + cnt) % n
        ti[i_cnt + s] = cnt + 1
    else:
        j = head
        ti[i_head + s] = (head + 1) % n
    o = base + (s * n + j) * width
    td[o] = a
    if width > 1:
        td[o + 1] = b
    if width > 2:
        td[o + 2] = c
        td[o + 3] = d


@njit(cache=True)
def _predict(td: NDArray[np.float64], ti: NDArray[np.int64], x: float, v: float, t: float, s: int,
             p: int) -> tuple[float, float]:  # fmt: skip
    """:meth:`StepPlanner._predict`: the LIP flow (seed Eq. 3) from ``t`` to the horizon."""
    tau = _horizon(td, ti, s, p) - t
    if tau < 0.0:  # (Python's max(tau, 0.0))
        tau = 0.0
    lam = td[TD_LAM]
    c, sh = math.cosh(lam * tau), math.sinh(lam * tau)
    return c * x + sh / lam * v, lam * sh * x + c * v


@njit(cache=True)
def _corrections(td: NDArray[np.float64], ti: NDArray[np.int64], mp: NDArray[np.float64],
                 law: NDArray[np.float64]) -> int:  # fmt: skip
    """:meth:`StepPlanner._corrections` and the law table's per-stance horizons and corrections
    (:meth:`StepPlanner._refresh_law_table`), the rate's onsets; -1 (nothing changed) when a map
    is missing, 1 when LAPACK finds the period-2 matrix singular."""
    mode = ti[TI_MODE]
    estimated = mode != 0 and ti[TI_NW] >= 2 and ti[TI_NW + 1] >= 2
    if estimated or ti[TI_FPIV] != 0:
        slots = np.empty(4, np.int64)
        for p in range(2):
            for s in range(2):
                k = _slot(td, ti, mp, s, p)
                if k < 0:
                    return -1
                slots[2 * p + s] = k
        ow, od = ti[TI_OW], ti[TI_OD]
        for s, out in ((0, TD_WL), (1, TD_WR)):
            for k in range(4):
                if estimated:
                    _average(td, ti, ow, 4, s, ti[TI_NW + s], ti[TI_HW + s], out, k)
                else:
                    td[out + k] = 0.0 if k < 2 else td[TD_PB + 2 * s + k - 2]
        c = np.empty(4)  # cl (x, y), cr (x, y)
        z = TD_Z
        for p in range(2):
            kl, kr = slots[2 * p], slots[2 * p + 1]
            # the period-2 matrix [[-A_R, I], [I, -A_L]] in column order (numpy's copy for LAPACK)
            fa = TD_FA
            for i in range(16):
                td[fa + i] = 0.0
            for r in range(2):
                for q in range(2):
                    td[fa + 4 * q + r] = -mp[kr, 1 + 2 * r + q]
                    td[fa + 4 * (q + 2) + r + 2] = -mp[kl, 1 + 2 * r + q]
                td[fa + 4 * (r + 2) + r] = 1.0
                td[fa + 4 * r + r + 2] = 1.0
            # the orbit's residual on the horizon maps (zero on the nominal one)
            rr0 = rr1 = rl0 = rl1 = 0.0
            if kr != 0:  # right: A_R X*_L + B_R u*_L - X*_R
                _gemv(td, ti, mp, kr, TD_PRE + 4 * p)
                rr0 = td[TD_G] + mp[kr, 5] * td[TD_STEP + 2 * p] - td[TD_PRE + 4 * p + 2]
                rr1 = td[TD_G + 1] + mp[kr, 6] * td[TD_STEP + 2 * p] - td[TD_PRE + 4 * p + 3]
            if kl != 0:
                _gemv(td, ti, mp, kl, TD_PRE + 4 * p + 2)
                rl0 = td[TD_G] + mp[kl, 5] * td[TD_STEP + 2 * p + 1] - td[TD_PRE + 4 * p]
                rl1 = td[TD_G + 1] + mp[kl, 6] * td[TD_STEP + 2 * p + 1] - td[TD_PRE + 4 * p + 1]
            td[z] = td[TD_WR + 2 * p] + rr0
            td[z + 1] = td[TD_WR + 2 * p + 1] + rr1
            td[z + 2] = td[TD_WL + 2 * p] + rl0
            td[z + 3] = td[TD_WL + 2 * p + 1] + rl1
            i, d = ti.ctypes.data, td.ctypes.data
            call_p8(
                ti[TI_GESV], i + 8 * TI_FOUR, i + 8 * TI_NRHS, d + 8 * fa, i + 8 * TI_FOUR, i + 8 * TI_PIV,
                d + 8 * z, i + 8 * TI_FOUR, i + 8 * TI_INFO,
            )  # fmt: skip
            if ti[TI_INFO] != 0:
                return 1
            c[p] = -_dot(td, ti, TD_KV + 2 * p, z)
            c[2 + p] = -_dot(td, ti, TD_KV + 2 * p, z + 2)
            if p == 1:
                for j in range(4):
                    td[TD_SHIFT + j] = td[z + j]
        if estimated and mode == 2:
            for s in range(2):
                if ti[TI_ND + s] > 0:
                    for k in range(2):
                        _average(td, ti, od, 2, s, ti[TI_ND + s], ti[TI_HD + s], TD_G, k)
                    c[2 * s] = c[2 * s] - td[TD_G]
                    c[2 * s + 1] = c[2 * s + 1] - td[TD_G + 1]
        for j in range(4):
            td[TD_CORR + j] = c[j]
    else:
        for j in range(4):
            td[TD_CORR + j] = 0.0
            td[TD_SHIFT + j] = 0.0
    for s in range(2):
        tx, ty = _horizon(td, ti, s, 0), _horizon(td, ti, s, 1)
        b = 14 + 9 * s
        law[b], law[b + 1] = tx, ty
        law[b + 4], law[b + 5] = td[TD_CORR + 2 * s], td[TD_CORR + 2 * s + 1]
        if ti[TI_EARLY] != 0:
            td[TD_ONSET + s] = ty if ty < tx else tx  # (Python's min(tx, ty))
        else:
            td[TD_ONSET + s] = -math.inf
    return 0


@njit(cache=True)
def touchdown(td: NDArray[np.float64], ti: NDArray[np.int64], mp: NDArray[np.float64],
              law: NDArray[np.float64], s: int, x: float, vx: float, y: float, vy: float, r0: float,
              r1: float, c0: float, c1: float, dur: float, has_dur: bool, full: bool, add: bool, ch: float,
              sh: float) -> int:  # fmt: skip
    """:meth:`StepPlanner.record_touchdown` of stance ``s`` (0 left, 1 right) with the state
    (x, vx, y, vy), the realised step (r0, r1), the commanded one (c0, c1) and the SSP's duration
    ``dur`` [s] (``has_dur`` False: None), then the corrections and the law table (``full`` False:
    only those, :meth:`StepPlanner._corrections`). Returns 0; 2 when a map is missing before
    anything changed (call again), 3 when it is missing after the residual's bookkeeping (call again
    with ``full`` False), 1 when the period-2 matrix is singular. ``td[TD_MISS]``: the horizon
    whose map is missing; the call again with ``add`` and numpy's cosh ``ch`` and sinh ``sh`` of
    lambda times it first adds that map (:func:`_add_map`)."""
    if add:
        _add_map(td, ti, mp, ch, sh)
    if full:
        o = 1 - s
        last = ti[TI_LAST] == o
        if last:
            for p in range(2):
                if _slot(td, ti, mp, s, p) < 0:
                    return 2
        cso = td[TD_CSO + s]
        if ti[TI_LAWIN] != 0 and has_dur:  # StepPlanner.law_input
            x, vx = _predict(td, ti, x, vx, dur, s, 0)
            if ti[TI_FOOT] != 0:
                y, vy = _predict(td, ti, y, vy, dur, s, 1)
                y = y - cso
            else:
                y, vy = _predict(td, ti, y - cso, vy, dur, s, 1)
        else:
            y = y - cso
        off = td[TD_OFFD + s]
        u0, u1 = r0, r1 - off
        uc1 = c1 - off
        n = ti[TI_N]
        if last:
            w = np.empty(4)
            for p in range(2):
                k = _slot(td, ti, mp, s, p)
                _gemv(td, ti, mp, k, TD_X0 + 2 * p)
                xp0, xp1 = (x, vx) if p == 0 else (y, vy)
                up = td[TD_U0 + p]
                w[2 * p] = xp0 - td[TD_G] - mp[k, 5] * up
                w[2 * p + 1] = xp1 - td[TD_G + 1] - mp[k, 6] * up
            ring_push(td, ti, ti[TI_OW], 4, n, s, TI_NW, TI_HW, w[0], w[1], w[2], w[3])
        ring_push(td, ti, ti[TI_OD], 2, n, s, TI_ND, TI_HD, u0 - c0, u1 - uc1, 0.0, 0.0)
        ti[TI_LAST] = s
        td[TD_X0], td[TD_X0 + 1], td[TD_X0 + 2], td[TD_X0 + 3] = x, vx, y, vy
        td[TD_U0], td[TD_U0 + 1] = u0, u1
        if has_dur:
            nt = ti[TI_NT]
            ring_push(td, ti, ti[TI_OT], 1, nt, s, TI_NTC, TI_HT, dur, 0.0, 0.0, 0.0)
            if ti[TI_REAL0] != 0 and ti[TI_NTC + s] == nt:
                m = ring_median(td, ti[TI_OT], 1, nt, s, nt, ti[TI_HT + s], 0, td[TD_SORT:])
                td[TD_TEND + s] = td[TD_TSSP] if td[TD_TSSP] < m else m  # (Python's min(m, T_SSP))
    code = _corrections(td, ti, mp, law)
    if code < 0:
        return 3 if full else 2
    return code


class CompiledCompensation:
    """The compiled touchdown path's arrays for one :class:`~hlip.planner.StepPlanner` and the
    Python around the kernel: the constants from the planner, the horizon maps, the windows as the
    planner's deques (for :meth:`StepPlanner.model_error` and the tests)."""

    def __init__(self, planner: Any, library: str) -> None:
        gp = planner.gp
        n = max(int(gp.model_error_window), 1)
        nt = planner.touchdown_window
        ti = self.ti = np.zeros(N_TI, np.int64)
        ti[TI_MODE] = {"off": 0, "w": 1, "w+step": 2}[gp.model_error]
        ti[TI_MEAN] = gp.model_error_average != "median"
        ti[TI_LAWIN] = gp.model_error_state == "law-input"
        ti[TI_MAPNOM] = gp.model_error_map == "nominal"
        ti[TI_REAL0], ti[TI_REAL1] = planner.plane_realised(0), planner.plane_realised(1)
        ti[TI_FOOT] = planner.foot_pivot or (planner.coronal_kind == "p1" and gp.cp1_predict_about_foot)
        ti[TI_FPIV] = planner.foot_pivot
        ti[TI_EARLY] = gp.step_rate_model != "pivot" or planner.foot_pivot
        ti[TI_N], ti[TI_NT] = n, nt
        ti[TI_LAST] = -1
        ti[TI_NMAPS] = 1
        ti[TI_TWO], ti[TI_ONE], ti[TI_FOUR], ti[TI_NRHS], ti[TI_TRANS] = 2, 1, 4, 1, ord("T")
        ti[TI_NOTRANS] = ord("N")
        ow = TD_SORT + max(n, nt)
        ti[TI_OW], ti[TI_OD], ti[TI_OT] = ow, ow + 8 * n, ow + 12 * n
        td = self.td = np.zeros(ow + 12 * n + 2 * nt)
        td[TD_TSSP], td[TD_LAM] = planner.params.t_ssp, planner.params.lam
        td[TD_TEND : TD_TEND + 2] = planner.params.t_ssp
        td[TD_ALPHA], td[TD_BETA] = 1.0, 0.0
        td[TD_TDSP] = planner.params.t_dsp
        td[TD_DSP : TD_DSP + 4] = [1.0, planner.params.t_dsp, 0.0, 1.0]  # (dynamics.step_to_step_matrices')
        self.mp = np.zeros((N_MAPS, 7))
        self.mp[0, 0] = planner.params.t_ssp
        self.mp[0, 1:5] = planner._A.ravel()
        self.mp[0, 5:7] = planner._B
        self.n, self.nt = n, nt
        self.library = library
        self._bind()
        # the kernel's compiled function for its one signature, without numba's dispatch
        # (hlip.numba_entry): a sample call that only zeroes the corrections
        self.call = entry_point(
            touchdown, td, ti, self.mp, np.zeros_like(planner.law_table), 0, *(0.0,) * 9, False, False,
            False, 0.0, 0.0, ints=(4,),
        )  # fmt: skip

    def _bind(self) -> None:
        """The BLAS routines' addresses (this process's) and the planner's read-only views of the
        corrections and shifts (per stance, the arrays the kernel writes)."""
        ti, td = self.ti, self.td
        for k, f in ((TI_DOT, "ddot"), (TI_GEMV, "dgemv"), (TI_GEMM, "dgemm"), (TI_GESV, "dgesv")):
            ti[k] = c_address(self.library, f"scipy_{f}_64_")
        views = []
        for base in (TD_CORR, TD_SHIFT):
            v = [td[base + 2 * s : base + 2 * s + 2] for s in range(2)]
            for a in v:
                a.flags.writeable = False
            views.append(MappingProxyType({Stance.LEFT: v[0], Stance.RIGHT: v[1]}))
        # (read-only mappings: a write into them, by the Python path's _correction, raises)
        self.corr, self.shift = cast("list[dict[Stance, NDArray[np.float64]]]", views)

    def __getstate__(self) -> dict[str, Any]:
        """A copy's (or a pickle's) state: the arrays, without the views and the addresses."""
        state = dict(self.__dict__)
        for k in ("corr", "shift", "call"):
            state.pop(k, None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.call = touchdown  # (the dispatcher: the entry point is found by a sample call)
        self._bind()

    def set_constants(self, planner: Any) -> None:
        """The constants that follow the command (:meth:`StepPlanner.set_velocity`): the virtual
        points' offsets, the laws' gains, the orbits' pre-impact states and steps, the pivot bias."""
        td = self.td
        for s, st in enumerate((Stance.LEFT, Stance.RIGHT)):
            td[TD_OFFD + s] = planner.coronal_offset_m(st) - planner.coronal_offset_m(st.other)
            td[TD_CSO + s] = 0.0 if planner.gp.cp1_mode == "offset-step" else planner.coronal_offset_m(st)
            td[TD_PB + 2 * s : TD_PB + 2 * s + 2] = planner.pivot_bias(st)
            for p in range(2):
                td[TD_PRE + 4 * p + 2 * s : TD_PRE + 4 * p + 2 * s + 2] = planner._orbit_pre(p, st)
                td[TD_STEP + 2 * p + s] = planner._orbit_step(p, st)
        td[TD_KV : TD_KV + 4] = planner._kv.ravel()

    def reset(self) -> None:
        """Forget the windows and the last touchdown (:meth:`StepPlanner.reset_model_error`)."""
        ti = self.ti
        ti[TI_NW : TI_HT + 2] = 0
        ti[TI_LAST] = -1
        self.td[TD_TEND : TD_TEND + 2] = self.td[TD_TSSP]

    def windows(self) -> tuple[list[deque[np.ndarray]], list[deque[np.ndarray]], list[deque[float]]]:
        """The residual, placement-error and SSP-duration windows per stance, oldest first, as the
        Python path's deques (copies)."""
        ti, td, n, nt = self.ti, self.td, self.n, self.nt
        w: list[deque[np.ndarray]] = []
        d: list[deque[np.ndarray]] = []
        t: list[deque[float]] = []
        for s in range(2):
            ow, od, ot = int(ti[TI_OW]), int(ti[TI_OD]), int(ti[TI_OT])
            idx = [(int(ti[TI_HW + s]) + i) % n for i in range(int(ti[TI_NW + s]))]
            rows = (td[ow + (s * n + j) * 4 : ow + (s * n + j) * 4 + 4] for j in idx)
            w.append(deque((r.reshape(2, 2).copy() for r in rows), n))
            idx = [(int(ti[TI_HD + s]) + i) % n for i in range(int(ti[TI_ND + s]))]
            d.append(deque((td[od + (s * n + j) * 2 : od + (s * n + j) * 2 + 2].copy() for j in idx), n))
            idx = [(int(ti[TI_HT + s]) + i) % nt for i in range(int(ti[TI_NTC + s]))]
            t.append(deque((float(td[ot + s * nt + j]) for j in idx), nt))
        return w, d, t
