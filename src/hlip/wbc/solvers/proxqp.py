"""ProxQP (proxsuite, dense backend with box constraints, portable build) behind
:class:`hlip.wbc.solvers.QPSolver`.

The default solver: one dense ProxQP object per problem shape (SSP and DSP have different numbers
of contact forces), warm-started from the previous tick's solution, the preconditioner kept.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hlip.wbc.qp import QPProblem, QPResult, make_result
from hlip.wbc.solvers.proxqp_build import import_portable_proxsuite

__all__ = ["ProxQPSolver"]

# the portable build: its results do not depend on heap addresses (proxqp_build.py, issue 15)
proxsuite = import_portable_proxsuite()
_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED


class ProxQPSolver:
    """ProxQP, warm-started per problem shape.

    Args:
        eps_abs: Absolute tolerance on the primal/dual residuals (``eps_rel`` is 0).
        max_iter: Iteration limit per solve.
    """

    name = "proxqp"

    def __init__(self, eps_abs: float = 1e-5, max_iter: int = 200) -> None:
        self._qps: dict[tuple[int, int, int], Any] = {}
        self.eps_abs = eps_abs
        self.max_iter = max_iter

    def solve(self, p: QPProblem, fallback_tau_nm: NDArray[np.float64] | None = None) -> QPResult:
        """Solve ``p``; on failure return ``fallback_tau_nm`` (zeros when None) with ``ok=False``."""
        t0 = time.perf_counter()
        key = (p.n, p.A.shape[0], p.C.shape[0])
        qp: Any = self._qps.get(key)
        if qp is None:
            qp = proxsuite.proxqp.dense.QP(p.n, p.A.shape[0], p.C.shape[0], True)
            qp.settings.eps_abs = self.eps_abs
            qp.settings.eps_rel = 0.0
            qp.settings.max_iter = self.max_iter
            qp.settings.verbose = False
            qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            qp.init(p.H, p.g, p.A, p.b, p.C, p.lo, p.u, p.lb, p.ub)
            self._qps[key] = qp
        else:
            qp.update(p.H, p.g, p.A, p.b, p.C, p.lo, p.u, p.lb, p.ub, update_preconditioner=False)
        try:
            qp.solve()
            res = qp.results
            info = res.info
            solved = info.status == _SOLVED
            status = "PROXQP_SOLVED" if solved else info.status.name
            z = np.array(res.x)
            iters = int(info.iter)
        except Exception as exc:  # the solver's own errors: never crash the control loop
            status, z, iters, solved = f"error:{exc}", np.full(p.n, np.nan), 0, False
        return make_result(p, z, solved, status, iters, time.perf_counter() - t0, fallback_tau_nm)
