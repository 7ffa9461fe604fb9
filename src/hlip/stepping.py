"""Stepping stabilization of H-LIP orbits (seed Sec. II-C, Theorems 2.1 and 2.2).

Every controller maps a pre-impact state (x [m], v [m/s]) of the current stance to the step length
l [m] taken at the end of that stance:

* :class:`P1Stepping` -- seed Eq. 13, ``l = l1(x, v) + K (v - v^-*)`` with ``l1 = x + T_DSP v + v / sigma1``.
* :class:`P2Stepping` -- seed Eq. 19, ``l = l2(x, v) - K (v - v^-*_{L/R})`` with
  ``l2 = x + T_DSP v + (v - d2) / sigma2``. Note the minus sign: on a P2 orbit the step-to-step
  velocity error map is ``e+ = -(1 - K lam sinh(lam T_SSP)) e``.
* :class:`LinearStepping` -- the general form ``u = u* + K (X - X*)`` with a 2-vector gain on the
  pre-impact state ``X = [x, v]``; :func:`deadbeat_gain_vector` places both eigenvalues of ``A + B K`` at 0
  and :func:`lqr_gain` solves the discrete-time LQR of the step-to-step model.

For scalar K both seed laws are stabilizing iff ``0 < K < 2 csch(lam T_SSP) / lam`` (Eq. 14) and
deadbeat at ``K* = csch(lam T_SSP) / lam`` (Eq. 15, the scalar :attr:`HLIPParams.deadbeat_gain`);
at K* both equal the general deadbeat law (the 2-vector :func:`deadbeat_gain_vector`).

Each controller has two evaluations: :meth:`SteppingController.step_length` once per step from the
pre-impact state, and :meth:`SteppingController.step_length_continuous` at any time during SSP, which
predicts the pre-impact state in closed form, ``X^- = Phi(T_SSP - t) X(t)``, and applies the same law.
"""

from __future__ import annotations

import math
import warnings
from abc import ABC, abstractmethod
from typing import Literal

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from hlip.dynamics import ssp_flow, step_to_step_matrices
from hlip.errors import InvalidParameter
from hlip.orbits import Orbit, P1Orbit, P2Orbit, Stance, p1_orbit, p2_orbit
from hlip.params import HLIPParams

__all__ = [
    "LinearStepping",
    "P1Stepping",
    "P2Stepping",
    "SteppingController",
    "closed_loop_matrix",
    "deadbeat_gain",
    "deadbeat_gain_vector",
    "lqr_gain",
    "make_controller",
    "seed_gain_as_vector",
]

FloatArray = NDArray[np.float64]


def _gain(params: HLIPParams, gain: float | Literal["deadbeat"]) -> float:
    if isinstance(gain, str):
        if gain != "deadbeat":
            raise InvalidParameter("gain", gain, "'deadbeat' or a real number")
        return params.deadbeat_gain
    try:
        k = float(gain)
    except (TypeError, ValueError):
        raise InvalidParameter("gain", gain, "'deadbeat' or a real number") from None
    if not math.isfinite(k):
        raise InvalidParameter("gain", gain, "finite")
    return k


