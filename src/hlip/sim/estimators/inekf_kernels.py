"""Compiled (numba) propagation and contact update of :class:`~hlip.sim.estimators.inekf.InEKF`.

The same equations as the module docstring of :mod:`hlip.sim.estimators.inekf` (Hartley et al., IJRR
2020, eqs. 19, 24-25, 30-31), on the filter's arrays in place: with numpy, one tick is a few dozen
small array operations whose per-call overhead dominates; compiled, it is a few microseconds.
tests/test_inekf.py checks the filter (consistency, switching) through these kernels; the dense
products they replaced are kept as references in :mod:`hlip.sim.estimators.inekf_dense`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.robots.mujoco_native import view_f1_at, view_f2_at

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = [
    "apply_into",
    "linearisation_into",
    "mean_into",
    "propagate",
    "propagate_views",
    "propagate_ws",
    "store_covariance_into",
    "take",
    "take2",
    "update",
    "update_ws",
    "workspace_size",
]

FloatArray = NDArray[np.float64]


@njit(cache=True)
def propagate(
    R: FloatArray,
    v: FloatArray,
    p: FloatArray,
    d: FloatArray,
    active: NDArray[np.bool_],
    P: FloatArray,
    gyro: FloatArray,
    accel: FloatArray,
    dt: float,
    g: FloatArray,
    sg2: float,
    sa2: float,
    sd2: float,
) -> None:
    """One IMU sample: covariance ``Phi P Phi^T + Phi G Qc G^T Phi^T dt`` (``G = Ad_X`` on the noise),
    then the mean; ``sg2``, ``sa2``, ``sd2`` are the gyro, accelerometer and contact noise densities.
    (:func:`propagate_ws` in a fresh workspace.)"""
    w = np.empty(workspace_size(P.shape[0], d.shape[0]))
    propagate_ws(R, v, p, d, active, P, gyro, accel, dt, g, sg2, sa2, sd2, w)


@njit(cache=True)
def update(
    R: FloatArray,
    v: FloatArray,
    p: FloatArray,
    d: FloatArray,
    active: NDArray[np.bool_],
    P: FloatArray,
    rows: NDArray[np.bool_],
    h: FloatArray,
    cov_body: FloatArray,
    k2: float,
) -> None:
    """Leg-kinematics update of the feet flagged in ``rows`` (each active): ``z = R h + p - d``,
    ``H = [0, 0, -I, I_j]``, ``N = R (cov + k2 I) R^T``; ``X <- exp(K z) X``, Joseph-form ``P``.
    (:func:`update_ws` in a fresh workspace.)"""
    w = np.empty(workspace_size(P.shape[0], d.shape[0]))
    update_ws(R, v, p, d, active, P, rows, h, cov_body, k2, w)


# ---------------------------------------------------------------------------------------------------
# The two steps without allocation (the estimator's fused tick calls them directly; :func:`propagate`
# and :func:`update` give them a fresh workspace): every product is a BLAS call into a slice of one
# workspace ``w`` (:func:`workspace_size`). They replaced the allocating forms bit for bit (the same
# products and elementwise steps in the same order; tests/test_estimator_fused.py compared the two
# paths through the filter before they were merged into one). The one allocation left is
# ``np.linalg.solve`` (LAPACK ``gesv`` copies its operands).


@njit(cache=True)
def workspace_size(n: int, nf: int) -> int:
    """Floats of workspace :func:`propagate_ws` / :func:`update_ws` need for ``n`` states and
    ``nf`` feet."""
    nq = 6 + 3 * nf
    m = 3 * nf
    prop = 9 * 9 + 5 * n * n + 3 * n * nq + nq + 9
    upd = 9 * 9 + m * n + m + 2 * m * m + n * m + m * m + n + 5 * n * n + n * m + 9
    return max(prop, upd)


@njit(cache=True)
def _take(w: FloatArray, o: int, k: int) -> tuple[FloatArray, int]:
    """``w[o : o + k]`` and the next offset (a view by address: ``w`` must be contiguous, and
    outlive the view, as a workspace does)."""
    return view_f1_at(w.ctypes.data + 8 * o, k), o + k


@njit(cache=True)
def _take2(w: FloatArray, o: int, r: int, c: int) -> tuple[FloatArray, int]:
    """``w[o : o + r c]`` as an (r, c) array and the next offset (by address, as :func:`_take`:
    no reshape call, which checks the layout at run time)."""
    return view_f2_at(w.ctypes.data + 8 * o, r, c), o + r * c


@njit(cache=True)
def _mm3(a: FloatArray, b: FloatArray, out: FloatArray) -> None:
    """``out = a b`` for 3 x 3 matrices (written out: a BLAS call costs more than the product)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]


