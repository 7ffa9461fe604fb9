"""The walking domain state machine, separate from the QP: stand -> SSP -> DSP -> SSP -> ...

Robot-agnostic: the robot says when its swing foot touched down (a callable, evaluated only when the
SSP is old enough); the machine keeps the domain, the stance leg and the domain's start time
(seed Sec. II: SSP of T_SSP, DSP of T_DSP, the leading leg becomes the stance leg).

* STAND -> SSP (left stance) at ``stand_time_s``;
* SSP -> DSP at touchdown after ``min_ssp_fraction`` of T_SSP, or at the timeout: ``max_ssp_fraction``
  T_SSP, or, while the robot's touchdown comes from a contact estimate (``update``'s ``reaching``),
  the later of that and T_SSP + ``reach_s`` (the swing's reach past T_SSP, given by the robot: the
  time its late descent takes to reach ``reach_depth_m`` below the stance foot);
* DSP -> SSP after T_DSP, the other leg in stance.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from hlip.domain import Domain
from hlip.orbits import Stance
from hlip.wbc.config import DomainConfig

__all__ = ["DomainMachine", "Switch", "SwitchKind"]

# the members update compares with every tick, as module names (an enum class's attribute read
# costs ~70 ns more than a global's)
_STAND, _SSP, _DSP = Domain.STAND, Domain.SSP, Domain.DSP


class SwitchKind(Enum):
    """What a domain switch was."""

    FIRST_STEP = "first-step"  # STAND -> SSP
    TOUCHDOWN = "touchdown"  # SSP -> DSP
    LIFTOFF = "liftoff"  # DSP -> SSP (support switch)


@dataclass(frozen=True)
class Switch:
    """A switch at ``t_s``: its kind, the stance leg before it and how long the ended domain lasted [s]."""

    kind: SwitchKind
    t_s: float
    previous_stance: Stance
    ended_s: float


_TOUCHDOWN = SwitchKind.TOUCHDOWN


def _switch(kind: SwitchKind, t_s: float, previous_stance: Stance, ended_s: float) -> Switch:
    """``Switch(kind, t_s, previous_stance, ended_s)`` with its fields set at once (the frozen
    dataclass's ``__init__`` sets them one ``object.__setattr__`` each: a switch tick's cost)."""
    sw = _new(Switch)
    _set(sw, "__dict__", {"kind": kind, "t_s": t_s, "previous_stance": previous_stance, "ended_s": ended_s})
    return sw


_new, _set = object.__new__, object.__setattr__


class DomainMachine:
    """Domain and stance of a walking controller.

    Args:
        config: Touchdown and SSP-duration thresholds (``wbc.domain.*``).
        t_ssp_s, t_dsp_s: The gait's nominal SSP and DSP durations [s].
        stand_time_s: Standing time before the first step [s].
        reach_s: How long past T_SSP the swing keeps reaching down for the ground [s] (0: the
            timeout is ``max_ssp_fraction`` T_SSP alone).
    """

    def __init__(
        self, config: DomainConfig, t_ssp_s: float, t_dsp_s: float, stand_time_s: float, reach_s: float = 0.0
    ) -> None:
        self.cfg = config
        self.t_ssp_s, self.t_dsp_s, self.stand_time_s = t_ssp_s, t_dsp_s, stand_time_s
        self.min_ssp_s = config.min_ssp_fraction * t_ssp_s  # shortest SSP [s] (the touchdown test's start)
        self.timeout_s = config.max_ssp_fraction * t_ssp_s  # longest SSP [s]
        self.reach_timeout_s = max(self.timeout_s, t_ssp_s + reach_s)  # ... while reaching [s]
        self.domain = Domain.STAND
        self.stance = Stance.LEFT
        self.t_domain = 0.0  # start of the current domain [s]
        self.last_ssp_s = t_ssp_s  # duration of the last completed SSP [s]

    def update(
        self, t: float, swing_touched_down: Callable[[], bool], reaching: bool = False
    ) -> Switch | None:
        """Advance to time ``t`` [s]; returns the switch that happened (None: none). ``reaching``:
        the touchdown comes from a contact estimate, so the swing reaches on past T_SSP until it
        (the timeout ``reach_timeout_s``); without one (a rule on the foot's height) a reach would
        push a landed foot into the ground, so the timeout is ``timeout_s``."""
        domain = self.domain
        if domain is _STAND:
            if t < self.stand_time_s:
                return None
            return self._enter_ssp(t, Stance.LEFT, SwitchKind.FIRST_STEP)
        ts = t - self.t_domain
        if domain is _SSP:
            timeout = self.reach_timeout_s if reaching else self.timeout_s
            if (ts >= self.min_ssp_s and swing_touched_down()) or ts >= timeout:
                self.domain, self.last_ssp_s, self.t_domain = _DSP, ts, t
                return _switch(_TOUCHDOWN, t, self.stance, ts)
            return None
        if ts >= self.t_dsp_s:  # DSP over: the leading leg takes the stance
            return self._enter_ssp(t, self.stance.other, SwitchKind.LIFTOFF)
        return None

    def _enter_ssp(self, t: float, stance: Stance, kind: SwitchKind) -> Switch:
        previous, ended = self.stance, t - self.t_domain
        self.domain, self.stance, self.t_domain = Domain.SSP, stance, t
        return _switch(kind, t, previous, ended)
