"""Closed-form H-LIP dynamics (seed Sec. II-A, Eqs. 1-4) and the step-to-step map.

State of one plane: ``x`` = COM position minus stance-foot position [m], ``v`` = COM velocity [m/s].
All functions broadcast over numpy arrays, so a batch of states is evaluated in one call.

The step-to-step map is written on the pre-impact states of the SSP (end of SSP, seed's
``x^-_SSP``): a DSP of duration T_DSP at constant velocity (Eq. 4), the support switch
``x <- x - l`` (Eq. 2), then an SSP of duration T_SSP (Eq. 3)::

    X_{k+1} = A X_k + B l_k,   A = Phi(T_SSP) [[1, T_DSP], [0, 1]],   B = -Phi(T_SSP) [1, 0]^T

with the SSP transition matrix ``Phi(t) = [[cosh(lam t), sinh(lam t)/lam], [lam sinh(lam t), cosh(lam t)]]``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hlip.params import HLIPParams

__all__ = [
    "dsp_flow",
    "orbital_energy",
    "ssp_flow",
    "ssp_transition_matrix",
    "step_to_step",
    "step_to_step_matrices",
]

FloatArray = NDArray[np.float64]


def ssp_transition_matrix(params: HLIPParams, t: float) -> FloatArray:
    """Phi(t), the SSP state-transition matrix of ``xddot = lam^2 x`` (seed Eq. 3) [-, s; 1/s, -]."""
    lam = params.lam
    c, s = np.cosh(lam * t), np.sinh(lam * t)
    return np.array([[c, s / lam], [lam * s, c]])


def ssp_flow(params: HLIPParams, x0: ArrayLike, v0: ArrayLike, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """SSP closed form (seed Eq. 3): state after time ``t`` [s] in SSP from (x0 [m], v0 [m/s]).

    ``x(t) = c1 e^{lam t} + c2 e^{-lam t}``, ``c1,2 = (x0 +- v0 / lam) / 2``, written with cosh/sinh.
    """
    lam = params.lam
    x0a, v0a, ta = np.asarray(x0, float), np.asarray(v0, float), np.asarray(t, float)
    c, s = np.cosh(lam * ta), np.sinh(lam * ta)
    return c * x0a + s / lam * v0a, lam * s * x0a + c * v0a


def dsp_flow(x0: ArrayLike, v0: ArrayLike, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """DSP closed form (seed Eq. 4): constant velocity, ``x(t) = x0 + v0 t``."""
    x0a, v0a, ta = np.asarray(x0, float), np.asarray(v0, float), np.asarray(t, float)
    return x0a + v0a * ta, v0a + 0.0 * ta


def orbital_energy(params: HLIPParams, x: ArrayLike, v: ArrayLike) -> FloatArray:
    """Orbital energy ``E = v^2 - lam^2 x^2`` [m^2/s^2] (seed Eq. 5), conserved in SSP."""
    xa, va = np.asarray(x, float), np.asarray(v, float)
    return va * va - params.lam**2 * xa * xa


def step_to_step_matrices(params: HLIPParams) -> tuple[FloatArray, FloatArray]:
    """(A, B) of the linear step-to-step map ``X_{k+1} = A X_k + B l_k`` on pre-impact states."""
    phi = ssp_transition_matrix(params, params.t_ssp)
    dsp = np.array([[1.0, params.t_dsp], [0.0, 1.0]])
    return phi @ dsp, -phi[:, :1]


def step_to_step(
    params: HLIPParams, x: ArrayLike, v: ArrayLike, step_length: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Next pre-impact state from a pre-impact state (x [m], v [m/s]) and a step length l [m].

    DSP for T_DSP (Eq. 4), support switch ``x+ = x- - l`` (Eq. 2), SSP for T_SSP (Eq. 3).
    """
    xd, vd = dsp_flow(x, v, params.t_dsp)
    return ssp_flow(params, xd - np.asarray(step_length, float), vd, params.t_ssp)