@njit(cache=True)
def _mv3(a: FloatArray, x: FloatArray, out: FloatArray) -> None:
    """``out = a x`` for a 3 x 3 matrix and a 3-vector."""
    for i in range(3):
        out[i] = a[i, 0] * x[0] + a[i, 1] * x[1] + a[i, 2] * x[2]


@njit(cache=True)
def _skew_into(w: FloatArray, out: FloatArray) -> None:
    """:func:`_skew` into ``out`` (zeros on the diagonal)."""
    out[0, 0], out[1, 1], out[2, 2] = 0.0, 0.0, 0.0
    out[0, 1], out[0, 2], out[1, 2] = -w[2], w[1], -w[0]
    out[1, 0], out[2, 0], out[2, 1] = w[2], -w[1], w[0]


@njit(cache=True)
def _exp_so3_into(phi: FloatArray, R: FloatArray, J: FloatArray, k: FloatArray, k2: FloatArray) -> None:
    """:func:`_exp_so3` into ``R``, ``J`` (``k``, ``k2``: 3 x 3 workspaces)."""
    t2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    _skew_into(phi, k)
    _mm3(k, k, k2)
    if t2 < 1e-12:
        a, b, c = 1.0, 0.5, 1.0 / 6.0
        a2 = 0.5
    else:
        t = math.sqrt(t2)
        a = math.sin(t) / t
        a2 = (1.0 - math.cos(t)) / t2
        b = a2
        c = (t - math.sin(t)) / (t2 * t)
    for i in range(3):
        for j in range(3):
            e = 1.0 if i == j else 0.0
            R[i, j] = e + a * k[i, j] + a2 * k2[i, j]
            J[i, j] = e + b * k[i, j] + c * k2[i, j]


@njit(cache=True)
def _store_covariance_into(P: FloatArray, Pn: FloatArray, active: np.ndarray) -> None:
    """:func:`_store_covariance` without temporaries."""
    n = Pn.shape[0]
    for f in range(active.shape[0]):
        if not active[f]:
            for i in range(9 + 3 * f, 12 + 3 * f):
                for j in range(n):
                    Pn[i, j] = 0.0
                    Pn[j, i] = 0.0
    for i in range(n):
        for j in range(n):
            P[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])


@njit(cache=True)
def _propagate_views(w: FloatArray, n: int, nf: int):  # (a tuple of 20 views)
    """The propagation's scratch arrays as views of the workspace ``w``, in its layout
    (:func:`workspace_size`): 3x3 blocks, ``Phi`` and the covariance products (n x n), ``G`` and
    its products (n x nq), the noise diagonal and two 3-vectors."""
    nq = 6 + 3 * nf
    o = 0
    gx, o = _take2(w, o, 3, 3)
    s3, o = _take2(w, o, 3, 3)
    vR, o = _take2(w, o, 3, 3)
    pR, o = _take2(w, o, 3, 3)
    dR, o = _take2(w, o, 3, 3)
    k, o = _take2(w, o, 3, 3)
    k2, o = _take2(w, o, 3, 3)
    Jx, o = _take2(w, o, 3, 3)
    RR, o = _take2(w, o, 3, 3)
    phi, o = _take2(w, o, n, n)
    T1, o = _take2(w, o, n, n)
    T2, o = _take2(w, o, n, n)
    T3, o = _take2(w, o, n, n)
    Pn, o = _take2(w, o, n, n)
    G, o = _take2(w, o, n, nq)
    PG, o = _take2(w, o, n, nq)
    PGq, o = _take2(w, o, n, nq)
    qc, o = _take(w, o, nq)
    acc, o = _take(w, o, 3)
    ph, o = _take(w, o, 3)
    return gx, s3, vR, pR, dR, k, k2, Jx, RR, phi, T1, T2, T3, Pn, G, PG, PGq, qc, acc, ph


