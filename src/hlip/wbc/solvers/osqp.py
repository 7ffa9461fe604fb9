"""OSQP (ADMM, sparse) behind :class:`hlip.wbc.solvers.QPSolver`: the second solver.

The problem's equality rows ``A z = b``, inequality rows ``lo <= C z <= u`` and bounds
``lb <= z <= ub`` are stacked into OSQP's one constraint matrix ``l <= [A; C; I] z <= u`` (equalities
as ``l = u``). The sparsity pattern is fixed per problem shape (``H``'s upper triangle and the
``A``, ``C`` rows dense, the identity block diagonal), so that the solver is set up once per shape
and updated in place each tick (``Px``, ``Ax``, ``q``, ``l``, ``u``), warm-started from the previous
solution. ``|bound| >= 1e19`` (the problem's "infinite") is passed as OSQP's infinity.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import sparse

from hlip.wbc.qp import QPProblem, QPResult, make_result

__all__ = ["OSQPSolver"]

_INF_IN = 1e19  # bounds beyond this are infinite
_SOLVED = ("solved",)


@dataclass(frozen=True)
class _Workspace:
    """One OSQP instance and the maps from the dense problem to its fixed CSC data arrays."""

    solver: Any
    p_rows: NDArray[np.int64]  # upper-triangle entries of H, in CSC data order
    p_cols: NDArray[np.int64]
    a_order: NDArray[np.int64]  # permutation of [A; C] row-major values + identity into CSC order


class OSQPSolver:
    """OSQP with a fixed sparsity pattern per problem shape, warm-started.

    Args:
        eps_abs, eps_rel: OSQP's absolute / relative tolerances.
        max_iter: Iteration limit per solve.
        polish: Polish the ADMM solution by an active-set refinement (more accurate, slower).
    """

    name = "osqp"

    def __init__(
        self, eps_abs: float = 1e-5, eps_rel: float = 1e-5, max_iter: int = 4000, polish: bool = True
    ) -> None:
        import osqp  # an optional dependency: imported only when this solver is chosen

        self._osqp = osqp
        self.eps_abs, self.eps_rel, self.max_iter, self.polish = eps_abs, eps_rel, max_iter, polish
        self._ws: dict[tuple[int, int, int], _Workspace] = {}

    def _setup(self, p: QPProblem, l_: NDArray[np.float64], u: NDArray[np.float64]) -> _Workspace:
        n, ne, ni = p.n, p.A.shape[0], p.C.shape[0]
        rows, cols = np.triu_indices(n)
        p_order = np.lexsort((rows, cols))  # CSC: by column, then row
        rows, cols = rows[p_order], cols[p_order]
        P = sparse.csc_matrix((p.H[rows, cols], (rows, cols)), shape=(n, n))
        m = ne + ni
        dense_r, dense_c = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
        ar = np.concatenate([dense_r.ravel(), m + np.arange(n)])
        ac = np.concatenate([dense_c.ravel(), np.arange(n)])
        av = np.concatenate([np.vstack((p.A, p.C)).ravel(), np.ones(n)])
        a_order = np.lexsort((ar, ac))
        A = sparse.csc_matrix((av, (ar, ac)), shape=(m + n, n))
        if P.nnz != rows.size or A.nnz != ar.size:  # the pattern must keep its explicit zeros
            raise RuntimeError("OSQP sparsity pattern lost entries")
        solver = self._osqp.OSQP()
        solver.setup(
            P, p.g, A, l_, u, eps_abs=self.eps_abs, eps_rel=self.eps_rel, max_iter=self.max_iter,
            polishing=self.polish, verbose=False, warm_starting=True,
        )  # fmt: skip
        return _Workspace(solver, rows, cols, a_order)

    def solve(self, p: QPProblem, fallback_tau_nm: NDArray[np.float64] | None = None) -> QPResult:
        """Solve ``p``; on failure return ``fallback_tau_nm`` (zeros when None) with ``ok=False``."""
        t0 = time.perf_counter()
        n = p.n
        l_ = np.concatenate((p.b, p.lo, p.lb))
        u = np.concatenate((p.b, p.u, p.ub))
        l_[l_ <= -_INF_IN] = -np.inf
        u[u >= _INF_IN] = np.inf
        key = (n, p.A.shape[0], p.C.shape[0])
        ws = self._ws.get(key)
        try:
            if ws is None:
                ws = self._ws[key] = self._setup(p, l_, u)
            else:
                av = np.concatenate([np.vstack((p.A, p.C)).ravel(), np.ones(n)])[ws.a_order]
                ws.solver.update(Px=p.H[ws.p_rows, ws.p_cols], Ax=av, q=p.g, l=l_, u=u)
            res = ws.solver.solve(raise_error=False)
            status = str(res.info.status)
            solved = status in _SOLVED
            z = np.array(res.x, dtype=float)
            iters = int(res.info.iter)
        except Exception as exc:  # the solver's own errors: never crash the control loop
            status, z, iters, solved = f"error:{exc}", np.full(n, np.nan), 0, False
        return make_result(p, z, solved, status, iters, time.perf_counter() - t0, fallback_tau_nm)
