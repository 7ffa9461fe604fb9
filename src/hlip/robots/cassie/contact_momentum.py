"""Touchdown from a generalized-momentum observer: the foot's ground reaction without the leg's own
inertia, from the measured joints, the commanded torques and the estimated pelvis state.

The rigid-body dynamics of the whole model, ``M(q) qdd + c(q, qd) = tau + tau_p(q, qd) + tau_ext``
(``c``: Coriolis, centrifugal and gravity, MuJoCo's ``qfrc_bias``; ``tau_p``: the springs and
dampers, ``qfrc_passive``; ``tau``: the actuators), give De Luca's momentum residual
``r = K (p(t) - p(0) - int (tau + tau_p + C^T qd - g + r) dt)`` with ``p = M qd`` (De Luca and
Mattone, ICRA 2005), whose dynamics ``rdot = K (tau_ext - r)`` low-pass the external generalized
force without a joint acceleration. Sampled at the control period ``dt`` with MuJoCo's Euler step
(``qd_k+1 = qd_k + dt qdd(q_k, qd_k, tau_k)``), ``p_k+1 - p_k - dt (C^T qd)_k = M_k (qd_k+1 - qd_k)``
to first order, so the residual's input splits into an inertial part and a static part,

    tau_ext,k = i_k + s_k,   i_k = M_k (qd_k+1 - qd_k) / dt,   s_k = c_k - tau_p,k - tau_k,

with ``M_k, c_k, tau_p,k`` at the sample ``k`` (the estimated state: joints and velocities from the
encoders and the closed chain, pelvis orientation and velocity from the InEKF, rates from the gyro)
and ``tau_k`` the command applied over that step. ``i`` carries the encoders' noise differentiated
(the shin and tarsus encoders' 2e-4 rad), so it is filtered by ``observer_order`` first-order stages
``H``: ``r_j,k+1 = r_j,k + (1 - exp(-K dt)) (r_j-1,k - r_j,k)`` (one stage is De Luca's observer).
Filtering ``i`` but not ``s`` gives ``s + H[i] = H[tau_ext] + (1 - H)[s]``: the high-passed static
part leaks into the estimate, and the fast part of ``s`` is the command's own steps. Two forms, with
``tau`` on either side of the stages (``observer_torque_path``):

* filtered: ``r_0 = i - tau``, ``tau_ext ~ (c - tau_p) + r_n`` (``= H[tau_ext]`` up to the slow
  springs and bias): the command passes the stages with the acceleration it causes, so a step of it
  on a free foot reads as no load; right for a foot in the air.
* held (direct): ``tau_ext ~ s + H[i] = (c - tau_p) + r_n + (H[tau] - tau)``: a step of the command
  reads at once; right for a foot held by the ground (the torque goes into the ground, not into
  acceleration).

"by_contact" (the default) reads the touchdown test (a foot in the air) on the filtered form and
the lift-off test (a held foot) on the held form; both from the same stages (``H[tau]`` is one more
set of stages on ``tau``), two least squares a tick.

``tau_ext`` holds the ground reaction and the loops'
equality forces; the latter do no work along motions that keep the loops closed, so per leg the
residual is projected onto the measured joints ``m`` with the closed chain's sensitivity
``G = [I; dx/dq_m]``: ``f_m = r_m + (dx/dq_m)^T r_x`` (7 rows per leg). The foot's ground reaction
is a force ``F`` at the capsule centre and a moment ``mu`` about the foot's pitch axis ``a`` (the
capsule is a line contact: no moment about its own axis, and MuJoCo's ``condim 3`` no torsion), so
``f_m = J_p^T F + J_r^T a mu`` (the foot body's ancestors are exactly the measured joints): least
squares for ``(F, mu)``; ``F_z`` (world) is the normal-load estimate.

A leg is declared in contact when, after ``min_air_s`` in the air, ``F_z > force_on_weight m g``
(filtered form; while a joint of the leg is within ``stop_margin_rad`` of its stop, whose torque
the 7-row fit reads as a ground reaction, ``F_z > force_stop_weight m g`` and the fit without the
stopped joints' rows above ``force_on_weight m g``: a stop's torque acts on its own row only,
:func:`_stop_free_loads`); in the air when ``F_z < force_off_weight m g`` (held form) for
``force_liftoff_debounce_s`` (hysteresis; no ground height). The thresholds are fractions of the
weight, the same for every command. :func:`_contact_confidence` gives the filter's contact update
the detector's confidence (``confidence_*``: a light or stopped leg's contact enters it loosely).
Cost: one ``mj_kinematics``, ``mj_comPos``, ``mj_crb``, ``mj_comVel``, ``mj_passive``, ``mj_rne``,
``mj_mulM`` and two ``mj_jac`` a tick on a private ``MjData`` (benchmarks/bench_estimation.py).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.closed_chain import ClosedChainSolver
from hlip.robots.cassie.contact import ContactConfig
from hlip.robots.geomless import without_geoms

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = [
    "MomentumContactDetector",
    "contact_confidence",
    "foot_loads",
    "legs_at_stop",
    "split_forces",
    "stage_input",
    "stages_step",
    "state_machine",
    "stop_free_loads",
]

FloatArray = NDArray[np.float64]


@njit(cache=True)
def _stages_step(stages: FloatArray, x: FloatArray, alpha: float) -> None:
    """``r_0 = x``; ``r_j += alpha (r_j-1 - r_j)`` for each stage row."""
    for j in range(stages.shape[0]):
        for k in range(stages.shape[1]):
            prev = x[k] if j == 0 else stages[j - 1, k]
            stages[j, k] += alpha * (prev - stages[j, k])


@njit(cache=True)
def _split_forces(
    bias: FloatArray,
    passive: FloatArray,
    torques: FloatArray,
    act_dof: NDArray[np.int64],
    gear: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    static: FloatArray,
    tau: FloatArray,
) -> None:
    """``static = c - tau_p`` and ``tau`` the commanded joint torques clipped to the control range
    (generalized, zero off the actuated DOFs)."""
    for k in range(bias.shape[0]):
        static[k] = bias[k] - passive[k]
        tau[k] = 0.0
    for a in range(act_dof.shape[0]):
        tau[act_dof[a]] += gear[a] * min(max(torques[a] / gear[a], lo[a]), hi[a])


@njit(cache=True)
def _stage_input(mdq: FloatArray, inv_dt: float, tau: FloatArray, x: FloatArray) -> None:
    """The filtered stages' input ``x = M (qd_k+1 - qd_k) / dt - tau_k``."""
    for k in range(x.shape[0]):
        x[k] = mdq[k] * inv_dt - tau[k]