@njit(cache=True)
def _linearisation_into(
    R: FloatArray, v: FloatArray, p: FloatArray, d: FloatArray, active: NDArray[np.bool_], dt: float,
    g: FloatArray, sg2: float, sa2: float, sd2: float, gx: FloatArray, s3: FloatArray, vR: FloatArray,
    pR: FloatArray, dR: FloatArray, phi: FloatArray, G: FloatArray, qc: FloatArray,
) -> None:  # fmt: skip
    """The linearised propagation (eq. 25) into ``phi`` (``Phi``), ``G`` (the noise map ``Ad_X``
    on the gyro, accelerometer and active feet's columns) and ``qc`` (the noise densities)."""
    n = phi.shape[0]
    nf = d.shape[0]
    nq = 6 + 3 * nf
    _skew_into(g, gx)
    for i in range(n):
        for j in range(n):
            phi[i, j] = 1.0 if i == j else 0.0
        for j in range(nq):
            G[i, j] = 0.0
    for i in range(3):
        for j in range(3):
            phi[3 + i, j] = gx[i, j] * dt
            phi[6 + i, j] = 0.5 * dt * dt * gx[i, j]
        phi[6 + i, 3 + i] = dt
    _skew_into(v, s3)
    _mm3(s3, R, vR)
    _skew_into(p, s3)
    _mm3(s3, R, pR)
    for i in range(3):
        for j in range(3):
            G[i, j] = R[i, j]
            G[3 + i, j] = vR[i, j]
            G[3 + i, 3 + j] = R[i, j]
            G[6 + i, j] = pR[i, j]
    for f in range(nf):
        if active[f]:
            _skew_into(d[f], s3)
            _mm3(s3, R, dR)
            for i in range(3):
                for j in range(3):
                    G[9 + 3 * f + i, j] = dR[i, j]
                    G[9 + 3 * f + i, 6 + 3 * f + j] = R[i, j]
    for i in range(3):
        qc[i] = sg2
        qc[3 + i] = sa2
    for i in range(3 * nf):
        qc[6 + i] = sd2


@njit(cache=True)
def _mean_into(
    R: FloatArray, v: FloatArray, p: FloatArray, gyro: FloatArray, accel: FloatArray, dt: float,
    g: FloatArray, acc: FloatArray, ph: FloatArray, dR: FloatArray, Jx: FloatArray, k: FloatArray,
    k2: FloatArray, RR: FloatArray,
) -> None:  # fmt: skip
    """The mean's propagation over ``dt`` (eq. 23): position, velocity, then the orientation by the
    gyro's exponential map."""
    _mv3(R, accel, acc)
    for i in range(3):
        acc[i] = acc[i] + g[i]
    for i in range(3):
        p[i] += v[i] * dt + 0.5 * dt * dt * acc[i]
        v[i] += acc[i] * dt
    for i in range(3):
        ph[i] = gyro[i] * dt
    _exp_so3_into(ph, dR, Jx, k, k2)
    _mm3(R, dR, RR)
    R[:, :] = RR


@njit(cache=True)
def _phi_rows_into(phi: FloatArray, dt: float, X: FloatArray, out: FloatArray) -> None:
    """``out = Phi X`` by ``Phi``'s structure (eq. 25): ``X`` but for the velocity rows 3..5
    (``+ A X[0:3]``, ``A = phi[3:6, 0:3]``) and the position rows 6..8 (``+ dt X[3:6] + B X[0:3]``,
    ``B = phi[6:9, 0:3]``); any number of columns (the covariance's, the noise map's)."""
    for c in range(X.shape[1]):
        for i in range(X.shape[0]):
            out[i, c] = X[i, c]
    for i in range(3):
        for c in range(X.shape[1]):
            out[3 + i, c] = (
                X[3 + i, c] + phi[3 + i, 0] * X[0, c] + phi[3 + i, 1] * X[1, c] + phi[3 + i, 2] * X[2, c]
            )
            out[6 + i, c] = (
                X[6 + i, c]
                + dt * X[3 + i, c]
                + phi[6 + i, 0] * X[0, c]
                + phi[6 + i, 1] * X[1, c]
                + phi[6 + i, 2] * X[2, c]
            )


