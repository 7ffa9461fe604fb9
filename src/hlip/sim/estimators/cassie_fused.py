"""The estimator's tick as one compiled call: sensors -> closed chain -> momentum contact -> InEKF.

:class:`~hlip.sim.estimators.cassie_inekf.CassieEstimator` runs its stages as Python methods
(``tick_staged``: :class:`~hlip.robots.cassie.sensors.CassieSensors`,
:class:`~hlip.robots.cassie.closed_chain.ClosedChainSolver`,
:class:`~hlip.robots.cassie.contact_momentum.MomentumContactDetector`,
:class:`~hlip.sim.estimators.inekf.InEKF`): about thirty compiled-kernel dispatches, fourteen MuJoCo
calls through the bindings and some forty small numpy operations a tick, whose per-call overhead
was most of the estimator's cost. :class:`FusedTick` does the same tick in one compiled call
(:func:`_tick`), on the same objects' arrays (their state advances exactly as theirs would), with
MuJoCo's C functions called from compiled code (:mod:`hlip.numba_ccall`, addresses and argument
tables from :mod:`hlip.robots.mujoco_native`) and no
allocation outside the compiled kernels. It calls the stages' own kernels (``_encoders``,
``chain_terms``, ``compliant_loops``, ``newton_step`` (as ``newton_step_into``), the observer's
``_stages_step`` ...
``_state_machine``, ``foot_covariances``, the InEKF's ``update`` and ``propagate``); the glue
between them is a line-for-line transcription of the stages' Python methods, with the same
floating-point operations in the same order: tests/test_estimator_fused.py runs both on the same
simulation and asserts identical outputs, tick by tick (bit for bit).

A contact switch (touchdown or lift-off: the filter augments or drops a foot, a few per second)
returns to Python: the filter's own ``InEKF.update`` does the switch, then :func:`_tail` finishes
the tick (propagation, observation). The gyro/accelerometer noise is drawn in blocks of
:data:`NOISE_BLOCK` samples from the sensors' generator (the same stream: numpy's generator fills a
block in order). Only the momentum detector is fused (``contact.method = "momentum"``, the default);
with the spring detector the estimator ticks stage by stage.
"""

from __future__ import annotations

from typing import Any, Protocol

import mujoco
import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.numba_ccall import call_p2, call_p2ip, call_p4, call_p5i
from hlip.robots import mujoco_native as mjn
from hlip.robots.cassie import chain_kernels as ck
from hlip.robots.cassie.closed_chain import ClosedChainSolver
from hlip.robots.cassie.contact_momentum import MomentumContactDetector
from hlip.robots.cassie.contact_momentum import contact_confidence as _contact_confidence
from hlip.robots.cassie.contact_momentum import foot_loads as _foot_loads
from hlip.robots.cassie.contact_momentum import legs_at_stop as _legs_at_stop
from hlip.robots.cassie.contact_momentum import split_forces as _split_forces
from hlip.robots.cassie.contact_momentum import stage_input as _stage_input
from hlip.robots.cassie.contact_momentum import stages_step as _stages_step
from hlip.robots.cassie.contact_momentum import state_machine as _state_machine
from hlip.robots.cassie.contact_momentum import stop_free_loads as _stop_free_loads
from hlip.robots.cassie.sensors import CassieSensors
from hlip.robots.cassie.sensors import read_encoders as _encoders
from hlip.robots.mujoco_native import arg_table
from hlip.robots.mujoco_native import view_b1 as _b1
from hlip.robots.mujoco_native import view_b2 as _b2
from hlip.robots.mujoco_native import view_f1 as _f1
from hlip.robots.mujoco_native import view_f2 as _f2
from hlip.robots.mujoco_native import view_f3 as _f3
from hlip.robots.mujoco_native import view_i1 as _i1
from hlip.robots.observation import Observation
from hlip.sim.estimators import inekf_kernels as kern
from hlip.sim.estimators.inekf import InEKF

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = ["NOISE_BLOCK", "FusedTick", "Stages", "cached_on_disk", "pelvis_velocity"]

FloatArray = NDArray[np.float64]
_new = object.__new__  # (the observation built without its dataclass __init__, see FusedTick.tick)
NOISE_BLOCK = 256  # sensor noise samples drawn at once
_KIN, _COMPOS, _CRB, _COMVEL, _PASSIVE, _RNE, _MULM, _JAC, _MAT2QUAT = range(len(mjn.FUNCTIONS))
_N_OUT = 28 + 26 + 4 + 3 + 3  # the observation: q, qd, quat, omega, v
# int state: sensors started, chain operator kept, observer started, chain iterations
_S_SENSORS, _S_HAVE_OP, _S_OBSERVER, _S_ITER = range(4)
# ContactConfig.observer_torque_path as the kernel's int argument
PATH_DIRECT, PATH_FILTERED, PATH_BY_CONTACT = 0, 1, 2
_PATH_CODE = {"direct": PATH_DIRECT, "filtered": PATH_FILTERED, "by_contact": PATH_BY_CONTACT}


