"""The compiled dual active-set solver (hlip.wbc.solvers.dual_active_set) on random strictly convex QPs.

The equalities enter in one Householder factorization (``_eliminate_equalities``); these tests check
the answer against the KKT conditions (stationarity with nonnegative inequality multipliers,
feasibility, complementarity), the equality-only case against the KKT system solved by numpy, and
that dependent equality rows are reported as infeasible.
"""

from __future__ import annotations

import numpy as np
import pytest

from hlip.wbc.solvers.dual_active_set import INFEASIBLE, SOLVED, solve_dense_qp

INF = 1e20


def _problem(rng: np.random.Generator, n: int, ne: int, ni: int):
    G = rng.standard_normal((n, n))
    H = G @ G.T + 0.5 * np.eye(n)
    g = rng.standard_normal(n) * 3.0
    A = rng.standard_normal((ne, n))
    b = rng.standard_normal(ne)
    C = rng.standard_normal((ni, n))
    lo = np.full(ni, -INF)
    u = rng.uniform(0.0, 1.0, ni)  # C z <= u: z = 0 is strictly inside
    lo[: ni // 2] = -rng.uniform(0.0, 1.0, ni // 2)
    lb = np.full(n, -2.0)
    ub = np.full(n, 2.0)
    lb[0], ub[1] = -INF, INF
    return H, g, A, b, C, lo, u, lb, ub


def _kkt_check(H, g, A, b, C, lo, u, lb, ub, z, tol=1e-7):
    n = z.shape[0]
    rows, c, is_eq = [], [], []
    for i in range(A.shape[0]):
        rows.append(A[i]), c.append(b[i]), is_eq.append(True)
    for i in range(C.shape[0]):
        if u[i] < 1e19:
            rows.append(-C[i]), c.append(-u[i]), is_eq.append(False)
        if lo[i] > -1e19:
            rows.append(C[i]), c.append(lo[i]), is_eq.append(False)
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        if ub[j] < 1e19:
            rows.append(-e), c.append(-ub[j]), is_eq.append(False)
        if lb[j] > -1e19:
            rows.append(e), c.append(lb[j]), is_eq.append(False)
    N, c, is_eq = np.array(rows), np.array(c), np.array(is_eq)
    slack = N @ z - c
    assert np.all(np.abs(slack[is_eq]) < tol)
    assert np.all(slack[~is_eq] > -tol)
    act = is_eq | (np.abs(slack) < tol)
    lam, *_ = np.linalg.lstsq(N[act].T, H @ z + g, rcond=None)
    assert np.linalg.norm(N[act].T @ lam - (H @ z + g)) < 1e-6 * (1.0 + np.linalg.norm(g))
    assert np.all(lam[~is_eq[act]] > -1e-6)


@pytest.mark.parametrize("seed", range(12))
def test_kkt_point_with_equalities_and_inequalities(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, ne, ni = 21, 10 if seed % 2 else 5, 12
    H, g, A, b, C, lo, u, lb, ub = _problem(rng, n, ne, ni)
    b *= 0.05  # keep the equalities' set inside the bounds
    z, status, it = solve_dense_qp(H, g, A, b, C, lo, u, lb, ub, 1e-9, 200)
    assert status == SOLVED
    assert it >= ne
    _kkt_check(H, g, A, b, C, lo, u, lb, ub, z)


def test_equality_only_matches_the_kkt_system() -> None:
    rng = np.random.default_rng(7)
    n, ne = 16, 5
    H, g, A, b, *_ = _problem(rng, n, ne, 0)
    none = np.empty((0, n))
    z, status, it = solve_dense_qp(
        H, g, A, b, none, np.empty(0), np.empty(0), np.full(n, -INF), np.full(n, INF), 1e-9, 200
    )
    K = np.block([[H, A.T], [A, np.zeros((ne, ne))]])
    ref = np.linalg.solve(K, np.concatenate([-g, b]))[:n]
    assert status == SOLVED and it == ne
    np.testing.assert_allclose(z, ref, rtol=0, atol=1e-10 * (1.0 + np.abs(ref).max()))


def test_dependent_equalities_are_infeasible() -> None:
    rng = np.random.default_rng(3)
    n = 8
    H, g, A, b, *_ = _problem(rng, n, 3, 0)
    A[2] = 2.0 * A[0] - A[1]  # in the span of the first two rows
    none = np.empty((0, n))
    _, status, _ = solve_dense_qp(
        H, g, A, b, none, np.empty(0), np.empty(0), np.full(n, -INF), np.full(n, INF), 1e-9, 200
    )
    assert status == INFEASIBLE
