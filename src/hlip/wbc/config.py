"""The whole-body controller's node of the config tree (``wbc.*``).

Keys (dotted, under ``wbc.``): ``weights.*`` (:class:`~hlip.wbc.qp.QPWeights`: QP cost weights,
friction), ``eps_s``, ``eps_swing_s`` (RES-CLF convergence, seed Eq. (16)), the per-output and
per-torque weights, ``domain.*`` (touchdown detection and SSP duration bounds) and ``solver.*``
(which QP solver, its tolerance and iteration limit).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from hlip.errors import InvalidParameter
from hlip.wbc.qp import QPWeights

__all__ = ["DomainConfig", "SolverConfig", "WbcConfig"]


@dataclass(frozen=True)
class SolverConfig:
    """The QP solver (:mod:`hlip.wbc.solvers`).

    Attributes:
        name: "active-set" (default: the compiled exact dual active set), "proxqp", "osqp" or "daqp"
            (:mod:`hlip.wbc.solvers`).
        eps_abs: Absolute tolerance of the solver's residuals (the active set and DAQP: of a
            constraint's violation; their answer is exact for the final active set).
        max_iter: Iteration limit per tick (0: the solver's own default, ProxQP 200, OSQP 4000, DAQP
            1000, active-set 200).
        eliminate_contacts: The active set only: solve the contact equalities out in closed form
            before the dual method (the reduced 11-variable QP; the DSP / standing solve ~2x
            faster, the tick median ~5% lower; the same answer to rounding). Off by default: its
            rounding flips the noise-sensitive uneven-ground touchdown acceptance walk
            (docs/cassie.md *Performance*, eleventh round).
    """

    name: Literal["active-set", "proxqp", "osqp", "daqp"] = "active-set"
    eps_abs: float = 1e-5
    max_iter: int = 0
    eliminate_contacts: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.eliminate_contacts, bool):
            raise InvalidParameter("eliminate_contacts", self.eliminate_contacts, "true or false")
        if self.eliminate_contacts and self.name != "active-set":
            raise InvalidParameter(
                "eliminate_contacts", self.eliminate_contacts, "false unless wbc.solver.name is 'active-set'"
            )
        if not (self.eps_abs > 0):
            raise InvalidParameter("eps_abs", self.eps_abs, "a number > 0")
        if not (isinstance(self.max_iter, int) and self.max_iter >= 0):
            raise InvalidParameter("max_iter", self.max_iter, "an integer >= 0")


@dataclass(frozen=True)
class DomainConfig:
    """Domain switching (the robot's own detection, no contact lists, no ground height).

    SSP -> DSP when the swing foot is down (``touchdown_source``, ``CassieController._touchdown``)
    after ``min_ssp_fraction`` of T_SSP, or at the timeout, ``max_ssp_fraction`` T_SSP; while the
    touchdown is a contact estimate's, the later of that and the end of the reach: T_SSP plus the
    time the swing's late descent (``planner.gait.late_descent_m_s``, past T_SSP) takes to bring the
    foot target ``reach_depth_m`` below the stance foot (a step down that deep is still met by the
    foot: the +-5 cm tiles have drops of up to 0.10 m). The flat-ground rule keeps the shorter
    timeout: it does not fire on a foot landed above the stance foot, which a reach would push on.

    ``touchdown_source``: "estimate" (default): the observation's contact estimate
    (``Observation.foot_contact``, the InEKF estimator's contact detector: no ground height) where
    the sample carries one, else the flat-ground rule; "flat-ground": that rule always. The
    flat-ground rule (the truth estimator's, whose samples carry no contact estimate): the heel spring
    past ``touchdown_deflection_rad`` while the swing foot is within ``touchdown_detect_height_m`` of
    the stance foot's height, or the foot level with it (2 mm).
    """

    touchdown_deflection_rad: float = 0.01
    touchdown_detect_height_m: float = 0.02
    min_ssp_fraction: float = 0.75
    max_ssp_fraction: float = 1.4
    reach_depth_m: float = 0.12
    touchdown_source: Literal["estimate", "flat-ground"] = "estimate"

    def __post_init__(self) -> None:
        if self.touchdown_source not in ("estimate", "flat-ground"):
            raise InvalidParameter("touchdown_source", self.touchdown_source, "'estimate' or 'flat-ground'")
        if not (0.0 < self.min_ssp_fraction <= self.max_ssp_fraction):
            raise InvalidParameter(
                "min_ssp_fraction",
                self.min_ssp_fraction,
                f"a number in (0, max_ssp_fraction = {self.max_ssp_fraction}]",
            )
        if not (0.0 <= self.reach_depth_m <= 0.5):
            raise InvalidParameter("reach_depth_m", self.reach_depth_m, "a number in [0, 0.5] m")


@dataclass(frozen=True)
class WbcConfig:
    """CLF-QP settings (SI units).

    Attributes:
        weights: QP cost weights and friction (:class:`~hlip.wbc.qp.QPWeights`).
        eps_s: CLF convergence parameter of the stance-side outputs (legs, pelvis) [s].
        eps_swing_s: ... of the swing-foot outputs (foot angles, step length / width) [s].
        stance_foot_torque_weight: Factor on the stance foot motor's torque weight (keeps the ankle
            torque near zero: the H-LIP pivot).
        dsp_pelvis_acceleration_weight: Tracking weight of the pelvis x, y rows in walking DSP.
        domain: Domain switching thresholds.
        solver: The QP solver.
    """

    weights: QPWeights = field(default_factory=QPWeights)
    eps_s: float = 0.12
    eps_swing_s: float = 0.05
    stance_foot_torque_weight: float = 20.0
    dsp_pelvis_acceleration_weight: float = 10.0
    domain: DomainConfig = field(default_factory=DomainConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)

    def __post_init__(self) -> None:
        for name in ("eps_s", "eps_swing_s"):
            if not (getattr(self, name) > 0):
                raise InvalidParameter(name, getattr(self, name), "a number > 0 [s]")
