"""A compiled dual active-set solver (Goldfarb-Idnani) for the small dense CLF-QP of one tick.

The method (Goldfarb and Idnani, Math. Programming 27 (1983): from the unconstrained minimum, add
the most violated constraint, stepping in primal and dual together, with the factors ``J = L^-T Q``
and ``R`` updated by Givens rotations; exact for its final active set) is
:mod:`hlip.wbc.solvers.dual_method`, with the general :func:`solve_dense_qp`.

For the CLF-QP (16 variables in SSP, 21 in DSP; 5 or 10 contact equalities, 6-12 friction rows, the
CLF row, the torque / normal-force / slack bounds) the contact equalities fix the contact forces
(their block of ``A`` is ``Jc M^-1 Jc^T`` on the holonomic manifold, invertible). By default the
general method takes them as its first active rows (QR steps). With ``eliminate_contacts``
(``wbc.solver.eliminate_contacts``), :func:`solve_contact_qp_into` eliminates them in closed form
(``f = K [tau; delta] + f0``) and runs the dual method on the reduced 11-variable QP without
equalities (1-8 inequality changes a tick on a 0.5 m/s walk; the DSP solve 9.4 -> 5.0 us, standing
13-16 -> 7.5 us; issue 12, eleventh round; off by default: its rounding, though within the
agreement tests' tolerances, flips the noise-sensitive uneven-ground touchdown acceptance walk,
docs/cassie.md *Performance*). Either is compiled by numba (``cache=True``) and called once per
tick, with the build (:func:`build_solve`), without Python work per iteration.

:class:`DualActiveSetSolver` is the adapter behind :class:`hlip.wbc.solvers.QPSolver` (name
``"active-set"``). ``H`` must be positive definite on the equalities' null space (it is: positive
torque, force and slack weights plus a Gram matrix); otherwise the Cholesky factorization fails and
the tick falls back.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.wbc.kernels import contact_work_size, ldl_solve_t, schur_assemble, solve_work_size, work_size
from hlip.wbc.qp import QPProblem, QPResult, make_result
from hlip.wbc.solvers.dual_method import (
    INF_IN,
    INFEASIBLE,
    MAX_ITER,
    NOT_CONVEX,
    SOLVED,
    dual_solve,
    solve_dense_qp,
    solve_dense_qp_into,
)
from hlip.wbc.solvers.dual_method import STATUS as _STATUS

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = [
    "INFEASIBLE",  # (the status codes re-exported from hlip.wbc.solvers.dual_method)
    "MAX_ITER",
    "NOT_CONVEX",
    "SOLVED",
    "DualActiveSetSolver",
    "build_solve",
    "cached_on_disk",
    "contact_work_size",  # (re-exported from hlip.wbc.kernels)
    "solve_contact_qp",
    "solve_contact_qp_into",
    "solve_dense_qp",
    "solve_dense_qp_into",
    "solve_work_size",  # (re-exported from hlip.wbc.kernels, with work_size)
    "work_size",
]


def cached_on_disk() -> bool | None:
    """Whether numba's on-disk cache holds the kernels (:func:`hlip.numba_cache.cached_on_disk`)."""
    return numba_cache.cached_on_disk(
        (solve_dense_qp, solve_dense_qp_into, _contact_elimination, solve_contact_qp_into, build_solve)
    )


def solve_contact_qp(
    H: NDArray[np.float64], g: NDArray[np.float64], A: NDArray[np.float64], b: NDArray[np.float64],
    C: NDArray[np.float64], lo: NDArray[np.float64], u: NDArray[np.float64],
    lb: NDArray[np.float64], ub: NDArray[np.float64], nx: int, tol: float, max_iter: int,
) -> tuple[NDArray[np.float64], int, int]:  # fmt: skip
    """:func:`solve_contact_qp_into` with a new work array (the larger of
    :func:`contact_work_size` and :func:`solve_work_size`, for its fallback)."""
    n, ne, ni = H.shape[0], A.shape[0], C.shape[0]
    work = np.empty(max(contact_work_size(n, ne, ni), solve_work_size(n, ne, ni)))
    return solve_contact_qp_into(H, g, A, b, C, lo, u, lb, ub, int(nx), float(tol), int(max_iter), work)