@njit(cache=True)
def _measured_rows(
    static: FloatArray,
    filtered: FloatArray,
    op: FloatArray,
    jl_m: FloatArray,
    meas_dof: NDArray[np.int64],
    pas_dof: NDArray[np.int64],
) -> FloatArray:
    """``f_m = r_m + (dx/dq_m)^T r_x = r_m - J_m^T op^T r_x`` with ``r = static + filtered`` (14,) [N m]."""
    n_x = pas_dof.shape[0]
    n_m = meas_dof.shape[0]
    u = np.zeros(op.shape[1])
    for c in range(op.shape[1]):
        s = 0.0
        for x in range(n_x):
            s += op[x, c] * (static[pas_dof[x]] + filtered[pas_dof[x]])
        u[c] = s
    f = np.zeros(n_m)
    for i in range(n_m):
        s = static[meas_dof[i]] + filtered[meas_dof[i]]
        for c in range(u.shape[0]):
            s -= jl_m[c, i] * u[c]
        f[i] = s
    return f


@njit(cache=True)
def _fit_matrix(
    leg: int,
    n: int,
    meas_dof: NDArray[np.int64],
    jacp: FloatArray,
    jacr: FloatArray,
    xaxis: FloatArray,
    foot_jnt: NDArray[np.int64],
    A: FloatArray,
) -> None:
    """``A = [J_p^T, J_r^T a]`` of ``leg`` over its ``n`` measured rows (n, 4)."""
    for i in range(n):
        k = meas_dof[n * leg + i]
        for r in range(3):
            A[i, r] = jacp[leg, r, k]
        ax = xaxis[foot_jnt[leg]]
        A[i, 3] = ax[0] * jacr[leg, 0, k] + ax[1] * jacr[leg, 1, k] + ax[2] * jacr[leg, 2, k]


