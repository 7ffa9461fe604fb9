"""The robot-agnostic whole-body controller: named output rows (:mod:`~hlip.wbc.tasks`), the
RES-CLF from the CARE (:mod:`~hlip.wbc.clf`), the CLF-QP as a solver-neutral problem
(:mod:`~hlip.wbc.qp`), its compiled kernels (:mod:`~hlip.wbc.kernels`), the solvers behind one
protocol (:mod:`~hlip.wbc.solvers`) and the ``wbc.*`` config node (:mod:`~hlip.wbc.config`).
"""
