"""Compiled (numba) kernels of the whole-body QP: robot-agnostic dense algebra of one tick.

The Schur complement of the holonomic constraints (:func:`schur_maps`), the RES-CLF rows of the
outputs (:func:`clf_rows`, seed Eq. (15)-(16)) and the CLF-QP matrices (:func:`qp_assemble`). Written
with numpy the tick is dominated by per-call overhead; these loops are compiled by numba
(``cache=True``: once per machine, then loaded from ``__pycache__``). Checked against the numpy
reference paths in tests/test_cassie_qp.py and tests/test_cassie_kernels.py.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = [
    "build_work_size",
    "cached_on_disk",
    "cholesky_column",
    "cholesky_solve",
    "clf_rows",
    "clf_rows_into",
    "contact_work_size",
    "ldl_solve_t",
    "mass_structure",
    "qp_assemble",
    "schur_assemble",
    "schur_maps",
    "solve_work_size",
    "work_size",
]


def build_work_size(nr: int, nh: int, ny: int, nc: int) -> int:
    """Entries of the float work array :func:`schur_assemble` needs (``nr`` right-hand-side rows,
    ``nh`` holonomic rows, ``ny`` outputs, ``nc`` contact rows): the rows'
    projections ``G X^T``, the Schur system, the output rows ``Ay``, ``by`` and the CLF rows; also
    enough for :func:`schur_maps` and :func:`qp_assemble`."""
    k = nr + nh
    return (nh + ny + nc) * k + nh * nh + ny * nr + 3 * ny


def solve_work_size(n: int, ne: int, ni: int) -> int:
    """Entries of the float work array of the dual active set's solve
    (:func:`hlip.wbc.solvers.dual_active_set.solve_dense_qp_into`; here so that the problem's
    buffers in :mod:`hlip.wbc.qp` can size it) for ``n`` variables, ``ne`` equality rows and ``ni``
    two-sided rows of ``C``: at most ``m = ne + 2 ni + 2 n`` constraints, their rows, right-hand
    sides, norms and flags, the factors, the active set and the vectors."""
    m = ne + 2 * ni + 2 * n
    return m * n + 4 * m + 3 * n * n + 8 * n + 1 + ne * n + 2 * n + ne


def contact_work_size(n: int, ne: int, ni: int) -> int:
    """Entries of the float work array of the dual active set's solve with the contact equalities
    eliminated (:func:`hlip.wbc.solvers.dual_active_set.solve_contact_qp_into`) for ``n``
    variables, ``ne`` equalities fixing ``ne`` of them and ``ni`` two-sided rows of ``C``: the
    elimination ``[A_f | -A_o | b]``, the reduced ``H T``, ``H_r``, ``g_r``, at most ``m = 2 ni + 2 n``
    reduced rows, and the dual method's work on ``n - ne`` variables."""
    nr, m = n - ne, 2 * ni + 2 * n
    w1 = nr + 1
    reduction = ne * (n + 1) + (n + nr) * w1 + nr * nr + 3 * nr + 1 + m * (nr + 2)
    return reduction + 3 * nr * nr + 10 * nr + 1 + 2 * m  # + the dual method's


def work_size(nu: int, nc: int, nh: int, ny: int, ni: int) -> int:
    """Entries of the work array of the whole compiled build + solve
    (:func:`hlip.wbc.solvers.dual_active_set.build_solve`): the build's (:func:`build_work_size`)
    then the solve's (the larger of :func:`solve_work_size` and :func:`contact_work_size`: the
    solve with the contact rows eliminated falls back to the general one), for ``nu`` torques,
    ``nc`` contact rows, ``nh`` holonomic rows, ``ny`` outputs and ``ni`` rows of ``C``."""
    n = nu + nc + 1
    return build_work_size(n, nh, ny, nc) + max(solve_work_size(n, nc, ni), contact_work_size(n, nc, ni))


