"""The Goldfarb-Idnani dual method for the small dense strictly convex QP, compiled by numba.

Goldfarb and Idnani, "A numerically stable dual method for solving strictly convex quadratic
programs", Math. Programming 27 (1983): start from the unconstrained minimum ``z0 = -H^-1 g`` and
add the most violated constraint, stepping in the primal and the dual space together and dropping
active inequalities whose multipliers would turn negative, until no constraint is violated. The
factors are kept as ``J = L^-T Q`` (``H = L L^T``) and an upper-triangular ``R``, updated by Givens
rotations when a constraint enters or leaves, so each change costs O(n^2). The answer is exact for
its final active set (no iterate within a tolerance): the KKT point of the QP to rounding.

:func:`solve_dense_qp` is the general method (``A z = b``, ``lo <= C z <= u``, ``lb <= z <= ub``):
the equalities enter first, all at once (one Householder QR of ``J^T A^T`` and the
equality-constrained minimum, :func:`_eliminate_equalities`, the state that one addition per row
would reach), and never leave. :func:`dual_solve` is the method on rows ``N z >= c``, shared with
the CLF-QP's solve with its contact rows eliminated
(:func:`hlip.wbc.solvers.dual_active_set.solve_contact_qp_into`). Split from
:mod:`hlip.wbc.solvers.dual_active_set` (issue 12, eleventh round: the module size).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hlip import numba_cache
from hlip.wbc.kernels import cholesky_column

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = [
    "INFEASIBLE",
    "INF_IN",
    "MAX_ITER",
    "NOT_CONVEX",
    "SOLVED",
    "STATUS",
    "cached_on_disk",
    "dual_solve",
    "solve_dense_qp",
    "solve_dense_qp_into",
]

INF_IN = 1e19  # bounds beyond this are infinite (hlip.wbc.qp.INF is 1e20)

# status codes of solve_dense_qp
SOLVED, INFEASIBLE, MAX_ITER, NOT_CONVEX = 0, 1, 2, 3
STATUS = {SOLVED: "solved", INFEASIBLE: "primal-infeasible", MAX_ITER: "max-iter", NOT_CONVEX: "not-convex"}


def cached_on_disk() -> bool | None:
    """Whether numba's on-disk cache holds the general method (:func:`hlip.numba_cache.cached_on_disk`)."""
    return numba_cache.cached_on_disk((solve_dense_qp, solve_dense_qp_into))


@njit(cache=True, error_model="numpy")
def _constraint_rows(A, b, C, lo, u, lb, ub, work):  # pragma: no cover (compiled)
    """All constraints as ``N[i] . z >= c[i]``, the equalities (``N z = c``) first, ``N``, ``c`` and
    ``unit`` in the first ``m (n + 2)`` entries of ``work`` (``unit[i]``: the variable of a bound's row
    ``+-e_j``, -1 for the others); returns (N, c, unit, number of equalities)."""
    n = A.shape[1]
    ne, ni = A.shape[0], C.shape[0]
    m = ne
    for i in range(ni):
        m += int(u[i] < INF_IN) + int(lo[i] > -INF_IN)
    for j in range(n):
        m += int(ub[j] < INF_IN) + int(lb[j] > -INF_IN)
    N = work[: m * n].reshape((m, n))
    c = work[m * n : m * (n + 1)]
    unit = work[m * (n + 1) : m * (n + 2)]
    N[:] = 0.0
    unit[:] = -1.0
    k = 0
    for i in range(ne):
        N[k] = A[i]
        c[k] = b[i]
        k += 1
    for i in range(ni):
        if u[i] < INF_IN:  # -C z >= -u
            for j in range(n):
                N[k, j] = -C[i, j]
            c[k] = -u[i]
            k += 1
        if lo[i] > -INF_IN:
            N[k] = C[i]
            c[k] = lo[i]
            k += 1
    for j in range(n):
        if ub[j] < INF_IN:
            N[k, j] = -1.0
            c[k] = -ub[j]
            unit[k] = j
            k += 1
        if lb[j] > -INF_IN:
            N[k, j] = 1.0
            c[k] = lb[j]
            unit[k] = j
            k += 1
    return N, c, unit, ne


