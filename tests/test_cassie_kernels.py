"""The compiled point kinematics (hlip.robots.cassie.kernels.point_kinematics via CassieKinematics) against
MuJoCo's own point Jacobians (mj_jac), their time derivative (mj_jacDot) and the body velocities."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hlip.robots.cassie import kernels as cassie_kernels
from hlip.robots.cassie import load_model
from hlip.robots.cassie.kinematics import POINTS, CassieKinematics
from hlip.sim.backend import MujocoBackend


@pytest.fixture(scope="module")
def state():
    model = load_model()
    backend = MujocoBackend(model)
    backend.reset()
    rng = np.random.default_rng(3)
    qpos = backend.data.qpos.copy()
    qpos[0:3] = 0.0
    # a generic configuration and velocity (hinges perturbed, ball joints and pelvis renormalised)
    qpos[7:] += 0.05 * rng.standard_normal(model.nq - 7)
    quat = np.array([1.0, -0.03, 0.06, 0.2])
    qpos[3:7] = quat / np.linalg.norm(quat)
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL:
            a = model.jnt_qposadr[j]
            qpos[a : a + 4] /= np.linalg.norm(qpos[a : a + 4])
    qvel = 0.7 * rng.standard_normal(model.nv)
    kin = CassieKinematics(model)
    s = kin.update_state(qpos, qvel)
    # reference: a plain MjData at the same state, full mj_forward
    d = mujoco.MjData(model)
    d.qpos[:], d.qvel[:] = qpos, qvel
    mujoco.mj_forward(model, d)
    return model, kin, s, d


def _reference_point(model, d, k, kin):
    b = int(kin._bodies[k])
    p = d.xpos[b] + d.xmat[b].reshape(3, 3) @ kin._offsets[k]
    jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jac(model, d, jp, jr, p, b)
    jdp, jdr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jacDot(model, d, jdp, jdr, p, b)
    return p, jp, jdp


def test_point_positions_jacobians_and_velocities_match_mujoco(state):
    model, kin, s, d = state
    assert s.v_points_m_s is not None
    for k, name in enumerate(POINTS):
        p, jp, _ = _reference_point(model, d, k, kin)
        np.testing.assert_allclose(s.p_points_m[k], p, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(s.jac_points[k], jp, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(s.v_points_m_s[k], jp @ d.qvel, atol=1e-11, err_msg=name)


def test_point_bias_accelerations_match_mj_jac_dot(state):
    """Jdot qdot of every point equals MuJoCo's mj_jacDot @ qvel (zero joint acceleration)."""
    model, kin, s, d = state
    for k, name in enumerate(POINTS):
        _, _, jdp = _reference_point(model, d, k, kin)
        np.testing.assert_allclose(s.jdqd_points_m_s2[k], jdp @ d.qvel, atol=1e-9, err_msg=name)


def test_point_index_maps_name_the_points_the_kernels_use():
    """kinematics' I_TOE / I_HEEL / I_HIP / I_LOOP_FIRST (taken from the kernels' indices) name the
    points of POINTS they stand for."""
    from hlip.robots.cassie.kinematics import I_HEEL, I_HIP, I_LOOP_FIRST, I_TOE

    for side in ("left", "right"):
        assert POINTS[I_TOE[side]] == f"{side}-toe"
        assert POINTS[I_HEEL[side]] == f"{side}-heel"
        assert POINTS[I_HIP[side]] == f"{side}-hip"
    assert POINTS[I_LOOP_FIRST] == "left-loop-plantar-1"