@njit(cache=True)
def propagate_ws(
    R: FloatArray, v: FloatArray, p: FloatArray, d: FloatArray, active: NDArray[np.bool_], P: FloatArray,
    gyro: FloatArray, accel: FloatArray, dt: float, g: FloatArray, sg2: float, sa2: float, sd2: float,
    w: FloatArray,
) -> None:  # fmt: skip
    """:func:`propagate` in the workspace ``w`` (at least :func:`workspace_size` floats), the
    covariance by ``Phi``'s structure (eq. 25): ``Phi`` is the identity but for its velocity rows
    (``[g]x dt`` on the orientation columns) and position rows (``0.5 dt^2 [g]x``, ``dt I`` on the
    velocity's), so ``Phi P Phi^T`` and ``Phi G`` are row / column operations on those six rows
    and columns, and ``(Phi G) Qc (Phi G)^T`` sums only the noise columns a pair of rows shares
    (the gyro's: all rows; the accelerometer's: velocity and position rows; a foot's: its own
    rows). The same sums as :func:`propagate_ws_dense`'s dense products in another order: equal
    to rounding (``tests/test_inekf_structured.py``: <= 1e-9 on a recorded run)."""
    n = P.shape[0]
    nf = d.shape[0]
    nq = 6 + 3 * nf
    gx, s3, vR, pR, dR, k, k2, Jx, RR, phi, T1, T2, T3, Pn, G, PG, PGq, qc, acc, ph = _propagate_views(
        w, n, nf
    )
    _linearisation_into(R, v, p, d, active, dt, g, sg2, sa2, sd2, gx, s3, vR, pR, dR, phi, G, qc)
    # T1 = Phi P, PG = Phi G (rows 3..8 change)
    _phi_rows_into(phi, dt, P, T1)
    _phi_rows_into(phi, dt, G, PG)
    # T2 = T1 Phi^T (columns 3..8 change)
    for r in range(n):
        for c in range(n):
            T2[r, c] = T1[r, c]
        for i in range(3):
            T2[r, 3 + i] = (
                T1[r, 3 + i] + phi[3 + i, 0] * T1[r, 0] + phi[3 + i, 1] * T1[r, 1] + phi[3 + i, 2] * T1[r, 2]
            )
            T2[r, 6 + i] = (
                T1[r, 6 + i] + dt * T1[r, 3 + i]
                + phi[6 + i, 0] * T1[r, 0] + phi[6 + i, 1] * T1[r, 1] + phi[6 + i, 2] * T1[r, 2]
            )  # fmt: skip
    # T3 = (Phi G) Qc (Phi G)^T over the noise columns each pair of rows shares
    for j in range(nq):
        for r in range(n):
            PGq[r, j] = PG[r, j] * qc[j]
    for r in range(n):
        for c in range(n):
            T3[r, c] = PGq[r, 0] * PG[c, 0] + PGq[r, 1] * PG[c, 1] + PGq[r, 2] * PG[c, 2]
    for r in range(3, 9):
        for c in range(3, 9):
            T3[r, c] += PGq[r, 3] * PG[c, 3] + PGq[r, 4] * PG[c, 4] + PGq[r, 5] * PG[c, 5]
    for f in range(nf):
        o3 = 9 + 3 * f
        k3 = 6 + 3 * f
        for r in range(o3, o3 + 3):
            for c in range(o3, o3 + 3):
                T3[r, c] += (
                    PGq[r, k3] * PG[c, k3] + PGq[r, k3 + 1] * PG[c, k3 + 1] + PGq[r, k3 + 2] * PG[c, k3 + 2]
                )
    for i in range(n):
        for j in range(n):
            Pn[i, j] = T2[i, j] + T3[i, j] * dt
    _store_covariance_into(P, Pn, active)
    _mean_into(R, v, p, gyro, accel, dt, g, acc, ph, dR, Jx, k, k2, RR)


