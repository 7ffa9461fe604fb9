"""The walking controller: ``step(observation) -> command`` at every 0.5 ms tick.

Behaviour: stand in double support (model-based balance through the QP: pelvis over the feet),
sway toward the first stance foot (``first_stance``, left by default), then step with H-LIP stepping
in both planes; the commanded velocity ramps from (0, 0) (stepping in place) to (vx, vy) from
``command_time_s`` (or, with ``command_phase``, from a lift-off of a given leg:
:mod:`hlip.robots.cassie.command`).

Domains (no contact lists): SSP -> DSP when the observation's contact estimate
(``Observation.foot_contact``: the InEKF estimator's contact detector, no ground height) has the
swing foot down after ``min_ssp_fraction`` of T_SSP (the truth estimator's samples carry none: the
flat-ground rule, ``_touchdown``), or at the timeout (the swing reaching
``wbc.domain.reach_depth_m`` below the stance foot); DSP -> SSP after T_DSP, with the leading leg
as the new stance leg.

Size: about 990 lines, over the ~600 guideline: the one controller class, whose per-domain targets are
one compiled call each (the level hip of leg_target="height" included) plus the Python overrides of
the issue-9 options (the swing length's whole second derivative), kept beside the kernel calls they
amend, the first stance / command start of the mirror check, and the fused tick's argument sets
beside the reference path they must match bit for bit (issue 12, docs/cassie.md *Performance*).
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from hlip import numba_entry
from hlip.domain import Domain
from hlip.errors import InvalidParameter
from hlip.orbits import Stance
from hlip.planner import (
    AslipLegProfile,
    PlannerConfig,
    StepPlanner,
    swing_height_target,
    swing_length_target,
)
from hlip.planner.compensation_kernel import numpy_blas_routine
from hlip.planner.step_planner import median_floats
from hlip.robots.cassie import kernels, ssp_setup, switch_kernels, tick_kernels
from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.command import (
    COMMAND_PHASES,
    chiral_gait,
    command_start_s,
    first_stance_of,
    ramped_command,
)
from hlip.robots.cassie.kinematics import (
    I_HEEL,
    I_HIP,
    I_TOE,
    N_LOOP_ROWS,
    CassieKinematics,
    KinematicState,
    spring_dofs,
)
from hlip.robots.cassie.model import torque_limits_nm
from hlip.robots.cassie.outputs import (
    DSP_OUTPUTS,
    SSP_OUTPUTS,
    dsp_outputs,
    ssp_outputs,
)
from hlip.robots.observation import Command, Observation
from hlip.wbc.config import WbcConfig
from hlip.wbc.domain import DomainMachine, Switch, SwitchKind
from hlip.wbc.qp import (
    QPInputs,
    QPProblem,
    QPResult,
    QPWorkspace,
    build_and_solve,
    make_result,
    prepare_compiled_build,
)
from hlip.wbc.solvers import QPSolver, make_solver
from hlip.wbc.solvers.dual_active_set import build_solve
from hlip.wbc.tasks import OutputRows, indices

__all__ = ["CassieController", "ControllerConfig", "TickInfo"]

FloatArray = NDArray[np.float64]


def swing_eps_outputs(swing: cst.Side) -> tuple[str, ...]:
    """The SSP outputs that converge with ``eps_swing_s``: swing foot pitch and yaw, step length and
    width (the swing leg length keeps ``eps_s``)."""
    return (f"{swing}-foot-pitch", f"{swing}-foot-yaw", "step-length", "step-width")


# the walking-DSP rows weighted by dsp_pelvis_acceleration_weight (hlip.robots.cassie.outputs names)
DSP_PELVIS_OUTPUTS = ("pelvis-x-over-feet", "pelvis-y-over-feet")


@dataclass(frozen=True)
class ControllerConfig:
    """What the controller runs with (SI units): the run's command and timing, the planner and the
    whole-body controller nodes of the config tree (``planner.gait`` the effective gait, see
    :func:`hlip.sim.walk.controller_config`) and the aSLIP leg profile built from them.

    Attributes:
        sagittal, coronal: Orbit kind per plane, "p1" or "p2".
        velocity: Commanded (vx, vy) [m/s], from ``command_time_s``, ramped over ``command_ramp_s``.
        stand_time_s, sway_time_s: Standing before the first step, the last ``sway_time_s`` of it
            moving the COM toward the first stance foot [s].
        first_stance: The first stance leg, "left", "right" or "command-side" (the commanded vy's
            side), with the sagittal P2 orbit's phase (``hlip.robots.cassie.command``:
            ``first_stance_of``, ``chiral_gait``).
        command_phase: When the command's ramp starts: "any" (at ``command_time_s``), "swing-out"
            or "swing-in" (a lateral command's first step swings the leg on the commanded side, or
            the other one; :func:`hlip.robots.cassie.command.command_start_s`).
        planner, wbc: The ``planner.*`` and ``wbc.*`` nodes of the config tree.
        leg_profile: Stance / DSP leg lengths from the aSLIP gait (None: ``L0``).
    """

    sagittal: str = "p2"
    coronal: str = "p2"
    velocity: tuple[float, float] = (0.0, 0.0)
    command_time_s: float = 3.5
    command_ramp_s: float = 1.0
    stand_time_s: float = 1.0
    sway_time_s: float = 0.4
    first_stance: str = "command-side"
    command_phase: str = "any"
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    wbc: WbcConfig = field(default_factory=WbcConfig)
    leg_profile: AslipLegProfile | None = None


@dataclass
class TickInfo:
    """What one tick did (for logging)."""

    domain: Domain
    stance: Stance | None  # the SSP stance leg (None outside SSP)
    qp: QPResult | None
    tick_s: float
    outputs: OutputRows | None
    step_event: dict[str, float | str] | None = None


_perf_counter = time.perf_counter
# the enum members the tick compares with, as module names (an enum class's attribute read costs
# ~70 ns more than a global's)
_SSP, _STAND, _LEFT = Domain.SSP, Domain.STAND, Stance.LEFT
_new = object.__new__  # (result objects built without their dataclass __init__, see step)
_set_dict = object.__setattr__  # (..., their __dict__ set at once: _set_dict(r, "__dict__", d))


def _side(stance: Stance) -> cst.Side:
    return "left" if stance is Stance.LEFT else "right"


class CassieController:
    """Pure controller: its only input is the :class:`Observation`.

    Args:
        model: The Cassie model (the controller's own copy of the dynamics).
        config: Settings; ``config.wbc.solver`` names the QP solver unless ``solver`` is given.
        solver: A ready :class:`hlip.wbc.solvers.QPSolver` (e.g. a test double).
        fused: Run each tick after the kinematics and the domain / planner events as one compiled
            call (:mod:`hlip.robots.cassie.tick_kernels`: outputs, targets, contact and loop rows,
            QP build and solve) when it can: the active-set solver with its compiled build, MuJoCo's
            library found, and no Python override of the targets (``swing_length_ff="full"`` with
            ``swing_target="foot-height"``, ``swing_curvature="qp"``). False: the reference path,
            the same kernels called one by one from Python (the same torques bit for bit,
            tests/test_tick_fused.py). :attr:`fused` says which one runs.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        config: ControllerConfig,
        solver: QPSolver | None = None,
        *,
        fused: bool = True,
    ) -> None:
        self.cfg = config
        if config.planner.velocity_estimate not in ("angular-momentum", "com"):
            raise InvalidParameter(
                "velocity_estimate", config.planner.velocity_estimate, "'angular-momentum' or 'com'"
            )
        self.kin = CassieKinematics(
            model, with_angular_momentum=config.planner.velocity_estimate == "angular-momentum"
        )
        nv, nu = model.nv, model.nu
        self.nv, self.nu = nv, nu
        self.B = np.zeros((nv, nu))
        for a in range(nu):
            self.B[model.jnt_dofadr[model.actuator_trnid[a, 0]], a] = 1.0
        self.tau_max = torque_limits_nm(model)
        self.tau_max.flags.writeable = False  # (build_qp then copies it into its bounds once)
        self.mass_kg = float(model.body_subtreemass[1])
        self.spring_dofs = spring_dofs(model)
        S = np.zeros((len(self.spring_dofs), nv))
        S[np.arange(len(self.spring_dofs)), self.spring_dofs] = 1.0
        self.S_spring = S
        n_loop = N_LOOP_ROWS  # independent loop rows (kinematics.KinematicState.loop_rows)
        self._Jh = np.vstack([np.zeros((n_loop, nv)), S])
        self._jh = np.zeros(n_loop + S.shape[0])
        self._loop_out = (self._Jh[:n_loop], self._jh[:n_loop])
        self.heel_qadr = {
            s: int(model.jnt_qposadr[model.joint(cst.joint(s, "heel-spring")).id]) - 7 for s in cst.SIDES
        }
        self.foot_act = {s: cst.ACTUATORS.index(cst.joint(s, cst.FOOT_JOINT)) for s in cst.SIDES}
        if solver is None:
            sc = config.wbc.solver
            settings: dict[str, float | int | bool] = {"eps_abs": sc.eps_abs}
            if sc.max_iter > 0:
                settings["max_iter"] = sc.max_iter
            if sc.eliminate_contacts:  # (SolverConfig admits it with the active set only)
                settings["eliminate_contacts"] = True
            solver = make_solver(sc.name, **settings)
        self.solver = solver
        self._swing_eps_rows = {
            st: indices(SSP_OUTPUTS[st], swing_eps_outputs("right" if st == "left" else "left"))
            for st in cst.SIDES
        }
        self._dsp_pelvis_rows = indices(DSP_OUTPUTS, DSP_PELVIS_OUTPUTS)
        self.first_stance = first_stance_of(config.first_stance, config.velocity)
        self.planner = StepPlanner(
            chiral_gait(config.planner.gait, self.first_stance), config.sagittal, config.coronal, (0.0, 0.0)
        )
        self.commanded = False
        self._ramp_done = False
        gp0 = config.planner.gait
        # the swing reaches down past T_SSP at its late rate until touchdown (DomainConfig.reach_depth_m)
        dc = config.wbc.domain
        if gp0.swing_target == "foot-height":
            depth, rate = dc.reach_depth_m + gp0.swing_touchdown_height_m, gp0.late_descent_m_s
        else:  # the leg-length profile: reaching by extension past its touchdown value
            depth, rate = dc.reach_depth_m - gp0.touchdown_extension_m, gp0.late_extension_m_s
        reach_s = max(0.0, depth) / rate if rate > 0 else 0.0
        self.phases = DomainMachine(dc, gp0.t_ssp_s, gp0.t_dsp_s, config.stand_time_s, reach_s)
        self._switch_on_estimate = dc.touchdown_source == "estimate"  # (read every tick by step)
        if config.command_phase not in COMMAND_PHASES:
            raise InvalidParameter("command_phase", config.command_phase, "'any', 'swing-out' or 'swing-in'")
        self.phases.stance = self.first_stance
        self._t_command: float | None = None  # the command ramp's start [s] (set at a lift-off)
        self._liftoffs: list[tuple[float, Stance]] = []  # (SSP start [s], stance) until it is set
        self.tau_prev = np.zeros(nu)
        self.swing_start_m = config.planner.gait.leg_length_m
        self.stance_start_m = config.planner.gait.leg_length_m
        self.step0 = np.zeros(2)
        self.stand_start: dict[str, float] | None = None
        self.sway: tuple[float, float] | None = None  # the standing sway's cubic (a2, a3)
        self.n_fail = 0
        self.last_desired_step = np.zeros(2)
        self._planned = False  # whether this SSP's step law has been evaluated (into _plan_arr)
        self._plan_tick = 0
        self._plan_ts = 0.0
        self._plan_rate = np.zeros(2)
        self._late_min_span_s = config.planner.gait.late_drift_min_span_s
        self._late_close = config.planner.gait.step_rate_model == "previous"
        # the lift-off's floats as one compiled call (switch_kernels.liftoff) where numpy's BLAS is
        # found (its ddot: the legs' lengths); None: _start_ssp's Python (the reference)
        self._liftoff_rows: np.ndarray | None = None
        ddot = numpy_blas_routine("ddot")
        if ddot:
            rows = np.zeros(switch_kernels.N_ROWS, dtype=np.int64)
            rows[:6] = [i[side] for side in cst.SIDES for i in (I_TOE, I_HEEL, I_HIP)]
            rows[switch_kernels.ROW_DOT] = ddot
            rows[switch_kernels.ROW_N], rows[switch_kernels.ROW_INC] = 3, 1
            self._liftoff_rows = rows
        n_hist = config.planner.gait.late_drift_history
        self._late_hist, self._late_hist_n = np.zeros(4 * max(n_hist, 1)), np.zeros(4, dtype=np.int64)
        self._liftoff_out = np.zeros(3)
        self._drift_hist: tuple[deque[list[float]], ...] = (
            deque(maxlen=config.planner.gait.late_drift_history),
            deque(maxlen=config.planner.gait.late_drift_history),
        )
        self._plan_arr = np.zeros(2)
        # the gait constants of the compiled SSP targets (kernels.PAR_*), fixed for the run
        gp = config.planner.gait
        par = np.zeros(kernels.N_PAR)
        par[kernels.PAR_T_SSP], par[kernels.PAR_L0] = gp.t_ssp_s, gp.leg_length_m
        par[kernels.PAR_PUSH_OFF], par[kernels.PAR_TD_EXT] = gp.push_off_m, gp.touchdown_extension_m
        par[kernels.PAR_LATE_EXT], par[kernels.PAR_RETRACTION] = gp.late_extension_m_s, gp.swing_retraction_m
        par[kernels.PAR_Z_END] = gp.swing_touchdown_height_m
        par[kernels.PAR_LATE_DESCENT] = gp.late_descent_m_s
        par[kernels.PAR_APEX] = gp.swing_apex_m
        par[kernels.PAR_BLEND_S] = gp.blend_fraction * gp.t_ssp_s
        par[kernels.PAR_FOOT_HEIGHT] = 1.0 if gp.swing_target == "foot-height" else 0.0
        par[kernels.PAR_LIFTOFF] = 1.0 if gp.swing_liftoff == "smooth" else 0.0
        par.flags.writeable = False
        self._gait_par = par
        # the SSP targets' outputs (yd, ydd, yddd, e, edot), overwritten every SSP tick
        self._ssp_buf = tuple(np.zeros(len(SSP_OUTPUTS["left"])) for _ in range(5))
        self._sides: dict[str, list[cst.Side]] = {"left": ["left"], "right": ["right"]}
        self._both_feet: list[cst.Side] = ["left", "right"]
        # the standing / DSP targets' outputs (yd, ydd, yddd, e, edot), overwritten every such tick
        self._dsp_buf = tuple(np.zeros(len(DSP_OUTPUTS)) for _ in range(5))
        # _dsp_setup's constants: 0.6 T_stand [s], L0 [m], the profile and level-hip flags; the
        # sway's window (start, length) [s]; the legs' first standing lengths (set at that tick)
        self._dsp_const = (
            0.6 * config.stand_time_s, gp0.leg_length_m, config.leg_profile is not None,
            gp0.leg_target == "height",
        )  # fmt: skip
        self._sway_window = (config.stand_time_s - config.sway_time_s, config.sway_time_s)
        self._stand_lengths = (0.0, 0.0)
        self._lead_offset_key, self._lead_offset_m = -1.0, 0.0  # (_dsp_lead_offset)
        self._qp_ws = QPWorkspace()  # build_qp's arrays: last_problem is overwritten every tick
        self.swing_z0 = 0.0
        self._weight_cache: dict[
            tuple[Domain, int, Stance | None], tuple[FloatArray, FloatArray, FloatArray]
        ] = {}
        self._pre_impact = (0.0, 0.0, 0.0, 0.0)
        self._realised_td = (0.0, 0.0)
        self._tracked_td = (0.0, 0.0)
        self._yd = np.zeros(9)
        self._acc_points: list[list[float]] | None = None
        # the fused tick (tick_kernels): where it applies, and per (domain, stance) its arrays
        python_targets = gp.swing_curvature == "qp" or (
            gp.swing_target == "foot-height" and gp.swing_length_ff == "full"
        )
        self.fused = bool(
            fused and not python_targets and getattr(solver, "fused_kernel", None) is build_solve
        )
        self._fused_sets: dict[tuple[Domain, Stance | None], tuple[Any, ...]] = {}
        self._trail, self._lead = np.zeros(3), np.zeros(3)
        self._feet: dict[tuple[str, ...], NDArray[np.int64]] = {
            (side,): np.array([0 if side == "left" else 1], dtype=np.int64) for side in cst.SIDES
        } | {("left", "right"): np.array([0, 1], dtype=np.int64)}
        self._pelvis_xy = self.kin._state.qpos[0:2]
        # per-tick reads of the (frozen) config, once
        self._command_time_s = config.command_time_s
        self._curvature_qp = gp.swing_curvature == "qp"
        self._decimation = config.planner.decimation
        self._rates_on = config.planner.step_rate_feedforward or gp.step_rate_model == "pivot"
        self._level = gp.leg_target == "height"
        # the aSLIP stance leg's evaluator for this gait (AslipLegProfile.stance, the same floats)
        prof = config.leg_profile
        self._stance_leg = prof.stance_evaluator(gp) if prof is not None else None
        self._dsp_legs = prof.dsp_evaluator(gp) if prof is not None else None  # (AslipLegProfile.dsp)
        # dsp_lead="touchdown": the leading leg's profile start, offset by its measured length
        self._dsp_lead_touchdown = prof is not None and prof.mapping.dsp_lead == "touchdown"
        self._dsp_lead0 = prof.dsp(gp, 0.0)[1][0] if self._dsp_lead_touchdown else 0.0  # type: ignore[union-attr]
        # step_rate_model="previous": the late drift's per-stance rates and this SSP's window samples
        # (ssp_setup.N_DRIFT layout: written by ssp_setup.late_drift_sample, read at the SSP's end)
        self._drift = np.zeros(ssp_setup.N_DRIFT)
        self._drift[ssp_setup.DR_ON] = 1.0 if gp.step_rate_model == "previous" else 0.0
        self._drift[ssp_setup.DR_WINDOW] = gp.t_ssp_s - gp.late_drift_window_s
        # the flat-ground touchdown rule's constants and, per stance, the swing foot's (toe, heel),
        # the other foot's rows, its heel spring's q index and contact index (_swing_touched_down)
        self._td_deflection_rad = dc.touchdown_deflection_rad
        self._td_height_m = dc.touchdown_detect_height_m
        swings: tuple[tuple[cst.Side, cst.Side], ...] = (("right", "left"), ("left", "right"))
        self._td_rows = tuple(  # (indexed by the stance: Stance.LEFT, Stance.RIGHT)
            (I_TOE[sw], I_HEEL[sw], I_TOE[other], I_HEEL[other], self.heel_qadr[sw], 0 if sw == "left" else 1)
            for sw, other in swings
        )
        # the H-LIP state's rows per stance (_hlip_state): toe, heel, ankle index
        self._hlip_rows = tuple((I_TOE[st], I_HEEL[st], 0 if st == "left" else 1) for st in cst.SIDES)
        self._angmom_velocity = config.planner.velocity_estimate == "angular-momentum"
        self._z0_m = gp.z0_m
        # the SSP tick's scalars as one compiled call (ssp_setup.ssp_scalars): the stance leg where
        # it is a spline, the H-LIP state, the step law and the late drift on the plan ticks
        s0 = self.kin._state
        leg_tab = prof.stance_table(gp) if prof is not None else None
        if leg_tab is None:
            leg_tab = (np.zeros(ssp_setup.N_LEG), np.zeros(1), np.zeros((1, 4)))
        self._leg_compiled = bool(leg_tab[0][ssp_setup.LEG_ON])
        hl = np.zeros(ssp_setup.N_HL)
        hl[ssp_setup.HL_ROWS : ssp_setup.HL_ROWS + 6] = [r for rows in self._hlip_rows for r in rows]
        hl[ssp_setup.HL_MASS], hl[ssp_setup.HL_Z0] = self.mass_kg, gp.z0_m
        hl[ssp_setup.HL_ANGMOM] = 1.0 if self._angmom_velocity else 0.0
        self._hlip_now = np.zeros(4)  # the H-LIP state (x, vx, y, vy) of the last plan tick
        self._ssp_arrays = (
            *leg_tab, s0.p_points_m, s0.p_ankle_m, s0.p_com_m, s0.v_com_m_s, s0.angmom_com, hl,
            self.planner.law_table, self._plan_arr, self._plan_rate, self._hlip_now, self._drift,
        )  # fmt: skip
        assert len(self._ssp_arrays) == len(ssp_setup.SLOTS)
        self._ssp_tab = kernels.array_table(self._ssp_arrays)
        # the call without numba's dispatch: its arguments are this table and Python scalars, always
        # of the same types (hlip.numba_entry.entry_point; a sample call that evaluates the leg alone)
        self._ssp_scalars = numba_entry.entry_point(
            ssp_setup.ssp_scalars, self._ssp_tab, 0.0, 0.0, 0.0, False, False, 0, ints=(6,)
        )
        self._td_obs: Observation | None = None  # this tick's observation and state (step)
        self._td_state: KinematicState | None = None
        self._fused_key: tuple[Domain, Stance | None] | None = None  # the last fused set and its key
        self._fused_last: tuple[Any, ...] = ()
        self._fused_res: tuple[dict[str, Any], slice] = ({}, slice(0))
        # the fused tick kernels' compiled functions for the argument types of their first call
        # (hlip.numba_entry.compiled_entry: ~0.4-0.8 us of numba's dispatch a tick), each with the module
        # attribute it was resolved from (a benchmark's wrapper put there is called as it is)
        self._ssp_entry: tuple[Any, Any] = (None, None)
        self._dsp_entry: tuple[Any, Any] = (None, None)
        self._last_inputs: QPInputs | None = None
        self.last_problem: QPProblem | None = None

    # ------------------------------------------------------------------ domain state (hlip.wbc.domain)
    @property
    def domain(self) -> Domain:
        """The current domain."""
        return self.phases.domain

    @property
    def stance(self) -> Stance:
        """The stance leg (of the current SSP, or of the SSP that ended in DSP)."""
        return self.phases.stance

    @stance.setter
    def stance(self, value: Stance) -> None:
        self.phases.stance = value

    @property
    def t_domain(self) -> float:
        """Start of the current domain [s]."""
        return self.phases.t_domain

    @property
    def last_ssp_s(self) -> float:
        """Duration of the last completed SSP [s]."""
        return self.phases.last_ssp_s

    # ------------------------------------------------------------------ helpers
    def _contact_rows(self, s: KinematicState, sides: list[cst.Side]) -> tuple[FloatArray, FloatArray, list]:
        return s.contact_rows(sides)  # toe x, y, z and heel z, lateral per stance foot

    def _foot_centre(self, s: KinematicState, side: cst.Side) -> FloatArray:
        return 0.5 * (s.p_points_m[I_TOE[side]] + s.p_points_m[I_HEEL[side]])

    def _touchdown(self, obs: Observation, s: KinematicState, side: cst.Side) -> bool:
        """Touchdown of ``side``'s foot (``wbc.domain.touchdown_source``): with "estimate" the
        observation's contact estimate (``obs.foot_contact``: the InEKF estimator's contact detector,
        from the measured joints and torques, no ground height) where the sample carries one;
        otherwise (the truth estimator's samples, or "flat-ground") the flat-ground rule: the heel
        spring deflected past ``touchdown_deflection_rad`` while the foot is within
        ``touchdown_detect_height_m`` of the stance foot's height (leg kinematics), or the foot level
        with the stance foot (2 mm)."""
        contact = obs.foot_contact
        if contact is not None and self._switch_on_estimate:
            return bool(contact[0 if side == "left" else 1])
        other: cst.Side = "right" if side == "left" else "left"
        P = s.p_points_m  # on floats: the foot centres' heights (the same arithmetic as _foot_centre)
        h = 0.5 * (float(P[I_TOE[side], 2]) + float(P[I_HEEL[side], 2])) - 0.5 * (
            float(P[I_TOE[other], 2]) + float(P[I_HEEL[other], 2])
        )
        deflected = (
            abs(float(obs.q_joints_rad[self.heel_qadr[side]])) > self.cfg.wbc.domain.touchdown_deflection_rad
        )
        return (deflected and h < self.cfg.wbc.domain.touchdown_detect_height_m) or h < 0.002

    # ------------------------------------------------------------------ main
    def step(self, obs: Observation) -> tuple[Command, TickInfo]:
        """One control tick."""
        t0 = _perf_counter()
        t = obs.t_s
        kin = self.kin
        s = kin.update(obs)
        if not self.commanded and t >= self._command_time_s:
            self.commanded = True  # the velocity command is active (ramping, see commanded_velocity)
        # ---- domain switching (hlip.wbc.domain), then what each switch means for the planner
        phases = self.phases
        self._td_obs, self._td_state = obs, s  # (read by _swing_touched_down, the machine's callable)
        # the reach's timeout while the touchdown is the contact estimate's (wbc.domain)
        reaching = self._switch_on_estimate and obs.foot_contact is not None
        switch = phases.update(t, self._swing_touched_down, reaching)
        event = None if switch is None else self._on_switch(switch, s, t)
        # ---- outputs, targets, rows and the QP: one compiled call (the fused tick) or the reference
        domain = phases.domain
        ssp = domain is _SSP
        # (CassieKinematics.solve_mass_c without its property and method calls: the factor's arrays
        # where the compiled path is this object's, None in a copy)
        mc = kin._solve_c if self.fused and id(kin.data) == kin._ptr_owner else None
        if mc is not None:
            res, out = self._fused_tick(s, t, ssp, mc)
        else:
            res, out = self._reference_tick(s, t, ssp)
        self.last_problem = res.problem  # for inspection and tests
        if not res.ok:
            self.n_fail += 1
        tau = self.tau_prev = res.tau_nm
        if self._curvature_qp:
            self._acc_points = (s.jac_points @ res.qdd + s.jdqd_points_m_s2).tolist() if res.ok else None
        # (the dataclasses' fields set at once: their generated __init__ costs ~0.5 us of the tick)
        info = _new(TickInfo)
        info.__dict__.update(
            {
                "domain": domain,
                "stance": phases.stance if ssp else None,
                "qp": res,
                "tick_s": _perf_counter() - t0,
                "outputs": out,
                "step_event": event,
            }
        )
        cmd = _new(Command)
        cmd.__dict__["torques_nm"] = tau
        return cmd, info

    def _swing_touched_down(self) -> bool:
        """The domain machine's touchdown callable: :meth:`_touchdown` of the swing foot on this
        tick's observation and state (a bound method instead of a lambda built per tick), its
        operations on the rows and thresholds read once at construction (``_td_rows``)."""
        obs = self._td_obs
        it, ih, jt, jh, iq, ic = self._td_rows[self.phases.stance]
        contact = obs.foot_contact  # type: ignore[union-attr]
        if contact is not None and self._switch_on_estimate:
            return bool(contact[ic])
        P = self._td_state.p_points_m  # type: ignore[union-attr]
        h = 0.5 * (P.item(it, 2) + P.item(ih, 2)) - 0.5 * (P.item(jt, 2) + P.item(jh, 2))
        deflected = abs(obs.q_joints_rad.item(iq)) > self._td_deflection_rad  # type: ignore[union-attr]
        return (deflected and h < self._td_height_m) or h < 0.002

    def _on_switch(self, switch: Switch, s: KinematicState, t: float) -> dict[str, float | str] | None:
        """What a domain switch at ``t`` [s] means for the planner; returns a lift-off's step event."""
        event: dict[str, float | str] | None = None
        if switch.kind is SwitchKind.FIRST_STEP:
            self.phases.stance = self.first_stance  # (the machine starts every walk on the left leg)
        elif switch.kind is SwitchKind.TOUCHDOWN:
            self._record_touchdown(s)
        elif switch.kind is SwitchKind.LIFTOFF:
            old = switch.previous_stance
            # the foot centres' x, y on floats (_foot_centre's arithmetic, element by element)
            P = s.p_points_m
            it, ih, _ = self._hlip_rows[old]
            jt, jh, _ = self._hlip_rows[self.phases.stance]
            corr = self.planner.correction(old)
            desired = self.last_desired_step
            event = {
                "t": t,
                "stance": _side(old),  # (old.name.lower(), without the enum's name property)
                "step_length": 0.5 * (P.item(jt, 0) + P.item(jh, 0)) - 0.5 * (P.item(it, 0) + P.item(ih, 0)),
                "step_width": 0.5 * (P.item(jt, 1) + P.item(jh, 1)) - 0.5 * (P.item(it, 1) + P.item(ih, 1)),
                "t_ssp": self.phases.last_ssp_s,
                "t_dsp": switch.ended_s,
                "desired_step_length": desired.item(0),
                "desired_step_width": desired.item(1),
                "correction_x": corr.item(0),
                "correction_y": corr.item(1),
                # measured pre-impact H-LIP state of the SSP that ended (planner coordinates)
                "x_pre": self._pre_impact[0],
                "vx_pre": self._pre_impact[1],
                "y_pre": self._pre_impact[2],
                "vy_pre": self._pre_impact[3],
                # realised step at touchdown (x ankle to ankle, y foot centre to foot centre)
                "step_length_td": self._realised_td[0],
                "step_width_td": self._realised_td[1],
                # the step target the QP tracked on the last SSP tick (the blended output target)
                "tracked_step_length": self._tracked_td[0],
                "tracked_step_width": self._tracked_td[1],
            }
        if switch.kind is not SwitchKind.TOUCHDOWN:
            self._start_ssp(s, t)
        return event

    @property
    def last_inputs(self) -> QPInputs | None:
        """The last tick's :class:`QPInputs` (on the controller's arrays, overwritten every tick)."""
        return self._last_inputs

    def _qp_inputs(self, s: KinematicState, out: OutputRows, Jc, jc, pts, yddd, e, edot) -> QPInputs:
        """The QP's inputs of this tick on the state's and the controller's arrays."""
        eps, w_out, tw = self._weights(out.y.shape[0])
        return QPInputs(
            mass_matrix=s.mass_matrix,
            bias_nm=s.bias_nm,
            actuation=self.B,
            jac_holonomic=self._Jh,
            jdqd_holonomic=self._jh,
            jac_contact=Jc,
            jdqd_contact=jc,
            contact_points=pts,
            jac_outputs=out.jac,
            jdqd_outputs=out.jdqd,
            e=e,
            edot=edot,
            yddot_d=yddd,
            eps=eps,
            output_weights=w_out,
            torque_limits_nm=self.tau_max,
            torque_weights=tw,
            weights=self.cfg.wbc.weights,
            mass_solve=self.kin.solve_mass,
            mass_solve_c=self.kin.solve_mass_c,
        )

    def _reference_tick(self, s: KinematicState, t: float, ssp: bool) -> tuple[QPResult, OutputRows]:
        """Outputs, targets, rows and the QP by the kernels one call each (the reference path)."""
        if ssp:
            out, yd, _ydd, yddd, e, edot, sides = self._ssp_targets(s, t)
        else:
            out, yd, _ydd, yddd, e, edot, sides = self._dsp_targets(s, t)
        Jc, jc, pts = self._contact_rows(s, sides)
        s.loop_rows(out=self._loop_out)  # the loop rows on top of the constant spring rows
        self._yd = yd
        inp = self._qp_inputs(s, out, Jc, jc, pts, yddd, e, edot)
        # build + solve, one compiled call with the active set (hlip.wbc.qp.build_and_solve)
        res = build_and_solve(inp, self._qp_ws, self.solver, self.tau_prev)
        self._last_inputs = inp
        return res, out

    def _fused_set(self, s: KinematicState, ssp: bool) -> tuple[Any, ...]:
        """The fused tick's constant arguments for the current domain (and SSP stance), built at its
        first tick: the table of its arrays (:func:`hlip.robots.cassie.tick_kernels.array_table`:
        the state's, the outputs' and targets' buffers, the contact and loop rows, the QP's from
        :func:`hlip.wbc.qp.prepare_compiled_build` on a workspace of this set's own), the arrays (kept
        alive with the table), the feet, the QP's scalars and the inputs / problem / output objects
        on those arrays."""
        key = (self.domain, self.stance if ssp else None)
        fs = self._fused_sets.get(key)
        if fs is not None:
            return fs
        if ssp:
            st = _side(self.stance)
            out = ssp_outputs(s, st)
            sides = self._sides[st]
            yd, ydd, yddd, e, edot = self._ssp_buf
        else:
            out = dsp_outputs(s, standing=True)
            sides = self._both_feet
            yd, ydd, yddd, e, edot = self._dsp_buf
        Jc, jc, pts = s.contact_rows(sides)
        inp = self._qp_inputs(s, out, Jc, jc, pts, yddd, e, edot)
        buf, a, p = prepare_compiled_build(inp, QPWorkspace())  # (a workspace of this set's own)
        assert a[1] is out.jac and a[4] is Jc  # (contiguous: passed as they are, not copies)
        nu = self.nu
        solver = self.solver
        qld, dinv, structure = inp.mass_solve_c  # type: ignore[misc]  # (not None: the caller checked)
        assert s.v_points_m_s is not None and s.plantar_bases is not None
        rows_qp = (
            Jc, jc, s.plantar_bases, self._loop_out[0], self._loop_out[1], buf.Y, buf.XT, s.bias_nm,
            self._Jh, self._jh, a[0], a[8], a[9], a[10], a[16], *a[18:24], buf.u, buf.lo, buf.lb,
            buf.ub, a[24], qld, dinv,
        )  # fmt: skip
        state = (s.p_points_m, s.jac_points, s.jdqd_points_m_s2, s.rot_pelvis, s.qvel)
        arrays: tuple[Any, ...]
        if ssp:
            arrays = (
                *state, out.y, out.jac, out.jdqd, self._gait_par, self._plan_arr, self._plan_rate,
                self.step0, s.v_points_m_s, yd, ydd, yddd, e, edot, self.last_desired_step,
                s.p_ankle_m, s.p_com_m, *rows_qp,
            )  # fmt: skip
            assert len(arrays) == len(tick_kernels.SSP_SLOTS)
        else:
            arrays = (
                *state, self._pelvis_xy, out.y, out.jac, out.jdqd, s.p_com_m, self._trail, self._lead,
                yd, ydd, yddd, e, edot, s.v_points_m_s, s.p_ankle_m, *rows_qp,
            )  # fmt: skip
            assert len(arrays) == len(tick_kernels.DSP_SLOTS)
        tab = tick_kernels.array_table(arrays)
        # Python floats and ints only: a numpy scalar argument (P's entries) takes numba's slow typing path
        scalars = (
            structure, int(nu), *(float(x) for x in a[11:16]), float(a[17]),  # type: ignore[arg-type]
            float(solver.tol), int(solver.max_iter), bool(solver.eliminate_contacts),  # type: ignore[attr-defined]
        )  # fmt: skip
        fs = self._fused_sets[key] = (tab, self._feet[tuple(sides)], scalars, arrays, inp, p, out)
        return fs

    def _fused_tick(
        self, s: KinematicState, t: float, ssp: bool, mc: tuple[Any, ...]
    ) -> tuple[QPResult, OutputRows]:
        """Outputs, targets, rows and the QP in one compiled call (:mod:`~hlip.robots.cassie.
        tick_kernels`); the targets' scalars from Python (the planner, the aSLIP profile)."""
        phases = self.phases
        key = (phases.domain, phases.stance if ssp else None)
        if key == self._fused_key:  # (the set of the last tick: no dict look-up)
            fs = self._fused_last
        else:
            fs = self._fused_last = self._fused_set(s, ssp)
            self._fused_key = key
            # the solved result's fields in QPResult's order (the constant ones set) and the forces'
            # slice of z, for this set
            q = fs[5]
            self._fused_res = (
                {
                    "ok": True, "status": "solved", "z": None, "tau_nm": None, "f_n": None, "delta": 0.0,
                    "iterations": 0, "solve_s": 0.0, "build_s": 0.0, "problem": q,
                },
                slice(q.nu, q.nu + q.nc),
            )  # fmt: skip
        tab, feet, scalars, _, inp, p, out = fs
        t1 = _perf_counter()
        if ssp:
            ts, prof, Lp, Lpd, Lpdd, level, lam2 = self._ssp_setup(s, t)
            yd = self._ssp_buf[0]
            kernel: Any = tick_kernels.ssp_tick
            of, call = self._ssp_entry
            if of is not kernel:
                call = kernel
            side = 0 if phases.stance is Stance.LEFT else 1
            _, V, z, status, iters, finite = call(
                tab, feet, side, ts, self.swing_start_m, self.swing_z0, prof, Lp, Lpd, Lpdd,
                self._plan_ts, level, lam2, *scalars,
            )  # fmt: skip
            if of is not kernel:  # (the first call: its signature's function for the next ones)
                self._ssp_entry = (kernel, numba_entry.compiled_entry(
                    kernel, tab, feet, side, ts, self.swing_start_m, self.swing_z0, prof, Lp, Lpd,
                    Lpdd, self._plan_ts, level, lam2, *scalars, ints=tick_kernels.SSP_INT_ARGS,
                ))  # fmt: skip
        else:
            args = self._dsp_setup(s, t, None)
            yd = self._dsp_buf[0]
            kernel = tick_kernels.dsp_tick
            of, call = self._dsp_entry
            if of is not kernel:
                call = kernel
            _, V, z, status, iters, finite = call(tab, feet, *args[:6], *args[7:], *scalars)
            if of is not kernel:
                self._dsp_entry = (
                    kernel,
                    numba_entry.compiled_entry(
                        kernel, tab, feet, *args[:6], *args[7:], *scalars, ints=tick_kernels.DSP_INT_ARGS
                    ),
                )
        t2 = _perf_counter()
        self._yd = yd
        self._last_inputs = inp
        p.V = float(V)
        if status != 0 or not finite:
            text = self.solver.status_text(status)  # type: ignore[attr-defined]
            return make_result(p, z, False, text, int(iters), t2 - t1, self.tau_prev, finite), out
        # make_result's solved branch (the same fields), without its generic checks; the torques and
        # forces are views of z, not copies: z is the solver's own new array each tick
        # (solve_dense_qp) and no reader writes into them (the backend, the log and the
        # estimators copy; tests/test_tick_python.py checks that two ticks share no memory)
        # (the fields from this set's template dict: its constant entries copied, not rebuilt)
        template, f_slice = self._fused_res
        d = template.copy()
        d["z"] = z
        d["tau_nm"] = z[: p.nu]
        d["f_n"] = z[f_slice]
        d["delta"] = z.item(-1)
        d["iterations"] = iters
        d["solve_s"] = t2 - t1
        d["build_s"] = p.build_s
        r = _new(QPResult)
        _set_dict(r, "__dict__", d)
        return r, out

    def _weights(self, ny: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Per-output CLF parameters eps [s], tracking weights and per-torque weights of the current
        domain (and stance), built once per combination (read-only)."""
        key = (self.domain, ny, self.stance if self.domain == Domain.SSP else None)
        cached = self._weight_cache.get(key)
        if cached is None:
            cfg = self.cfg
            eps = np.full(ny, cfg.wbc.eps_s)
            w = np.ones(ny)
            tw = np.ones(self.nu)
            if self.domain == Domain.SSP:
                eps[self._swing_eps_rows[_side(self.stance)]] = cfg.wbc.eps_swing_s
                tw[self.foot_act[_side(self.stance)]] = cfg.wbc.stance_foot_torque_weight
            elif self.domain == Domain.DSP:
                w[self._dsp_pelvis_rows] = cfg.wbc.dsp_pelvis_acceleration_weight
            for a in (eps, w, tw):
                a.flags.writeable = False
            cached = self._weight_cache[key] = (eps, w, tw)
        return cached

    def commanded_velocity(self, t: float) -> tuple[float, float]:
        """Velocity command at ``t`` [s]: the ramp (:func:`~hlip.robots.cassie.command.ramped_command`)
        from its start (:func:`~hlip.robots.cassie.command.command_start_s` of the lift-offs so
        far; the command is 0 while the start is not fixed)."""
        cfg = self.cfg
        t_c = self._t_command if self._t_command is not None else self._command_start_of(())
        return ramped_command(cfg.velocity, cfg.command_ramp_s, t_c, t)

    def _command_start_of(self, liftoffs: Sequence[tuple[float, Stance]]) -> float | None:
        cfg, gp = self.cfg, self.cfg.planner.gait
        return command_start_s(
            cfg.velocity, cfg.command_time_s, cfg.command_phase, gp.t_ssp_s + gp.t_dsp_s, liftoffs
        )

    def _command_start(self, t: float) -> None:
        """At a lift-off at ``t`` [s] (``self.stance`` the new stance): fix the command ramp's start
        once it can be told."""
        if self._t_command is None:
            self._liftoffs.append((t, self.stance))
            self._t_command = self._command_start_of(self._liftoffs)

    def _start_ssp(self, s: KinematicState, t: float) -> None:
        """A new SSP began (the domain machine switched): update the planner's command, reset the
        plan, measure the legs and the step at lift-off."""
        # the orbits follow the (ramped) command, updated once per step until the ramp is complete;
        # afterwards the planner is left alone (the interactive viewer changes it directly)
        if not self._ramp_done:
            self._command_start(t)
            v = self.commanded_velocity(t)
            if v != self.planner.velocity:
                self.planner.set_velocity(v)
            self._ramp_done = v == self.cfg.velocity and t >= self.cfg.command_time_s
        self._planned, self._plan_tick = False, 0
        stance = self.phases.stance
        rows = self._liftoff_rows
        if rows is not None:  # (the Python below in one compiled call: the same floats)
            out = self._liftoff_out
            switch_kernels.liftoff(
                s.p_points_m, rows, int(stance), self._late_close, self._late_min_span_s, self._drift,
                self._late_hist, self._late_hist_n, self._plan_rate, self.step0, out,
            )  # fmt: skip
            self.swing_start_m, self.stance_start_m, self.swing_z0 = out.tolist()
            return
        self._plan_rate[:] = 0.0
        if self._late_close:
            self._late_drift_close()
        swing = _side(stance.other)
        self.swing_start_m = self._leg_length_m(s, swing)
        self.stance_start_m = self._leg_length_m(s, _side(stance))
        # on floats: the foot centres' heights (_foot_centre's arithmetic) and the toes' x, y
        P = s.p_points_m
        it, ih, _ = self._hlip_rows[stance]
        jt, jh, _ = self._hlip_rows[stance.other]
        self.swing_z0 = 0.5 * (P.item(jt, 2) + P.item(jh, 2)) - 0.5 * (P.item(it, 2) + P.item(ih, 2))
        # the step vector's value (outputs.step_vector's y, without its rows), in place: the fused tick's
        step0 = self.step0
        step0[0] = P.item(jt, 0) - P.item(it, 0)
        step0[1] = P.item(jt, 1) - P.item(it, 1)

    @staticmethod
    def _leg_length_m(s: KinematicState, side: cst.Side) -> float:
        """Hip-pitch joint to foot centre [m]: :func:`hlip.robots.cassie.outputs.leg_length`'s value
        by its own operations, without the Jacobian and bias rows (a lift-off tick's cost)."""
        P = s.p_points_m
        d = 0.5 * (P[I_TOE[side]] + P[I_HEEL[side]]) - P[I_HIP[side]]
        return math.sqrt(float(d @ d))

    def _record_touchdown(self, s: KinematicState) -> None:
        """Touchdown of the swing foot: the measured pre-impact H-LIP state, the realised step (new
        pivot minus old) and the commanded one go to the planner's model-error estimate."""
        stance = self.phases.stance
        # on floats: the ankles' x and the foot centres' y (_foot_centre's arithmetic)
        it, ih, ia = self._hlip_rows[stance]
        jt, jh, ja = self._hlip_rows[stance.other]
        P, Pa = s.p_points_m, s.p_ankle_m
        realised = (
            Pa.item(ja, 0) - Pa.item(ia, 0),
            0.5 * (P.item(jt, 1) + P.item(jh, 1)) - 0.5 * (P.item(it, 1) + P.item(ih, 1)),
        )
        desired = self.last_desired_step
        commanded = (desired.item(0), desired.item(1))
        self._pre_impact = self._hlip_state(s)
        self._realised_td = realised
        yd = self._yd
        self._tracked_td = (yd.item(7), yd.item(8))  # last SSP tick's step target
        self.planner.record_touchdown(stance, self._pre_impact, realised, commanded, self.phases.last_ssp_s)

    def _hlip_state(self, s: KinematicState) -> tuple[float, float, float, float]:
        """H-LIP state (x, vx, y, vy) of the current stance."""
        # H-LIP pivot: sagittal, the ankle (foot joint) -- the stance foot torque is kept near zero,
        # so the ground reaction passes through it; coronal, the foot's contact line (foot centre).
        # on floats (the same arithmetic as _foot_centre and numpy's on the state's arrays)
        P = s.p_points_m
        it, ih, ia = self._hlip_rows[self.phases.stance]
        fc_y = 0.5 * (P.item(it, 1) + P.item(ih, 1))
        fc_z = 0.5 * (P.item(it, 2) + P.item(ih, 2))
        ankle_x = s.p_ankle_m.item(ia, 0)
        px, py, pz = s.p_com_m.tolist()
        x, y = px - ankle_x, py - fc_y
        cvx, cvy, cvz = s.v_com_m_s.tolist()
        vx, vy = cvx, cvy
        if self._angmom_velocity:
            # H-LIP velocity from the angular momentum about the stance pivot, L = L_com + m r x v:
            # for the LIP, vx = L_y / (m z0) and vy = -L_x / (m z0). Unlike the COM velocity it is
            # not moved by internal motions (swing leg, pelvis), only by gravity about the pivot.
            # only the horizontal components of L are needed
            rx, ry, rz = x, y, pz - fc_z
            Lx_com, Ly_com, _ = s.angmom_com.tolist()
            m = self.mass_kg
            Lx = Lx_com + m * (ry * cvz - rz * cvy)
            Ly = Ly_com + m * (rz * cvx - rx * cvz)
            vx = Ly / (m * self._z0_m)
            vy = -Lx / (m * self._z0_m)
        return x, vx, y, vy

    def _ssp_setup(self, s: KinematicState, t: float) -> tuple[float, bool, float, float, float, bool, float]:
        """The SSP targets' scalars: the time in SSP, the aSLIP profile's stance leg (flag, L, Ldot,
        Lddot), the planner's step law into the plan arrays when it is due, the
        ``leg_target="height"`` flag and lambda^2; returns (ts, profile, Lp, Lpd, Lpdd, level, lam2).
        One compiled call (:func:`hlip.robots.cassie.ssp_setup.ssp_scalars`: the Python evaluators'
        floats) where the leg is a spline and the step law compiled; the step law's rate past its
        onset, a non-spline leg and a law the kernel does not know in Python."""
        phases = self.phases
        ts = t - phases.t_domain
        stance = phases.stance
        side = 0 if stance is _LEFT else 1
        # the H-LIP step law is re-evaluated every `planner_decimation` ticks (2 ms): its output is
        # smooth and the closed-form prediction costs more than the rest of the targets
        due = self._plan_tick % self._decimation == 0 or not self._planned
        self._plan_tick += 1
        planner = self.planner
        law_c = due and planner.law_compiled
        # the rate is (0, 0) before its onset (StepPlanner.rate_onset_s: the law's horizons)
        rate_py = due and self._rates_on and ts >= planner.rate_onset_s[stance]
        Lp, Lpd, Lpdd = self._ssp_scalars(  # (ssp_setup.ssp_scalars)
            self._ssp_tab, ts, self.stance_start_m, phases.last_ssp_s, law_c, not rate_py, side
        )
        stance_leg = self._stance_leg  # (AslipLegProfile.stance_evaluator: the profile's stance())
        if stance_leg is not None and not self._leg_compiled:
            Lp, Lpd, Lpdd = stance_leg(ts, self.stance_start_m, phases.last_ssp_s)
        if due:
            plan = self._plan_arr
            if law_c:
                x, vx, y, vy = self._hlip_now.tolist()
            else:  # (StepPlanner.desired_steps_into: desired_steps for a law the kernel lacks)
                x, vx, y, vy = self._hlip_state(s)
                planner.desired_steps_into(plan, x, vx, y, vy, ts, stance)
            self._planned = True
            self._plan_ts = ts
            if rate_py:
                steps = (plan.item(0), plan.item(1))
                self._plan_rate[:] = planner.desired_step_rates(x, vx, y, vy, ts, stance, steps)
            elif not law_c:
                self._plan_rate[:] = 0.0
            if rate_py or not law_c:
                self._late_drift_sample(ts)
        # leg_target="height": the kernel takes the stance leg's value through the level hip
        # (kernels.level_hip, hlip.planner.level_hip_length on the points; docs/cassie.md, *Speed*)
        level = self._level
        return ts, stance_leg is not None, Lp, Lpd, Lpdd, level, planner.params.lam**2 if level else 0.0

    def _late_drift_sample(self, ts: float) -> None:
        """``step_rate_model="previous"``: add to the fed-forward rate [m/s] the rate at which the
        law's target drifted over the last 0.15 s of the previous SSPs of this stance (the median of
        the last 3, each from its window's two ends), and record this SSP's first sample in that
        window and its latest (docs/cassie.md, *Speed*): :func:`hlip.robots.cassie.ssp_setup.
        late_drift_sample` on the drift array (what :meth:`_ssp_setup`'s compiled call does)."""
        d = self._drift
        if d[ssp_setup.DR_ON] != 0.0:
            side = int(self.phases.stance is Stance.RIGHT)
            ssp_setup.late_drift_sample(d, self._plan_rate, self._plan_arr, ts, side)

    def _late_drift_close(self) -> None:
        """At an SSP start: the ended SSP's late drift rate, per stance (the median of the last
        ``late_drift_history`` windows' rates, each from its first and last sample)."""
        d = self._drift
        f, la = ssp_setup.DR_FIRST, ssp_setup.DR_LAST
        if d.item(f) != 0.0 and d.item(la) != 0.0:
            a, b = d[f + 1 : f + 4].tolist(), d[la + 1 : la + 4].tolist()
            if b[0] - a[0] > self._late_min_span_s:
                st = int(d.item(ssp_setup.DR_STANCE))
                hist = self._drift_hist[st]
                hist.append([(b[k] - a[k]) / (b[0] - a[0]) for k in (1, 2)])
                if len(hist) == hist.maxlen:  # the median of the last late_drift_history (default 3)
                    r = ssp_setup.DR_RATE + 2 * st
                    d[r : r + 2] = [median_floats([h[k] for h in hist]) for k in (0, 1)]
        d[f] = d[la] = 0.0

    def _ssp_targets(self, s: KinematicState, t: float):
        """SSP outputs, their targets and errors (:func:`hlip.robots.cassie.kernels.ssp_targets`, one
        compiled call: the leg lengths of hlip.planner.trajectories, the swing height, the step blend);
        the planner and the aSLIP leg profile stay in Python (:meth:`_ssp_setup`)."""
        gp = self.cfg.planner.gait
        st = _side(self.stance)
        out = ssp_outputs(s, st)
        ts, prof, Lp, Lpd, Lpdd, level, lam2 = self._ssp_setup(s, t)
        # between evaluations the plan moves on at its rate (zero unless step_rate_feedforward)
        yd, ydd, yddd, e, edot = self._ssp_buf
        kernels.ssp_targets(
            self._gait_par, ts, self.swing_start_m, self.swing_z0, prof, Lp, Lpd, Lpdd,
            self._plan_arr, self._plan_rate, self._plan_ts, self.step0,
            s.p_points_m, s.v_points_m_s, 0 if st == "left" else 1, out.y, out.jac, s.qvel,
            yd, ydd, yddd, e, edot, self.last_desired_step, level, s.p_ankle_m, s.p_com_m, lam2,
        )  # fmt: skip
        if gp.swing_target == "foot-height" and (gp.swing_length_ff == "full" or gp.swing_curvature == "qp"):
            # the swing length's whole second derivative (options; the kernel's default keeps the
            # height term only): from the step rows' planned acceleration (swing_length_ff="full",
            # issue 9 (f)) or from the previous tick's QP accelerations (swing_curvature="qp", *Speed*)
            Lw, Lwd, Lwdd = self._swing_length_from_height(s, ts, yddd[7:9])
            yd[1], ydd[1], yddd[1] = Lw, Lwd, Lwdd
            e[1] = float(out.y[1]) - Lw
            edot[1] = float(out.jac[1] @ s.qvel) - Lwd
        return out, yd, ydd, yddd, e, edot, self._sides[st]

    def _swing_length_from_height(
        self, s: KinematicState, ts: float, ddstep: FloatArray | None = None
    ) -> tuple[float, float, float]:
        """Swing leg length target that puts the swing foot at the desired height (see gait.py).

        ``swing_length_ff="full"``: the target's second derivative also carries the terms the real
        leg length's has, ``(|v|^2 + dv'^2 - Ldot^2 + d . a) / L`` (v, a: foot minus hip, horizontal;
        a from the step rows' planned acceleration ``ddstep`` minus the LIP's COM acceleration
        lambda^2 (COM - stance foot)), so that the length error is the height error alone.

        ``swing_curvature="qp"``: the whole ``(d . dddot + |ddot|^2 - Ldot^2) / L`` with ``dddot``
        from the previous tick's QP accelerations of the swing foot, the hip and the stance foot (one
        tick old; the vertical term alone at the first tick of a run). Without either term the foot
        runs 3-4 mm below its height target at 0.6 m/s and lands 14 ms before T_SSP (docs/cassie.md,
        *Speed*)."""
        st = _side(self.stance)
        sw = _side(self.stance.other)
        z, dz, ddz = swing_height_target(self.cfg.planner.gait, ts, self.swing_z0)
        # on Python floats: points P and their velocities V (= J qdot) from the kinematic state
        P = s.p_points_m.tolist()
        V = s.v_points_m_s.tolist() if s.v_points_m_s is not None else (s.jac_points @ s.qvel).tolist()
        (tx, ty, _), (hx, hy, _) = P[I_TOE[sw]], P[I_HEEL[sw]]
        (vtx, vty, _), (vhx, vhy, _) = V[I_TOE[sw]], V[I_HEEL[sw]]
        (px, py, pz), (vpx, vpy, vpz) = P[I_HIP[sw]], V[I_HIP[sw]]
        z_st = 0.5 * (P[I_TOE[st]][2] + P[I_HEEL[st]][2])
        vz = vpz - 0.5 * (V[I_TOE[st]][2] + V[I_HEEL[st]][2])
        dx, dy = 0.5 * (tx + hx) - px, 0.5 * (ty + hy) - py  # foot centre - hip, horizontal
        vx, vy = 0.5 * (vtx + vhx) - vpx, 0.5 * (vty + vhy) - vpy
        a = self._acc_points  # the previous tick's QP accelerations of the points ("qp")
        if a is not None and self.cfg.planner.gait.swing_curvature == "qp":
            dv = pz - z_st - z
            L = math.sqrt(dx * dx + dy * dy + dv * dv)
            Ld = (dx * vx + dy * vy + dv * (vz - dz)) / L
            wz = vz - dz
            ax = 0.5 * (a[I_TOE[sw]][0] + a[I_HEEL[sw]][0]) - a[I_HIP[sw]][0]
            ay = 0.5 * (a[I_TOE[sw]][1] + a[I_HEEL[sw]][1]) - a[I_HIP[sw]][1]
            az = a[I_HIP[sw]][2] - 0.5 * (a[I_TOE[st]][2] + a[I_HEEL[st]][2])
            Ldd = (dx * ax + dy * ay + dv * (az - ddz) + vx * vx + vy * vy + wz * wz - Ld * Ld) / L
            return L, Ld, float(Ldd)
        full = self.cfg.planner.gait.swing_length_ff == "full"
        ax = ay = 0.0
        if full and ddstep is not None:
            # foot minus hip: the step rows' planned acceleration minus the hip's, taken as the LIP's
            # COM acceleration about the stance foot, lambda^2 (COM - foot) (seed Eq. 1)
            lam2 = self.planner.params.lam**2
            fc = self._foot_centre(s, st)
            ax = float(ddstep[0]) - lam2 * float(s.p_com_m[0] - fc[0])
            ay = float(ddstep[1]) - lam2 * float(s.p_com_m[1] - fc[1])
        return swing_length_target((dx, dy), (vx, vy), (ax, ay), pz - z_st - z, vz - dz, ddz, full)

    def _dsp_setup(self, s: KinematicState, t: float, out: OutputRows | None) -> tuple[Any, ...]:
        """The standing / DSP targets' scalars from Python (the legs' first lengths, from ``out`` (or
        evaluated, when None) at the first standing tick; the sway's cubic; the aSLIP profile's DSP
        legs into ``_trail`` / ``_lead``): :func:`hlip.robots.cassie.kernels.dsp_targets`' arguments
        from ``standing`` to ``i_trail``, then ``level`` (the config's constants read once,
        ``_dsp_const``)."""
        phases = self.phases
        standing = phases.domain is _STAND
        sway_on, a2, a3, tau = False, 0.0, 0.0, 0.0
        trail, lead = self._trail, self._lead
        if standing:
            if self.stand_start is None:
                # the legs' first lengths (the fused tick: its outputs ahead of the call, the same)
                out = dsp_outputs(s, standing=True) if out is None else out
                self.stand_start = {"L_left": float(out.y[0]), "L_right": float(out.y[1])}
                self._stand_lengths = (self.stand_start["L_left"], self.stand_start["L_right"])
            # COM over the feet: pelvis target = feet centre + (pelvis - COM) + sway
            t_sw0, sway_s = self._sway_window
            if t >= t_sw0:
                sway_on = True
                a2, a3 = self._sway_cubic(s)
                tau = min(t - t_sw0, sway_s)
            trail[0] = trail[1] = trail[2] = lead[0] = lead[1] = lead[2] = 0.0
        elif self._dsp_legs is not None:
            # trailing = the stance leg of the SSP that ended (self.stance until the next SSP)
            (trail[0], trail[1], trail[2]), (lead[0], lead[1], lead[2]) = self._dsp_legs(t - phases.t_domain)
            if self._dsp_lead_touchdown:
                lead[0] += self._dsp_lead_offset(s, self._dsp_lead0)
        else:
            trail[0] = trail[1] = trail[2] = lead[0] = lead[1] = lead[2] = 0.0
        L_left, L_right = self._stand_lengths
        t_half, L0, profile, level = self._dsp_const
        return (
            standing, t, t_half, L0, L_left, L_right, s.p_com_m, sway_on, a2, a3, tau, profile,
            0 if phases.stance is _LEFT else 1, level,
        )  # fmt: skip

    def _dsp_lead_offset(self, s: KinematicState, lead0: float) -> float:
        """``dsp_lead="touchdown"``: the DSP leading leg's offset [m] from its profile, evaluated at the
        DSP's first tick and held through it: its measured length (hip pitch to foot centre, from the
        leg kinematics) in the profile's terms (the level hip's inverse ``L_p = sqrt(L^2 - dx^2 +
        c^2)`` with ``leg_target="height"``) minus the profile's start ``lead0``."""
        if self._lead_offset_key != self.t_domain:
            self._lead_offset_key = self.t_domain
            side = _side(self.phases.stance.other)  # the leading leg: the SSP's swing leg
            L = self._leg_length_m(s, side)
            if self.cfg.planner.gait.leg_target == "height":
                P, i = s.p_points_m, 0 if side == "left" else 1
                fc = 0.5 * (float(P[I_TOE[side], 0]) + float(P[I_HEEL[side], 0]))
                dx = float(P[I_HIP[side], 0]) - fc
                c = float(s.p_ankle_m[i, 0]) - fc
                L = math.sqrt(max(L * L - dx * dx + c * c, 0.0))
            self._lead_offset_m = L - lead0
        return self._lead_offset_m

    def _dsp_targets(self, s: KinematicState, t: float):
        """Standing and walking-DSP outputs, targets and errors (one compiled call,
        :func:`hlip.robots.cassie.kernels.dsp_targets`; the sway's cubic and the aSLIP profile's
        values from Python, :meth:`_dsp_setup`)."""
        # Walking DSP also carries the pelvis x, y rows, with zero error and zero desired
        # acceleration: the H-LIP's DSP moves the COM at constant velocity, so the QP is asked not to
        # accelerate the pelvis horizontally (a cost only: V and LgV of these rows are zero).
        out = dsp_outputs(s, standing=True)
        yd, ydd, yddd, e, edot = self._dsp_buf
        args = self._dsp_setup(s, t, out)
        # leg_target="height": in walking DSP both legs keep the hip level (kernels.level_hip;
        # docs/cassie.md, *Speed*)
        kernels.dsp_targets(  # type: ignore[call-arg]  # (numba's Dispatcher and the unpacked tuple)
            *args[:13], self._trail, self._lead, out.y, out.jac, s.qvel, yd, ydd, yddd, e, edot,
            args[13], s.p_points_m, s.v_points_m_s, s.p_ankle_m,
        )  # fmt: skip
        return out, yd, ydd, yddd, e, edot, self._both_feet

    def _sway_cubic(self, s: KinematicState) -> tuple[float, float]:
        """Coefficients (a2, a3) of the COM's sway from the feet centre during standing (the last
        ``sway_time_s`` of it), evaluated at its first tick: the cubic ``a2 tau^2 + a3 tau^3`` from
        rest to the first stance's (``first_stance``, left by default) post-impact state of the
        stepping-in-place orbit (y relative to that foot) at stand end."""
        if self.sway is None:
            cfg = self.cfg
            first = self.first_stance
            fl, fr = self._foot_centre(s, "left"), self._foot_centre(s, "right")
            half = 0.5 * (fl[1] - fr[1])  # the first stance foot relative to the feet centre: +-half
            orbit = self.planner.coronal.orbit.stance(first)
            y_target = orbit.x_post + self.planner.coronal_offset_m(first)
            y_target += half if first is Stance.LEFT else -half  # rel. centre
            v_target = orbit.v_post
            # the fixed point moved by the known pivot bias (cp1_pivot="foot"; zero otherwise): the
            # first post-impact state is the other stance's pre-impact one carried through the DSP
            dy, dv = self.planner.fixed_point_shift(first.other)
            y_target += dy + dv * cfg.planner.gait.t_dsp_s
            v_target += dv
            T = cfg.sway_time_s
            # cubic p(tau) with p(0)=0, p'(0)=0, p(T)=y, p'(T)=v
            a2 = (3 * y_target - v_target * T) / T**2
            a3 = (v_target * T - 2 * y_target) / T**3
            self.sway = (float(a2), float(a3))
        return self.sway
