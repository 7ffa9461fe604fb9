"""Per-tick copies into preallocated log rows as one compiled call (:class:`RowCopier`).

The loop's recorders (:class:`~hlip.sim.log.WalkRecorder`, the estimator's
:class:`~hlip.sim.estimators.evaluation.EstimationMonitor`) copy a few arrays that stay in place for
the whole run (``MjData`` buffers, the filter's state) into row ``k`` of their log arrays every
tick. Done with numpy, each copy is a Python-level ``__setitem__`` (0.3-1 us); here the pairs
(source, destination row 0) are described once by their addresses, and a tick is one dispatch of one
table and the row index. The bytes copied are the same (a plain copy: the log holds the same bits).

:func:`log_row` and :func:`monitor_row` are the recorders' whole per-tick rows as one compiled call
each: the copies, plus (the recorder) MuJoCo's ``mj_jacSubtreeCom`` called from compiled code and
its product with ``qvel`` by numba's ``np.dot`` (the same BLAS ``dgemv`` as numpy's: the same
bits), the torques and the tick's scalars; (the monitor) the velocity error and the feet's truth
contacts from the contact list's geom pairs.

The rows' arrays are allocated resident (:func:`resident_zeros`), a rule for every array the loop
writes per tick: ``np.zeros`` of a large array maps its pages lazily (the kernel's zero page, or
nothing), so the first write to each new 4 KiB page in the loop takes a page fault (1-10 us on this
VM; a recorder's rows cross a page every few ticks); :func:`resident_zeros` writes every page once
at construction, outside the timed loop (tests/test_walk_loop_fast.py counts the faults of a run's
rows).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.numba_ccall import call_d_p5, call_p3i
from hlip.planner.compensation_kernel import numpy_blas_routine
from hlip.robots.mujoco_native import (
    addresses,
    arg_table,
    view_b1,
    view_b2,
    view_bytes,
    view_f1,
    view_f2,
    view_i1,
)
from hlip.wbc.qp import CLF_ACTIVE_TOL

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = [
    "RowCopier",
    "finite_sum",
    "log_row",
    "log_table",
    "monitor_row",
    "monitor_table",
    "resident_zeros",
    "warm_up",
]


def resident_zeros(shape: int | tuple[int, ...], dtype: type | np.dtype = np.float64) -> NDArray[Any]:
    """``np.zeros(shape, dtype)`` with every page already written (resident, private to the
    process): the loop's first write to a row costs no page fault (see the module docstring). The
    same zeros; the writes cost about 0.1 ms per MiB, once."""
    a = np.zeros(shape, dtype)
    b = a.reshape(-1).view(np.uint8)
    if b.size:  # a byte in every page: one byte every 4096 (every page but maybe the last), the last
        b[::4096] = 0
        b[-1] = 0
    return a


@njit(cache=True)
def finite_sum(x: NDArray[np.float64]) -> bool:
    """Whether the sum of ``x`` is finite (``math.isfinite(x.sum())``: False for any NaN or inf in
    ``x``, or a sum past the float range): the loop's check of the state, as one dispatch instead of
    numpy's reduction machinery (about 1.5 us a tick)."""
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i]
    return np.isfinite(s)


@njit(cache=True)
def _copy_row(T: NDArray[np.int64], k: int) -> None:
    """For each row ``(src, dst0, nbytes, stride)`` of ``T``: copy ``nbytes`` from ``src`` to
    ``dst0 + k * stride``."""
    for j in range(T.shape[0]):
        n = T[j, 2]
        src = view_bytes(T[j, 0], n)
        dst = view_bytes(T[j, 1] + k * T[j, 3], n)
        for i in range(n):
            dst[i] = src[i]