@pytest.mark.parametrize("compiled", [False, True])
def test_com_jacobian_and_angular_momentum_from_the_mass_matrix_match_mujoco(compiled):
    """kernels.com_momentum (M's free-joint rows) against MuJoCo's body-by-body sums
    (mj_jacSubtreeCom, mj_subtreeVel) at a generic state, on both update paths."""
    model = load_model()
    backend = MujocoBackend(model)
    obs = backend.reset()
    rng = np.random.default_rng(5)
    obs = type(obs)(
        **{
            **obs.__dict__,
            "q_joints_rad": obs.q_joints_rad + 0.05 * rng.standard_normal(obs.q_joints_rad.shape),
            "qd_joints_rad_s": 0.8 * rng.standard_normal(obs.qd_joints_rad_s.shape),
            "v_pelvis_in_world_m_s": np.array([0.3, -0.2, 0.1]),
            "omega_pelvis_in_pelvis_rad_s": np.array([0.4, -0.3, 0.5]),
            "quat_pelvis_wxyz": np.array([0.98, 0.05, -0.1, 0.15]) / np.linalg.norm([0.98, 0.05, -0.1, 0.15]),
        }
    )
    kin = CassieKinematics(model, with_angular_momentum=True)
    s = kin.update(obs) if compiled else kin.update_python(obs)
    m, d = kin.model, kin.data
    jac = np.zeros((3, model.nv))
    mujoco.mj_jacSubtreeCom(m, d, jac, 1)
    mujoco.mj_subtreeVel(m, d)
    scale = np.abs(d.subtree_angmom[1]).max()
    assert scale > 0.1  # (a state that moves)
    np.testing.assert_allclose(s.jac_com, jac, rtol=0, atol=1e-13)
    np.testing.assert_allclose(s.v_com_m_s, jac @ d.qvel, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.angmom_com, d.subtree_angmom[1], rtol=0, atol=1e-12 * max(1.0, scale))


@pytest.mark.parametrize("compiled", [False, True])
def test_the_reduced_model_evaluation_is_mj_fwd_position_and_velocity_bit_for_bit(compiled):
    """The kinematics update calls only the stages of ``mj_fwdPosition`` / ``mj_fwdVelocity`` the
    controller reads (kernels.MJ_FUNCTIONS) and computes ``cacc`` at zero ``qacc`` itself
    (kernels.bias_accelerations): every MjData array it reads equals the full stages' and
    ``mj_rnePostConstraint``'s."""
    model = load_model()
    kin = CassieKinematics(model)
    rng = np.random.default_rng(3)
    ref = mujoco.MjData(kin.model)
    fields = ("xpos", "xmat", "subtree_com", "cdof", "cvel", "cacc", "qfrc_bias", "qfrc_passive")
    fields += ("xaxis", "xanchor", "qLD", "qLDiagInv", "M")
    for _ in range(5):
        q = kin.model.qpos0 + 0.1 * rng.standard_normal(kin.model.nq)
        q[3:7] /= np.linalg.norm(q[3:7])
        v = rng.standard_normal(kin.model.nv)
        if compiled:  # the compiled update from a sensor sample, as the controller's tick calls it
            fn = kin._mj_fn
            assert fn is not None
            cassie_kernels.kinematics_update_table(
                fn, kin._mj_ptr[0], kin._mj_ptr[1], kin._kin_table, kin._mass, *_obs_arrays(q, v),
                kin._bodies, kin._mask, kin._foot_joints, kin._tree,
            )  # fmt: skip
        else:
            kin.update_state(q, v)
        ref.qpos[:], ref.qvel[:] = kin.data.qpos, kin.data.qvel
        mujoco.mj_fwdPosition(kin.model, ref)
        mujoco.mj_fwdVelocity(kin.model, ref)
        ref.qacc[:] = 0.0
        mujoco.mj_rnePostConstraint(kin.model, ref)
        for f in fields:
            assert np.array_equal(getattr(kin.data, f), getattr(ref, f)), f


def _obs_arrays(q, v):
    """kinematics_update_table's sensor arguments for the state (q, v) with the pelvis at the origin."""
    return (
        np.ascontiguousarray(q[3:7]), np.ascontiguousarray(q[7:]), np.ascontiguousarray(v[0:3]),
        np.ascontiguousarray(v[3:6]), np.ascontiguousarray(v[6:]),
    )  # fmt: skip