class Stages(Protocol):
    """What :class:`FusedTick` reads of its estimator (a
    :class:`~hlip.sim.estimators.cassie_inekf.CassieEstimator`; not imported here, which imports
    this module)."""

    sensors: CassieSensors
    chain: ClosedChainSolver
    contact: Any
    filter: InEKF
    dt_s: float
    r_imu: FloatArray
    _quat: FloatArray
    _v_pelvis: FloatArray
    _cov: FloatArray


@njit(cache=True)
def pelvis_velocity(
    R: FloatArray, v_imu: FloatArray, w: FloatArray, r_imu: FloatArray, out: FloatArray
) -> None:
    """``out = v_imu - R (w x r_imu)``: the pelvis origin's velocity from the IMU site's [m/s]."""
    c0 = w[1] * r_imu[2] - w[2] * r_imu[1]
    c1 = w[2] * r_imu[0] - w[0] * r_imu[2]
    c2 = w[0] * r_imu[1] - w[1] * r_imu[0]
    for i in range(3):
        out[i] = v_imu[i] - (R[i, 0] * c0 + R[i, 1] * c1 + R[i, 2] * c2)


@njit(cache=True)
def _tail(
    fns: NDArray[np.int64], R: FloatArray, v: FloatArray, p: FloatArray, d: FloatArray,
    active: NDArray[np.bool_], P: FloatArray, gyro: FloatArray, accel: FloatArray, dt: float,
    g: FloatArray, sg2: float, sa2: float, sd2: float, r_imu: FloatArray, q_joints: FloatArray,
    qd_joints: FloatArray, out: FloatArray, w_ekf: FloatArray,
) -> None:  # fmt: skip
    """The filter's propagation (``InEKF.propagate``, allocation-free: ``propagate_ws``) and the observation
    (``CassieEstimator.observation``) into ``out``: q (28), qd (26), quat (4), omega (3), v (3)."""
    kern.propagate_ws(R, v, p, d, active, P, gyro, accel, dt, g, sg2, sa2, sd2, w_ekf)
    nq, nv = q_joints.shape[0], qd_joints.shape[0]
    out[:nq] = q_joints
    out[nq : nq + nv] = qd_joints
    o = nq + nv
    call_p2(fns[_MAT2QUAT], out[o : o + 4].ctypes.data, R.ctypes.data)
    out[o + 4 : o + 7] = gyro
    pelvis_velocity(R, v, out[o + 4 : o + 7], r_imu, out[o + 7 : o + 10])


