"""SO(3) and SE_K(3) maps used by the invariant EKF (Barrau & Bonnabel 2017; Hartley et al., IJRR 2020).

SE_K(3) ("SE_{K+1}(3)" with K vectors) is the group of matrices ``[[R, x_1 .. x_K], [0, I_K]]``; its
Lie algebra element for the tangent vector ``xi = (phi, xi_1, .., xi_K)`` (3 (K+1) numbers, rotation
first) is ``[[phi^, xi_1 .. xi_K], [0, 0]]``. We store group elements as a rotation ``R`` (3, 3) and a
(K, 3) array of the vectors, never as the big matrix.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["exp_sek3", "exp_so3", "left_jacobian_so3", "log_so3", "skew"]

FloatArray = NDArray[np.float64]


def skew(w: FloatArray) -> FloatArray:
    """The matrix ``w^`` with ``w^ u = w x u``."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def exp_so3(phi: FloatArray) -> FloatArray:
    """Rodrigues' formula: ``Exp(phi) = I + sin(t)/t phi^ + (1 - cos t)/t^2 phi^2`` with t = |phi| [rad]."""
    t2 = float(phi @ phi)
    k = skew(phi)
    if t2 < 1e-12:
        return np.eye(3) + k + 0.5 * (k @ k)
    t = math.sqrt(t2)
    return np.eye(3) + (math.sin(t) / t) * k + ((1.0 - math.cos(t)) / t2) * (k @ k)


def left_jacobian_so3(phi: FloatArray) -> FloatArray:
    """Left Jacobian of SO(3): ``J_l(phi) = I + (1 - cos t)/t^2 phi^ + (t - sin t)/t^3 phi^2``."""
    t2 = float(phi @ phi)
    k = skew(phi)
    if t2 < 1e-12:
        return np.eye(3) + 0.5 * k + (k @ k) / 6.0
    t = math.sqrt(t2)
    return np.eye(3) + ((1.0 - math.cos(t)) / t2) * k + ((t - math.sin(t)) / (t2 * t)) * (k @ k)


def log_so3(R: FloatArray) -> FloatArray:
    """Inverse of :func:`exp_so3` for rotation angles below pi [rad]."""
    c = max(-1.0, min(1.0, 0.5 * (float(np.trace(R)) - 1.0)))
    t = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if t < 1e-6:
        return 0.5 * w
    return (t / (2.0 * math.sin(t))) * w


def exp_sek3(xi: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Exponential of SE_K(3): ``xi`` (3 (K + 1),) -> (``Exp(phi)``, (K, 3) vectors ``J_l(phi) xi_k``)."""
    phi = xi[:3]
    return exp_so3(phi), xi[3:].reshape(-1, 3) @ left_jacobian_so3(phi).T
