"""The legs' ``lam^2 = F / (m r)`` recorded over a domain of the hybrid simulation (issue 14).

The aSLIP's horizontal law is ``x_ddot = sum_i c_i F_i (x - a_i) / (m r_i)`` (:mod:`hlip.aslip.model`):
linear in the mass position relative to each foot for given ``lam_i^2(t) = F_i / (m r_i)``. The
simulator records both legs' ``lam_i^2`` [1/s^2] at every tick end of a domain (and at its events) so
that the stepping law can take the step-to-step map of the last realised step
(:meth:`hlip.aslip.matching.GaitLinearization.with_ssp_profile`, ``with_dsp_profile``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from hlip.aslip.model import NX

__all__ = ["DomainProfile", "contact_flags"]

FloatArray = NDArray[np.float64]


def contact_flags(domain: str, stance: int) -> tuple[float, float]:
    """Contact flags of legs 0 and 1 in ``domain`` (``"ssp"`` / ``"dsp"``) with ``stance`` the SSP stance
    leg (both legs in the DSP)."""
    if domain == "dsp":
        return (1.0, 1.0)
    return (1.0, 0.0) if stance == 0 else (0.0, 1.0)


class DomainProfile:
    """Both legs' ``lam^2 = F / (m r)`` [1/s^2] over the current domain at the recorded times [s] since
    its start (``F`` [N] the clipped force in contact, 0 for a swing leg; ``r`` [m] from the leg's foot;
    ``mass`` [kg])."""

    def __init__(self, mass: float) -> None:
        self.m = float(mass)
        self.feet = np.zeros(2)
        self.tau: list[FloatArray] = []
        self.lam2: list[FloatArray] = []

    def start(self, X: FloatArray, feet: FloatArray, F: FloatArray, contact: tuple[float, float]) -> None:
        """A domain begins in state ``X`` (8) with the feet at ``feet`` [m] and raw forces ``F`` [N]."""
        self.feet = np.array(feet[:2], float)
        self.tau, self.lam2 = [], []
        Fc = (np.maximum(np.asarray(F, float), 0.0) * np.array(contact)).reshape(2, 1)
        self.add(np.zeros(1), X.reshape(NX, 1), Fc)

    def add(self, tau: FloatArray, X: FloatArray, F: FloatArray) -> None:
        """Samples at times ``tau`` (n) [s] with states ``X`` (8 x n) and clipped forces ``F`` (2 x n)."""
        if len(tau):
            r = np.hypot(X[0][None, :] - self.feet[:, None], X[1][None, :])
            self.tau.append(np.asarray(tau, float))
            self.lam2.append(np.asarray(F, float) / (self.m * r))

    def arrays(self) -> tuple[FloatArray, FloatArray]:
        """``(tau (n), lam2 (2 x n))`` of the domain so far."""
        return np.concatenate(self.tau), np.concatenate(self.lam2, axis=1)