@njit(cache=True)
def _solve4(ab: FloatArray) -> None:
    """Solve the 4 x 4 system ``[a | b]`` in place (``ab``: (4, 5); the solution in ``ab[:, 4]``):
    Gaussian elimination with partial pivoting, as LAPACK's ``gesv`` (no allocation; a singular
    matrix gives inf / nan, as a rank-deficient fit has no reading)."""
    for k in range(4):
        p = k
        for i in range(k + 1, 4):
            if abs(ab[i, k]) > abs(ab[p, k]):
                p = i
        if p != k:
            for c in range(k, 5):
                ab[k, c], ab[p, c] = ab[p, c], ab[k, c]
        inv = 1.0 / ab[k, k]
        for i in range(k + 1, 4):
            e = ab[i, k] * inv
            for c in range(k + 1, 5):
                ab[i, c] -= e * ab[k, c]
    for k in range(3, -1, -1):
        s = ab[k, 4]
        for c in range(k + 1, 4):
            s -= ab[k, c] * ab[c, 4]
        ab[k, 4] = s / ab[k, k]


@njit(cache=True)
def _foot_loads(
    static: FloatArray,
    filtered: FloatArray,
    op: FloatArray,
    jl_m: FloatArray,
    meas_dof: NDArray[np.int64],
    pas_dof: NDArray[np.int64],
    jacp: FloatArray,
    jacr: FloatArray,
    xaxis: FloatArray,
    foot_jnt: NDArray[np.int64],
    force: FloatArray,
    load: FloatArray,
) -> None:
    """Per leg: ``f_m = r_m + (dx/dq_m)^T r_x = r_m - J_m^T op^T r_x`` with ``r = static + filtered``,
    then the least-squares ``(F, mu)`` of ``f_m = J_p^T F + (J_r^T a) mu`` (normal equations, 4 x 4,
    by :func:`_solve4`);
    ``force[leg] = F``, ``load[leg] = F_z``. ``jacp``, ``jacr``: (2, 3, nv) foot Jacobians (point,
    rotation); ``xaxis[foot_jnt[leg]]``: the foot joints' axes (world)."""
    f = _measured_rows(static, filtered, op, jl_m, meas_dof, pas_dof)
    n = meas_dof.shape[0] // 2
    A = np.zeros((n, 4))
    normal = np.zeros((4, 5))  # [A^T A | A^T f]
    for leg in range(2):
        _fit_matrix(leg, n, meas_dof, jacp, jacr, xaxis, foot_jnt, A)
        for r in range(4):
            for c in range(4):
                s = 0.0
                for i in range(n):
                    s += A[i, r] * A[i, c]
                normal[r, c] = s
            s = 0.0
            for i in range(n):
                s += A[i, r] * f[n * leg + i]
            normal[r, 4] = s
        _solve4(normal)
        for r in range(3):
            force[leg, r] = normal[r, 4]
        load[leg] = normal[2, 4]