@njit(cache=True)
def _tick(
    fns: NDArray[np.int64], state: NDArray[np.int64], fstate: FloatArray, tau_in: FloatArray,
    # sensors (CassieSensors.read)
    sd: FloatArray, s_adr: NDArray[np.int64], s_gear: FloatArray, s_std: FloatArray, s_step: FloatArray,
    f_adr: NDArray[np.int64], f_std: FloatArray, f_step: FloatArray, noise: FloatArray, row: int,
    noisy: bool, s_x: FloatArray, s_xd: FloatArray, alpha: FloatArray, beta: FloatArray, dt: float,
    imu_adr: NDArray[np.int64], gyro_std: float, accel_std: float, q_meas: FloatArray,
    qd_meas: FloatArray, foot_out: FloatArray, quat: FloatArray, gyro: FloatArray, accel: FloatArray,
    mag: FloatArray,
    # closed chain (ClosedChainSolver.solve)
    cm: int, cd: int, c_qpos: FloatArray, c_xpos: FloatArray, c_xmat: FloatArray, c_xanchor: FloatArray,
    c_xaxis: FloatArray, c_site_xpos: FloatArray, meas_qadr: NDArray[np.int64], pt_body: NDArray[np.int64],
    pt_local: FloatArray, col_kind: NDArray[np.int64], col_jnt: NDArray[np.int64],
    col_body: NDArray[np.int64], col_axis: NDArray[np.int64], anc: NDArray[np.bool_], n_loop: int,
    pts: FloatArray, jac: FloatArray, res: FloatArray, jl: FloatArray, compliant: bool,
    ach_loop: NDArray[np.int64], ach_ball: NDArray[np.int64], heel_x: NDArray[np.int64],
    heel_qadr: NDArray[np.int64], heel_k: FloatArray, heel_ref: FloatArray, ach_weight: FloatArray,
    ach_stiffness: float, ach_solimp: FloatArray, stretch: FloatArray, tol: float, max_it: int,
    x_qadr: NDArray[np.int64], x_ball: NDArray[np.bool_], n_x: int, damping: float, op: FloatArray,
    w_a: FloatArray, w_y: FloatArray, w_jm: FloatArray, w_dxdm: FloatArray, foot_pts: NDArray[np.int64],
    n_leg: int, qd_x: FloatArray, foot_jac: FloatArray, heel_jac: FloatArray, q_joints: FloatArray,
    dv: FloatArray, meas_dof: NDArray[np.int64], pas_dof: NDArray[np.int64], qd_joints: FloatArray,
    foot_in_pelvis: FloatArray, imu_site: int, heel_spring: FloatArray,
    # momentum contact detector (CassieEstimator.detect, MomentumContactDetector.update)
    km: int, kd: int, k_qpos: FloatArray, k_qvel: FloatArray, k_passive: FloatArray, k_xaxis: FloatArray,
    k_geom_xpos: FloatArray, foot_geom: NDArray[np.int64], foot_body: NDArray[np.int64], k_quat: FloatArray,
    k_vpel: FloatArray, k_qd: FloatArray, qd_prev: FloatArray, dq: FloatArray, mdq: FloatArray,
    tau_prev: FloatArray, k_x: FloatArray, stages: FloatArray, k_alpha: float, inv_dt: float,
    static: FloatArray, force_prev: FloatArray, bias: FloatArray, act_dof: NDArray[np.int64],
    gear: FloatArray, lo: FloatArray, hi: FloatArray, path: int, jacp: FloatArray,
    jacr: FloatArray, foot_jnt: NDArray[np.int64], force: FloatArray, load: FloatArray,
    contact: NDArray[np.bool_], t_state: FloatArray, t_low: FloatArray, min_air: float, debounce: float,
    force_on: float, force_off: float,
    # filter (InEKF.update without a switch, foot covariances) and the tail
    cov: FloatArray, var: FloatArray, R: FloatArray, v: FloatArray, p: FloatArray, d: FloatArray,
    active: NDArray[np.bool_], P: FloatArray, mask: NDArray[np.bool_], k2: float, g: FloatArray,
    sg2: float, sa2: float, sd2: float, r_imu: FloatArray, out: FloatArray, w_ekf: FloatArray,
    # the detector's torque forms and joint stops (appended: the table's earlier slots keep their places)
    tau_stages: FloatArray, held: FloatArray, force_held: FloatArray, load_held: FloatArray,
    lim_qadr: NDArray[np.int64], lim_lo: FloatArray, lim_hi: FloatArray, lim_leg: NDArray[np.int64],
    at_stop: NDArray[np.bool_], force_stop: float,
    # the filter's trust in a contact from its load (appended)
    force_conf: float, conf_noise: float,
    # the fit without the rows of joints at their stops (appended; lstsq on the rows left)
    row_qadr: NDArray[np.int64], row_lo: FloatArray, row_hi: FloatArray, load_free: FloatArray,
) -> int:  # fmt: skip
    """One estimator tick (the module docstring). Returns 0 when done (``out`` holds the
    observation), 1 at a contact switch (the caller runs ``InEKF.update``, then :func:`_tail`)."""
    # ---- sensors: encoders, velocity filter, IMU (CassieSensors.read)
    w = noise[row]
    _encoders(
        sd, s_adr, s_gear, s_std, s_step, f_adr, f_std, f_step, w, noisy, state[_S_SENSORS] != 0,
        s_x, s_xd, alpha, beta, dt, q_meas, qd_meas, foot_out,
    )  # fmt: skip
    state[_S_SENSORS] = 1
    nw = w.shape[0]
    ia, ig, ic, im = imu_adr[0], imu_adr[1], imu_adr[2], imu_adr[3]
    for i in range(3):
        gyro[i] = sd[ig + i] + gyro_std * w[nw - 6 + i]
        accel[i] = sd[ic + i] + accel_std * w[nw - 3 + i]
    qn = np.sqrt(np.dot(sd[ia : ia + 4], sd[ia : ia + 4]))
    for i in range(4):
        quat[i] = sd[ia + i] / qn
    for i in range(3):
        mag[i] = sd[im + i]
    # ---- closed chain (ClosedChainSolver.solve / _terms): the predictor, the new measured joints
    # (``w_y``, which dls_operator_into no longer uses, holds the Newton steps: newton_step_into)
    if state[_S_HAVE_OP] != 0:
        ck.predict_residual(res, jl, n_x, q_meas, c_qpos, meas_qadr)
        ck.newton_step_into(op, res, c_qpos, x_qadr, x_ball, w_y)
    for i in range(meas_qadr.shape[0]):
        c_qpos[meas_qadr[i]] = q_meas[i]
    it = 0
    call_p2(fns[_KIN], cm, cd)
    worst = ck.chain_terms(
        c_xpos, c_xmat, c_xanchor, c_xaxis, pt_body, pt_local, col_kind, col_jnt, col_body, col_axis, anc,
        n_loop, pts, jac, res, jl,
    )  # fmt: skip
    if compliant:
        worst = ck.compliant_loops(
            pts, c_xanchor, c_qpos, ach_loop, ach_ball, heel_x, heel_qadr, heel_k, heel_ref, ach_weight,
            ach_stiffness, ach_solimp, res, jl, stretch,
        )  # fmt: skip
    while worst > tol and it < max_it:
        if state[_S_HAVE_OP] == 0 or it >= 2:  # chord steps with the last operator, fresh if slow
            ck.dls_operator_into(jl, n_x, damping, w_a, w_y, op)
            state[_S_HAVE_OP] = 1
        ck.newton_step_into(op, res, c_qpos, x_qadr, x_ball, w_y)
        call_p2(fns[_KIN], cm, cd)
        worst = ck.chain_terms(
            c_xpos, c_xmat, c_xanchor, c_xaxis, pt_body, pt_local, col_kind, col_jnt, col_body, col_axis,
            anc, n_loop, pts, jac, res, jl,
        )  # fmt: skip
        if compliant:
            worst = ck.compliant_loops(
                pts, c_xanchor, c_qpos, ach_loop, ach_ball, heel_x, heel_qadr, heel_k, heel_ref,
                ach_weight, ach_stiffness, ach_solimp, res, jl, stretch,
            )  # fmt: skip
        it += 1
    ck.dls_operator_into(jl, n_x, damping, w_a, w_y, op)
    ck.chain_outputs_into(
        op, jl, jac, n_x, qd_meas, foot_pts, n_leg, heel_x, qd_x, foot_jac, heel_jac, w_jm, w_dxdm
    )
    q_joints[:] = c_qpos[7:]
    for i in range(meas_dof.shape[0]):
        dv[meas_dof[i]] = qd_meas[i]
    for i in range(pas_dof.shape[0]):
        dv[pas_dof[i]] = qd_x[i]
    qd_joints[:] = dv[6:]
    dv[:] = 0.0
    for leg in range(foot_pts.shape[0]):
        for r in range(3):
            foot_in_pelvis[leg, r] = pts[foot_pts[leg], r] - c_site_xpos[imu_site, r]
    for leg in range(heel_qadr.shape[0]):
        heel_spring[leg] = c_qpos[heel_qadr[leg]]
    fstate[0] = worst
    state[_S_ITER] = it
    # ---- contact: the momentum observer at the filter's previous estimate (CassieEstimator.detect)
    call_p2(fns[_MAT2QUAT], k_quat.ctypes.data, R.ctypes.data)
    pelvis_velocity(R, v, gyro, r_imu, k_vpel)
    k_qd[0:3] = k_vpel
    k_qd[3:6] = gyro
    k_qd[6:] = qd_joints
    started = state[_S_OBSERVER] != 0
    if started:
        for i in range(k_qd.shape[0]):
            dq[i] = k_qd[i] - qd_prev[i]
        call_p4(fns[_MULM], km, kd, mdq.ctypes.data, dq.ctypes.data)
        _stage_input(mdq, inv_dt, tau_prev, k_x)
        _stages_step(stages, k_x, k_alpha)
        _stages_step(tau_stages, tau_prev, k_alpha)
        static[:] = force_prev
        last = stages.shape[0] - 1
        for i in range(held.shape[0]):  # the held-foot form: r_n + (H[tau] - tau)
            held[i] = tau_stages[last, i] - tau_prev[i]
            held[i] += stages[last, i]
    k_qpos[3:7] = k_quat
    k_qpos[7:] = q_joints
    k_qvel[:] = k_qd
    call_p2(fns[_KIN], km, kd)
    call_p2(fns[_COMPOS], km, kd)
    call_p2(fns[_CRB], km, kd)
    call_p2(fns[_COMVEL], km, kd)
    call_p2(fns[_PASSIVE], km, kd)
    call_p2ip(fns[_RNE], km, kd, 0, bias.ctypes.data)
    _split_forces(bias, k_passive, tau_in, act_dof, gear, lo, hi, force_prev, tau_prev)
    qd_prev[:] = k_qd
    if started:
        for leg in range(2):
            call_p5i(
                fns[_JAC], km, kd, jacp[leg].ctypes.data, jacr[leg].ctypes.data,
                k_geom_xpos[foot_geom[leg]].ctypes.data, foot_body[leg],
            )  # fmt: skip
        _legs_at_stop(k_qpos, lim_qadr, lim_lo, lim_hi, lim_leg, at_stop)
        fast = held if path == PATH_DIRECT else stages[stages.shape[0] - 1]
        _foot_loads(
            static, fast, op, jl[:, n_x:], meas_dof, pas_dof, jacp, jacr, k_xaxis, foot_jnt, force, load,
        )  # fmt: skip
        _stop_free_loads(
            static, fast, op, jl[:, n_x:], meas_dof, pas_dof, jacp, jacr, k_xaxis, foot_jnt, k_qpos,
            row_qadr, row_lo, row_hi, load, load_free,
        )  # fmt: skip
        if path == PATH_BY_CONTACT:
            _foot_loads(
                static, held, op, jl[:, n_x:], meas_dof, pas_dof, jacp, jacr, k_xaxis, foot_jnt,
                force_held, load_held,
            )  # fmt: skip
        else:
            force_held[:] = force
            load_held[:] = load
        _state_machine(
            load, load_held, contact, t_state, t_low, dt, min_air, debounce, force_on, force_off,
            force_stop, at_stop, load_free,
        )  # fmt: skip
    state[_S_OBSERVER] = 1
    # ---- filter: foot covariances, contact update (InEKF.update when no foot switches)
    ck.foot_covariances(foot_jac, var, cov)
    _contact_confidence(cov, load, load_held, at_stop, force_off, force_conf, conf_noise)
    for j in range(contact.shape[0]):
        if contact[j] != active[j]:
            return 1
    rows = False
    for j in range(contact.shape[0]):
        mask[j] = contact[j]
        rows = rows or contact[j]
    if rows:
        kern.update_ws(R, v, p, d, active, P, mask, foot_in_pelvis, cov, k2, w_ekf)
    _tail(
        fns, R, v, p, d, active, P, gyro, accel, dt, g, sg2, sa2, sd2, r_imu, q_joints, qd_joints, out,
        w_ekf,
    )  # fmt: skip
    return 0