@njit(cache=True, error_model="numpy")
def _contact_elimination(A, b, nx, aug):  # pragma: no cover (compiled)
    """``f = K [x; s] + f0`` from ``A z = b`` with ``z = [x (nx); f (ne); s]`` and the f block ``A_f``
    square: Gaussian elimination with partial pivoting of ``[A_f | -A_x -A_s | b]`` in ``aug``
    (ne, n + 1), then back substitution, leaving ``[K | f0]`` in its last ``n - ne + 1`` columns.
    Returns False when a pivot is below ``1e-12`` times the largest entry of ``A_f`` (the block is
    singular to working precision: the caller solves the general problem instead)."""
    ne, n = A.shape
    nr = n - ne
    w = n + 1
    big = 0.0
    for i in range(ne):
        for k in range(ne):
            a = A[i, nx + k]
            aug[i, k] = a
            big = max(big, abs(a))
        for r in range(nx):
            aug[i, ne + r] = -A[i, r]
        for r in range(nx, nr):
            aug[i, ne + r] = -A[i, r + ne]
        aug[i, n] = b[i]
    if not big > 0.0:
        return False
    for k in range(ne):
        p = k
        for i in range(k + 1, ne):
            if abs(aug[i, k]) > abs(aug[p, k]):
                p = i
        if not abs(aug[p, k]) > 1e-12 * big:
            return False
        if p != k:
            for j in range(k, w):
                aug[k, j], aug[p, j] = aug[p, j], aug[k, j]
        inv = 1.0 / aug[k, k]
        for i in range(k + 1, ne):
            a = aug[i, k] * inv
            if a == 0.0:
                continue
            for j in range(k + 1, w):
                aug[i, j] -= a * aug[k, j]
    for k in range(ne - 1, -1, -1):
        for i in range(k + 1, ne):
            a = aug[k, i]
            if a == 0.0:
                continue
            for j in range(ne, w):
                aug[k, j] -= a * aug[i, j]
        inv = 1.0 / aug[k, k]
        for j in range(ne, w):
            aug[k, j] *= inv
    return True


@njit(cache=True, error_model="numpy")
def _two_sided_rows(
    N, c, unit, kk, row, nr, sh, hi, upper, low, lower, uj, tol
):  # pragma: no cover (compiled)
    """The reduced QP's rows of one two-sided constraint ``lower <= row . y + sh <= upper`` (the sides
    ``hi`` / ``low`` that are finite) from row ``kk`` of ``N``, ``c``, ``unit`` (``uj``: its bound's
    variable, -1 for a general row): ``-row . y >= sh - upper``, then ``row . y >= lower - sh``.
    A zero ``row`` (a bound on a force that ``A z = b`` fixes) adds none, met or infeasible as it
    stands. Returns the next free row, -1 when infeasible."""
    if _zero_row(row, nr):
        if (hi and sh > upper + tol) or (low and sh < lower - tol):
            return -1
        return kk
    if hi:
        for r in range(nr):
            N[kk, r] = -row[r]
        c[kk] = sh - upper
        unit[kk] = uj
        kk += 1
    if low:
        for r in range(nr):
            N[kk, r] = row[r]
        c[kk] = lower - sh
        unit[kk] = uj
        kk += 1
    return kk


@njit(cache=True, error_model="numpy")
def _zero_row(row, nr):  # pragma: no cover (compiled)
    """Whether the reduced row ``row[:nr]`` is all zeros (a bound on a force that ``A z = b`` fixes)."""
    for r in range(nr):  # noqa: SIM110 (compiled: no generator)
        if row[r] != 0.0:
            return False
    return True