@njit(cache=True, error_model="numpy")
def _givens(JT, d, R, q, n):  # pragma: no cover (compiled)
    """Rotate ``d[q:]`` onto ``d[q]`` (zeroing ``d[q+1:]``), applying the rotations to J's columns
    (``JT = J^T``'s rows: contiguous)."""
    for j in range(n - 1, q, -1):
        a, bb = d[j - 1], d[j]
        if bb == 0.0:
            continue
        h = math.hypot(a, bb)
        cs, sn = a / h, bb / h
        d[j - 1], d[j] = h, 0.0
        for i in range(n):
            x, y = JT[j - 1, i], JT[j, i]
            JT[j - 1, i] = cs * x + sn * y
            JT[j, i] = -sn * x + cs * y


@njit(cache=True, error_model="numpy")
def _drop(JT, R, active, udual, q, k, n):  # pragma: no cover (compiled)
    """Remove the k-th active constraint: delete R's column k and restore triangularity by Givens
    rotations of rows (k, k+1), ... (and of J's columns alike: ``JT``'s rows). Returns the new q."""
    for col in range(k, q - 1):
        for i in range(q):
            R[i, col] = R[i, col + 1]
        active[col] = active[col + 1]
        udual[col] = udual[col + 1]
    for i in range(q):
        R[i, q - 1] = 0.0
    q -= 1
    for r in range(k, q):
        a, bb = R[r, r], R[r + 1, r]
        if bb == 0.0:
            continue
        h = math.hypot(a, bb)
        cs, sn = a / h, bb / h
        for col in range(r, q):
            x, y = R[r, col], R[r + 1, col]
            R[r, col] = cs * x + sn * y
            R[r + 1, col] = -sn * x + cs * y
        R[r + 1, r] = 0.0
        for i in range(n):
            x, y = JT[r, i], JT[r + 1, i]
            JT[r, i] = cs * x + sn * y
            JT[r + 1, i] = -sn * x + cs * y
    return q


