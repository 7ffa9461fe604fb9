"""The QP solver protocol of the whole-body controller: a solver-neutral problem in, a result out.

Any solver of ``min 1/2 z^T H z + g^T z`` s.t. ``A z = b``, ``lo <= C z <= u``, ``lb <= z <= ub``
(:class:`hlip.wbc.qp.QPProblem`) fits behind :class:`QPSolver`: it returns a
:class:`hlip.wbc.qp.QPResult` built by :func:`hlip.wbc.qp.make_result` (the same fallback rule for all:
on failure the previous torques, clipped to the limits, with ``ok=False``). Adapters live one per
module in this package and import their solver package when constructed.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from hlip.wbc.qp import QPProblem, QPResult

__all__ = ["FusedQPSolver", "QPSolver"]


class QPSolver(Protocol):
    """A QP solver warm-started across ticks (one instance per controller)."""

    name: str

    def solve(self, p: QPProblem, fallback_tau_nm: NDArray[np.float64] | None = None) -> QPResult:
        """Solve ``p``; on failure return ``fallback_tau_nm`` (zeros when None) with ``ok=False``."""
        ...


class FusedQPSolver(QPSolver, Protocol):
    """A :class:`QPSolver` that also builds and solves a tick's QP in one compiled call
    (:func:`hlip.wbc.qp.build_and_solve`, which calls ``fused_kernel`` with the stacked rows, the
    arguments of :func:`hlip.wbc.kernels.schur_assemble`, the bounds, ``tol``, ``max_iter`` and
    ``eliminate_contacts``; see :func:`hlip.wbc.solvers.dual_active_set.build_solve`). Its answer
    must be that of ``solve(build_qp(...))`` bit for bit (tests/test_qp_fused.py)."""

    tol: float
    max_iter: int
    eliminate_contacts: bool  # (the kernel's last argument: its contact equalities solved out first)
    fused_kernel: Any

    def status_text(self, status: int) -> str:
        """The status text of a status code of ``fused_kernel`` (0: "solved")."""
        ...
