"""The walk's chiral conventions and when the velocity command starts (``first_stance``,
``command_time``, ``command_ramp``, ``command_phase`` of the walk's config tree): one encoding for the
controller and the figures.

A walk has two left/right conventions: the first stance leg and the sagittal P2 orbit's phase (the
stance whose step is ``v T - a``, :func:`hlip.orbits.p2_orbit_from_step_width`); the mirror image of
a walk swaps both. :func:`first_stance_of` resolves ``first_stance`` ("left", "right", or
"command-side": the leg on the side of the commanded vy, left for vy >= 0), :func:`chiral_gait` gives
the planner's gait of that convention, so that a command and its mirror (vy -> -vy) with
"command-side" are mirror-image walks (docs/cassie.md, *Mirror symmetry*).

The controller hands the command to the step planner once per step, at each lift-off (the orbits
of the ramped command, seed Sec. III); :func:`command_start_s` fixes the ramp's start from the
lift-offs, :func:`ramped_command` is the command at a time.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from hlip.errors import InvalidParameter
from hlip.orbits import Stance
from hlip.planner import GaitParams, smooth_blend

__all__ = [
    "COMMAND_PHASES",
    "FIRST_STANCES",
    "chiral_gait",
    "command_start_s",
    "first_stance_of",
    "ramped_command",
]

COMMAND_PHASES = ("any", "swing-out", "swing-in")
FIRST_STANCES = ("left", "right", "command-side")


def first_stance_of(first_stance: str, velocity: tuple[float, float]) -> Stance:
    """The first stance leg of a walk: ``first_stance`` "left" / "right", or "command-side" (the
    leg on the side of the commanded lateral velocity: right for vy < 0, else left)."""
    if first_stance not in FIRST_STANCES:
        raise InvalidParameter("first_stance", first_stance, "'left', 'right' or 'command-side'")
    if first_stance == "command-side":
        return Stance.RIGHT if velocity[1] < 0.0 else Stance.LEFT
    return Stance.LEFT if first_stance == "left" else Stance.RIGHT


def chiral_gait(gait: GaitParams, first: Stance) -> GaitParams:
    """The planner's gait of a walk that starts on ``first``: as given for the left leg; for the
    right one the mirror image, the sagittal P2 orbit's short step ``v T - a`` on the right stance
    (``sagittal_p2_asymmetry_m`` negated: ``l_L = v T + a``, ``l_R = v T - a``)."""
    if first is Stance.LEFT:
        return gait
    return dataclasses.replace(gait, sagittal_p2_asymmetry_m=-gait.sagittal_p2_asymmetry_m)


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
