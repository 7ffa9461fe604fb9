"""The config tree of a walking run: :class:`WalkConfig`, its root, and :class:`Push`.

One nested, typed, serialisable tree (``hlip.config``: TOML / JSON, dotted ``--set`` keys) holds
every setting of a run; nothing the controller uses has a second default elsewhere:

* the run itself (root keys): ``sagittal``, ``coronal``, ``velocity``, ``duration``,
  ``command_time``, ``command_ramp``, ``stand_time``, ``sway_time``, ``first_stance``,
  ``command_phase``, ``pushes``, ``stop_on_fall``;
* ``planner.*`` (:class:`~hlip.planner.config.PlannerConfig`): gait constants, aSLIP mapping, the
  H-LIP velocity estimate, step-rate feed-forward, decimation;
* ``wbc.*`` (:class:`~hlip.wbc.config.WbcConfig`): QP weights, CLF eps, domain thresholds, solver;
* ``robot.*`` (:class:`~hlip.robots.config.RobotConfig`): robot spec and model file;
* ``estimator.*`` (:class:`~hlip.sim.estimators.config.EstimatorConfig`).

``hlip cassie walk --print-config`` prints the resolved tree; docs/config.md lists the keys.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from hlip.errors import InvalidParameter
from hlip.planner.config import PlannerConfig
from hlip.robots.config import RobotConfig
from hlip.sim.estimators.config import EstimatorConfig
from hlip.wbc.config import WbcConfig

__all__ = ["FALL_HEIGHT_M", "Push", "WalkConfig"]

FALL_HEIGHT_M = 0.55  # pelvis height below which a run counts as a fall (standing: ~0.95 m)


@dataclass(frozen=True)
class Push:
    """An external force on the pelvis: ``force_n`` (x, y, z) [N] from ``t_s`` for ``duration_s``."""

    t_s: float
    duration_s: float
    force_n: tuple[float, float, float]


@dataclass(frozen=True)
class WalkConfig:
    """One walking run (the root of the config tree).

    Attributes:
        sagittal, coronal: Orbit kind per plane, "p1" or "p2" (seed compositions sPx-cPy).
        velocity: Commanded (vx, vy) [m/s], applied at ``command_time`` (stepping in place before).
        duration: Simulated time [s].
        command_time: When the velocity command starts [s] (seed: about 3.5 s).
        command_ramp: The command ramps (smoothstep) from 0 to ``velocity`` over this time [s] (0: a step).
        stand_time: Standing before the first step [s].
        sway_time: The last part of standing that moves the COM toward the first stance foot [s].
        first_stance: The first stance leg, "left", "right" or "command-side" (the side of the
            commanded vy: right for vy < 0, else left); the sagittal P2 orbit's phase follows it
            (the right leg: the mirror image, ``hlip.robots.cassie.command.chiral_gait``).
        command_phase: When the command's ramp starts: "any" (at ``command_time``) or "swing-out"
            (a lateral command from the lift-off that makes its first nonzero step a swing-out of
            the leg on the commanded side; docs/cassie.md, *Mirror symmetry*).
        pushes: External pushes on the pelvis.
        stop_on_fall: End the run at the first fall.
        planner, wbc, robot, estimator: The nodes of the layers (see the module docstring).
    """

    sagittal: Literal["p1", "p2"] = "p2"
    coronal: Literal["p1", "p2"] = "p2"
    velocity: tuple[float, float] = (0.0, 0.0)
    duration: float = 10.0
    command_time: float = 3.5
    command_ramp: float = 1.0
    stand_time: float = 1.0
    sway_time: float = 0.4
    first_stance: Literal["left", "right", "command-side"] = "command-side"
    command_phase: Literal["any", "swing-out", "swing-in"] = "any"
    pushes: tuple[Push, ...] = ()
    stop_on_fall: bool = True
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    wbc: WbcConfig = field(default_factory=WbcConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)

    def __post_init__(self) -> None:
        for name in ("sagittal", "coronal"):
            if getattr(self, name) not in ("p1", "p2"):
                raise InvalidParameter(name, getattr(self, name), "'p1' or 'p2'")
        if not (self.duration > 0 and math.isfinite(self.duration)):
            raise InvalidParameter("duration", self.duration, "a finite number > 0")
        if not (self.command_time >= 0 and math.isfinite(self.command_time)):
            raise InvalidParameter("command_time", self.command_time, "a finite number >= 0")
        if not (self.command_ramp >= 0 and math.isfinite(self.command_ramp)):
            raise InvalidParameter("command_ramp", self.command_ramp, "a finite number >= 0 [s]")
        if not (0 <= self.sway_time <= self.stand_time):
            raise InvalidParameter(
                "sway_time", self.sway_time, f"a number in [0, stand_time = {self.stand_time}]"
            )
        v = tuple(float(x) for x in self.velocity)
        if len(v) != 2 or not all(math.isfinite(x) and abs(x) <= 1.0 for x in v):
            raise InvalidParameter("velocity", self.velocity, "two numbers in [-1, 1] m/s")
        object.__setattr__(self, "velocity", v)

    @property
    def name(self) -> str:
        """Composition label, e.g. ``sP1-cP2``."""
        return f"s{self.sagittal.upper()}-c{self.coronal.upper()}"
