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

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.numba_ccall import call_p3i
from hlip.robots.mujoco_native import addresses, view_bytes

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = ["RowCopier", "log_row", "monitor_row", "warm_up"]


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
    T: NDArray[np.int64],
    k: int,
    jac_fn: int,
    m: int,
    d: int,
    jac: NDArray[np.float64],
    qvel: NDArray[np.float64],
    cv: NDArray[np.float64],
    tau: NDArray[np.float64],
    tau_log: NDArray[np.float64],
    S: NDArray[np.float64],
    s: NDArray[np.float64],
    N: NDArray[np.int8],
    n: NDArray[np.int8],
    B: NDArray[np.bool_],
    b: NDArray[np.bool_],
) -> None:
    """:class:`~hlip.sim.log.WalkRecorder`'s row ``k``: ``T``'s copies (:func:`_copy_row`), the
    COM velocity ``cv[k] = J qvel`` with ``J`` from ``mj_jacSubtreeCom(m, d, J, 1)`` (``jac_fn``
    its address, ``m``, ``d`` the structs' addresses, ``jac`` the (3, nv) buffer it writes),
    ``tau_log[k] = tau`` and the scalar columns: ``S[c, k] = s[c]`` (float), ``N[c, k] = n[c]``
    (int8), ``B[c, k] = b[c]`` (bool): ``S``, ``N``, ``B`` are (columns, rows) stacks whose rows
    are the log's 1-D columns."""
    _copy_row(T, k)
    call_p3i(jac_fn, m, d, jac.ctypes.data, 1)
    np.dot(jac, qvel, cv[k])
    tau_log[k, :] = tau
    for c in range(s.shape[0]):
        S[c, k] = s[c]
    for c in range(n.shape[0]):
        N[c, k] = n[c]
    for c in range(b.shape[0]):
        B[c, k] = b[c]


@njit(cache=True)
def monitor_row(
    T: NDArray[np.int64],
    k: int,
    v_hat: NDArray[np.float64],
    v: NDArray[np.float64],
    verr: NDArray[np.float64],
    geom: NDArray[np.int32],
    feet: NDArray[np.int64],
    world: NDArray[np.bool_],
    truth: NDArray[np.bool_],
) -> None:
    """:class:`~hlip.sim.estimators.evaluation.EstimationMonitor`'s row ``k``: ``T``'s copies,
    ``verr[k] = v_hat - v`` and ``truth[k, s]`` for each foot ``s`` (geom ``feet[s]``) touching a
    geom of the world body (``world[g]``) in the contact list's (ncon, 2) ``geom`` pairs."""
    _copy_row(T, k)
    for j in range(3):
        verr[k, j] = v_hat[j] - v[j]
    for c in range(geom.shape[0]):
        g0, g1 = geom[c, 0], geom[c, 1]
        for s in range(feet.shape[0]):
            f = feet[s]
            if (g0 == f and world[g1]) or (g1 == f and world[g0]):
                truth[k, s] = True


def warm_up() -> None:
    """Compile (or load) :func:`log_row` and :func:`monitor_row` for every argument layout a run
    passes (the contact list's geom pairs: a strided view, or contiguous when empty), outside any
    timed loop: the recorder's MuJoCo call on a throwaway model."""
    import mujoco

    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>"
    )
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    jac = np.zeros((3, m.nv))
    fn = int(addresses(("mj_jacSubtreeCom",))[0])
    T = np.zeros((0, 4), np.int64)
    log_row(
        T,
        0,
        fn,
        m._address,
        d._address,
        jac,
        d.qvel,
        np.zeros((1, 3)),
        np.zeros(2),
        np.zeros((1, 2)),
        np.zeros((1, 1)),
        np.zeros(1),
        np.zeros((1, 1), np.int8),
        np.zeros(1, np.int8),
        np.zeros((1, 1), bool),
        np.zeros(1, bool),
    )
    pairs = np.zeros((4, 2), np.int32)
    for geom in (pairs[::2], pairs[:0]):
        monitor_row(
            T,
            0,
            np.zeros(3),
            np.zeros(3),
            np.zeros((1, 3)),
            geom,
            np.zeros(2, np.int64),
            np.zeros(1, bool),
            np.zeros((1, 2), bool),
        )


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
