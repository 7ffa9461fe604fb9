"""Closed-chain reconstruction of Cassie's passive joints from the measured ones."""

from __future__ import annotations

import mujoco
import mujoco_menagerie
import numpy as np
import pytest
from scipy.optimize import least_squares

from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.closed_chain import ClosedChainSolver
from hlip.robots.cassie.model import load_model

PASSIVE_HINGES = ("heel-spring", "foot-crank", "plantar-rod")


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return load_model()


def _passive_q_index(m: mujoco.MjModel) -> list[int]:
    return [m.jnt_qposadr[m.joint(cst.joint(s, n)).id] - 7 for s in cst.SIDES for n in PASSIVE_HINGES]


def _rod_axes(m: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """Pelvis-frame x axes of the achilles rods (the direction the loop fixes; the spin about it is
    free)."""
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    d.qpos[:7] = (0, 0, 0, 1, 0, 0, 0)
    mujoco.mj_kinematics(m, d)
    return np.array([d.xmat[m.body(cst.body(s, "achilles-rod")).id].reshape(3, 3)[:, 0] for s in cst.SIDES])


def test_jacobians_match_mj_jac(model: mujoco.MjModel) -> None:
    cc = ClosedChainSolver(model)
    rng = np.random.default_rng(0)
    q = cc.d.qpos[cc.meas_qadr] + rng.normal(0, 0.05, cc.meas_qadr.size)
    cc.solve(q, np.zeros(q.size))
    cc._terms()
    m, d = cc.m, cc.d
    mujoco.mj_comPos(m, d)
    jp = np.zeros((3, m.nv))
    cols = np.concatenate([cc.pas_dof, cc.meas_dof])
    for i, b in enumerate(cc.pt_body):
        mujoco.mj_jac(m, d, jp, None, cc._pts[i], int(b))
        assert np.allclose(cc._jac[i], jp[:, cols], atol=1e-12)


def test_reconstruction_matches_an_independent_solver(model: mujoco.MjModel) -> None:
    """At measured joints perturbed from the keyframe, the passive joints agree with a trust-region
    least-squares solve of the same residual (scipy, numerical Jacobian) to 1e-6 rad, and the loops
    close to 1e-8 m."""
    cc = ClosedChainSolver(model)
    m = cc.m
    ref = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    q0 = cc.d.qpos[cc.meas_qadr].copy()
    pidx = _passive_q_index(m)
    for _ in range(5):
        q = q0 + rng.normal(0, 0.08, q0.size)
        sol = cc.solve(q, np.zeros(q.size))
        assert sol.residual_m < 1e-8
        mujoco.mj_resetDataKeyframe(m, ref, m.key(cst.KEYFRAME_HOME).id)
        ref.qpos[:7] = (0, 0, 0, 1, 0, 0, 0)
        ref.qpos[cc.meas_qadr] = q
        base = ref.qpos.copy()

        def resid(x: np.ndarray, base: np.ndarray = base) -> np.ndarray:
            qq = base.copy()
            dv = np.zeros(m.nv)
            dv[cc.pas_dof] = x
            mujoco.mj_integratePos(m, qq, dv, 1.0)
            ref.qpos[:] = qq
            mujoco.mj_kinematics(m, ref)
            r = [
                ref.xpos[b1]
                + ref.xmat[b1].reshape(3, 3) @ a1
                - ref.xpos[b2]
                - ref.xmat[b2].reshape(3, 3) @ a2
                for b1, b2, a1, a2 in (
                    (cc.pt_body[2 * e], cc.pt_body[2 * e + 1], cc.pt_local[2 * e], cc.pt_local[2 * e + 1])
                    for e in range(cc.n_loop)
                )
            ]
            return np.concatenate(r)

        out = least_squares(resid, np.zeros(cc.pas_dof.size), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        qq = base.copy()
        dv = np.zeros(m.nv)
        dv[cc.pas_dof] = out.x
        mujoco.mj_integratePos(m, qq, dv, 1.0)
        assert np.max(np.abs(resid(out.x))) < 1e-10
        assert np.max(np.abs(sol.q_joints_rad[pidx] - qq[7:][pidx])) < 1e-6
        assert np.max(np.abs(_rod_axes(m, cc.d.qpos) - _rod_axes(m, qq))) < 1e-6


def test_reconstruction_matches_the_simulator_where_its_loops_close() -> None:
    """The simulator's loops are soft (they open by millimetres under load), so the check against
    MuJoCo uses a state where they close: the robot floating without gravity (a scene option; the
    robot model is unchanged), settled for 2 s; there the rigid reconstruction from the measured
    joints equals the simulator's passive joints to 1e-6 rad, and the velocities to 1e-4 rad/s."""
    spec = mujoco_menagerie.get(cst.MENAGERIE_NAME).spec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(cst.KEYFRAME_HOME).id)
    d.qpos[2] += 1.0  # clear of the floor
    for _ in range(4000):
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    eq_rows = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert np.max(np.abs(d.efc_pos[eq_rows])) < 1e-7  # the loops are closed in the simulator
    cc = ClosedChainSolver(m)
    sol = cc.solve(d.qpos[cc.meas_qadr], d.qvel[cc.meas_dof])
    pidx = _passive_q_index(m)
    assert np.max(np.abs(sol.q_joints_rad[pidx] - d.qpos[7:][pidx])) < 1e-6
    assert np.max(np.abs(_rod_axes(m, cc.d.qpos) - _rod_axes(m, d.qpos))) < 1e-6
    vidx = [m.jnt_dofadr[m.joint(cst.joint(s, n)).id] - 6 for s in cst.SIDES for n in PASSIVE_HINGES]
    assert np.max(np.abs(sol.qd_joints_rad_s[vidx] - d.qvel[6:][vidx])) < 1e-4


def test_compliant_loops_match_the_simulator_under_load() -> None:
    """Under load MuJoCo's soft achilles loops stretch (here 0.8 mm): the robot floating without
    gravity, tarsus torques of (-40, -15) N m held for 4 s load the heel springs. The compliant
    reconstruction (``compliant=True``: the rod stretches by the soft constraint's quasi-static
    compliance under the heel spring's force) gives the simulator's heel springs to 1e-6 rad; the rigid
    one is off by more than 1e-2 rad (the loop's compliance, not the heel spring, takes most of the
    motion)."""
    spec = mujoco_menagerie.get(cst.MENAGERIE_NAME).spec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key(cst.KEYFRAME_HOME).id)
    d.qpos[2] += 1.0
    for s, tau in zip(cst.SIDES, (-40.0, -15.0), strict=True):
        d.qfrc_applied[m.jnt_dofadr[m.joint(cst.joint(s, "tarsus")).id]] = tau
    for _ in range(8000):
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    eq_rows = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert np.max(np.abs(d.efc_pos[eq_rows])) > 5e-4  # the loops are stretched
    assert np.max(np.abs(d.efc_vel[eq_rows])) < 1e-5  # and settled
    errors = {}
    for compliant in (False, True):
        cc = ClosedChainSolver(m, compliant=compliant)
        sol = cc.solve(d.qpos[cc.meas_qadr], d.qvel[cc.meas_dof])
        errors[compliant] = np.abs(sol.heel_spring_rad - d.qpos[cc.heel_qadr])
    assert np.all(errors[True] < 1e-6), errors
    assert np.all(errors[False] > 1e-2), errors


def test_velocities_satisfy_the_loop_constraints(model: mujoco.MjModel) -> None:
    """``J_x qd_x + J_m qd_m = 0``: the reconstructed velocities keep the loops closed (finite
    difference of two solves)."""
    cc = ClosedChainSolver(model)
    rng = np.random.default_rng(5)
    q = cc.d.qpos[cc.meas_qadr].copy()
    qd = rng.normal(0, 1.0, q.size)
    sol = cc.solve(q, qd)
    h = 1e-6
    qa = sol.q_joints_rad.copy()
    va = sol.qd_joints_rad_s.copy()
    sol_b = cc.solve(q + h * qd, qd)
    # passive hinge velocities match the finite difference of the solutions
    pidx = _passive_q_index(model)
    vidx = [model.jnt_dofadr[model.joint(cst.joint(s, n)).id] - 6 for s in cst.SIDES for n in PASSIVE_HINGES]
    fd = (sol_b.q_joints_rad[pidx] - qa[pidx]) / h
    assert np.allclose(va[vidx], fd, atol=1e-4 * (1 + np.abs(fd).max()))