@njit(cache=True, error_model="numpy")
def solve_contact_qp_into(
    H, g, A, b, C, lo, u, lb, ub, nx, tol, max_iter, work
):  # pragma: no cover (compiled)
    """:func:`solve_dense_qp_into` for a QP whose equalities fix a block of the variables: ``z = [x
    (nx); f (ne); s]`` with ``A z = b``'s f block ``A_f`` (ne, ne) invertible (the CLF-QP's contact
    rows, ``A_f = Jc M^-1 Jc^T`` on the holonomic manifold, positive definite). The equalities are
    eliminated in closed form, ``f = K y + f0`` with ``y = [x; s]`` (:func:`_contact_elimination`),
    and the dual method runs on the reduced strictly convex QP in ``y`` without equalities:
    ``H_r = T^T H T``, ``g_r = T^T (g + H z0)`` (``z = T y + z0``), the rows ``C T`` (over the
    nonzeros of ``C``'s f columns: the friction rows have two), the bounds on ``f`` as rows ``K y``
    and those on ``x``, ``s`` as bounds. The same KKT point as the general method (the QP is the
    same), from an ``n - ne`` variable factorization and no equality phase: 11 instead of 21
    variables in DSP. Falls back to :func:`solve_dense_qp_into` when ``A_f`` is singular to working
    precision. ``work``: at least ``max(contact_work_size, solve_work_size)`` floats. Returns (z,
    status, iterations: the ``ne`` equalities plus the reduced problem's active-set changes)."""
    n, ne, ni = H.shape[0], A.shape[0], C.shape[0]
    nr = n - ne
    o = 0
    aug = work[o : o + ne * (n + 1)].reshape((ne, n + 1))
    o += ne * (n + 1)
    if not _contact_elimination(A, b, nx, aug):
        return solve_dense_qp_into(H, g, A, b, C, lo, u, lb, ub, tol, max_iter, work)
    w1 = nr + 1
    G = work[o : o + n * w1].reshape((n, w1))  # [H T | g + H z0]
    o += n * w1
    Hx = work[o : o + nr * w1].reshape((nr, w1))  # [H_r | g_r] = T^T G
    o += nr * w1
    Hr = work[o : o + nr * nr].reshape((nr, nr))
    o += nr * nr
    gr = work[o : o + nr]
    o += nr
    y = work[o : o + nr]
    o += nr
    # G = [H T | g + H z0]: G[:, r] = H[:, j_r] + H[:, f] K[:, r], the last column g + H[:, f] f0
    # (aug's rows [K | f0] are contiguous: each term one vector update of a row of G)
    for i in range(n):
        for r in range(nx):
            G[i, r] = H[i, r]
        for r in range(nx, nr):
            G[i, r] = H[i, r + ne]
        G[i, nr] = g[i]
        for k in range(ne):
            a = H[i, nx + k]
            if a == 0.0:
                continue
            for r in range(w1):
                G[i, r] += a * aug[k, ne + r]
    # [H_r | g_r] = T^T G: the rows j_r of G plus K^T G[f], one row of G per term
    for r in range(nx):
        for q in range(w1):
            Hx[r, q] = G[r, q]
    for r in range(nx, nr):
        for q in range(w1):
            Hx[r, q] = G[r + ne, q]
    for k in range(ne):
        for r in range(nr):
            a = aug[k, ne + r]
            if a == 0.0:
                continue
            for q in range(w1):
                Hx[r, q] += a * G[nx + k, q]
    for r in range(nr):
        for q in range(nr):
            Hr[r, q] = Hx[r, q]
        gr[r] = Hx[r, nr]
    # the rows N y >= c: C's finite sides, then the bounds (f's as rows of K)
    m = 0
    for i in range(ni):
        m += int(u[i] < INF_IN) + int(lo[i] > -INF_IN)
    for j in range(n):
        m += int(ub[j] < INF_IN) + int(lb[j] > -INF_IN)
    N = work[o : o + m * nr].reshape((m, nr))
    o += m * nr
    c = work[o : o + m]
    o += m
    unit = work[o : o + m]
    o += m
    row = work[o : o + nr + 1]
    o += nr + 1
    kk = 0
    for i in range(ni):
        hi, low = u[i] < INF_IN, lo[i] > -INF_IN
        if not (hi or low):
            continue
        for r in range(nx):
            row[r] = C[i, r]
        for r in range(nx, nr):
            row[r] = C[i, r + ne]
        row[nr] = 0.0
        for k in range(ne):  # [C T | C z0]
            a = C[i, nx + k]
            if a == 0.0:
                continue
            for r in range(nr + 1):
                row[r] += a * aug[k, ne + r]
        kk = _two_sided_rows(N, c, unit, kk, row, nr, row[nr], hi, u[i], low, lo[i], -1.0, tol)
        if kk < 0:
            return np.full(n, np.nan), INFEASIBLE, ne
    for j in range(n):
        hi, low = ub[j] < INF_IN, lb[j] > -INF_IN
        if not (hi or low):
            continue
        if nx <= j < nx + ne:  # a force: the row K[k] y + f0[k]
            k = j - nx
            for r in range(nr):
                row[r] = aug[k, ne + r]
            sh = aug[k, n]
            uj = -1.0
        else:
            for r in range(nr):
                row[r] = 0.0
            uj = j if j < nx else j - ne
            row[uj] = 1.0
            sh = 0.0
        kk = _two_sided_rows(N, c, unit, kk, row, nr, sh, hi, ub[j], low, lb[j], float(uj), tol)
        if kk < 0:
            return np.full(n, np.nan), INFEASIBLE, ne
    status, it = dual_solve(Hr, gr, N[:kk], c[:kk], unit[:kk], 0, y, work[o:], tol, max_iter)
    z = np.empty(n)
    for r in range(nr):
        z[r if r < nx else r + ne] = y[r]
    for k in range(ne):
        s = aug[k, n]
        for r in range(nr):
            s += aug[k, ne + r] * y[r]
        z[nx + k] = s
    return z, status, it + ne