@njit(cache=True)
def log_row(
    C: NDArray[np.int64], T: NDArray[np.int64], k: int, tau: NDArray[np.float64], t: float, tick_s: float,
    domain: int, stance: int, ok: bool, delta: float, V: float, clf: int, z: NDArray[np.float64],
    Cq: NDArray[np.float64], uq: NDArray[np.float64], row: int,
) -> bool:  # fmt: skip
    """:class:`~hlip.sim.log.WalkRecorder`'s row ``k``: ``C``'s copies (:func:`_copy_row`), then
    from the argument table ``T`` (:func:`~hlip.robots.mujoco_native.arg_table`: ``mj_jacSubtreeCom``'s
    address, the model's and the data's, the (3, nv) Jacobian buffer, ``qvel``, the COM velocity
    log, the torque log, the float columns' (4, rows) stack, the int8 columns' (2, rows) stack's
    address, the bool columns' (2, rows) stack, numpy's ``ddot``'s address (0: none) and its two
    int64 arguments ``(n, 1)``): the COM velocity ``J qvel`` with ``J`` from
    ``mj_jacSubtreeCom(m, d, J, 1)``, the torques ``tau`` and the scalar columns (t, controller_s
    ``tick_s``, qp_delta ``delta``, clf_value ``V`` | domain, stance | qp_ok ``ok``, clf_active).

    ``clf_active`` is ``clf`` (0 / 1) when given; ``clf = -1`` computes it here as
    ``QPResult.clf_active`` does on the tick's QP (``ok``, its solution ``z``, its ``C`` and ``u``
    ``Cq``, ``uq``, the CLF row ``row``; C-contiguous): ``ok`` and the margin ``u[row] - C[row] @ z``
    (the dot by numpy's own ``ddot``, the routine its ``@`` calls: the same bits) at most
    ``CLF_ACTIVE_TOL max(1, |u[row]|)``. Returns False (the column left False) where it cannot
    compute it so (no ``ddot``, arrays of other strides or types, a row or a size out of range):
    the caller writes it from the ``QPResult``."""
    _copy_row(C, k)
    jac, qvel, cv, tau_log = view_f2(T, 3), view_f1(T, 4), view_f2(T, 5), view_f2(T, 6)
    S, B = view_f2(T, 7), view_b2(T, 9)
    call_p3i(T[0], T[4], T[8], jac.ctypes.data, 1)
    np.dot(jac, qvel, cv[k])
    tau_log[k, :] = tau
    S[0, k], S[1, k], S[2, k], S[3, k] = t, tick_s, delta, V
    n = S.shape[1]
    view_bytes(T[32] + k, 1)[0] = np.uint8(domain & 255)  # int8 columns: the value's byte
    view_bytes(T[32] + n + k, 1)[0] = np.uint8(stance & 255)
    B[0, k] = ok
    if clf >= 0:
        B[1, k] = clf != 0
        return True
    B[1, k] = False
    if not ok:
        return True
    if Cq.itemsize != 8 or z.itemsize != 8 or Cq.strides[1] != 8 or z.strides[0] != 8:
        return False  # (numpy's dot with other increments or types: the caller's)
    if Cq.shape[1] != z.shape[0] or not 0 <= row < Cq.shape[0] or T[40] == 0:
        return False
    ints = view_i1(T, 11)
    ints[0] = z.shape[0]
    p = ints.ctypes.data
    dot = call_d_p5(T[40], p, Cq.ctypes.data + Cq.strides[0] * row, p + 8, z.ctypes.data, p + 8)
    u = uq[row]
    m = abs(u)
    B[1, k] = u - dot <= CLF_ACTIVE_TOL * (m if m > 1.0 else 1.0)  # (Python's max(1.0, m))
    return True


@njit(cache=True)
def monitor_row(
    C: NDArray[np.int64], T: NDArray[np.int64], k: int, v_hat: NDArray[np.float64], geom: NDArray[np.int32]
) -> None:
    """:class:`~hlip.sim.estimators.evaluation.EstimationMonitor`'s row ``k``: ``C``'s copies, then
    from the argument table ``T`` (the simulator's pelvis velocity ``v``, the velocity error log
    ``verr``, the feet's geom ids, the world body's geom mask, the truth contact log ``truth``):
    ``verr[k] = v_hat - v`` and ``truth[k, s]`` for each foot ``s`` touching a geom of the world
    body in the contact list's (ncon, 2) ``geom`` pairs."""
    _copy_row(C, k)
    v, verr, feet, world, truth = view_f1(T, 0), view_f2(T, 1), view_i1(T, 2), view_b1(T, 3), view_b2(T, 4)
    for j in range(3):
        verr[k, j] = v_hat[j] - v[j]
    for c in range(geom.shape[0]):
        g0, g1 = geom[c, 0], geom[c, 1]
        for s in range(feet.shape[0]):
            f = feet[s]
            if (g0 == f and world[g1]) or (g1 == f and world[g0]):
                truth[k, s] = True


