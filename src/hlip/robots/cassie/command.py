"""When the velocity command starts and how it ramps (``command_time``, ``command_ramp``,
``command_phase`` of the walk's config tree): one encoding for the controller and the figures.

The controller hands the command to the step planner once per step, at each lift-off (the orbits
of the ramped command, seed Sec. III); :func:`command_start_s` fixes the ramp's start from the
lift-offs, :func:`ramped_command` is the command at a time.
"""

from __future__ import annotations

from collections.abc import Sequence

from hlip.orbits import Stance
from hlip.planner import smooth_blend

__all__ = ["COMMAND_PHASES", "command_start_s", "ramped_command"]

COMMAND_PHASES = ("any", "swing-out", "swing-in")


def command_start_s(
    velocity: tuple[float, float],
    command_time_s: float,
    command_phase: str,
    step_period_s: float,
    liftoffs: Sequence[tuple[float, Stance]],
) -> float | None:
    """The start [s] of the command's ramp, from the lift-offs so far (SSP start [s], its stance
    leg; the first step's included); None while it is not fixed yet (the command is then 0).

    ``command_phase="any"``, or no lateral command (vy = 0): ``command_time_s``. ``"swing-out"`` /
    ``"swing-in"`` with vy != 0: the lift-off *before* the first lift-off at or after
    ``command_time_s`` whose swing leg is the one on the commanded side (``"swing-out"``: the left
    leg for vy > 0, i.e. a right stance) or the other one (``"swing-in"``: the right leg for vy > 0,
    stepping toward the stance foot first). The ramp is 0 at its start, so the command's first
    nonzero step is planned in that stance, and a command and its mirror (vy -> -vy) meet the gait
    at mirrored phases whatever ``command_time_s`` (docs/cassie.md, *Mirror symmetry*). Without an
    earlier lift-off: one nominal step ``step_period_s`` (T_SSP + T_DSP) before.
    """
    vy = velocity[1]
    if command_phase == "any" or vy == 0.0:
        return command_time_s
    prev: float | None = None
    for t, stance in liftoffs:
        if t >= command_time_s:
            out_swing = (stance is Stance.RIGHT) == (vy > 0.0)  # the commanded side's leg swings
            if out_swing == (command_phase == "swing-out"):
                return prev if prev is not None else t - step_period_s
        prev = t
    return None


def ramped_command(
    velocity: tuple[float, float], ramp_s: float, t_start_s: float | None, t: float
) -> tuple[float, float]:
    """The command (vx, vy) [m/s] at ``t`` [s]: 0 before ``t_start_s`` (or while it is None), then
    a smoothstep ramp (:func:`hlip.planner.smooth_blend`) to ``velocity`` over ``ramp_s`` (0: a step)."""
    if t_start_s is None or t < t_start_s:
        return (0.0, 0.0)
    c = 1.0 if ramp_s <= 0 else smooth_blend(t - t_start_s, ramp_s)[0]
    return (c * velocity[0], c * velocity[1])
