"""Robot-agnostic H-LIP planning: step planner (both planes, continuous law, model-error
compensation), swing-foot / leg-length trajectories and the aSLIP leg-length profile.

Works on any biped given its pivot points (stance foot positions) and its COM state.
"""

from hlip.planner.config import PlannerConfig
from hlip.planner.gait_params import GaitParams
from hlip.planner.leg_profile import AslipLegProfile, AslipMapping
from hlip.planner.step_planner import StepPlanner
from hlip.planner.trajectories import (
    leg_length_targets,
    level_hip_length,
    smooth_blend,
    swing_height_target,
    swing_length_target,
)

__all__ = [
    "AslipLegProfile",
    "AslipMapping",
    "GaitParams",
    "PlannerConfig",
    "StepPlanner",
    "leg_length_targets",
    "level_hip_length",
    "smooth_blend",
    "swing_height_target",
    "swing_length_target",
]
