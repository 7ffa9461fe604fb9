"""hlip: Hybrid passive Linear Inverted Pendulum walking (Xiong & Ames, IROS 2019).

The reduced-order core is importable from the top level; the aSLIP (:mod:`hlip.aslip`) and the
Cassie layers (:mod:`hlip.planner`, :mod:`hlip.wbc`, :mod:`hlip.robots.cassie`, :mod:`hlip.sim`,
docs/architecture.md) are subpackages imported on demand.
"""

from hlip.dynamics import (
    dsp_flow,
    orbital_energy,
    ssp_flow,
    ssp_transition_matrix,
    step_to_step,
    step_to_step_matrices,
)
from hlip.errors import (
    HLIPError,
    InfeasibleOrbit,
    InvalidParameter,
    ModelLoadError,
    QPFailure,
    SimulationError,
    TrajOptFailed,
)
from hlip.orbits import (
    BoundaryStates,
    Orbit,
    Orbit3D,
    P1Orbit,
    P2Orbit,
    Stance,
    compose,
    p1_orbit,
    p1_pre_impact_velocity,
    p2_d2,
    p2_orbit,
    p2_orbit_from_step_width,
)
from hlip.params import HLIPParams
from hlip.simulation import HLIPTrajectory, StepRollout, rollout, simulate
from hlip.stepping import (
    LinearStepping,
    P1Stepping,
    P2Stepping,
    SteppingController,
    closed_loop_matrix,
    deadbeat_gain,
    lqr_gain,
    make_controller,
    seed_gain_as_vector,
)

__version__ = "0.1.0"

__all__ = [
    "BoundaryStates",
    "HLIPError",
    "HLIPParams",
    "HLIPTrajectory",
    "InfeasibleOrbit",
    "InvalidParameter",
    "LinearStepping",
    "ModelLoadError",
    "Orbit",
    "Orbit3D",
    "P1Orbit",
    "P1Stepping",
    "P2Orbit",
    "P2Stepping",
    "QPFailure",
    "SimulationError",
    "Stance",
    "StepRollout",
    "SteppingController",
    "TrajOptFailed",
    "__version__",
    "closed_loop_matrix",
    "compose",
    "deadbeat_gain",
    "dsp_flow",
    "lqr_gain",
    "make_controller",
    "orbital_energy",
    "p1_orbit",
    "p1_pre_impact_velocity",
    "p2_d2",
    "p2_orbit",
    "p2_orbit_from_step_width",
    "rollout",
    "seed_gain_as_vector",
    "simulate",
    "ssp_flow",
    "ssp_transition_matrix",
    "step_to_step",
    "step_to_step_matrices",
]
