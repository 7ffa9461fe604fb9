"""Compiled (numba) propagation and contact update of :class:`~hlip.sim.estimators.inekf.InEKF`.

The same equations as the module docstring of :mod:`hlip.sim.estimators.inekf` (Hartley et al., IJRR
2020, eqs. 19, 24-25, 30-31), on the filter's arrays in place: with numpy, one tick is a few dozen
small array operations whose per-call overhead dominates; compiled, it is a few microseconds.
tests/test_inekf.py checks the filter (consistency, switching) through these kernels.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["propagate", "update"]

FloatArray = NDArray[np.float64]


@njit(cache=True)
def _skew(w: FloatArray) -> FloatArray:
    out = np.zeros((3, 3))
    out[0, 1], out[0, 2], out[1, 2] = -w[2], w[1], -w[0]
    out[1, 0], out[2, 0], out[2, 1] = w[2], -w[1], w[0]
    return out


@njit(cache=True)
def _exp_so3(phi: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Rodrigues' formula and the left Jacobian of SO(3)."""
    t2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    k = _skew(phi)
    k2 = k @ k
    if t2 < 1e-12:
        a, b, c = 1.0, 0.5, 1.0 / 6.0
        a2 = 0.5
    else:
        t = math.sqrt(t2)
        a = math.sin(t) / t
        a2 = (1.0 - math.cos(t)) / t2
        b = a2
        c = (t - math.sin(t)) / (t2 * t)
    R = np.eye(3) + a * k + a2 * k2
    J = np.eye(3) + b * k + c * k2
    return R, J


@njit(cache=True)
def _store_covariance(P: FloatArray, Pn: FloatArray, active: np.ndarray) -> None:
    """``P = sym(Pn)`` with the rows and columns of every inactive foot (state block
    ``9 + 3 f : 12 + 3 f``) zeroed: a foot out of contact carries no covariance."""
    n = Pn.shape[0]
    for f in range(active.shape[0]):
        if not active[f]:
            for i in range(9 + 3 * f, 12 + 3 * f):
                for j in range(n):
                    Pn[i, j] = 0.0
                    Pn[j, i] = 0.0
    P[:, :] = 0.5 * (Pn + Pn.T)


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
    then the mean; ``sg2``, ``sa2``, ``sd2`` are the gyro, accelerometer and contact noise densities."""
    n = P.shape[0]
    nf = d.shape[0]
    gx = _skew(g)
    phi = np.eye(n)
    for i in range(3):
        for j in range(3):
            phi[3 + i, j] = gx[i, j] * dt
            phi[6 + i, j] = 0.5 * dt * dt * gx[i, j]
        phi[6 + i, 3 + i] = dt
    G = np.zeros((n, 6 + 3 * nf))
    qc = np.empty(6 + 3 * nf)
    vR = _skew(v) @ R
    pR = _skew(p) @ R
    for i in range(3):
        for j in range(3):
            G[i, j] = R[i, j]
            G[3 + i, j] = vR[i, j]
            G[3 + i, 3 + j] = R[i, j]
            G[6 + i, j] = pR[i, j]
    for f in range(nf):
        if active[f]:
            dR = _skew(d[f]) @ R
            for i in range(3):
                for j in range(3):
                    G[9 + 3 * f + i, j] = dR[i, j]
                    G[9 + 3 * f + i, 6 + 3 * f + j] = R[i, j]
    for i in range(3):
        qc[i] = sg2
        qc[3 + i] = sa2
    for i in range(3 * nf):
        qc[6 + i] = sd2
    PG = phi @ G
    PGq = PG * qc
    Pn = phi @ P @ phi.T + (PGq @ PG.T) * dt
    _store_covariance(P, Pn, active)
    acc_w = R @ accel + g
    for i in range(3):
        p[i] += v[i] * dt + 0.5 * dt * dt * acc_w[i]
        v[i] += acc_w[i] * dt
    dR, _ = _exp_so3(gyro * dt)
    R[:, :] = R @ dR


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
    ``H = [0, 0, -I, I_j]``, ``N = R (cov + k2 I) R^T``; ``X <- exp(K z) X``, Joseph-form ``P``."""
    n = P.shape[0]
    nf = d.shape[0]
    m = 0
    for f in range(nf):
        if rows[f]:
            m += 3
    if m == 0:
        return
    H = np.zeros((m, n))
    z = np.zeros(m)
    N = np.zeros((m, m))
    r = 0
    for f in range(nf):
        if not rows[f]:
            continue
        c = cov_body[f].copy()
        for i in range(3):
            c[i, i] += k2
        Nw = R @ c @ R.T
        zw = R @ h[f]
        for i in range(3):
            H[r + i, 6 + i] = -1.0
            H[r + i, 9 + 3 * f + i] = 1.0
            z[r + i] = zw[i] + p[i] - d[f, i]
            for j in range(3):
                N[r + i, r + j] = Nw[i, j]
        r += 3
    PHt = P @ H.T
    S = H @ PHt + N
    K = np.linalg.solve(S, PHt.T).T
    delta = K @ z
    dR, J = _exp_so3(delta[0:3])
    R[:, :] = dR @ R
    v[:] = dR @ v + J @ delta[3:6]
    p[:] = dR @ p + J @ delta[6:9]
    for f in range(nf):
        if active[f]:
            d[f] = dR @ d[f] + J @ delta[9 + 3 * f : 12 + 3 * f]
    IKH = np.eye(n) - K @ H
    Pn = IKH @ P @ IKH.T + K @ N @ K.T
    _store_covariance(P, Pn, active)