def cached_on_disk() -> bool | None:
    """Whether numba's on-disk cache holds every kernel of this module compiled for this source,
    numba and CPU (None when it cannot tell; :func:`hlip.numba_cache.cached_on_disk`)."""
    kernels = (
        ldl_solve_t,
        cholesky_solve,
        _project_rows,
        schur_maps,
        clf_rows,
        clf_rows_into,
        qp_assemble,
        _cost_rows,
    )
    return numba_cache.cached_on_disk((*kernels, _sparse_rows_times, schur_assemble))


def mass_structure(
    rownnz: NDArray[np.integer], rowadr: NDArray[np.integer], colind: NDArray[np.integer]
) -> NDArray[np.int64]:
    """The sparsity of MuJoCo's factor ``qLD`` (``MjModel.M_rownnz``, ``M_rowadr``, ``M_colind``:
    per DOF row its columns, ascending, the diagonal last) as one int64 array
    ``[rownnz, rowadr, colind, colptr, colrow, colq]`` for :func:`ldl_solve_t`: after MuJoCo's row
    layout its transpose, per column ``j`` (``colptr[j]:colptr[j + 1]``, ``nv + 1`` pointers) the rows
    ``i > j`` of its off-diagonal nonzeros, descending, and their positions ``q`` in ``qLD`` (``nM -
    nv`` each; the length, ``3 nM + nv + 1``, gives ``nM``)."""
    nv = len(rownnz)
    cols: list[list[tuple[int, int]]] = [[] for _ in range(nv)]
    for i in range(nv - 1, 0, -1):
        for q in range(int(rowadr[i]), int(rowadr[i]) + int(rownnz[i]) - 1):
            cols[int(colind[q])].append((i, q))
    colptr = np.cumsum([0] + [len(c) for c in cols])
    colrow = [i for c in cols for i, _ in c]
    colq = [q for c in cols for _, q in c]
    parts = (rownnz, rowadr, colind, colptr, np.array(colrow, dtype=np.int64), np.array(colq, dtype=np.int64))
    return np.ascontiguousarray(np.concatenate(parts), dtype=np.int64)


# ------------------------------------------------------------------ QP
@njit(cache=True, error_model="numpy")
def ldl_solve_t(qLD, dinv, structure, XT):  # pragma: no cover (compiled)
    """``XT <- M^-1 XT`` for the columns of ``XT`` (nv, k), with ``M = L^T D L`` factored by MuJoCo
    (``MjData.qLD`` in the CSR layout of :func:`mass_structure`: row ``i`` holds ``L[i, :i]``'s
    nonzeros, ``L`` unit lower triangular with the tree's sparsity, then ``D[i]``; ``dinv`` =
    ``qLDiagInv``): ``L^-T``, ``D^-1``, ``L^-1`` as ``mj_solveLD`` does, but each step on all ``k``
    right-hand sides at once (the inner loops run along a row of ``XT``: the ~30 right-hand sides of
    a tick in one pass over the factor instead of one ``mj_solveM`` row each). The ``L^-T`` step by
    the factor's transpose (in ``structure``) and both triangular steps four nonzeros per pass over a
    row of ``XT``, every entry's operations in ``mj_solveLD``'s order: the same floats (issue 12,
    twelfth round)."""
    nv, k = XT.shape
    nM = (structure.shape[0] - nv - 1) // 3
    cp = 2 * nv + nM  # the transpose's pointers (mass_structure)
    cr = cp + nv + 1
    cq = cr + nM - nv
    # XT <- L^-T XT, by rows j descending: row j pulls its descendants' rows i (descending), four at a
    # time: XT[j] - L[i0, j] XT[i0] - L[i1, j] XT[i1] - ..., each entry's subtractions in the order in
    # which row i's pass pushes them (i descending), on the same final rows XT[i]: the same floats
    for j in range(nv - 2, -1, -1):
        p, e = structure[cp + j], structure[cp + j + 1]
        while p + 3 < e:
            i0, i1 = structure[cr + p], structure[cr + p + 1]
            i2, i3 = structure[cr + p + 2], structure[cr + p + 3]
            a0, a1 = qLD[structure[cq + p]], qLD[structure[cq + p + 1]]
            a2, a3 = qLD[structure[cq + p + 2]], qLD[structure[cq + p + 3]]
            for c in range(k):
                XT[j, c] = (((XT[j, c] - a0 * XT[i0, c]) - a1 * XT[i1, c]) - a2 * XT[i2, c]) - a3 * XT[i3, c]
            p += 4
        while p < e:
            i0 = structure[cr + p]
            a0 = qLD[structure[cq + p]]
            for c in range(k):
                XT[j, c] -= a0 * XT[i0, c]
            p += 1
    for i in range(nv):  # XT <- D^-1 XT
        a = dinv[i]
        for c in range(k):
            XT[i, c] *= a
    for i in range(1, nv):  # XT <- L^-1 XT, four nonzeros of row i at a time (in their order)
        q = structure[nv + i]
        e = q + structure[i] - 1
        while q + 3 < e:
            j0, j1 = structure[2 * nv + q], structure[2 * nv + q + 1]
            j2, j3 = structure[2 * nv + q + 2], structure[2 * nv + q + 3]
            a0, a1, a2, a3 = qLD[q], qLD[q + 1], qLD[q + 2], qLD[q + 3]
            for c in range(k):
                XT[i, c] = (((XT[i, c] - a0 * XT[j0, c]) - a1 * XT[j1, c]) - a2 * XT[j2, c]) - a3 * XT[j3, c]
            q += 4
        while q < e:
            j0 = structure[2 * nv + q]
            a0 = qLD[q]
            for c in range(k):
                XT[i, c] -= a0 * XT[j0, c]
            q += 1