@njit(cache=True, error_model="numpy")
def build_solve(
    qLD, dinv, structure, Y, XT, nu, Jc_rows, h, Jh, jdqd_h, lam, Jy, jdqd_y, yddd, Jc, jdqd_c, e,
    edot, eps, w_out, diag, slack_linear, P11, P12, P22, c3, F, pd_reference, H, g, A, b, C, l0, u,
    lo, lb, ub, work, tol, max_iter, eliminate,
):  # fmt: skip  # pragma: no cover (compiled)
    """The tick's whole QP in one compiled call (:func:`hlip.wbc.qp.build_and_solve`): the stacked
    right-hand sides ``XT = [B | Jc^T | -h | Jh^T]`` (nv, nr + nh) (``B^T`` from ``Y[:nu]``),
    ``XT <- M^-1 XT`` with MuJoCo's sparse factor of M (``qLD``, ``dinv`` = ``qLDiagInv``, its
    ``structure``: :func:`hlip.wbc.kernels.ldl_solve_t`, all columns in one pass),
    :func:`hlip.wbc.kernels.schur_assemble` into the problem's arrays, the CLF row's bound
    ``u[-1]`` and :func:`solve_dense_qp_into` (``eliminate`` true: :func:`solve_contact_qp_into`, the
    contact equalities solved out first): the arithmetic of ``build_qp`` + :meth:`solve` in the
    same order. ``work``: the float work array of both (:func:`hlip.wbc.kernels.work_size`: nothing
    is allocated but the answer ``z``). Returns (u_clf, V, z, status, iterations, whether z is
    finite)."""
    nc, nv = Jc_rows.shape[0], XT.shape[0]
    nr = nu + nc + 1
    nh = Jh.shape[0]
    for j in range(nv):
        for i in range(nu):
            XT[j, i] = Y[i, j]
        for i in range(nc):
            XT[j, nu + i] = Jc_rows[i, j]
        XT[j, nu + nc] = -h[j]
        for i in range(nh):
            XT[j, nr + i] = Jh[i, j]
    ldl_solve_t(qLD, dinv, structure, XT)
    u_clf, V = schur_assemble(
        XT, Jh, jdqd_h, lam, Jy, jdqd_y, yddd, Jc, jdqd_c, e, edot, eps, w_out, diag,
        slack_linear, P11, P12, P22, c3, F, pd_reference, H, g, A, b, C, l0, work,
    )  # fmt: skip
    u[u.shape[0] - 1] = u_clf
    ny, k = Jy.shape[0], nr + nh
    kb = (nh + ny + nc) * k + nh * nh + ny * nr + 3 * ny  # kernels.build_work_size
    if eliminate:  # the contact equalities solved out first (wbc.solver.eliminate_contacts)
        z, status, it = solve_contact_qp_into(H, g, A, b, C, lo, u, lb, ub, nu, tol, max_iter, work[kb:])
    else:
        z, status, it = solve_dense_qp_into(H, g, A, b, C, lo, u, lb, ub, tol, max_iter, work[kb:])
    finite = True
    for i in range(z.shape[0]):
        if not math.isfinite(z[i]):
            finite = False
    return u_clf, V, z, status, it, finite


