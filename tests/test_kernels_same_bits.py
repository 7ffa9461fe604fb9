"""The QP build's compiled kernels give the floats of their one-term-at-a-time forms bit for bit.

Issue 12's twelfth round rewrote the inner loops of :func:`hlip.wbc.kernels.ldl_solve_t` (the
``L^-T`` step by the factor's transpose, four nonzeros per pass), :func:`~hlip.wbc.kernels.
cholesky_solve`, ``_project_rows``, ``_sparse_rows_times`` and ``_cost_rows``'s Gram matrix (several
independent sums advanced together) without changing any sum's order. These tests hold each kernel
to a plain-Python transcription of the form before (Python floats are IEEE doubles and numba runs
without fast-math, so the same operations in the same order give the same bits), on data with exact
zeros, negative zeros and, for the triangular solve, MuJoCo's own factor of Cassie's mass matrix
(also checked against ``mj_solveM``).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hlip.robots.cassie import load_model
from hlip.wbc import kernels


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


def _data(rng: np.random.Generator, shape: tuple[int, ...], zeros: float = 0.3) -> np.ndarray:
    x = rng.standard_normal(shape)
    x[rng.random(shape) < zeros] = 0.0
    x.flat[0] = -0.0
    return x


def _ldl_reference(qLD, dinv, rownnz, rowadr, colind, XT):
    nv, k = XT.shape
    for i in range(nv - 1, 0, -1):  # mj_solveLD's order, one nonzero at a time
        for q in range(rowadr[i], rowadr[i] + rownnz[i] - 1):
            j = colind[q]
            for c in range(k):
                XT[j, c] -= qLD[q] * XT[i, c]
    for i in range(nv):
        for c in range(k):
            XT[i, c] *= dinv[i]
    for i in range(1, nv):
        for q in range(rowadr[i], rowadr[i] + rownnz[i] - 1):
            j = colind[q]
            for c in range(k):
                XT[i, c] -= qLD[q] * XT[j, c]


@pytest.fixture(scope="module")
def cassie_factor():
    model = load_model()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    data.qpos[:] = model.qpos0
    data.qpos[7:] += 0.1 * rng.standard_normal(model.nq - 7)
    mujoco.mj_forward(model, data)
    return model, data


def test_ldl_solve_is_mj_solveLD_order_bit_for_bit(cassie_factor):
    model, data = cassie_factor
    m = model
    structure = kernels.mass_structure(m.M_rownnz, m.M_rowadr, m.M_colind)
    assert structure.shape[0] == 3 * m.nM + m.nv + 1  # the transpose appended
    rng = np.random.default_rng(0)
    for k in (1, 3, 30, 35):
        X0 = _data(rng, (m.nv, k))
        XT = X0.copy()
        kernels.ldl_solve_t(data.qLD, data.qLDiagInv, structure, XT)
        ref = X0.copy()
        _ldl_reference(data.qLD, data.qLDiagInv, m.M_rownnz, m.M_rowadr, m.M_colind, ref)
        assert np.array_equal(_bits(XT), _bits(ref)), k
        solved = np.empty((k, m.nv))
        mujoco.mj_solveM(m, data, solved, np.ascontiguousarray(X0.T))
        assert np.allclose(XT.T, solved, rtol=1e-10, atol=1e-12), k


def _cholesky_reference(S, lam, nh, nr):
    for j in range(nh):
        s = S[j, j]
        for q in range(j):
            s -= S[j, q] * S[j, q]
        d = float(np.sqrt(s))
        S[j, j] = d
        for i in range(j + 1, nh):
            s = S[i, j]
            for q in range(j):
                s -= S[i, q] * S[j, q]
            S[i, j] = s / d
    for i in range(nh):
        for q in range(i):
            for c in range(nr):
                lam[i, c] -= S[i, q] * lam[q, c]
        for c in range(nr):
            lam[i, c] /= S[i, i]
    for i in range(nh - 1, -1, -1):
        for q in range(i + 1, nh):
            for c in range(nr):
                lam[i, c] -= S[q, i] * lam[q, c]
        for c in range(nr):
            lam[i, c] /= S[i, i]


@pytest.mark.parametrize("nh", [1, 3, 4, 5, 14])
def test_cholesky_solve_bit_for_bit(nh):
    rng = np.random.default_rng(nh)
    G = _data(rng, (nh, nh + 3), zeros=0.2)
    S0 = G @ G.T + 0.1 * np.eye(nh)
    lam0 = _data(rng, (nh, 21))
    S, lam = S0.copy(), lam0.copy()
    kernels.cholesky_solve(S, lam, nh, 21)
    Sr, lr = S0.copy(), lam0.copy()
    _cholesky_reference(Sr, lr, nh, 21)
    assert np.array_equal(_bits(np.tril(S)), _bits(np.tril(Sr)))
    assert np.array_equal(_bits(lam), _bits(lr))
    assert np.allclose(S0 @ lam, lam0, atol=1e-9)


def test_row_products_bit_for_bit():
    rng = np.random.default_rng(7)
    for rows, nv, k, nh in ((7, 32, 35, 14), (5, 9, 4, 3), (3, 6, 8, 1)):
        G = _data(rng, (rows, nv), zeros=0.6)
        XT = _data(rng, (nv, k))
        out = np.empty((rows, k))
        kernels._sparse_rows_times(G, XT, out)
        ref = np.zeros((rows, k))
        for i in range(rows):
            for j in range(nv):
                if G[i, j] != 0.0:
                    for c in range(k):
                        ref[i, c] += G[i, j] * XT[j, c]
        assert np.array_equal(_bits(out), _bits(ref))
        nr = k - nh
        lam = _data(rng, (nh, nr))
        proj = np.empty((rows, nr))
        kernels._project_rows(out, lam, proj)
        ref2 = out[:, :nr].copy()
        for i in range(rows):
            for q in range(nh):
                for c in range(nr):
                    ref2[i, c] += out[i, nr + q] * lam[q, c]
        assert np.array_equal(_bits(proj), _bits(ref2))


@pytest.mark.parametrize(("ny", "n"), [(7, 21), (9, 16), (2, 3)])
def test_cost_rows_gram_bit_for_bit(ny, n):
    rng = np.random.default_rng(n)
    Ay = _data(rng, (ny, n))
    by, e, edot = rng.standard_normal(ny), rng.standard_normal(ny), rng.standard_normal(ny)
    eps, w = 0.1 + rng.random(ny), rng.random(ny)
    diag = rng.random(n)
    F = _data(rng, (4, n))
    H, g, C = np.empty((n, n)), np.empty(n), np.empty((5, n))
    scalars = (0.5, 1.0, 0.2, 0.7, 0.3)  # slack_linear, P11, P12, P22, c3
    kernels._cost_rows(Ay, by, e, edot, eps, w, diag, *scalars, F, 1.0, H, g, C, np.empty(2 * ny))
    ref = np.empty((n, n))
    for a in range(n):
        for c in range(a, n):
            s = 0.0
            for i in range(ny):
                s += w[i] * Ay[i, a] * Ay[i, c]
            ref[a, c] = ref[c, a] = s
        ref[a, a] += diag[a]
    assert np.array_equal(_bits(H), _bits(ref))
