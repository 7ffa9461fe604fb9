"""QP solvers behind one protocol (:class:`QPSolver`), chosen by name (config key ``wbc.solver.name``).

``active-set`` (default: the compiled Goldfarb-Idnani dual active set,
:mod:`hlip.wbc.solvers.dual_active_set`), ``proxqp`` (:mod:`hlip.wbc.solvers.proxqp`, the reference
of the agreement tests), ``osqp`` (:mod:`hlip.wbc.solvers.osqp`) and ``daqp``
(:mod:`hlip.wbc.solvers.daqp`); each adapter module is imported only when its solver is made, so a
missing optional package only matters to the runs that choose it. To add a solver: a module here
with a class satisfying :class:`QPSolver` (build its result with :func:`hlip.wbc.qp.make_result`)
and a line in :data:`SOLVERS`.
"""

from __future__ import annotations

import importlib
from typing import Any

from hlip.errors import InvalidParameter
from hlip.wbc.solvers.base import QPSolver

__all__ = ["SOLVERS", "QPSolver", "make_solver"]

# name -> (module, class)
SOLVERS: dict[str, tuple[str, str]] = {
    "proxqp": ("hlip.wbc.solvers.proxqp", "ProxQPSolver"),
    "osqp": ("hlip.wbc.solvers.osqp", "OSQPSolver"),
    "daqp": ("hlip.wbc.solvers.daqp", "DAQPSolver"),
    "active-set": ("hlip.wbc.solvers.dual_active_set", "DualActiveSetSolver"),
}


def make_solver(name: str = "active-set", **settings: Any) -> QPSolver:
    """A new solver ``name`` (one of :data:`SOLVERS`) with its keyword ``settings``
    (e.g. ``eps_abs``, ``max_iter``)."""
    if name not in SOLVERS:
        raise InvalidParameter("solver", name, " or ".join(repr(k) for k in SOLVERS))
    module, cls = SOLVERS[name]
    solver: QPSolver = getattr(importlib.import_module(module), cls)(**settings)
    return solver