class DualActiveSetSolver:
    """The compiled Goldfarb-Idnani solver behind :class:`hlip.wbc.solvers.QPSolver`.

    Args:
        eps_abs: Violation tolerance of a constraint row, ``(N_i z - c_i) / |N_i|`` (the units of
            the row's variables: N m, N or m/s^2); the answer itself is exact for its active set.
        max_iter: Limit on active-set changes per solve.
        eliminate_contacts: Solve the contact equalities out in closed form first
            (:func:`solve_contact_qp_into`, the dual method on the reduced 11-variable QP) instead
            of the general method's QR steps (:func:`solve_dense_qp_into`). The same QP and answer
            (to rounding); the DSP / standing solve ~2x faster. Off by default
            (``wbc.solver.eliminate_contacts``; docs/cassie.md *Performance*, eleventh round: its
            rounding flips the uneven-ground touchdown acceptance walk, a noise-sensitive outcome).
    """

    name = "active-set"
    # the compiled build + solve (hlip.wbc.qp.build_and_solve; solvers.base.FusedQPSolver)
    fused_kernel = staticmethod(build_solve)

    def __init__(self, eps_abs: float = 1e-9, max_iter: int = 200, eliminate_contacts: bool = False) -> None:
        self.tol = float(eps_abs)
        self.max_iter = int(max_iter)
        self.eliminate_contacts = bool(eliminate_contacts)

    @staticmethod
    def status_text(status: int) -> str:
        """The status text of a :func:`solve_dense_qp` / :func:`build_solve` status code."""
        return _STATUS[int(status)]

    def solve(self, p: QPProblem, fallback_tau_nm: NDArray[np.float64] | None = None) -> QPResult:
        """Solve ``p`` (with ``eliminate_contacts``, its contact rows eliminated,
        :func:`solve_contact_qp`, as the compiled :func:`build_solve` then does); on failure return
        ``fallback_tau_nm`` (zeros when None) with ``ok=False``."""
        t0 = time.perf_counter()
        if self.eliminate_contacts and p.nc > 0 and p.A.shape[0] == p.nc:  # the contact rows fix the forces
            z, status, iters = solve_contact_qp(
                p.H, p.g, p.A, p.b, p.C, p.lo, p.u, p.lb, p.ub, p.nu, self.tol, self.max_iter
            )
        else:
            z, status, iters = solve_dense_qp(
                p.H, p.g, p.A, p.b, p.C, p.lo, p.u, p.lb, p.ub, self.tol, self.max_iter
            )
        return make_result(
            p,
            z,
            status == SOLVED,
            _STATUS[int(status)],
            int(iters),
            time.perf_counter() - t0,
            fallback_tau_nm,
        )