@njit(cache=True, error_model="numpy")
def cholesky_column(A, L, j, n, d):  # pragma: no cover (compiled)
    """Rows ``j + 1 .. n - 1`` of column ``j`` of the Cholesky factor ``L`` of ``A = L L^T`` (its
    columns before ``j`` and ``L[j, j] = d`` done): ``L[i, j] = (A[i, j] - L[i, 0] L[j, 0] - ...
    - L[i, j-1] L[j, j-1]) / d``, the subtractions in the order of the columns, four rows' sums
    advanced together (the floats of one row at a time). ``A`` may be ``L`` (in place). The
    factor of :func:`cholesky_solve` and of the dual method's ``H``
    (:mod:`hlip.wbc.solvers.dual_method`)."""
    i = j + 1
    while i + 3 < n:
        s0, s1, s2, s3 = A[i, j], A[i + 1, j], A[i + 2, j], A[i + 3, j]
        for q in range(j):
            a = L[j, q]
            s0 -= L[i, q] * a
            s1 -= L[i + 1, q] * a
            s2 -= L[i + 2, q] * a
            s3 -= L[i + 3, q] * a
        L[i, j], L[i + 1, j], L[i + 2, j], L[i + 3, j] = s0 / d, s1 / d, s2 / d, s3 / d
        i += 4
    while i < n:
        s = A[i, j]
        for q in range(j):
            s -= L[i, q] * L[j, q]
        L[i, j] = s / d
        i += 1


@njit(cache=True, error_model="numpy")
def cholesky_solve(S, lam, nh, nr):  # pragma: no cover (compiled)
    """``S = L L^T`` in place (the lower triangle of the symmetric positive definite ``S``, nh x nh),
    then ``L L^T lam = lam`` in place for all ``nr`` columns at once (forward then backward
    substitution by row operations: the inner loops run along ``lam``'s contiguous rows). The
    Schur system of :func:`schur_maps` and :func:`schur_assemble`, and the closed chain's damped
    least-squares operator (:func:`hlip.robots.cassie.chain_kernels.dls_operator_into`)."""
    for j in range(nh):
        s = S[j, j]
        for q in range(j):
            s -= S[j, q] * S[j, q]
        d = np.sqrt(s)
        S[j, j] = d
        cholesky_column(S, S, j, nh, d)
    # the substitutions four terms per pass over a row of lam, each entry's subtractions in the
    # order of q (the same floats as one term at a time)
    for i in range(nh):
        q = 0
        while q + 3 < i:
            a0, a1, a2, a3 = S[i, q], S[i, q + 1], S[i, q + 2], S[i, q + 3]
            for c in range(nr):
                lam[i, c] = (
                    ((lam[i, c] - a0 * lam[q, c]) - a1 * lam[q + 1, c]) - a2 * lam[q + 2, c]
                ) - a3 * lam[q + 3, c]
            q += 4
        while q < i:
            a = S[i, q]
            for c in range(nr):
                lam[i, c] -= a * lam[q, c]
            q += 1
        d = S[i, i]
        for c in range(nr):
            lam[i, c] /= d
    for i in range(nh - 1, -1, -1):
        q = i + 1
        while q + 3 < nh:
            a0, a1, a2, a3 = S[q, i], S[q + 1, i], S[q + 2, i], S[q + 3, i]
            for c in range(nr):
                lam[i, c] = (
                    ((lam[i, c] - a0 * lam[q, c]) - a1 * lam[q + 1, c]) - a2 * lam[q + 2, c]
                ) - a3 * lam[q + 3, c]
            q += 4
        while q < nh:
            a = S[q, i]
            for c in range(nr):
                lam[i, c] -= a * lam[q, c]
            q += 1
        d = S[i, i]
        for c in range(nr):
            lam[i, c] /= d