class SteppingController(ABC):
    """A step-length law on the H-LIP pre-impact state of one plane.

    Subclasses implement :meth:`step_length`; :meth:`step_length_continuous` is shared.
    """

    params: HLIPParams
    orbit: Orbit

    @abstractmethod
    def step_length(self, x: ArrayLike, v: ArrayLike, stance: Stance = Stance.LEFT) -> FloatArray:
        """Step length [m] from the pre-impact state (x [m], v [m/s]) of ``stance``."""

    def _repr_gain(self) -> str:
        return f"gain={float(getattr(self, 'gain', math.nan)):.6g} s"

    def __repr__(self) -> str:
        p = self.params
        extra = ""
        if isinstance(self.orbit, P2Orbit):
            extra = f", x_minus_left={self.orbit.left.x_pre:.6g} m"
        return (
            f"{type(self).__name__}({type(self.orbit).__name__[:2]}, velocity={self.orbit.velocity:.6g} m/s"
            f"{extra}, {self._repr_gain()}, z0={p.z0:g} m, t_ssp={p.t_ssp:g} s, t_dsp={p.t_dsp:g} s)"
        )

    def desired_pre_impact(self, stance: Stance = Stance.LEFT) -> tuple[float, float]:
        """Target pre-impact state (x*, v*) of ``stance`` on the orbit."""
        b = self.orbit.stance(stance)
        return b.x_pre, b.v_pre

    def predict_pre_impact(
        self, x: ArrayLike, v: ArrayLike, t_in_ssp: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Pre-impact state predicted in closed form from the state at time ``t_in_ssp`` [s] of SSP.

        Past the nominal end of SSP (``t_in_ssp >= T_SSP``) the current state is returned.
        """
        t_left = np.maximum(self.params.t_ssp - np.asarray(t_in_ssp, float), 0.0)
        return ssp_flow(self.params, x, v, t_left)

    def step_length_continuous(
        self, x: ArrayLike, v: ArrayLike, t_in_ssp: ArrayLike, stance: Stance = Stance.LEFT
    ) -> FloatArray:
        """Step length [m] from the current SSP state, through the predicted pre-impact state."""
        xp, vp = self.predict_pre_impact(x, v, t_in_ssp)
        return self.step_length(xp, vp, stance)


class P1Stepping(SteppingController):
    """Seed Theorem 2.1: ``l = x + T_DSP v + v / sigma1 + K (v - v^-*)`` (Eqs. 7, 13)."""

    def __init__(
        self, params: HLIPParams, velocity: float, gain: float | Literal["deadbeat"] = "deadbeat"
    ) -> None:
        self.params = params
        self.orbit: P1Orbit = p1_orbit(params, velocity)
        self.gain = _gain(params, gain)

    def step_length(self, x: ArrayLike, v: ArrayLike, stance: Stance = Stance.LEFT) -> FloatArray:
        p = self.params
        xa, va = np.asarray(x, float), np.asarray(v, float)
        l1 = xa + p.t_dsp * va + va / p.sigma1
        return l1 + self.gain * (va - self.orbit.states.v_pre)


class P2Stepping(SteppingController):
    """Seed Theorem 2.2: ``l = x + T_DSP v + (v - d2) / sigma2 - K (v - v^-*_{L/R})`` (Eqs. 11, 19)."""

    def __init__(
        self,
        params: HLIPParams,
        velocity: float,
        x_minus_left: float = 0.0,
        gain: float | Literal["deadbeat"] = "deadbeat",
        *,
        orbit: P2Orbit | None = None,
    ) -> None:
        self.params = params
        self.orbit: P2Orbit = orbit if orbit is not None else p2_orbit(params, velocity, x_minus_left)
        self.gain = _gain(params, gain)

    def step_length(self, x: ArrayLike, v: ArrayLike, stance: Stance = Stance.LEFT) -> FloatArray:
        p = self.params
        xa, va = np.asarray(x, float), np.asarray(v, float)
        l2 = xa + p.t_dsp * va + (va - self.orbit.d2) / p.sigma2
        return l2 - self.gain * (va - self.orbit.stance(Stance(stance)).v_pre)


def closed_loop_matrix(params: HLIPParams, gain_vector: ArrayLike) -> FloatArray:
    """``A + B K`` of the error dynamics under ``u = u* + K (X - X*)``."""
    A, B = step_to_step_matrices(params)
    K = np.asarray(gain_vector, float).reshape(1, 2)
    return A + B @ K


def deadbeat_gain_vector(params: HLIPParams) -> FloatArray:
    """2-vector K [1, s] on ``X = [x, v]`` with both eigenvalues of ``A + B K`` at zero (Ackermann's
    formula). Not the scalar K* [s] of the seed's laws (Eq. 15), which is
    :attr:`HLIPParams.deadbeat_gain`."""
    A, B = step_to_step_matrices(params)
    ctrb = np.hstack([B, A @ B])
    k_ack = np.array([[0.0, 1.0]]) @ np.linalg.solve(ctrb, A @ A)
    return -k_ack.ravel()


def deadbeat_gain(params: HLIPParams) -> FloatArray:
    """Deprecated name of :func:`deadbeat_gain_vector` (the 2-vector K); it was easily confused with
    the scalar K* [s], :attr:`HLIPParams.deadbeat_gain`. Warns with :class:`DeprecationWarning`."""
    warnings.warn(
        "hlip.deadbeat_gain(params) is the 2-vector gain and is renamed deadbeat_gain_vector; "
        "the scalar K* [s] is HLIPParams.deadbeat_gain",
        DeprecationWarning,
        stacklevel=2,
    )
    return deadbeat_gain_vector(params)


def lqr_gain(params: HLIPParams, Q: ArrayLike | None = None, R: float = 1.0) -> FloatArray:
    """2-vector K of the infinite-horizon discrete LQR on the step-to-step model.

    Minimises ``sum e_k^T Q e_k + R (u_k - u*)^2``; default ``Q = I`` (errors in [m] and [m/s]).
    """
    A, B = step_to_step_matrices(params)
    Qm = np.eye(2) if Q is None else np.asarray(Q, float)
    if Qm.shape != (2, 2):
        raise InvalidParameter("Q shape", Qm.shape, "(2, 2)")
    if not R > 0:
        raise InvalidParameter("R", R, "> 0")
    Rm = np.array([[float(R)]])
    P = scipy.linalg.solve_discrete_are(A, B, Qm, Rm)
    k = np.linalg.solve(Rm + B.T @ P @ B, B.T @ P @ A)
    return -k.ravel()


def seed_gain_as_vector(params: HLIPParams, kind: Literal["p1", "p2"], gain: float) -> FloatArray:
    """The seed's scalar-gain law written as ``u = u* + K_vec (X - X*)``.

    P1: ``K_vec = [1, T_DSP + 1/sigma1 + K]``; P2: ``K_vec = [1, T_DSP + 1/sigma2 - K]``.
    """
    if kind == "p1":
        return np.array([1.0, params.t_dsp + 1.0 / params.sigma1 + gain])
    if kind == "p2":
        return np.array([1.0, params.t_dsp + 1.0 / params.sigma2 - gain])
    raise InvalidParameter("orbit", kind, "'p1' or 'p2'")


class LinearStepping(SteppingController):
    """General form ``u = u*_{stance} + K (X - X*_{stance})`` on an orbit (P1 or P2)."""

    def __init__(self, orbit: Orbit, gain_vector: ArrayLike | None = None) -> None:
        self.params = orbit.params
        self.orbit = orbit
        K = deadbeat_gain_vector(self.params) if gain_vector is None else np.asarray(gain_vector, float)
        if K.shape != (2,) or not np.all(np.isfinite(K)):
            raise InvalidParameter("gain_vector", K.tolist(), "two finite numbers")
        self.gain_vector = K

    def _repr_gain(self) -> str:
        k1, k2 = self.gain_vector
        return f"gain_vector=[{k1:.6g}, {k2:.6g} s]"

    def step_length(self, x: ArrayLike, v: ArrayLike, stance: Stance = Stance.LEFT) -> FloatArray:
        b = self.orbit.stance(Stance(stance))
        xa, va = np.asarray(x, float), np.asarray(v, float)
        k1, k2 = self.gain_vector
        return b.step_length + k1 * (xa - b.x_pre) + k2 * (va - b.v_pre)


def make_controller(
    params: HLIPParams,
    kind: str,
    velocity: float,
    *,
    x_minus_left: float = 0.0,
    gain: float | Literal["deadbeat"] = "deadbeat",
) -> SteppingController:
    """Seed controller for ``kind`` in {"p1", "p2"} (Theorem 2.1 or 2.2)."""
    if kind == "p1":
        return P1Stepping(params, velocity, gain)
    if kind == "p2":
        return P2Stepping(params, velocity, x_minus_left, gain)
    raise InvalidParameter("orbit", kind, "'p1' or 'p2'")
