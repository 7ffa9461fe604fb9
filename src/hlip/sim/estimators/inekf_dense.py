"""The InEKF's propagation and contact update by dense products: the references of the structured
kernels of :mod:`hlip.sim.estimators.inekf_kernels` (``propagate_ws``, ``update_ws``), which replaced
them (``tests/test_inekf_structured.py`` compares the two to rounding). Same arguments and
workspace as theirs (:func:`~hlip.sim.estimators.inekf_kernels.workspace_size`).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.sim.estimators.inekf_kernels import apply_into as _apply_into
from hlip.sim.estimators.inekf_kernels import linearisation_into as _linearisation_into
from hlip.sim.estimators.inekf_kernels import mean_into as _mean_into
from hlip.sim.estimators.inekf_kernels import propagate_views as _propagate_views
from hlip.sim.estimators.inekf_kernels import store_covariance_into as _store_covariance_into
from hlip.sim.estimators.inekf_kernels import take as _take
from hlip.sim.estimators.inekf_kernels import take2 as _take2
from hlip.sim.estimators.inekf_kernels import update_rows as _update_rows
from hlip.sim.estimators.inekf_kernels import update_small_views as _update_small_views
from hlip.sim.estimators.inekf_kernels import workspace_size

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = ["propagate_dense", "propagate_ws_dense", "update_ws_dense"]

FloatArray = NDArray[np.float64]


@njit(cache=True)
def propagate_dense(
    R: FloatArray, v: FloatArray, p: FloatArray, d: FloatArray, active: NDArray[np.bool_], P: FloatArray,
    gyro: FloatArray, accel: FloatArray, dt: float, g: FloatArray, sg2: float, sa2: float, sd2: float,
) -> None:  # fmt: skip
    """:func:`~hlip.sim.estimators.inekf_kernels.propagate` by :func:`propagate_ws_dense` (the
    reference arithmetic)."""
    w = np.empty(workspace_size(P.shape[0], d.shape[0]))
    propagate_ws_dense(R, v, p, d, active, P, gyro, accel, dt, g, sg2, sa2, sd2, w)


@njit(cache=True)
def propagate_ws_dense(
    R: FloatArray, v: FloatArray, p: FloatArray, d: FloatArray, active: NDArray[np.bool_], P: FloatArray,
    gyro: FloatArray, accel: FloatArray, dt: float, g: FloatArray, sg2: float, sa2: float, sd2: float,
    w: FloatArray,
) -> None:  # fmt: skip
    """:func:`~hlip.sim.estimators.inekf_kernels.propagate_ws` by dense products (``Phi P
    Phi^T``, ``Phi G``, ``(Phi G) Qc (Phi G)^T``: BLAS on the full matrices): the arithmetic
    before the structured one, kept as its reference (``tests/test_inekf_structured.py``)."""
    n = P.shape[0]
    nf = d.shape[0]
    nq = 6 + 3 * nf
    gx, s3, vR, pR, dR, k, k2, Jx, RR, phi, T1, T2, T3, Pn, G, PG, PGq, qc, acc, ph = _propagate_views(
        w, n, nf
    )
    _linearisation_into(R, v, p, d, active, dt, g, sg2, sa2, sd2, gx, s3, vR, pR, dR, phi, G, qc)
    np.dot(phi, G, PG)
    for i in range(n):
        for j in range(nq):
            PGq[i, j] = PG[i, j] * qc[j]
    np.dot(phi, P, T1)
    np.dot(T1, phi.T, T2)
    np.dot(PGq, PG.T, T3)
    for i in range(n):
        for j in range(n):
            Pn[i, j] = T2[i, j] + T3[i, j] * dt
    _store_covariance_into(P, Pn, active)
    _mean_into(R, v, p, gyro, accel, dt, g, acc, ph, dR, Jx, k, k2, RR)


@njit(cache=True)
def update_ws_dense(
    R: FloatArray, v: FloatArray, p: FloatArray, d: FloatArray, active: NDArray[np.bool_], P: FloatArray,
    rows: NDArray[np.bool_], h: FloatArray, cov_body: FloatArray, k2: float, w: FloatArray,
) -> None:  # fmt: skip
    """:func:`~hlip.sim.estimators.inekf_kernels.update_ws` by dense products (``H`` formed,
    ``P H^T``, ``K H``, the Joseph form's ``(I - K H) P (I - K H)^T`` and ``K N K^T`` by BLAS on
    the full matrices, ``K`` by LAPACK's ``gesv``): the arithmetic before the structured one, kept
    as its reference
    (``tests/test_inekf_structured.py``)."""
    n = P.shape[0]
    nf = d.shape[0]
    m = _update_rows(rows, nf)
    if m == 0:
        return
    c3, t33, Nw, dR, J, k, kk, RR, v3, o = _update_small_views(w)
    H, o = _take2(w, o, m, n)
    z, o = _take(w, o, m)
    N, o = _take2(w, o, m, m)
    HPHt, o = _take2(w, o, m, m)
    PHt, o = _take2(w, o, n, m)
    S, o = _take2(w, o, m, m)
    delta, o = _take(w, o, n)
    KH, o = _take2(w, o, n, n)
    IKH, o = _take2(w, o, n, n)
    A1, o = _take2(w, o, n, n)
    A2, o = _take2(w, o, n, n)
    Pn, o = _take2(w, o, n, n)
    KN, o = _take2(w, o, n, m)
    for i in range(m):
        z[i] = 0.0
        for j in range(n):
            H[i, j] = 0.0
        for j in range(m):
            N[i, j] = 0.0
    r = 0
    for f in range(nf):
        if not rows[f]:
            continue
        c3[:, :] = cov_body[f]
        for i in range(3):
            c3[i, i] += k2
        np.dot(R, c3, t33)
        np.dot(t33, R.T, Nw)
        zw = v3[0]
        np.dot(R, h[f], zw)
        for i in range(3):
            H[r + i, 6 + i] = -1.0
            H[r + i, 9 + 3 * f + i] = 1.0
            z[r + i] = zw[i] + p[i] - d[f, i]
            for j in range(3):
                N[r + i, r + j] = Nw[i, j]
        r += 3
    np.dot(P, H.T, PHt)
    np.dot(H, PHt, HPHt)
    for i in range(m):
        for j in range(m):
            S[i, j] = HPHt[i, j] + N[i, j]
    K = np.linalg.solve(S, PHt.T).T
    np.dot(K, z, delta)
    _apply_into(delta, R, v, p, d, active, dR, J, k, kk, RR, v3[1], v3[2])
    np.dot(K, H, KH)
    for i in range(n):
        for j in range(n):
            IKH[i, j] = (1.0 if i == j else 0.0) - KH[i, j]
    np.dot(IKH, P, A1)
    np.dot(A1, IKH.T, A2)
    np.dot(K, N, KN)
    np.dot(KN, K.T, A1)
    for i in range(n):
        for j in range(n):
            Pn[i, j] = A2[i, j] + A1[i, j]
    _store_covariance_into(P, Pn, active)