@njit(cache=True)
def _stop_free_loads(
    static: FloatArray,
    filtered: FloatArray,
    op: FloatArray,
    jl_m: FloatArray,
    meas_dof: NDArray[np.int64],
    pas_dof: NDArray[np.int64],
    jacp: FloatArray,
    jacr: FloatArray,
    xaxis: FloatArray,
    foot_jnt: NDArray[np.int64],
    qpos: FloatArray,
    row_qadr: NDArray[np.int64],
    row_lo: FloatArray,
    row_hi: FloatArray,
    load: FloatArray,
    load_free: FloatArray,
) -> None:
    """Per leg, ``F_z`` of the fit of :func:`_foot_loads` without the rows of the measured joints
    beyond ``[row_lo, row_hi]`` (their range less the stop margin) [N]: a joint stop's torque acts
    on its own joint's row only, so the fit on the other rows does not read it. With no row at its
    stop it is the full fit's ``load[leg]`` (not refitted); 0 when fewer than 5 rows are left (4
    unknowns would fit any torque) or when the rows left do not determine them. (Nothing is
    allocated unless a leg is refitted: its arrays at the first leg that is.)"""
    n = meas_dof.shape[0] // 2
    f = np.zeros(0)  # (the refit's arrays, allocated at the first leg refitted)
    A = np.zeros((0, 4))
    free = np.zeros(0, np.bool_)  # a row whose joint is inside its range less the margin
    for leg in range(2):
        kept = 0
        for i in range(n):
            q = qpos[row_qadr[n * leg + i]]
            kept += not (q < row_lo[n * leg + i] or q > row_hi[n * leg + i])
        if kept == n:
            load_free[leg] = load[leg]
            continue
        if kept < 5:
            load_free[leg] = 0.0
            continue
        if f.shape[0] == 0:
            f = _measured_rows(static, filtered, op, jl_m, meas_dof, pas_dof)
            A = np.zeros((n, 4))
            free = np.zeros(n, np.bool_)
        for i in range(n):
            q = qpos[row_qadr[n * leg + i]]
            free[i] = not (q < row_lo[n * leg + i] or q > row_hi[n * leg + i])
        _fit_matrix(leg, n, meas_dof, jacp, jacr, xaxis, foot_jnt, A)
        Ak = np.zeros((kept, 4))
        fk = np.zeros(kept)
        j = 0
        for i in range(n):
            if free[i]:
                Ak[j] = A[i]
                fk[j] = f[n * leg + i]
                j += 1
        sol, _, rank, sv = np.linalg.lstsq(Ak, fk)
        # a rank-deficient or ill-conditioned fit reads noise as load: no reading
        load_free[leg] = sol[2] if rank == 4 and sv[3] > 1e-6 * sv[0] else 0.0


@njit(cache=True)
def _legs_at_stop(
    qpos: FloatArray,
    qadr: NDArray[np.int64],
    lo: FloatArray,
    hi: FloatArray,
    leg_of: NDArray[np.int64],
    out: NDArray[np.bool_],
) -> None:
    """``out[leg]``: some joint of the leg beyond ``[lo, hi]`` (its range less the margin) [rad]."""
    out[:] = False
    for i in range(qadr.shape[0]):
        q = qpos[qadr[i]]
        if q < lo[i] or q > hi[i]:
            out[leg_of[i]] = True


@njit(cache=True)
def _state_machine(
    load: FloatArray,
    load_held: FloatArray,
    contact: NDArray[np.bool_],
    t_state: FloatArray,
    t_low: FloatArray,
    dt: float,
    min_air: float,
    debounce: float,
    force_on: float,
    force_off: float,
    force_stop: float,
    at_stop: NDArray[np.bool_],
    load_free: FloatArray,
) -> None:
    """Per leg (hysteresis): touchdown when ``load > force_on`` after ``min_air`` [s] in the air
    (while a joint of the leg is at its stop, ``at_stop``: ``load > force_stop`` and the fit without
    the stopped joints' rows ``load_free > force_on``); lift-off when
    ``load_held < force_off`` for ``debounce`` [s]. ``t_state``: time in the current state,
    ``t_low``: time below ``force_off`` in contact [s] (updated in place)."""
    for leg in range(contact.shape[0]):
        t_state[leg] += dt
        fz = load[leg]
        if contact[leg]:
            t_low[leg] = t_low[leg] + dt if load_held[leg] < force_off else 0.0
            if t_low[leg] >= debounce:
                contact[leg] = False
                t_state[leg] = 0.0
        elif t_state[leg] >= min_air and (
            fz > force_on if not at_stop[leg] else fz > force_stop and load_free[leg] > force_on
        ):
            contact[leg] = True
            t_state[leg] = 0.0
            t_low[leg] = 0.0


