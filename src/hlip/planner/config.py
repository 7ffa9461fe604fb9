"""The planner's node of the config tree (``planner.*``): gait constants, the aSLIP leg-length
mapping and how the H-LIP state is measured.

Keys (dotted, under ``planner.``): ``gait.*`` (:class:`~hlip.planner.gait_params.GaitParams`: T_SSP,
T_DSP, z0, trajectories, stepping gain scale, model-error compensation), ``aslip_mapping.*``
(:class:`~hlip.planner.leg_profile.AslipMapping`), ``gait_source``, ``gait_timing``,
``velocity_estimate``, ``step_rate_feedforward``, ``decimation``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from hlip.errors import InvalidParameter
from hlip.planner.gait_params import GaitParams
from hlip.planner.leg_profile import AslipMapping

__all__ = ["PlannerConfig"]


@dataclass(frozen=True)
class PlannerConfig:
    """Planner settings.

    Attributes:
        gait: Gait constants (T_SSP, T_DSP, leg length, step width, gains, ...).
        aslip_mapping: How the aSLIP gait's leg lengths map onto the robot's (``gait_source="aslip"``).
        gait_source: "aslip" (default: the stance and DSP leg lengths follow the aSLIP optimized
            gait's physical leg, :class:`hlip.planner.leg_profile.AslipLegProfile`; the gait comes from
            :func:`hlip.aslip.get_gait`, optimized once, about 2 s, and cached) or "simple" (the legs
            at the nominal length, with a small push-off).
        gait_timing: "cassie" (T_SSP, T_DSP of ``gait``) or "aslip" (T_SSP, T_DSP of the aSLIP gait,
            :func:`hlip.aslip.hlip_params_from_gait`, replace those of ``gait`` at run time; z0 stays
            the robot's). Only with ``gait_source="aslip"``.
        velocity_estimate: The H-LIP velocity: "angular-momentum" (whole-robot angular momentum about
            the stance pivot over m z0) or "com" (COM velocity; see docs/cassie.md).
        step_rate_feedforward: Feed the step law's rate past the nominal end of SSP forward to the
            swing foot (:meth:`hlip.planner.step_planner.StepPlanner.desired_step_rates`).
        decimation: The step law is re-evaluated every ``decimation`` control ticks (4: 2 ms).
    """

    gait: GaitParams = field(default_factory=GaitParams)
    aslip_mapping: AslipMapping = field(default_factory=AslipMapping)
    gait_source: Literal["simple", "aslip"] = "aslip"
    gait_timing: Literal["cassie", "aslip"] = "cassie"
    velocity_estimate: Literal["angular-momentum", "com"] = "angular-momentum"
    step_rate_feedforward: bool = True
    decimation: int = 4

    def __post_init__(self) -> None:
        if self.gait_source not in ("simple", "aslip"):
            raise InvalidParameter("gait_source", self.gait_source, "'simple' or 'aslip'")
        if self.gait_timing not in ("cassie", "aslip"):
            raise InvalidParameter("gait_timing", self.gait_timing, "'cassie' or 'aslip'")
        if self.gait_timing == "aslip" and self.gait_source != "aslip":
            raise InvalidParameter("gait_timing", self.gait_timing, "'cassie' unless gait_source='aslip'")
        if self.velocity_estimate not in ("angular-momentum", "com"):
            raise InvalidParameter("velocity_estimate", self.velocity_estimate, "'angular-momentum' or 'com'")
        if not (isinstance(self.decimation, int) and self.decimation >= 1):
            raise InvalidParameter("decimation", self.decimation, "an integer >= 1")
