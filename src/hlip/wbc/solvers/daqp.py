"""DAQP (dual active-set, dense, C) behind :class:`hlip.wbc.solvers.QPSolver`.

DAQP (Arnström, Bemporad, Axehill, IEEE TAC 2022) solves ``min 1/2 z^T H z + f^T z`` s.t.
``blower <= [I; A] z <= bupper`` with a positive definite ``H`` by a dual active-set method on the
Cholesky factor of ``H``: an exact method (the answer is the vertex of the active set, not an
iterate within a tolerance), fast for the dense 16-21-variable CLF-QP of a tick. The problem's
bounds ``lb <= z <= ub`` are DAQP's simple bounds (the first ``n`` rows), its equality rows
``A z = b`` are rows of sense 5 (equality) and its inequality rows ``lo <= C z <= u`` follow.

One ``daqp.Model`` per problem shape (SSP and DSP differ), set up on the first tick of that shape and
updated in place afterwards; DAQP keeps the previous solve's active set as the starting working set
of the next one (a warm start: a tick usually solves in 0-2 active-set changes). Bounds beyond
``1e19`` in magnitude (the problem's "infinite", :data:`hlip.wbc.qp.INF`) are passed as DAQP's
infinity.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hlip.wbc.qp import QPProblem, QPResult, make_result

__all__ = ["DAQPSolver"]

_INF_IN = 1e19  # bounds beyond this are infinite
_DAQP_INF = 1e30  # DAQP's own infinity (DAQP_INF in daqp's api.h)
_SENSE_EQ = 5  # DAQP: equality constraint (ACTIVE + IMMUTABLE)


class _Workspace:
    """One DAQP model and its stacked constraint buffers for one problem shape."""

    def __init__(self, daqp: Any, p: QPProblem, settings: dict[str, float | int]) -> None:
        n, ne, ni = p.n, p.A.shape[0], p.C.shape[0]
        self.A = np.empty((ne + ni, n))
        self.bu = np.empty(n + ne + ni)
        self.bl = np.empty(n + ne + ni)
        self.sense = np.zeros(n + ne + ni, dtype=np.int32)
        self.sense[n : n + ne] = _SENSE_EQ
        self.n, self.ne = n, ne
        self._fill(p)
        self.model = daqp.Model()
        self.model.settings = settings
        flag, _ = self.model.setup(p.H, p.g, self.A, self.bu, self.bl, self.sense)
        if flag < 0:
            raise RuntimeError(f"daqp setup failed (exit flag {flag})")

    def _fill(self, p: QPProblem) -> None:
        n, ne = self.n, self.ne
        self.A[:ne] = p.A
        self.A[ne:] = p.C
        bu, bl = self.bu, self.bl
        bu[:n], bl[:n] = p.ub, p.lb
        bu[n : n + ne] = bl[n : n + ne] = p.b
        bu[n + ne :], bl[n + ne :] = p.u, p.lo
        bu[bu >= _INF_IN] = _DAQP_INF
        bl[bl <= -_INF_IN] = -_DAQP_INF

    def update(self, p: QPProblem) -> None:
        """New data of the same shape; the active set of the last solve is kept (warm start)."""
        self._fill(p)
        flag = self.model.update(H=p.H, f=p.g, A=self.A, bupper=self.bu, blower=self.bl)
        if flag < 0:
            raise RuntimeError(f"daqp update failed (exit flag {flag})")


class DAQPSolver:
    """DAQP, one warm-started model per problem shape.

    Args:
        eps_abs: Primal feasibility tolerance (DAQP's ``primal_tol``; its dual tolerance is kept at
            its default). DAQP's answer is exact for its final active set; the tolerance decides
            when a constraint counts as violated.
        max_iter: Active-set iteration limit per solve.
    """

    name = "daqp"

    def __init__(self, eps_abs: float = 1e-5, max_iter: int = 1000) -> None:
        import daqp  # imported only when this solver is chosen

        self._daqp = daqp
        self.settings: dict[str, float | int] = {"primal_tol": eps_abs, "iter_limit": max_iter}
        self._ws: dict[tuple[int, int, int], _Workspace] = {}

    def solve(self, p: QPProblem, fallback_tau_nm: NDArray[np.float64] | None = None) -> QPResult:
        """Solve ``p``; on failure return ``fallback_tau_nm`` (zeros when None) with ``ok=False``."""
        t0 = time.perf_counter()
        key = (p.n, p.A.shape[0], p.C.shape[0])
        try:
            ws = self._ws.get(key)
            if ws is None:
                ws = self._ws[key] = _Workspace(self._daqp, p, self.settings)
            else:
                ws.update(p)
            x, _, flag, info = ws.model.solve()
            solved = flag > 0
            status = "solved" if solved else f"daqp-exitflag-{flag}"
            z = np.array(x, dtype=float)
            iters = int(info["iterations"])
        except Exception as exc:  # the solver's own errors: never crash the control loop
            status, z, iters, solved = f"error:{exc}", np.full(p.n, np.nan), 0, False
        return make_result(p, z, solved, status, iters, time.perf_counter() - t0, fallback_tau_nm)