@njit(cache=True)
def _apply_into(
    delta: FloatArray, R: FloatArray, v: FloatArray, p: FloatArray, d: FloatArray,
    active: NDArray[np.bool_], dR: FloatArray, J: FloatArray, k: FloatArray, kk: FloatArray,
    RR: FloatArray, a: FloatArray, b: FloatArray,
) -> None:  # fmt: skip
    """``X <- exp(delta) X`` (eq. 30; the state's vectors ``v``, ``p``, ``d_j`` moved by the
    exponential's rotation plus its Jacobian times their part of ``delta``), in place."""
    _exp_so3_into(delta[0:3], dR, J, k, kk)
    _mm3(dR, R, RR)
    R[:, :] = RR
    _mv3(dR, v, a)
    _mv3(J, delta[3:6], b)
    for i in range(3):
        v[i] = a[i] + b[i]
    _mv3(dR, p, a)
    _mv3(J, delta[6:9], b)
    for i in range(3):
        p[i] = a[i] + b[i]
    for f in range(d.shape[0]):
        if active[f]:
            _mv3(dR, d[f], a)
            _mv3(J, delta[9 + 3 * f : 12 + 3 * f], b)
            for i in range(3):
                d[f, i] = a[i] + b[i]


@njit(cache=True)
def _update_rows(rows: NDArray[np.bool_], nf: int) -> int:
    """The measurement's row count ``m``: 3 per foot of the ``nf`` in the update (``rows[f]``)."""
    m = 0
    for f in range(nf):
        if rows[f]:
            m += 3
    return m


@njit(cache=True)
def _update_small_views(w: FloatArray) -> tuple[Any, ...]:
    """The update's nine 3 x 3 work blocks at the start of ``w`` (the foot's body covariance, its
    product, its world covariance, the mean's increments dR, J, k, kk, RR and three 3-vectors) and
    the offset after them: the set-up that :func:`update_ws` and the dense reference share."""
    o = 0
    c3, o = _take2(w, o, 3, 3)
    t33, o = _take2(w, o, 3, 3)
    Nw, o = _take2(w, o, 3, 3)
    dR, o = _take2(w, o, 3, 3)
    J, o = _take2(w, o, 3, 3)
    k, o = _take2(w, o, 3, 3)
    kk, o = _take2(w, o, 3, 3)
    RR, o = _take2(w, o, 3, 3)
    v3, o = _take2(w, o, 3, 3)  # three 3-vectors: products and the rotated foot point
    return c3, t33, Nw, dR, J, k, kk, RR, v3, o