@njit(cache=True, error_model="numpy")
def _eliminate_equalities(JT, R, N, c, ne, z, n, norms, work):  # pragma: no cover (compiled)
    """All ``ne`` equality rows ``N[:ne] z = c[:ne]`` made active at once, from the unconstrained
    minimum ``z`` and ``JT = J^T`` (``J = L^-T``): the Householder QR ``Q^T D = [R; 0]`` of
    ``D = J^T N_eq^T`` (n, ne), applied to J (``JT <- Q^T JT``, so ``J^T N_eq^T = [R; 0]`` as the
    dual method keeps it), then the equality-constrained minimum ``z += J_1 R^-T (c_eq - N_eq z)``
    (``J_1`` the first ``ne`` columns of J; in J's coordinates the cost is ``|y|^2 / 2``, the
    least-norm ``y`` meets the rows). The same state as ``ne`` additions of Goldfarb-Idnani's step
    with a zero or full step each (their multipliers are not kept: equalities never leave), in one
    factorization instead of one Givens sweep of J per row. Returns ``ne``, or -1 when the rows are
    dependent (a zero column of ``R``, below ``1e-14 |N_i|``, ``norms[i]`` as :func:`dual_solve`
    computed it: the dual method reports such a row as infeasible too). ``work``: at least
    ``ne (n + 1) + 2 n`` floats."""
    Dt = work[: ne * n].reshape((ne, n))  # D's columns as rows
    i0 = 0
    while i0 + 3 < ne:  # four rows' sums advanced together (each in its own order, j ascending)
        for k in range(n):
            s0 = s1 = s2 = s3 = 0.0
            for j in range(k + 1):  # JT = L^-1 is lower triangular on entry
                a = JT[k, j]
                s0 += a * N[i0, j]
                s1 += a * N[i0 + 1, j]
                s2 += a * N[i0 + 2, j]
                s3 += a * N[i0 + 3, j]
            Dt[i0, k], Dt[i0 + 1, k], Dt[i0 + 2, k], Dt[i0 + 3, k] = s0, s1, s2, s3
        i0 += 4
    for i in range(i0, ne):
        for k in range(n):
            s = 0.0
            for j in range(k + 1):
                s += JT[k, j] * N[i, j]
            Dt[i, k] = s
    v = work[ne * n : ne * n + n]
    w = work[ne * n + n : ne * n + 2 * n]
    for i in range(ne):
        s = 0.0
        for k in range(i, n):
            s += Dt[i, k] * Dt[i, k]
        nrm = math.sqrt(s)
        if nrm <= 1e-14 * norms[i]:  # (|N_i|, as dual_solve computed it)
            return -1
        x0 = Dt[i, i]
        alpha = -nrm if x0 >= 0.0 else nrm
        for k in range(i, n):
            v[k] = Dt[i, k]
        v[i] = x0 - alpha
        beta = 1.0 / (nrm * (nrm + abs(x0)))  # 2 / (v^T v)
        for ii in range(i):
            R[ii, i] = Dt[i, ii]
        R[i, i] = alpha
        jj = i + 1
        while jj + 1 < ne:  # the later columns of D, two sums advanced together
            s0 = s1 = 0.0
            for k in range(i, n):
                vk = v[k]
                s0 += vk * Dt[jj, k]
                s1 += vk * Dt[jj + 1, k]
            s0 *= beta
            s1 *= beta
            for k in range(i, n):
                Dt[jj, k] -= s0 * v[k]
                Dt[jj + 1, k] -= s1 * v[k]
            jj += 2
        if jj < ne:
            s = 0.0
            for k in range(i, n):
                s += v[k] * Dt[jj, k]
            s *= beta
            for k in range(i, n):
                Dt[jj, k] -= s * v[k]
        for col in range(n):  # JT's rows i.. (J's columns)
            w[col] = 0.0
        for k in range(i, n):
            vk = v[k]
            for col in range(n):
                w[col] += vk * JT[k, col]
        for k in range(i, n):
            a = beta * v[k]
            for col in range(n):
                JT[k, col] -= a * w[col]
    # R^T y1 = c_eq - N_eq z (forward substitution), z += J_1 y1
    y1 = work[ne * n + 2 * n : ne * n + 2 * n + ne]
    for i in range(ne):
        s = c[i]
        for j in range(n):
            s -= N[i, j] * z[j]
        for k in range(i):
            s -= R[k, i] * y1[k]
        y1[i] = s / R[i, i]
    for k in range(ne):
        a = y1[k]
        for col in range(n):
            z[col] += JT[k, col] * a
    return ne


@njit(cache=True, error_model="numpy")
def solve_dense_qp(H, g, A, b, C, lo, u, lb, ub, tol, max_iter):  # pragma: no cover (compiled)
    """``min 1/2 z^T H z + g^T z`` s.t. ``A z = b``, ``lo <= C z <= u``, ``lb <= z <= ub`` (H positive
    definite) by the Goldfarb-Idnani dual method (module docstring): :func:`solve_dense_qp_into` with
    a new work array.

    ``tol``: a constraint counts as violated when ``(N_i z - c_i) / |N_i| < -tol``. Returns (z,
    status: 0 solved / 1 infeasible / 2 iteration limit / 3 H not positive definite, iterations:
    active-set changes).
    """
    n, ne, ni = H.shape[0], A.shape[0], C.shape[0]
    m = ne + 2 * ni + 2 * n
    work = np.empty(m * n + 4 * m + 3 * n * n + 8 * n + 1 + ne * n + 2 * n + ne)  # solve_work_size
    return solve_dense_qp_into(H, g, A, b, C, lo, u, lb, ub, tol, max_iter, work)


@njit(cache=True, error_model="numpy")
def solve_dense_qp_into(H, g, A, b, C, lo, u, lb, ub, tol, max_iter, work):  # pragma: no cover (compiled)
    """:func:`solve_dense_qp` with its work arrays in ``work`` (at least :func:`solve_work_size`
    floats; the active set's indices and flags are kept there as floats, exact integers): nothing is
    allocated but the answer ``z``. Returns (z, status, iterations)."""
    n = H.shape[0]
    N, c, unit, ne = _constraint_rows(A, b, C, lo, u, lb, ub, work)
    z = np.zeros(n)
    status, it = dual_solve(H, g, N, c, unit, ne, z, work[N.shape[0] * (n + 2) :], tol, max_iter)
    return z, status, it


