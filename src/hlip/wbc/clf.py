"""Rapidly exponentially stabilizing control Lyapunov function (RES-CLF) of the output dynamics.

Each output error obeys a double integrator ``e_ddot = mu``. With ``eta = [e / eps, e_dot]`` the
continuous algebraic Riccati equation (CARE) ``F^T P + P F - P G G^T P + Q = 0`` (F = [[0, 1], [0, 0]],
G = [0, 1]^T, Q = I) gives P, and ``V = sum_i eta_i^T P eta_i`` satisfies

    Vdot = sum_i (1/eps_i) eta_i^T (F^T P + P F) eta_i + (2 eta_i^T P G) mu_i

The CLF condition is ``Vdot <= -c3 sum_i V_i / eps_i + delta`` with ``c3 = lambda_min(Q) / lambda_max(P)``
(per-output eps_i; summing the per-output conditions bounds Vdot by -(c3 / max eps) V). It is always
feasible for the unconstrained system with ``mu_i = -(1/eps_i) G^T P eta_i``, the PD law
``mu = -e / eps^2 - sqrt(3) e_dot / eps`` (the LQR law of the CARE).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from hlip.wbc import kernels

__all__ = ["ClfTerms", "care_solution", "clf_terms"]

FloatArray = NDArray[np.float64]


@cache
def care_solution() -> tuple[FloatArray, float]:
    """P of the CARE for one double integrator with Q = I, R = 1, and ``c3 = 1 / lambda_max(P)``."""
    F = np.array([[0.0, 1.0], [0.0, 0.0]])
    G = np.array([[0.0], [1.0]])
    P = scipy.linalg.solve_continuous_are(F, G, np.eye(2), np.eye(1))
    return P, float(1.0 / np.linalg.eigvalsh(P).max())


@dataclass(frozen=True)
class ClfTerms:
    """CLF quantities at one tick: ``V``, ``LfV``, ``LgV`` (per output, multiplies mu), the decay
    ``c3 sum V_i / eps_i`` and the PD reference ``mu_pd`` (the CARE's LQR law)."""

    V: float
    LfV: float
    LgV: FloatArray
    decay: float
    mu_pd: FloatArray


def clf_terms(e: FloatArray, edot: FloatArray, eps: FloatArray) -> ClfTerms:
    """CLF terms for output errors ``e``, ``edot`` and per-output convergence parameters ``eps`` [s]."""
    P, c3 = care_solution()
    V, LfV, decay, LgV, mu_pd = kernels.clf_rows(
        np.asarray(e, float), np.asarray(edot, float), np.asarray(eps, float),
        float(P[0, 0]), float(P[0, 1]), float(P[1, 1]), c3,
    )  # fmt: skip
    return ClfTerms(V=float(V), LfV=float(LfV), LgV=LgV, decay=float(decay), mu_pd=mu_pd)