@njit(cache=True)
def update_ws(
    R: FloatArray, v: FloatArray, p: FloatArray, d: FloatArray, active: NDArray[np.bool_], P: FloatArray,
    rows: NDArray[np.bool_], h: FloatArray, cov_body: FloatArray, k2: float, w: FloatArray,
) -> None:  # fmt: skip
    """:func:`update` in the workspace ``w`` (at least :func:`workspace_size` floats), by the
    measurement's structure (eq. 31): ``H = [0, 0, -I, I_j]`` has one ``-1`` and one ``+1`` per
    row, so ``H P`` (``= (P H^T)^T``, ``P`` symmetric) and ``H P H^T`` are row / column
    differences of ``P``; the gain ``K^T = S^-1 H P`` by the Cholesky factor of ``S = H P H^T +
    N`` (symmetric positive definite); the Joseph form ``(I - K H) P (I - K H)^T + K N K^T`` as
    ``A = P - K (H P)``, then ``A + (K N - A H^T) K^T`` (n x m x n products, m <= 6). Every
    product runs along the rows of ``H P``, ``K^T`` (contiguous, n wide). The same update as
    :func:`update_ws_dense` to rounding (``tests/test_inekf_structured.py``)."""
    n = P.shape[0]
    nf = d.shape[0]
    m = _update_rows(rows, nf)
    if m == 0:
        return
    c3, t33, Nw, dR, J, k, kk, RR, v3, o = _update_small_views(w)
    z, o = _take(w, o, m)
    N, o = _take2(w, o, m, m)
    HP, o = _take2(w, o, m, n)
    L, o = _take2(w, o, m, m)
    Kt, o = _take2(w, o, m, n)
    delta, o = _take(w, o, n)
    A, o = _take2(w, o, n, n)
    Ct, o = _take2(w, o, m, n)
    for i in range(m):
        for j in range(m):
            N[i, j] = 0.0
    # z, N (world) and H P, block by block (a block: the 3 rows of one updated foot)
    r = 0
    for f in range(nf):
        if not rows[f]:
            continue
        c3[:, :] = cov_body[f]
        for i in range(3):
            c3[i, i] += k2
        _mm3(R, c3, t33)
        _mm3(t33, R.T, Nw)
        zw = v3[0]
        _mv3(R, h[f], zw)
        for i in range(3):
            z[r + i] = zw[i] + p[i] - d[f, i]
            for j in range(3):
                N[r + i, r + j] = Nw[i, j]
            for c in range(n):
                HP[r + i, c] = P[9 + 3 * f + i, c] - P[6 + i, c]
        r += 3
    # S = (H P) H^T + N into L, factored in place: S = L L^T (lower triangle)
    r = 0
    for f in range(nf):
        if not rows[f]:
            continue
        for i in range(3):
            for j in range(m):
                L[j, r + i] = HP[j, 9 + 3 * f + i] - HP[j, 6 + i] + N[j, r + i]
        r += 3
    for j in range(m):
        s = L[j, j]
        for q in range(j):
            s -= L[j, q] * L[j, q]
        ljj = math.sqrt(s)
        L[j, j] = ljj
        for i in range(j + 1, m):
            s = L[i, j]
            for q in range(j):
                s -= L[i, q] * L[j, q]
            L[i, j] = s / ljj
    # K^T = S^-1 (H P): forward then back substitution, each row n wide
    for i in range(m):
        for c in range(n):
            Kt[i, c] = HP[i, c]
        for q in range(i):
            lq = L[i, q]
            for c in range(n):
                Kt[i, c] -= lq * Kt[q, c]
        li = 1.0 / L[i, i]
        for c in range(n):
            Kt[i, c] *= li
    for i in range(m - 1, -1, -1):
        for q in range(i + 1, m):
            lq = L[q, i]
            for c in range(n):
                Kt[i, c] -= lq * Kt[q, c]
        li = 1.0 / L[i, i]
        for c in range(n):
            Kt[i, c] *= li
    for c in range(n):
        delta[c] = 0.0
    for j in range(m):
        zj = z[j]
        for c in range(n):
            delta[c] += Kt[j, c] * zj
    _apply_into(delta, R, v, p, d, active, dR, J, k, kk, RR, v3[1], v3[2])
    # Joseph form: A = (I - K H) P = P - K (H P)
    for a in range(n):
        for c in range(n):
            A[a, c] = P[a, c]
        for j in range(m):
            kaj = Kt[j, a]
            for c in range(n):
                A[a, c] -= kaj * HP[j, c]
    # C^T = (K N - A H^T)^T, then A (I - K H)^T + K N K^T = A + C K^T
    for j in range(m):
        for c in range(n):
            Ct[j, c] = 0.0
        for q in range(m):
            nq = N[q, j]
            for c in range(n):
                Ct[j, c] += nq * Kt[q, c]
    r = 0
    for f in range(nf):
        if not rows[f]:
            continue
        for i in range(3):
            for a in range(n):
                Ct[r + i, a] -= A[a, 9 + 3 * f + i] - A[a, 6 + i]
        r += 3
    for a in range(n):
        for j in range(m):
            caj = Ct[j, a]
            for c in range(n):
                A[a, c] += caj * Kt[j, c]
    _store_covariance_into(P, A, active)


# the helpers under public names, for the dense references (hlip.sim.estimators.inekf_dense), which
# share the structured kernels' set-up and mean arithmetic
apply_into = _apply_into
update_rows = _update_rows
update_small_views = _update_small_views
linearisation_into = _linearisation_into
mean_into = _mean_into
propagate_views = _propagate_views
store_covariance_into = _store_covariance_into
take = _take
take2 = _take2