# ---- the arguments as one table: an array is (address, shape) in four int64 slots of ``T``, an
# int or bool scalar the first slot, a float scalar ``S[i]``; ``_TICK_KINDS`` / ``_TAIL_KINDS`` are the
# argument kinds ``_run`` / ``_run_tail`` were written for (checked by :func:`_table`).
_TICK_TEXT = (
    "i1 i1 f1 f1 f1 i1 f1 f1 f1 i1 f1 f1 f2 i b f1 f1 f1 f1 f i1 f f f1 f1 f1 f1 f1 f1 f1 i i f1 "
    "f2 f2 f2 f2 f2 i1 i1 f2 i1 i1 i1 i1 b2 i f2 f3 f1 f2 b i1 i1 i1 i1 f1 f1 f1 f f1 f1 f i i1 "
    "b1 i f f2 f2 f1 f2 f2 i1 i f1 f3 f2 f1 f1 i1 i1 f1 f2 i f1 i i f1 f1 f1 f2 f2 i1 i1 f1 f1 f1 "
    "f1 f1 f1 f1 f1 f2 f f f1 f1 f1 i1 f1 f1 f1 i f3 f3 i1 f2 f1 b1 f1 f1 f f f f f3 f1 f2 f1 f1 "
    "f2 b1 f2 b1 f f1 f f f f1 f1 f1 f2 f1 f2 f1 i1 f1 f1 i1 b1 f f f i1 f1 f1 f1"
)
_TAIL_TEXT = "i1 f2 f1 f1 f2 b1 f2 f1 f1 f f1 f f f f1 f1 f1 f1 f1"
_TICK_KINDS, _TAIL_KINDS = _TICK_TEXT.split(), _TAIL_TEXT.split()


