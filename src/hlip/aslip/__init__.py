"""The aSLIP walking layer (seed Sec. III, Appendix): model, hybrid simulator, stepping-in-place
trajectory optimization, leg tracking + H-LIP stepping, walks and sweeps. See docs/aslip.md.

The aSLIP knows no robot: a robot spec supplies its leg spring (Cassie's identification:
:func:`hlip.robots.cassie.leg_spring.cassie_aslip_params`).
"""

from hlip.aslip.control import (
    DEFAULT_X_MINUS_LEFT,
    GaitReference,
    LegTrajectory,
    WalkingController,
    hlip_params_from_gait,
)
from hlip.aslip.matching import GaitLinearization, MatchedStepping
from hlip.aslip.model import (
    CASSIE_TOTAL_MASS,
    ASLIPParams,
    ConstantLegSpring,
    Dynamics,
    LegSpringLike,
    build_dynamics,
    energy,
    leg_forces,
)
from hlip.aslip.sim import HybridSimulator, SimLog, SimResult, StepRecord, simulate_reference
from hlip.aslip.trajopt import (
    DomainTrajectory,
    Gait,
    TrajOptConfig,
    TrajOptResult,
    default_gait_path,
    load_gait,
    optimize_stepping_in_place,
)
from hlip.aslip.walking import (
    Converged,
    WalkResult,
    converged,
    default_params,
    get_gait,
    resimulate_gait,
    sweep,
    walk,
)

__all__ = [
    "CASSIE_TOTAL_MASS",
    "DEFAULT_X_MINUS_LEFT",
    "ASLIPParams",
    "ConstantLegSpring",
    "Converged",
    "DomainTrajectory",
    "Dynamics",
    "Gait",
    "GaitLinearization",
    "GaitReference",
    "HybridSimulator",
    "LegSpringLike",
    "LegTrajectory",
    "MatchedStepping",
    "SimLog",
    "SimResult",
    "StepRecord",
    "TrajOptConfig",
    "TrajOptResult",
    "WalkResult",
    "WalkingController",
    "build_dynamics",
    "converged",
    "default_gait_path",
    "default_params",
    "energy",
    "get_gait",
    "hlip_params_from_gait",
    "leg_forces",
    "load_gait",
    "optimize_stepping_in_place",
    "resimulate_gait",
    "simulate_reference",
    "sweep",
    "walk",
]
