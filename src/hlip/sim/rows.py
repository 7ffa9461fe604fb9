"""Per-tick copies into preallocated log rows as one compiled call (:class:`RowCopier`).

The loop's recorders (:class:`~hlip.sim.log.WalkRecorder`, the estimator's
:class:`~hlip.sim.estimators.evaluation.EstimationMonitor`) copy a few arrays that stay in place for
the whole run (``MjData`` buffers, the filter's state) into row ``k`` of their log arrays every
tick. Done with numpy, each copy is a Python-level ``__setitem__`` (0.3-1 us); here the pairs
(source, destination row 0) are described once by their addresses, and a tick is one dispatch of one
table and the row index. The bytes copied are the same (a plain copy: the log holds the same bits).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.robots.mujoco_native import view_bytes

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = ["RowCopier"]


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
