"""H-LIP parameters (seed Sec. II-A) as a frozen dataclass with derived quantities.

Symbols (paper -> code): z0 -> ``z0`` [m], T_SSP -> ``t_ssp`` [s], T_DSP -> ``t_dsp`` [s], g -> ``g``
[m/s^2], lambda = sqrt(g / z0) -> ``lam`` [1/s], sigma1 (Eq. 6) -> ``sigma1`` [1/s], sigma2 (Eq. 10) ->
``sigma2`` [1/s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hlip.errors import InvalidParameter

__all__ = ["DEFAULT_G", "DEFAULT_T_DSP", "DEFAULT_T_SSP", "DEFAULT_Z0", "HLIPParams"]

DEFAULT_Z0 = 0.8  # [m]
DEFAULT_T_SSP = 0.35  # [s]
DEFAULT_T_DSP = 0.05  # [s]
DEFAULT_G = 9.81  # [m/s^2]


def _check_positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidParameter(name, value, "a real number") from None
    if not math.isfinite(v):
        raise InvalidParameter(name, value, "finite")
    if allow_zero:
        if v < 0.0:
            raise InvalidParameter(name, value, ">= 0")
    elif v <= 0.0:
        raise InvalidParameter(name, value, "> 0")
    return v


@dataclass(frozen=True)
class HLIPParams:
    """Parameters of one plane of the H-LIP.

    Attributes:
        z0: Nominal height of the point mass [m], > 0.
        t_ssp: Single-support duration T_SSP [s], > 0.
        t_dsp: Double-support duration T_DSP [s], >= 0 (0 recovers the passive LIP with instant transfer).
        g: Gravitational acceleration [m/s^2], > 0.
    """

    z0: float = DEFAULT_Z0
    t_ssp: float = DEFAULT_T_SSP
    t_dsp: float = DEFAULT_T_DSP
    g: float = DEFAULT_G

    def __post_init__(self) -> None:
        object.__setattr__(self, "z0", _check_positive("z0", self.z0))
        object.__setattr__(self, "t_ssp", _check_positive("t_ssp", self.t_ssp))
        object.__setattr__(self, "t_dsp", _check_positive("t_dsp", self.t_dsp, allow_zero=True))
        object.__setattr__(self, "g", _check_positive("g", self.g))
        if self.lam * self.t_ssp > 350.0:
            raise InvalidParameter("lambda * t_ssp", self.lam * self.t_ssp, "<= 350 (cosh overflows beyond)")

    @property
    def lam(self) -> float:
        """lambda = sqrt(g / z0) [1/s] (seed Eq. SSP)."""
        return math.sqrt(self.g / self.z0)

    @property
    def period(self) -> float:
        """Step period T = T_SSP + T_DSP [s]."""
        return self.t_ssp + self.t_dsp

    @property
    def sigma1(self) -> float:
        """P1 orbital slope sigma1 = lambda coth(lambda T_SSP / 2) [1/s] (seed Eq. 6)."""
        return self.lam / math.tanh(0.5 * self.lam * self.t_ssp)

    @property
    def sigma2(self) -> float:
        """P2 orbital slope sigma2 = lambda tanh(lambda T_SSP / 2) [1/s] (seed Eq. 10)."""
        return self.lam * math.tanh(0.5 * self.lam * self.t_ssp)

    @property
    def deadbeat_gain(self) -> float:
        """Optimal (deadbeat) gain K* = csch(lambda T_SSP) / lambda [s] (seed Eq. 15)."""
        return 1.0 / (self.lam * math.sinh(self.lam * self.t_ssp))

    @property
    def gain_range(self) -> tuple[float, float]:
        """Open interval of stabilizing gains 0 < K < 2 csch(lambda T_SSP) / lambda [s] (seed Eq. 14)."""
        return (0.0, 2.0 * self.deadbeat_gain)
