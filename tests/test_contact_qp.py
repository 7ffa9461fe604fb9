"""The dual active set with the contact equalities eliminated
(hlip.wbc.solvers.dual_active_set.solve_contact_qp) on random strictly convex QPs of the CLF-QP's
shape ``z = [x; f; s]``, ``A z = b`` with an invertible f block: the same answer as the general
method (a unique KKT point), the KKT conditions, the fallback when the f block is singular, and the
infeasible and non-convex cases."""

from __future__ import annotations

import numpy as np
import pytest

from hlip.wbc.solvers.dual_active_set import (
    INFEASIBLE,
    NOT_CONVEX,
    SOLVED,
    solve_contact_qp,
    solve_dense_qp,
)

INF = 1e20


def _problem(rng: np.random.Generator, nx: int, ne: int, ns: int, ni: int):
    n = nx + ne + ns
    G = rng.standard_normal((n, n))
    H = G @ G.T + 0.5 * np.eye(n)
    g = rng.standard_normal(n) * 3.0
    A = rng.standard_normal((ne, n))
    A[:, nx : nx + ne] += 3.0 * np.eye(ne)  # the f block: well conditioned
    b = rng.standard_normal(ne) * 0.3
    C = rng.standard_normal((ni, n))
    C[: ni // 2, :nx] = 0.0  # friction-like rows: on the forces only
    C[: ni // 2, nx + ne :] = 0.0
    lo = np.full(ni, -INF)
    u = rng.uniform(0.5, 1.5, ni)
    lo[ni // 2 :] = -rng.uniform(0.5, 1.5, ni - ni // 2)
    lb = np.full(n, -1.0)
    ub = np.full(n, 1.0)
    lb[nx], ub[nx + 1] = -INF, INF  # one-sided force bounds
    ub[-1] = INF
    return H, g, A, b, C, lo, u, lb, ub


def _kkt_residuals(H, g, A, b, C, lo, u, lb, ub, z):
    rows, c, eq = [A], [b], [np.ones(A.shape[0], bool)]
    for i in range(C.shape[0]):
        if u[i] < 1e19:
            rows.append(-C[i : i + 1]), c.append(-u[i : i + 1]), eq.append(np.zeros(1, bool))
        if lo[i] > -1e19:
            rows.append(C[i : i + 1]), c.append(lo[i : i + 1]), eq.append(np.zeros(1, bool))
    E = np.eye(z.shape[0])
    for j in range(z.shape[0]):
        if ub[j] < 1e19:
            rows.append(-E[j : j + 1]), c.append(-ub[j : j + 1]), eq.append(np.zeros(1, bool))
        if lb[j] > -1e19:
            rows.append(E[j : j + 1]), c.append(lb[j : j + 1]), eq.append(np.zeros(1, bool))
    N, cc, is_eq = np.vstack(rows), np.concatenate(c), np.concatenate(eq)
    slack = N @ z - cc
    act = is_eq | (np.abs(slack) < 1e-7)
    lam, *_ = np.linalg.lstsq(N[act].T, H @ z + g, rcond=None)
    stat = np.linalg.norm(N[act].T @ lam - (H @ z + g))
    return np.abs(slack[is_eq]).max(), -min(0.0, slack[~is_eq].min()), stat, lam[~is_eq[act]].min(initial=0.0)


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("shape", [(10, 5, 1, 7), (10, 10, 1, 13), (4, 3, 2, 5)])
def test_same_answer_as_the_general_method(seed: int, shape: tuple[int, int, int, int]) -> None:
    nx, ne, ns, ni = shape
    p = _problem(np.random.default_rng(seed), nx, ne, ns, ni)
    z, status, it = solve_contact_qp(*p, nx, 1e-10, 200)
    z_ref, status_ref, _ = solve_dense_qp(*p, 1e-10, 200)
    assert status_ref == SOLVED  # the random problems are feasible (z = 0 is near the inside)
    assert status == SOLVED and it >= ne
    np.testing.assert_allclose(z, z_ref, rtol=0.0, atol=1e-9 * max(1.0, np.abs(z_ref).max()))
    eq, viol, stat, lam_min = _kkt_residuals(*p, z)
    assert eq < 1e-10 and viol < 1e-10
    assert stat < 1e-8 * (1.0 + np.linalg.norm(p[1])) and lam_min > -1e-8


def test_singular_force_block_falls_back_to_the_general_method() -> None:
    """An f block of rank ne - 1 (the forces are not fixed): the general method's answer."""
    nx, ne, ns = 6, 3, 1
    p = list(_problem(np.random.default_rng(3), nx, ne, ns, 4))
    A = p[2]
    A[:, nx : nx + ne] = 0.0
    A[:, nx : nx + ne - 1] = np.random.default_rng(4).standard_normal((ne, ne - 1))
    z, status, _ = solve_contact_qp(*p, nx, 1e-10, 200)
    z_ref, status_ref, _ = solve_dense_qp(*p, 1e-10, 200)
    assert status == status_ref == SOLVED
    np.testing.assert_array_equal(z, z_ref)


def test_infeasible_and_not_convex() -> None:
    nx, ne, ns = 6, 3, 1
    H, g, A, b, C, lo, u, lb, ub = _problem(np.random.default_rng(5), nx, ne, ns, 4)
    b = b + 50.0  # the forces would need |f| ~ 17 > 1 with |x| <= 1: beyond the bounds
    _, status, _ = solve_contact_qp(H, g, A, b, C, lo, u, lb, np.full_like(ub, 1.0), nx, 1e-10, 200)
    assert status == INFEASIBLE
    lb2 = lb.copy()
    lb2[nx] = -1.0
    _, status, _ = solve_contact_qp(H, g, A, b, C, lo, u, lb2, np.full_like(ub, 1.0), nx, 1e-10, 200)
    assert status == INFEASIBLE
    z, status, _ = solve_contact_qp(-H, g, A, b, C, lo, u, lb, ub, nx, 1e-10, 200)
    assert status == NOT_CONVEX and np.isnan(z).all()