@njit(cache=True, error_model="numpy")
def dual_solve(H, g, N, c, unit, ne, z, work, tol, max_iter):  # pragma: no cover (compiled)
    """The dual method on the rows ``N z >= c`` (the first ``ne`` equalities), writing the answer
    into ``z`` (NaN where ``H`` is not positive definite). ``unit[i] = j >= 0`` marks a bound's row
    ``+-e_j`` (its product with a vector read from entry ``j`` alone: the same sum, without its zero
    terms). ``work``: at least ``3 n^2 + 8 n + 1 + 2 m + ne (n + 1) + 2 n`` floats (``m`` rows).
    Returns (status, iterations)."""
    n = H.shape[0]
    m = N.shape[0]
    o = 0
    norms = work[o : o + m]
    o += m
    for i in range(m):
        uj = int(unit[i])
        if uj >= 0:  # a bound's row +-e_j: |N_i| = 1
            norms[i] = abs(N[i, uj])
            continue
        s = 0.0
        for j in range(n):
            s += N[i, j] * N[i, j]
        norms[i] = math.sqrt(s)
    # Cholesky H = L L^T, J = L^-T (upper triangular)
    L = work[o : o + n * n].reshape((n, n))
    Linv = work[o + n * n : o + 2 * n * n].reshape((n, n))  # lower triangular inverse of L
    R = work[o + 2 * n * n : o + 3 * n * n].reshape((n, n))
    o += 3 * n * n
    Linv[:] = 0.0
    R[:] = 0.0
    # by columns (the order of the sums as before: entry (i, j) is H[i, j] - L[i, 0] L[j, 0] - ... in
    # the order of k, then / L[j, j]), four rows' sums of a column advanced together
    for j in range(n):
        s = H[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            z[:] = np.nan
            return NOT_CONVEX, 0
        dj = math.sqrt(s)
        L[j, j] = dj
        cholesky_column(H, L, j, n, dj)
    # L^-1 by rows: Linv[i, j] = (0 - L[i, j] Linv[j, j] - L[i, j + 1] Linv[j + 1, j] - ...) / L[i, i],
    # k ascending as in the column-by-column form, all j of row i advanced together
    for i in range(n):
        for k in range(i):
            a = L[i, k]
            for j in range(k + 1):
                Linv[i, j] -= a * Linv[k, j]
        di = L[i, i]
        for j in range(i):
            Linv[i, j] = Linv[i, j] / di
        Linv[i, i] = 1.0 / di
    # J = L^-T is kept as its transpose JT = L^-1 (J's columns are JT's rows: the rotations and
    # products run along contiguous rows; every sum keeps the order of the column-wise form)
    JT = Linv
    # unconstrained minimum z = -H^-1 g = -J J^T g
    z[:] = 0.0
    w = work[o : o + n]  # J^T g, as a loop (numba's @ calls BLAS: its call overhead is the cost here)
    acc = work[o + n : o + 2 * n]
    d = work[o + 2 * n : o + 3 * n]
    zstep = work[o + 3 * n : o + 4 * n]
    r = work[o + 4 * n : o + 5 * n]
    active = work[o + 5 * n : o + 6 * n]  # the active rows' indices (exact integers as floats)
    udual = work[o + 6 * n : o + 7 * n + 1]
    is_active = work[o + 7 * n + 1 : o + 7 * n + 1 + m]  # 1.0 / 0.0 per row
    n_p = work[o + 7 * n + 1 + m : o + 8 * n + 1 + m]  # the entering row, oriented
    o += 8 * n + 1 + m
    acc[:] = 0.0
    udual[:] = 0.0
    is_active[:] = 0.0
    for k in range(n):
        s = 0.0
        for i in range(n):
            s += JT[k, i] * g[i]
        w[k] = s
    for k in range(n):
        wk = w[k]
        for i in range(n):
            acc[i] += JT[k, i] * wk
    for i in range(n):
        z[i] = -acc[i]
    q = 0
    it = 0
    if ne > 0:
        q = _eliminate_equalities(JT, R, N, c, ne, z, n, norms, work[o:])
        if q < 0:
            return INFEASIBLE, ne
        for i in range(ne):
            active[i] = i
            is_active[i] = 1.0
        it = ne
    while True:
        # ---- step 1: the next constraint: the equalities in order, then the most violated row
        p = -1
        sign = 1.0
        if q < ne and is_active[q] == 0.0:
            p = q
            s = c[p]
            for j in range(n):
                s -= N[p, j] * z[j]
            sign = 1.0 if s >= 0.0 else -1.0  # N_p z - c_p = -s: orient the row so that it is violated
        else:
            worst = 0.0
            for i in range(ne, m):
                if is_active[i] != 0.0:
                    continue
                s = -c[i]
                uj = int(unit[i])
                if uj >= 0:
                    s += N[i, uj] * z[uj]
                else:
                    for j in range(n):
                        s += N[i, j] * z[j]
                v = s / norms[i]
                if v < -tol and v < worst:
                    worst, p = v, i
        if p < 0:
            return SOLVED, it
        for j in range(n):
            n_p[j] = sign * N[p, j]
        c_p = sign * c[p]
        up = int(unit[p])
        u_p = 0.0
        while True:
            it += 1
            if it > max_iter:
                return MAX_ITER, it
            # ---- step 2(a): primal direction zstep = J2 d2, dual direction r = R^-1 d1
            if up >= 0:
                for k in range(n):
                    d[k] = 0.0 + JT[k, up] * n_p[up]
            else:
                for k in range(n):
                    s = 0.0
                    for i in range(n):
                        s += JT[k, i] * n_p[i]
                    d[k] = s
            for i in range(n):
                zstep[i] = 0.0
            for k in range(q, n):
                dk = d[k]
                for i in range(n):
                    zstep[i] += JT[k, i] * dk
            for i in range(q - 1, -1, -1):
                s = d[i]
                for k in range(i + 1, q):
                    s -= R[i, k] * r[k]
                r[i] = s / R[i, i]
            # ---- step 2(b): partial step (an active inequality's multiplier reaches 0), full step
            t1 = np.inf
            k_drop = -1
            for k in range(q):
                if int(active[k]) >= ne and r[k] > 0.0:
                    tk = udual[k] / r[k]
                    if tk < t1:
                        t1, k_drop = tk, k
            zn = 0.0
            viol = c_p
            for i in range(n):  # (two sums, each in its own order)
                zn += zstep[i] * n_p[i]
                viol -= n_p[i] * z[i]
            if viol <= 0.0 and p >= ne:  # satisfied meanwhile: nothing to add
                break
            if viol <= 0.0:  # an equality already met enters with a zero step
                t2 = 0.0
            elif zn > 1e-14 * norms[p] * norms[p]:
                t2 = viol / zn
            else:
                t2 = np.inf  # n_p in the span of the active rows: a dual step, then a drop
            t = min(t1, t2)
            if t == np.inf:
                return INFEASIBLE, it
            if t2 == np.inf:  # dual step only, then drop
                for k in range(q):
                    udual[k] -= t * r[k]
                u_p += t
                is_active[int(active[k_drop])] = 0.0
                q = _drop(JT, R, active, udual, q, k_drop, n)
                continue
            for i in range(n):
                z[i] += t * zstep[i]
            for k in range(q):
                udual[k] -= t * r[k]
            u_p += t
            if t == t2:  # full step: add p
                _givens(JT, d, R, q, n)
                for i in range(q + 1):
                    R[i, q] = d[i]
                active[q] = p
                udual[q] = u_p
                is_active[p] = 1.0
                q += 1
                break
            is_active[int(active[k_drop])] = 0.0  # partial step: drop, then retry p
            q = _drop(JT, R, active, udual, q, k_drop, n)
