"""hlip: Hybrid passive Linear Inverted Pendulum walking (Xiong & Ames, IROS 2019).

The reduced-order core is importable from the top level; the aSLIP (:mod:`hlip.aslip`) and the
Cassie layers (:mod:`hlip.planner`, :mod:`hlip.wbc`, :mod:`hlip.robots.cassie`, :mod:`hlip.sim`,
docs/architecture.md) are subpackages imported on demand.

The top-level names are loaded lazily (PEP 562): ``import hlip`` itself imports nothing heavy, so
the ``hlip`` command installs its Ctrl-C handling before numpy and scipy load
(:mod:`hlip.interrupts`); ``hlip.p1_orbit`` and ``from hlip import p1_orbit`` work as usual.
"""

from __future__ import annotations

TYPE_CHECKING = False  # typing is not imported either: `import hlip` stays a few statements

if TYPE_CHECKING:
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
    from hlip.params import (
        HLIPParams,
    )
    from hlip.simulation import HLIPTrajectory, StepRollout, rollout, simulate
    from hlip.stepping import (
        LinearStepping,
        P1Stepping,
        P2Stepping,
        SteppingController,
        closed_loop_matrix,
        deadbeat_gain,
        deadbeat_gain_vector,
        lqr_gain,
        make_controller,
        seed_gain_as_vector,
    )

__version__ = "0.1.0"

_LAZY: dict[str, str] = {
    "dsp_flow": "hlip.dynamics",
    "orbital_energy": "hlip.dynamics",
    "ssp_flow": "hlip.dynamics",
    "ssp_transition_matrix": "hlip.dynamics",
    "step_to_step": "hlip.dynamics",
    "step_to_step_matrices": "hlip.dynamics",
    "HLIPError": "hlip.errors",
    "InfeasibleOrbit": "hlip.errors",
    "InvalidParameter": "hlip.errors",
    "ModelLoadError": "hlip.errors",
    "QPFailure": "hlip.errors",
    "SimulationError": "hlip.errors",
    "TrajOptFailed": "hlip.errors",
    "BoundaryStates": "hlip.orbits",
    "HLIPTrajectory": "hlip.simulation",
    "StepRollout": "hlip.simulation",
    "rollout": "hlip.simulation",
    "simulate": "hlip.simulation",
    "Orbit": "hlip.orbits",
    "Orbit3D": "hlip.orbits",
    "P1Orbit": "hlip.orbits",
    "P2Orbit": "hlip.orbits",
    "Stance": "hlip.orbits",
    "compose": "hlip.orbits",
    "p1_orbit": "hlip.orbits",
    "p1_pre_impact_velocity": "hlip.orbits",
    "p2_d2": "hlip.orbits",
    "p2_orbit": "hlip.orbits",
    "p2_orbit_from_step_width": "hlip.orbits",
    "HLIPParams": "hlip.params",
    "LinearStepping": "hlip.stepping",
    "P1Stepping": "hlip.stepping",
    "P2Stepping": "hlip.stepping",
    "SteppingController": "hlip.stepping",
    "closed_loop_matrix": "hlip.stepping",
    "deadbeat_gain": "hlip.stepping",
    "deadbeat_gain_vector": "hlip.stepping",
    "lqr_gain": "hlip.stepping",
    "make_controller": "hlip.stepping",
    "seed_gain_as_vector": "hlip.stepping",
}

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
    "deadbeat_gain_vector",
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


def __getattr__(name: str) -> object:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'hlip' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
