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
"""

from __future__ import annotations

import mujoco
import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.numba_ccall import call_p3i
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

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = ["RowCopier", "finite_sum", "log_row", "log_table", "monitor_row", "monitor_table", "warm_up"]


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
def log_row(C: NDArray[np.int64], T: NDArray[np.int64], k: int, tau: NDArray[np.float64]) -> None:
    """:class:`~hlip.sim.log.WalkRecorder`'s row ``k``: ``C``'s copies (:func:`_copy_row`), then
    from the argument table ``T`` (:func:`~hlip.robots.mujoco_native.arg_table`: ``mj_jacSubtreeCom``'s
    address, the model's and the data's, the (3, nv) Jacobian buffer, ``qvel``, the COM velocity
    log, the torque log, the float columns' (4, rows) stack, the int8 columns' (2, rows) stack's
    address, the bool columns' (2, rows) stack, this tick's 8 scalars ``s``): the COM velocity
    ``J qvel`` with ``J`` from ``mj_jacSubtreeCom(m, d, J, 1)``, the torques ``tau`` and the scalar
    columns (``s``: t, controller_s, qp_delta, clf_value | domain, stance | qp_ok, clf_active)."""
    _copy_row(C, k)
    jac, qvel, cv, tau_log = view_f2(T, 3), view_f1(T, 4), view_f2(T, 5), view_f2(T, 6)
    S, B, s = view_f2(T, 7), view_b2(T, 9), view_f1(T, 10)
    call_p3i(T[0], T[4], T[8], jac.ctypes.data, 1)
    np.dot(jac, qvel, cv[k])
    tau_log[k, :] = tau
    for c in range(4):
        S[c, k] = s[c]
    n = S.shape[1]
    for c in range(2):  # int8 columns: the value's byte
        view_bytes(T[32] + c * n + k, 1)[0] = np.uint8(int(s[4 + c]) & 255)
        B[c, k] = s[6 + c] != 0.0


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
    s: NDArray[np.float64],
) -> NDArray[np.int64]:  # fmt: skip
    """:func:`log_row`'s argument table (the caller keeps the arrays alive and in place)."""
    if N.dtype != np.int8 or not N.flags.c_contiguous or N.shape != (2, S.shape[1]) or B.shape != N.shape:
        raise ValueError("log_table: int8 and bool columns as (2, rows) C-contiguous stacks")
    fn = int(addresses(("mj_jacSubtreeCom",))[0])
    args = (fn, model._address, data._address, jac, data.qvel, cv, tau_log, S, N.ctypes.data, B, s)
    T, _ = arg_table(args, ["i", "i", "i", "f2", "f1", "f2", "f2", "f2", "i", "b2", "f1"])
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
    ib = (np.zeros((2, 1), np.int8), np.zeros((2, 1), bool), np.zeros(8))
    log_row(C, log_table(m, d, *keep, *ib), 0, np.zeros(2))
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