def log_table(
    model: mujoco.MjModel, data: mujoco.MjData, jac: NDArray[np.float64], cv: NDArray[np.float64],
    tau_log: NDArray[np.float64], S: NDArray[np.float64], N: NDArray[np.int8], B: NDArray[np.bool_],
    ints: NDArray[np.int64], ddot: int,
) -> NDArray[np.int64]:  # fmt: skip
    """:func:`log_row`'s argument table (the caller keeps the arrays alive and in place): ``ints`` a
    (2,) int64 scratch for ``ddot``'s arguments, ``ddot`` numpy's ``ddot``'s address (0: none, then
    the caller passes ``clf`` itself)."""
    if N.dtype != np.int8 or not N.flags.c_contiguous or N.shape != (2, S.shape[1]) or B.shape != N.shape:
        raise ValueError("log_table: int8 and bool columns as (2, rows) C-contiguous stacks")
    if ints.shape != (2,):
        raise ValueError("log_table: ddot's arguments as a (2,) int64 array")
    ints[1] = 1  # the increments
    fn = int(addresses(("mj_jacSubtreeCom",))[0])
    args = (fn, model._address, data._address, jac, data.qvel, cv, tau_log, S, N.ctypes.data, B, ddot, ints)
    T, _ = arg_table(args, ["i", "i", "i", "f2", "f1", "f2", "f2", "f2", "i", "b2", "i", "i1"])
    return T


def monitor_table(
    v: NDArray[np.float64], verr: NDArray[np.float64], feet: NDArray[np.int64], world: NDArray[np.bool_],
    truth: NDArray[np.bool_],
) -> NDArray[np.int64]:  # fmt: skip
    """:func:`monitor_row`'s argument table (the caller keeps the arrays alive and in place)."""
    T, _ = arg_table((v, verr, feet, world, truth), ["f1", "f2", "i1", "b1", "b2"])
    return T


def warm_up() -> None:
    """Compile (or load) :func:`log_row` and :func:`monitor_row` for every argument layout a run
    passes (the contact list's geom pairs: a strided view, or contiguous when empty), and
    :func:`finite_sum`, outside any timed loop: the recorder's MuJoCo call on a throwaway model."""
    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>"
    )
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    finite_sum(d.qpos)
    C = np.zeros((0, 4), np.int64)
    keep = (np.zeros((3, m.nv)), np.zeros((1, 3)), np.zeros((1, 2)), np.zeros((4, 1)))
    ib = (np.zeros((2, 1), np.int8), np.zeros((2, 1), bool), np.zeros(2, np.int64))
    T = log_table(m, d, *keep, *ib, numpy_blas_routine("ddot"))
    z, Cq, uq = np.zeros(2), np.zeros((1, 2)), np.zeros(1)
    for clf in (
        (0, -1) if numpy_blas_routine("ddot") else (0,)
    ):  # (the default walk's types: int enums as ints)
        log_row(C, T, 0, np.zeros(2), 0.0, 0.0, 0, -1, True, 0.0, 0.0, clf, z, Cq, uq, 0)
    mk = (np.zeros(3), np.zeros((1, 3)), np.zeros(2, np.int64), np.zeros(1, bool), np.zeros((1, 2), bool))
    pairs = np.zeros((4, 2), np.int32)
    for geom in (pairs[::2], pairs[:0]):
        monitor_row(C, monitor_table(*mk), 0, np.zeros(3), geom)


class RowCopier:
    """Copies each source array into row ``k`` of its destination (one compiled call per tick).

    Args:
        pairs: ``(source, destination)``: ``source`` a C-contiguous array that stays in place (its
            address is taken once), ``destination`` a C-contiguous array of rows (``destination[k]``
            has ``source``'s size and dtype). The caller keeps both alive and in place.
    """

    def __init__(self, pairs: list[tuple[NDArray[np.generic], NDArray[np.generic]]]) -> None:
        rows = []
        for src, dst in pairs:
            if not (src.flags.c_contiguous and dst.flags.c_contiguous):
                raise ValueError("RowCopier: arrays must be C-contiguous")
            if src.dtype != dst.dtype or src.size * dst.shape[0] != dst.size:
                raise ValueError(
                    f"RowCopier: a {src.dtype} {src.shape} source into {dst.dtype} {dst.shape} rows"
                )
            rows.append((src.ctypes.data, dst.ctypes.data, src.nbytes, dst.strides[0]))
        self._sources = pairs  # keeps the arrays alive with the table
        self.table = np.array(rows, dtype=np.int64).reshape(-1, 4)
        self.rows = min((dst.shape[0] for _, dst in pairs), default=0)

    def copy(self, k: int) -> None:
        """Copy every source into row ``k`` (``0 <= k < rows``; checked)."""
        if not 0 <= k < self.rows:
            raise IndexError(f"RowCopier: row {k} outside [0, {self.rows})")
        _copy_row(self.table, k)