@njit(cache=True, error_model="numpy")
def schur_maps(X, Jh, jdqd_h, nr, qdd, lam, work):
    """Schur complement on the holonomic rows: from ``X = Y M^-1`` with ``Y = [R; Jh]`` (``R`` the nr
    right-hand-side rows) writes ``qdd`` (nv, nr) and ``lam`` (nh, nr) with
    ``(Jh M^-1 Jh^T) lam = -Jh M^-1 R^T - Jhdot qd e_last`` and ``qdd = M^-1 (R^T + Jh^T lam)``.

    Loops over the nonzeros of ``Jh`` (the loop rows touch a few joints, the spring rows one), the
    symmetric positive definite ``Jh M^-1 Jh^T`` by Cholesky: no BLAS / LAPACK call and no array
    returned to Python (writing into ``qdd`` and ``lam`` avoids boxing new arrays). ``work``: at
    least ``nh * (nh + nr)`` floats (the Schur system and its right-hand sides: nothing allocated)."""
    nh, nv = Jh.shape
    S = work[: nh * nh].reshape((nh, nh))
    rhs = work[nh * nh : nh * (nh + nr)].reshape((nh, nr))
    S[:] = 0.0
    rhs[:] = 0.0
    for i in range(nh):
        for j in range(nv):
            a = Jh[i, j]
            if a == 0.0:
                continue
            for k in range(nh):
                S[i, k] += a * X[nr + k, j]
            for k in range(nr):
                rhs[i, k] -= a * X[k, j]
        rhs[i, nr - 1] -= jdqd_h[i]
    # L L^T lam = rhs (the Cholesky factor in S's lower triangle; S is symmetric)
    for i in range(nh):
        for c in range(nr):
            lam[i, c] = rhs[i, c]
    cholesky_solve(S, lam, nh, nr)
    for j in range(nv):
        for c in range(nr):
            qdd[j, c] = X[c, j]
        for i in range(nh):
            x = X[nr + i, j]
            for c in range(nr):
                qdd[j, c] += x * lam[i, c]


@njit(cache=True, error_model="numpy")
def clf_rows(e, edot, eps, P11, P12, P22, c3):
    """:func:`clf_rows_into` into new arrays ``LgV``, ``mu_pd``; returns (V, LfV, decay, LgV, mu_pd)."""
    LgV = np.empty(e.shape[0])
    mu_pd = np.empty(e.shape[0])
    V, LfV, decay = clf_rows_into(e, edot, eps, P11, P12, P22, c3, LgV, mu_pd)
    return V, LfV, decay, LgV, mu_pd