@njit(cache=True)
def _run(T: NDArray[np.int64], S: FloatArray) -> int:
    """:func:`_tick` on the arguments that ``T`` and ``S`` describe (one dispatch of two arrays)."""
    return _tick(
        _i1(T, 0), _i1(T, 1), _f1(T, 2), _f1(T, 3), _f1(T, 4), _i1(T, 5), _f1(T, 6), _f1(T, 7), _f1(T, 8),
        _i1(T, 9), _f1(T, 10), _f1(T, 11), _f2(T, 12), T[52], T[56] != 0, _f1(T, 15), _f1(T, 16),
        _f1(T, 17), _f1(T, 18), S[19], _i1(T, 20), S[21], S[22], _f1(T, 23), _f1(T, 24), _f1(T, 25),
        _f1(T, 26), _f1(T, 27), _f1(T, 28), _f1(T, 29), T[120], T[124], _f1(T, 32), _f2(T, 33), _f2(T, 34),
        _f2(T, 35), _f2(T, 36), _f2(T, 37), _i1(T, 38), _i1(T, 39), _f2(T, 40), _i1(T, 41), _i1(T, 42),
        _i1(T, 43), _i1(T, 44), _b2(T, 45), T[184], _f2(T, 47), _f3(T, 48), _f1(T, 49), _f2(T, 50),
        T[204] != 0, _i1(T, 52), _i1(T, 53), _i1(T, 54), _i1(T, 55), _f1(T, 56), _f1(T, 57), _f1(T, 58),
        S[59], _f1(T, 60), _f1(T, 61), S[62], T[252], _i1(T, 64), _b1(T, 65), T[264], S[67], _f2(T, 68),
        _f2(T, 69), _f1(T, 70), _f2(T, 71), _f2(T, 72), _i1(T, 73), T[296], _f1(T, 75), _f3(T, 76),
        _f2(T, 77), _f1(T, 78), _f1(T, 79), _i1(T, 80), _i1(T, 81), _f1(T, 82), _f2(T, 83), T[336],
        _f1(T, 85), T[344], T[348], _f1(T, 88), _f1(T, 89), _f1(T, 90), _f2(T, 91), _f2(T, 92), _i1(T, 93),
        _i1(T, 94), _f1(T, 95), _f1(T, 96), _f1(T, 97), _f1(T, 98), _f1(T, 99), _f1(T, 100), _f1(T, 101),
        _f1(T, 102), _f2(T, 103), S[104], S[105], _f1(T, 106), _f1(T, 107), _f1(T, 108), _i1(T, 109),
        _f1(T, 110), _f1(T, 111), _f1(T, 112), T[452], _f3(T, 114), _f3(T, 115), _i1(T, 116),
        _f2(T, 117), _f1(T, 118), _b1(T, 119), _f1(T, 120), _f1(T, 121), S[122], S[123], S[124], S[125],
        _f3(T, 126), _f1(T, 127), _f2(T, 128), _f1(T, 129), _f1(T, 130), _f2(T, 131), _b1(T, 132),
        _f2(T, 133), _b1(T, 134), S[135], _f1(T, 136), S[137], S[138], S[139], _f1(T, 140), _f1(T, 141),
        _f1(T, 142), _f2(T, 143), _f1(T, 144), _f2(T, 145), _f1(T, 146), _i1(T, 147), _f1(T, 148),
        _f1(T, 149), _i1(T, 150), _b1(T, 151), S[152], S[153], S[154],
        _i1(T, 155), _f1(T, 156), _f1(T, 157), _f1(T, 158),
    )  # fmt: skip