@njit(cache=True)
def _contact_confidence(
    cov: FloatArray,
    load: FloatArray,
    load_held: FloatArray,
    at_stop: NDArray[np.bool_],
    force_off: float,
    force_conf: float,
    noise: float,
) -> None:
    """The filter's trust in each foot's contact from its load: ``cov[leg] += (noise (1 - w))^2 I``
    with ``w = clip((F - force_off) / (force_conf - force_off), 0, 1)``, ``F`` the lower of the two
    forms' loads [N] (both must read the foot as loaded), and ``w = 0`` while a joint of the leg is
    at its stop (the stop's torque is in the load reading); ``cov``: (2, 3, 3) [m^2]."""
    if noise <= 0.0:
        return
    for leg in range(cov.shape[0]):
        f = min(load[leg], load_held[leg])
        w = 0.0 if at_stop[leg] else min(max((f - force_off) / (force_conf - force_off), 0.0), 1.0)
        s = noise * (1.0 - w)
        for r in range(3):
            cov[leg, r, r] += s * s


class MomentumContactDetector:
    """Per-leg contact from the momentum observer's foot load (left, right).

    Args:
        model: The Cassie model (copied, only the feet's geoms placed; the copy holds the estimated
            state for ``M``, ``c``, ``tau_p``).
        config: Thresholds and the observer gain (``observer_bandwidth_hz``: ``K`` = 2 pi f).
        chain: The estimator's closed-chain solver (its DOF indices and loop sensitivity).
        in_contact: Initial state of both legs (standing: True).
    """

    def __init__(
        self, model: mujoco.MjModel, config: ContactConfig, chain: ClosedChainSolver, in_contact: bool = True
    ) -> None:
        self.cfg = config
        feet = [int(model.geom_bodyid[cst.foot_collision_geom(model, s)]) for s in cst.SIDES]
        self.m = without_geoms(model, feet)  # only the feet's geoms placed (hlip.robots.geomless)
        self.d = mujoco.MjData(self.m)
        m = self.m
        self.dt_s = float(m.opt.timestep)
        self.chain = chain
        self.meas_dof = np.asarray(chain.meas_dof, dtype=np.int64)
        self.pas_dof = np.asarray(chain.pas_dof, dtype=np.int64)
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * config.observer_bandwidth_hz * self.dt_s)
        self.act_dof = np.array([m.jnt_dofadr[m.actuator_trnid[i, 0]] for i in range(m.nu)], dtype=np.int64)
        self.ctrl_lo = m.actuator_ctrlrange[:, 0].copy()
        self.ctrl_hi = m.actuator_ctrlrange[:, 1].copy()
        self.gear = m.actuator_gear[:, 0].copy()
        self.foot_geom = [cst.foot_collision_geom(m, s) for s in cst.SIDES]
        self.foot_body = [int(m.geom_bodyid[g]) for g in self.foot_geom]
        self.foot_jnt = [m.joint(cst.joint(s, cst.FOOT_JOINT)).id for s in cst.SIDES]
        weight = float(m.body_subtreemass[1]) * float(np.linalg.norm(m.opt.gravity))
        self.force_on = config.force_on_weight * weight
        self.force_off = config.force_off_weight * weight
        self.force_stop = config.force_stop_weight * weight
        self.force_conf = config.confidence_load_weight * weight
        self.contact = np.full(2, in_contact)
        self._t_state = np.zeros(2)  # time in the current state [s]
        self._t_low = np.zeros(2)  # time below force_off while in contact [s]
        nv = m.nv
        # the observer's stages (the last: the filtered inertial term M qdd)
        self._stages = np.zeros((config.observer_order, nv))
        self._qd_prev = np.zeros(nv)
        self._force_prev = np.zeros(nv)  # c - tau_p (- tau, unfiltered torques) at the previous sample
        self._tau_prev = np.zeros(nv)  # the commanded torques at the previous sample (filtered path)
        self._bias = np.zeros(nv)
        self._x = np.zeros(nv)
        self._mdq = np.zeros(nv)
        self._jacp = np.zeros((2, 3, nv))
        self._jacr = np.zeros((2, 3, nv))
        self._qd = np.zeros(nv)
        self._dq = np.zeros(nv)
        self._started = False
        self._static = np.zeros(nv)
        # views of the private MjData's arrays (fixed buffers), taken once
        self._qpos, self._qvel, self._qfrc_passive = self.d.qpos, self.d.qvel, self.d.qfrc_passive
        self._xaxis = self.d.xaxis
        self._foot_point = [self.d.geom_xpos[g] for g in self.foot_geom]
        self._foot_jnt = np.array(self.foot_jnt, dtype=np.int64)
        self._tau_stages = np.zeros((config.observer_order, nv))  # H[tau]
        self._held = np.zeros(nv)
        self.force_held_n = np.zeros((2, 3))  # the held-foot form's force (world) [N]
        self.load_held_n = np.zeros(2)  # its vertical component [N]
        # the legs' joint stops: hinges with a range among the leg's DOFs (measured or passive)
        nm, nx = self.meas_dof.size // 2, self.pas_dof.size // 2
        meas, pas = self.meas_dof, self.pas_dof
        leg_dofs = [set(meas[nm * i : nm * (i + 1)]) | set(pas[nx * i : nx * (i + 1)]) for i in (0, 1)]
        lim = [
            (leg, int(m.jnt_qposadr[j]), float(m.jnt_range[j, 0]), float(m.jnt_range[j, 1]))
            for j in range(m.njnt)
            if m.jnt_limited[j] and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
            for leg in (0, 1)
            if int(m.jnt_dofadr[j]) in leg_dofs[leg]
        ]
        margin = float(config.stop_margin_rad)
        self._lim_leg = np.array([x[0] for x in lim], dtype=np.int64)
        self._lim_qadr = np.array([x[1] for x in lim], dtype=np.int64)
        self._lim_lo = np.array([x[2] + margin for x in lim])
        self._lim_hi = np.array([x[3] - margin for x in lim])
        self.at_stop = np.zeros(2, dtype=np.bool_)  # a joint of the leg at (within the margin of) its stop
        # per measured row (the fit's rows): its joint's qpos address and range less the margin
        dof_jnt = {int(m.jnt_dofadr[j]): j for j in range(m.njnt)}
        rows = [dof_jnt[int(k)] for k in meas]
        self._row_qadr = np.array([int(m.jnt_qposadr[j]) for j in rows], dtype=np.int64)
        self._row_lo = np.array([m.jnt_range[j, 0] + margin if m.jnt_limited[j] else -np.inf for j in rows])
        self._row_hi = np.array([m.jnt_range[j, 1] - margin if m.jnt_limited[j] else np.inf for j in rows])
        self.load_free_n = np.zeros(2)  # F_z of the fit without the rows of joints at their stops [N]
        self.force_n = np.zeros((2, 3))  # foot force estimate (world) [N]
        self.load_n = np.zeros(2)  # its vertical component [N]

    def update(
        self,
        q_joints_rad: FloatArray,
        qd_joints_rad_s: FloatArray,
        quat_wxyz: FloatArray,
        v_pelvis_world_m_s: FloatArray,
        omega_pelvis_rad_s: FloatArray,
        joint_torques_nm: FloatArray,
    ) -> NDArray[np.bool_]:
        """Advance one tick with the sample ``k+1``; returns the contact flags (left, right).

        Args:
            q_joints_rad: (28,) joint positions after the free joint (the chain's solution).
            qd_joints_rad_s: (26,) joint velocities.
            quat_wxyz: Estimated pelvis orientation.
            v_pelvis_world_m_s: Estimated pelvis origin velocity, world frame [m/s].
            omega_pelvis_rad_s: Pelvis angular velocity, pelvis frame (gyro) [rad/s].
            joint_torques_nm: (nu,) actuator torques commanded for the step that starts at this
                sample [N m] (joint side); used at the next tick.
        """
        m, d = self.m, self.d
        qd = self._qd
        qd[0:3] = v_pelvis_world_m_s
        qd[3:6] = omega_pelvis_rad_s
        qd[6:] = qd_joints_rad_s
        if self._started:
            # i_k = M_k (qd_k+1 - qd_k) / dt, the stages on i_k (- tau_k); d still holding sample k
            np.subtract(qd, self._qd_prev, out=self._dq)
            mujoco.mj_mulM(m, d, self._mdq, self._dq)
            _stage_input(self._mdq, 1.0 / self.dt_s, self._tau_prev, self._x)
            _stages_step(self._stages, self._x, self.alpha)
            _stages_step(self._tau_stages, self._tau_prev, self.alpha)
            self._static[:] = self._force_prev
            # the held-foot form: r_n + (H[tau] - tau), i.e. s - tau at once and H[i]
            np.subtract(self._tau_stages[-1], self._tau_prev, out=self._held)
            self._held += self._stages[-1]
        qpos = self._qpos
        qpos[3:7] = quat_wxyz
        qpos[7:] = q_joints_rad
        self._qvel[:] = qd
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_crb(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_passive(m, d)
        mujoco.mj_rne(m, d, 0, self._bias)
        _split_forces(
            self._bias, self._qfrc_passive, np.asarray(joint_torques_nm, dtype=float), self.act_dof,
            self.gear, self.ctrl_lo, self.ctrl_hi, self._force_prev, self._tau_prev,
        )  # fmt: skip
        self._qd_prev[:] = qd
        if not self._started:
            self._started = True
            return self.contact
        # tau_ext ~ s + r_n; project out the loops' forces: f_m = r_m + (dx/dq_m)^T r_x
        for leg in range(2):
            mujoco.mj_jac(m, d, self._jacp[leg], self._jacr[leg], self._foot_point[leg], self.foot_body[leg])
        op, jl_m = self.chain.loop_operator()
        _legs_at_stop(qpos, self._lim_qadr, self._lim_lo, self._lim_hi, self._lim_leg, self.at_stop)
        path = self.cfg.observer_torque_path
        fast = self._held if path == "direct" else self._stages[-1]
        _foot_loads(
            self._static, fast, op, jl_m, self.meas_dof, self.pas_dof, self._jacp, self._jacr,
            self._xaxis, self._foot_jnt, self.force_n, self.load_n,
        )  # fmt: skip
        _stop_free_loads(
            self._static, fast, op, jl_m, self.meas_dof, self.pas_dof, self._jacp, self._jacr,
            self._xaxis, self._foot_jnt, qpos, self._row_qadr, self._row_lo, self._row_hi, self.load_n,
            self.load_free_n,
        )  # fmt: skip
        if path == "by_contact":
            _foot_loads(
                self._static, self._held, op, jl_m, self.meas_dof, self.pas_dof, self._jacp, self._jacr,
                self._xaxis, self._foot_jnt, self.force_held_n, self.load_held_n,
            )  # fmt: skip
        else:
            self.force_held_n[:] = self.force_n
            self.load_held_n[:] = self.load_n
        _state_machine(
            self.load_n, self.load_held_n, self.contact, self._t_state, self._t_low, self.dt_s,
            self.cfg.min_air_s, self.cfg.force_liftoff_debounce_s, self.force_on, self.force_off,
            self.force_stop, self.at_stop, self.load_free_n,
        )  # fmt: skip
        return self.contact


# the compiled steps under public names, for the estimator's fused tick (hlip.sim.estimators.cassie_fused),
# which calls them from its own compiled code in the order of MomentumContactDetector.update
stages_step = _stages_step
split_forces = _split_forces
stage_input = _stage_input
foot_loads = _foot_loads
legs_at_stop = _legs_at_stop
state_machine = _state_machine
contact_confidence = _contact_confidence
stop_free_loads = _stop_free_loads