@njit(cache=True, error_model="numpy")
def clf_rows_into(e, edot, eps, P11, P12, P22, c3, LgV, mu_pd):
    """RES-CLF terms of the outputs (clf.py): per output ``eta_i = [e_i / eps_i, edot_i]``,
    ``V = sum eta^T P eta``, ``LfV = sum 2 edot_i (P eta)_1 / eps_i``, ``LgV_i = 2 (P eta)_2``, the decay
    ``c3 sum V_i / eps_i`` and the PD reference ``mu_pd_i = -(P eta)_2 / eps_i``.

    Writes ``LgV`` and ``mu_pd`` (ny,); returns (V, LfV, decay)."""
    ny = e.shape[0]
    V = 0.0
    LfV = 0.0
    decay = 0.0
    for i in range(ny):
        inv = 1.0 / eps[i]
        n1 = e[i] * inv
        di = edot[i]
        a = P12 * n1 + P22 * di  # (P eta)_2
        bb = P11 * n1 + P12 * di  # (P eta)_1
        Vi = n1 * bb + di * a
        V += Vi
        LfV += 2.0 * di * bb * inv
        decay += Vi * inv
        LgV[i] = 2.0 * a
        mu_pd[i] = -a * inv
    return V, LfV, c3 * decay


@njit(cache=True, error_model="numpy")
def qp_assemble(
    qdd,
    lam,
    Jy,
    jdqd_y,
    yddd,
    Jc,
    jdqd_c,
    e,
    edot,
    eps,
    w_out,
    diag,
    slack_linear,
    P11,
    P12,
    P22,
    c3,
    F,
    pd_reference,
    H,
    g,
    A,
    b,
    C,
    q0,
    l0,
    work,
):
    """CLF-QP matrices from the affine maps ``qdd = qdd[:, :-1] z + qdd[:, -1]`` (and ``lam``) of
    ``z = [tau, f, delta]`` (the slack column holds the offsets; zeroed on return).

    Output error accelerations ``mu = Ay z + by`` (``Ay = Jy qdd``, ``by = Jy q0 + Jdot_y qd - yddot_d``);
    contact rows ``A z = b`` (``Jc qdd = -Jdot_c qd``); the CLF terms from :func:`clf_rows`;
    cost ``|W^1/2 (mu - pd_reference mu_pd)|^2 + z^T diag z`` (+ ``slack_linear`` delta; ``pd_reference``
    1: tracking of the CLF's own LQR law, 0: output effort ``|W^1/2 mu|^2``, the CLF row drives the
    outputs); inequality rows ``C = [F; LgV Ay - e_delta]`` with the CLF row's upper bound ``u_clf``.

    Writes H (n, n), g (n,), A (nc, n), b (nc,), C (nf + 1, n), q0 (nv,), l0 (nh,) (the outputs,
    so that no array is boxed for Python); returns (u_clf, V). ``work``: at least ``ny * (n + 3)``
    floats (``Ay``, ``by`` and the CLF rows: nothing allocated). Loops over the nonzeros of the
    output and contact Jacobians (no BLAS call: at these sizes its per-call overhead is most of the
    cost).
    """
    n = qdd.shape[1]
    nv, nh = qdd.shape[0], lam.shape[0]
    ny, nc = Jy.shape[0], Jc.shape[0]
    for j in range(nv):
        q0[j] = qdd[j, n - 1]
    for j in range(nh):
        l0[j] = lam[j, n - 1]
    Ay = work[: ny * n].reshape((ny, n))
    by = work[ny * n : ny * (n + 1)]
    Ay[:] = 0.0
    for i in range(ny):
        for j in range(nv):
            a = Jy[i, j]
            if a != 0.0:
                for k in range(n):
                    Ay[i, k] += a * qdd[j, k]
    for i in range(ny):
        by[i] = Ay[i, n - 1] + jdqd_y[i] - yddd[i]
        Ay[i, n - 1] = 0.0
    A[:] = 0.0
    for i in range(nc):
        for j in range(nv):
            a = Jc[i, j]
            if a != 0.0:
                for k in range(n):
                    A[i, k] += a * qdd[j, k]
        b[i] = -(A[i, n - 1] + jdqd_c[i])
        A[i, n - 1] = 0.0
    qdd[:, n - 1] = 0.0
    lam[:, n - 1] = 0.0
    return _cost_rows(
        Ay, by, e, edot, eps, w_out, diag, slack_linear, P11, P12, P22, c3, F, pd_reference, H, g, C,
        work[ny * (n + 1) :],
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def _cost_rows(
    Ay, by, e, edot, eps, w_out, diag, slack_linear, P11, P12, P22, c3, F, pd_reference, H, g, C, work
):  # fmt: skip
    """The CLF-QP's cost and inequality rows from the output rows ``mu = Ay z + by`` (the second half
    of :func:`qp_assemble`, shared with :func:`schur_assemble`): writes H, g, C; returns (u_clf, V).
    ``work``: at least ``2 ny`` floats (the CLF rows ``LgV``, ``mu_pd``)."""
    ny, n = Ay.shape
    LgV = work[:ny]
    mu_pd = work[ny : 2 * ny]
    V, LfV, decay = clf_rows_into(e, edot, eps, P11, P12, P22, c3, LgV, mu_pd)
    nf = F.shape[0]
    C[:nf] = F
    u_clf = -decay - LfV
    for k in range(n):
        g[k] = 0.0
        C[nf, k] = 0.0
    for i in range(ny):
        wi = w_out[i]
        ri = wi * (by[i] - pd_reference * mu_pd[i])
        li = LgV[i]
        u_clf -= li * by[i]
        for k in range(n):
            g[k] += Ay[i, k] * ri
            C[nf, k] += li * Ay[i, k]
    for a in range(n):  # H = Ay^T W Ay + diag (symmetric)
        # four entries' sums of row a advanced together, each 0.0 + (w_0 Ay[0, a]) Ay[0, c] + ... in
        # the order of i (the same floats as one entry at a time)
        c = a
        while c + 3 < n:
            s0 = s1 = s2 = s3 = 0.0
            for i in range(ny):
                wa = w_out[i] * Ay[i, a]
                s0 += wa * Ay[i, c]
                s1 += wa * Ay[i, c + 1]
                s2 += wa * Ay[i, c + 2]
                s3 += wa * Ay[i, c + 3]
            H[a, c], H[a, c + 1], H[a, c + 2], H[a, c + 3] = s0, s1, s2, s3
            H[c, a], H[c + 1, a], H[c + 2, a], H[c + 3, a] = s0, s1, s2, s3
            c += 4
        while c < n:
            s = 0.0
            for i in range(ny):
                s += w_out[i] * Ay[i, a] * Ay[i, c]
            H[a, c] = s
            H[c, a] = s
            c += 1
        H[a, a] += diag[a]
    g[n - 1] += slack_linear
    C[nf, n - 1] = -1.0
    return u_clf, V


@njit(cache=True, error_model="numpy")
def _sparse_rows_times(G, XT, out):
    """``out = G XT`` over the nonzeros of ``G`` (rows, nv) for ``XT`` (nv, k): each nonzero adds a
    contiguous row of ``XT`` (the loop, contact, output and spring rows touch a few joints each)."""
    rows, nv = G.shape
    k = XT.shape[1]
    for i in range(rows):
        for c in range(k):
            out[i, c] = 0.0
        for j in range(nv):
            a = G[i, j]
            if a != 0.0:
                for c in range(k):
                    out[i, c] += a * XT[j, c]


@njit(cache=True, error_model="numpy")
def _project_rows(K, lam, out):  # pragma: no cover (compiled)
    """``out = K[:, :nr] + K[:, nr:] lam`` (``K = G M^-1 [R; Jh]^T`` of rows ``G``, ``lam`` (nh, nr)):
    the rows ``G qdd`` of :func:`schur_assemble` without forming ``qdd``, each out row along ``lam``'s
    contiguous rows."""
    nh, nr = lam.shape
    for i in range(K.shape[0]):
        for c in range(nr):
            out[i, c] = K[i, c]
        q = 0
        while q + 3 < nh:  # four terms per pass, each entry's additions in the order of q
            a0, a1, a2, a3 = K[i, nr + q], K[i, nr + q + 1], K[i, nr + q + 2], K[i, nr + q + 3]
            for c in range(nr):
                out[i, c] = (
                    ((out[i, c] + a0 * lam[q, c]) + a1 * lam[q + 1, c]) + a2 * lam[q + 2, c]
                ) + a3 * lam[q + 3, c]
            q += 4
        while q < nh:
            a = K[i, nr + q]
            for c in range(nr):
                out[i, c] += a * lam[q, c]
            q += 1


@njit(cache=True, error_model="numpy")
def schur_assemble(
    XT, Jh, jdqd_h, lam, Jy, jdqd_y, yddd, Jc, jdqd_c, e, edot, eps, w_out, diag, slack_linear,
    P11, P12, P22, c3, F, pd_reference, H, g, A, b, C, l0, work,
):  # fmt: skip
    """The tick's QP build after ``M^-1`` (Schur complement on the holonomic rows), without forming
    the (nv, nr) ``qdd`` map: from ``XT = M^-1 Y^T`` (nv, nr + nh) (``Y = [R; Jh]``, ``R`` the ``nr``
    right-hand-side rows ``[B^T; Jc; -h]``, ``nr`` = the columns of ``lam``) the projections ``G XT`` of the
    holonomic, output and contact rows ``G`` (over their nonzeros), the multipliers' map ``lam``
    (nh, nr) with ``(Jh M^-1 Jh^T) lam = -Jh M^-1 R^T - Jhdot qd e_last`` (Cholesky), then the output
    and contact rows ``Ay = Jy X_R^T + (Jy X_h^T) lam`` and ``A = Jc X_R^T + (Jc X_h^T) lam``
    (``Jy qdd`` and ``Jc qdd`` of :func:`qp_assemble`, the same quantities in another order of
    summation), ``b = -(Jc qdd_0 + Jcdot qd)``, and the cost and inequality rows
    (:func:`_cost_rows`). Writes lam (its offset column into ``l0``, zeroed), H, g, A, b, C;
    returns (u_clf, V). ``qdd = XT_R [z; 1] + XT_h lam [z; 1]`` is left to the caller that
    needs it (:meth:`hlip.wbc.qp.QPProblem.qdd_of`). ``work``: at least :func:`build_work_size`
    floats (nothing allocated)."""
    nh = Jh.shape[0]
    nr = lam.shape[1]
    ny, nc = Jy.shape[0], Jc.shape[0]
    k = nr + nh
    o = 0
    KH = work[o : o + nh * k].reshape((nh, k))
    o += nh * k
    KY = work[o : o + ny * k].reshape((ny, k))
    o += ny * k
    KC = work[o : o + nc * k].reshape((nc, k))
    o += nc * k
    S = work[o : o + nh * nh].reshape((nh, nh))
    o += nh * nh
    Ay = work[o : o + ny * nr].reshape((ny, nr))
    o += ny * nr
    by = work[o : o + ny]
    o += ny
    _sparse_rows_times(Jh, XT, KH)
    _sparse_rows_times(Jy, XT, KY)
    _sparse_rows_times(Jc, XT, KC)
    # S = Jh M^-1 Jh^T (factored by cholesky_solve)
    for i in range(nh):
        for j in range(nh):
            S[i, j] = KH[i, nr + j]
    # L L^T lam = -Jh X_R^T - Jhdot qd e_last, all columns at once
    for i in range(nh):
        for c in range(nr):
            lam[i, c] = -KH[i, c]
        lam[i, nr - 1] -= jdqd_h[i]
    cholesky_solve(S, lam, nh, nr)
    # the output and contact rows: G X_R^T + (G X_h^T) lam, their offsets out of the last column
    _project_rows(KY, lam, Ay)
    for i in range(ny):
        by[i] = Ay[i, nr - 1] + jdqd_y[i] - yddd[i]
        Ay[i, nr - 1] = 0.0
    _project_rows(KC, lam, A)
    for i in range(nc):
        b[i] = -(A[i, nr - 1] + jdqd_c[i])
        A[i, nr - 1] = 0.0
    for i in range(nh):
        l0[i] = lam[i, nr - 1]
        lam[i, nr - 1] = 0.0
    return _cost_rows(
        Ay, by, e, edot, eps, w_out, diag, slack_linear, P11, P12, P22, c3, F, pd_reference, H, g, C,
        work[o:],
    )  # fmt: skip