@njit(cache=True)
def _run_tail(T: NDArray[np.int64], S: FloatArray) -> None:
    """:func:`_tail` on the arguments that ``T`` and ``S`` describe."""
    _tail(
        _i1(T, 0), _f2(T, 1), _f1(T, 2), _f1(T, 3), _f2(T, 4), _b1(T, 5), _f2(T, 6), _f1(T, 7), _f1(T, 8),
        S[9], _f1(T, 10), S[11], S[12], S[13], _f1(T, 14), _f1(T, 15), _f1(T, 16), _f1(T, 17), _f1(T, 18),
    )  # fmt: skip


class FusedTick:
    """The fused tick of one :class:`~hlip.sim.estimators.cassie_inekf.CassieEstimator` (momentum
    detector), made after the estimator's construction (its first sensor read and chain solve);
    from then on call :meth:`tick` instead of the estimator's stages.

    The kernel's ~140 arguments are described once in an address table (:func:`_table`), so a tick
    is one dispatch of two arrays instead of ~140 argument conversions (about 20 us).

    Args:
        est: The estimator whose stages' arrays the tick advances.
        data: The simulation's data whose ``sensordata`` the ticks read.
    """

    def __init__(self, est: Stages, data: mujoco.MjData) -> None:
        s, c, k, f = est.sensors, est.chain, est.contact, est.filter
        if not isinstance(k, MomentumContactDetector):
            raise TypeError("the fused tick needs the momentum contact detector")
        self.est = est
        self._rng = s.rng if s.noisy else None
        n_noise = s._n_noise
        self._noise = np.zeros((NOISE_BLOCK if s.noisy else 1, n_noise))
        self._row = self._noise.shape[0] if s.noisy else 0  # the next row; a block is drawn when used up
        self._n_rows = self._noise.shape[0]
        self._contact = k.contact  # the detector's flags (updated in place, never replaced)
        self._tau = np.zeros(k.gear.shape[0])
        self._state = np.array([1 if s._started else 0, 1 if c._have_op else 0, 1 if k._started else 0, 0])
        self._fstate = np.zeros(1)
        self._mask = np.zeros(2, dtype=bool)
        self._out = np.zeros(_N_OUT)
        self._w_ekf = np.zeros(kern.workspace_size(f.P.shape[0], f.d.shape[0]))
        fns = mjn.function_table()
        fr, sol, cd, kd, cfg = s.frame, c.sol, c.d, k.d, f.cfg
        imu = s.imu_adr
        imu_adr = np.array([imu["quat"], imu["gyro"], imu["accel"], imu["mag"]], dtype=np.int64)
        n_m = c._jl.shape[1] - c.n_x
        dt = est.dt_s
        self._head: tuple[Any, ...] = (fns, self._state, self._fstate, self._tau)
        self._sensors: tuple[Any, ...] = (
            s.adr, s.gear, s.std, s.step, s.foot_adr, s.foot_std, s.foot_step, self._noise,
        )  # fmt: skip
        self._rest: tuple[Any, ...] = (
            s.noisy, s._x, s._xd, s.alpha, s.beta, s.dt_s, imu_adr, s.imu_std["gyro"], s.imu_std["accel"],
            fr.q_measured_rad, fr.qd_measured_rad_s, fr.foot_output_rad, fr.quat_wxyz, fr.gyro_rad_s,
            fr.accel_m_s2, fr.magnetometer,
            # closed chain
            c.m._address, cd._address, cd.qpos, cd.xpos, cd.xmat, cd.xanchor, cd.xaxis, cd.site_xpos,
            np.ascontiguousarray(c.meas_qadr, dtype=np.int64), c.pt_body, c.pt_local, c.col_kind, c.col_jnt,
            c.col_body, c.col_axis, c.anc, c.n_loop, c._pts, c._jac, c._res, c._jl, c.compliant, c.ach_loop,
            c.ach_ball, c.heel_x.astype(np.int64), c.heel_qadr.astype(np.int64), c.ach_heel_k,
            c.ach_heel_ref, c.ach_weight, float(c.ach_stiffness), c.ach_solimp, c._stretch, c.tol_m,
            c.max_iterations, c.x_qadr, c.x_ball, c.n_x, c.damping, c._op, np.zeros((c.n_x, c.n_x)),
            np.zeros(c.n_x), np.zeros((c._jl.shape[0], n_m)), np.zeros((c.n_x, n_m)), c.foot_pts,
            sol.foot_jac_measured.shape[2], c._qd_x, sol.foot_jac_measured, sol.heel_jac_measured,
            sol.q_joints_rad, c._dv, np.ascontiguousarray(c.meas_dof, dtype=np.int64),
            np.ascontiguousarray(c.pas_dof, dtype=np.int64), sol.qd_joints_rad_s, sol.foot_in_pelvis_m,
            int(c.imu_site), sol.heel_spring_rad,
            # momentum detector
            k.m._address, kd._address, kd.qpos, kd.qvel, kd.qfrc_passive, kd.xaxis, kd.geom_xpos,
            np.array(k.foot_geom, dtype=np.int64), np.array(k.foot_body, dtype=np.int64), est._quat,
            est._v_pelvis, k._qd, k._qd_prev, k._dq, k._mdq, k._tau_prev, k._x, k._stages, k.alpha,
            1.0 / k.dt_s, k._static, k._force_prev, k._bias, k.act_dof, k.gear, k.ctrl_lo, k.ctrl_hi,
            _PATH_CODE[k.cfg.observer_torque_path], k._jacp, k._jacr, k._foot_jnt, k.force_n, k.load_n,
            k.contact, k._t_state, k._t_low, k.cfg.min_air_s, k.cfg.force_liftoff_debounce_s, k.force_on,
            k.force_off,
            # filter
            est._cov, s.var, f.R, f.v, f.p, f.d, f.active, f.P, self._mask, cfg.kinematics_noise_m**2,
            f.g, cfg.gyro_noise_rad_s**2 * dt, cfg.accel_noise_m_s2**2 * dt,
            cfg.contact_velocity_noise_m_s**2, est.r_imu, self._out, self._w_ekf,
            # the detector's torque forms and joint stops
            k._tau_stages, k._held, k.force_held_n, k.load_held_n, k._lim_qadr, k._lim_lo, k._lim_hi,
            k._lim_leg, k.at_stop, k.force_stop,
            # the filter's trust in a contact
            k.force_conf, float(k.cfg.confidence_noise_m),
            # the fit without the stopped joints' rows
            k._row_qadr, k._row_lo, k._row_hi, k.load_free_n,
        )  # fmt: skip
        self._tail: tuple[Any, ...] = (
            fns, f.R, f.v, f.p, f.d, f.active, f.P, fr.gyro_rad_s, fr.accel_m_s2, dt, f.g,
            cfg.gyro_noise_rad_s**2 * dt, cfg.accel_noise_m_s2**2 * dt, cfg.contact_velocity_noise_m_s**2,
            est.r_imu, sol.q_joints_rad, sol.qd_joints_rad_s, self._out, self._w_ekf,
        )  # fmt: skip
        self._row_slot = 4 * (len(self._head) + 1 + len(self._sensors))
        self._frame, self._sol = s.frame, c.sol  # kept in place by their owners (the table's arrays)
        self.torques_nm = self._tau  # a caller may write the next tick's torques here (no copy)
        self._tail_table = arg_table(self._tail, _TAIL_KINDS)
        self._bind(data)

    def _bind(self, data: mujoco.MjData) -> None:
        """The tick's table for ``data`` (its ``sensordata`` buffer's address)."""
        self._data = data
        self._args = (*self._head, data.sensordata, *self._sensors, 0, *self._rest)
        self._tick_table = arg_table(self._args, _TICK_KINDS)

    def warm_up_tail(self) -> None:
        """Run the contact switch's kernels once (numba compiles or loads them, outside a timed
        loop; a tick compiles the other): the tail, which propagates this estimator's filter (a
        throwaway's), and ``InEKF.update``'s allocating update (on copies of the filter's state)."""
        _run_tail(*self._tail_table)
        f = self.est.filter
        both = np.ones(f.active.shape[0], dtype=bool)
        kern.update(
            f.R.copy(), f.v.copy(), f.p.copy(), f.d.copy(), both, f.P.copy(), both,
            np.ascontiguousarray(self._sol.foot_in_pelvis_m, dtype=float),
            np.ascontiguousarray(self.est._cov, dtype=float), f.cfg.kinematics_noise_m**2,
        )  # fmt: skip

    def tick(self, data: mujoco.MjData, t_s: float, joint_torques_nm: FloatArray) -> Observation:
        """One tick on ``data.sensordata`` (after ``mj_step``, time ``t_s``) with the torques
        commanded for the step just taken (joint side, actuator order) [N m; :attr:`torques_nm`
        itself is read in place]: the observation at ``t_s``, as ``CassieEstimator.tick_staged``
        gives it."""
        if data is not self._data:
            self._bind(data)
        T, S = self._tick_table
        if self._rng is not None:
            row = self._row
            if row == self._n_rows:
                self._rng.standard_normal(out=self._noise)
                row = 0
            T[self._row_slot] = row
            self._row = row + 1
        if joint_torques_nm is not self._tau:
            self._tau[:] = joint_torques_nm
        self._frame.t_s = t_s
        if _run(T, S) != 0:  # a contact switch: the filter's own update, then the tail
            est = self.est
            est.filter.update(self._contact, self._sol.foot_in_pelvis_m, est._cov)
            _run_tail(*self._tail_table)
        sol = self._sol
        sol.residual_m, sol.iterations = float(self._fstate[0]), int(self._state[_S_ITER])
        o = self._out.copy()
        # the Observation's fields without its dataclass __init__ (a frozen one sets each field by
        # object.__setattr__); the contact detector's state is the controller's touchdown estimate
        obs = _new(Observation)
        obs.__dict__.update(
            t_s=t_s, q_joints_rad=o[0:28], qd_joints_rad_s=o[28:54], quat_pelvis_wxyz=o[54:58],
            omega_pelvis_in_pelvis_rad_s=o[58:61], v_pelvis_in_world_m_s=o[61:64],
            foot_contact=self._contact.copy(),
        )  # fmt: skip
        return obs


def cached_on_disk() -> bool | None:
    """Whether numba's on-disk cache holds the fused tick's kernels for this source, numba and CPU
    (:func:`hlip.numba_cache.cached_on_disk`; False: the first tick compiles them, tens of seconds)."""
    return numba_cache.cached_on_disk((_run, _run_tail))
