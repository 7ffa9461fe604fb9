"""Output Jacobians and Jdot*qdot of hlip.robots.cassie.outputs against finite differences of h(q)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hlip.robots.cassie import load_model
from hlip.robots.cassie.kinematics import CassieKinematics
from hlip.robots.cassie.outputs import dsp_outputs, ssp_outputs
from hlip.sim.backend import MujocoBackend


@pytest.fixture(scope="module")
def setup():
    model = load_model()
    backend = MujocoBackend(model)
    backend.reset()
    kin = CassieKinematics(model)
    rng = np.random.default_rng(0)
    qpos = backend.data.qpos.copy()
    qpos[0:3] = 0.0
    # a generic configuration: perturb every hinge and the pelvis orientation
    qpos[7:] += 0.05 * rng.standard_normal(model.nq - 7)
    quat = np.array([1.0, 0.05, -0.04, 0.1])
    qpos[3:7] = quat / np.linalg.norm(quat)
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL:
            a = model.jnt_qposadr[j]
            qpos[a : a + 4] /= np.linalg.norm(qpos[a : a + 4])
    qvel = 0.5 * rng.standard_normal(model.nv)
    return model, kin, qpos, qvel


def _integrate(model, qpos, qvel, h):
    q = qpos.copy()
    mujoco.mj_integratePos(model, q, qvel, h)
    return q


def _all_outputs(kin, qpos, qvel):
    s = kin.update_state(qpos, qvel)
    return [ssp_outputs(s, "left"), ssp_outputs(s, "right"), dsp_outputs(s, standing=True)]


def test_output_jacobians_match_finite_differences(setup):
    model, kin, qpos, qvel = setup
    h = 1e-6
    base = _all_outputs(kin, qpos, qvel)
    for k, block in enumerate(base):
        jac, y0 = block.jac.copy(), block.y.copy()
        fd = np.zeros_like(jac)
        for i in range(model.nv):
            e = np.zeros(model.nv)
            e[i] = 1.0
            # the blocks' arrays are the kinematic state's, overwritten by the next update: copied
            yp = _all_outputs(kin, _integrate(model, qpos, e, h), qvel)[k].y.copy()
            ym = _all_outputs(kin, _integrate(model, qpos, e, -h), qvel)[k].y.copy()
            fd[:, i] = (yp - ym) / (2 * h)
        assert np.abs(fd - jac).max() < 1e-6, (block.names, np.abs(fd - jac).max(axis=1))
        assert np.all(np.isfinite(y0))


def test_output_jdot_qdot_matches_second_difference(setup):
    """d^2/dt^2 h(q(t)) along q(t) = q + t qdot (qddot = 0) equals Jdot qdot."""
    model, kin, qpos, qvel = setup
    h = 1e-4
    y0 = [b.y.copy() for b in _all_outputs(kin, qpos, qvel)]
    jdqd = [b.jdqd.copy() for b in _all_outputs(kin, qpos, qvel)]
    yp = [b.y.copy() for b in _all_outputs(kin, _integrate(model, qpos, qvel, h), qvel)]
    ym = [b.y.copy() for b in _all_outputs(kin, _integrate(model, qpos, qvel, -h), qvel)]
    for a, p, m, jd in zip(y0, yp, ym, jdqd, strict=True):
        second = (p - 2 * a + m) / h**2
        assert np.abs(second - jd).max() < 1e-3 * (1 + np.abs(jd).max()), (second, jd)


def test_loop_rows_match_finite_differences(setup):
    model, kin, qpos, qvel = setup
    s = kin.update_state(qpos, qvel)
    jac, jdqd = (a.copy() for a in s.loop_rows_full())
    h = 1e-6
    rp = kin.update_state(_integrate(model, qpos, qvel, h), qvel).loop_residual_m().copy()
    rm = kin.update_state(_integrate(model, qpos, qvel, -h), qvel).loop_residual_m().copy()
    assert np.abs((rp - rm) / (2 * h) - jac @ qvel).max() < 1e-6
    h2 = 1e-4
    r0 = kin.update_state(qpos, qvel).loop_residual_m().copy()
    rp = kin.update_state(_integrate(model, qpos, qvel, h2), qvel).loop_residual_m().copy()
    rm = kin.update_state(_integrate(model, qpos, qvel, -h2), qvel).loop_residual_m().copy()
    assert np.abs((rp - 2 * r0 + rm) / h2**2 - jdqd).max() < 1e-3 * (1 + np.abs(jdqd).max())


def test_fast_output_blocks_match_the_stacked_reference(setup):
    """ssp_outputs / dsp_outputs (combined evaluation) equal the stack of the per-output functions."""
    from hlip.robots.cassie.outputs import dsp_outputs_reference, ssp_outputs_reference

    model, kin, qpos, qvel = setup
    rng = np.random.default_rng(3)
    for _ in range(5):
        v = qvel + 0.5 * rng.standard_normal(model.nv)
        s = kin.update_state(_integrate(model, qpos, rng.standard_normal(model.nv), 0.02), v)
        pairs = [(ssp_outputs(s, st), ssp_outputs_reference(s, st)) for st in ("left", "right")]
        pairs += [(dsp_outputs(s, standing=b), dsp_outputs_reference(s, standing=b)) for b in (True, False)]
        for fast, ref in pairs:
            assert fast.names == ref.names
            for a, b in ((fast.y, ref.y), (fast.jac, ref.jac), (fast.jdqd, ref.jdqd)):
                assert a.shape == b.shape
                assert np.abs(a - b).max() <= 1e-10 * (1.0 + np.abs(b).max()), fast.names


def test_loop_rows_match_the_per_loop_projection(setup):
    """loop_rows (batched) equals projecting each plantar loop's 3 rows on its basis, per loop."""
    _model, kin, qpos, qvel = setup
    s = kin.update_state(qpos, qvel)
    jac_full, jd_full = s.loop_rows_full()
    rows, acc = [], []
    for k in range(4):  # left plantar, left achilles, right plantar, right achilles
        Jk, ak = jac_full[3 * k : 3 * k + 3], jd_full[3 * k : 3 * k + 3]
        if k % 2 == 0:
            Bk = s.plantar_basis[k // 2]
            np.testing.assert_allclose(Bk @ Bk.T, np.eye(2), atol=1e-12)
            Jk, ak = Bk @ Jk, Bk @ ak
        rows.append(Jk)
        acc.append(ak)
    jac, jd = s.loop_rows()
    np.testing.assert_allclose(jac, np.vstack(rows), rtol=0, atol=1e-12)
    np.testing.assert_allclose(jd, np.concatenate(acc), rtol=0, atol=1e-10)
    # the plantar bases are normal to the foot joint axis
    for side, Bk in enumerate(s.plantar_basis):
        ax = kin.data.xaxis[kin._foot_joints[side]]
        assert np.abs(Bk @ ax).max() < 1e-12


def test_contact_rows_match_the_per_foot_construction(setup):
    """KinematicState.contact_rows equals the rows built per foot: toe x, y, z, heel z and lateral."""
    _model, kin, qpos, qvel = setup
    from hlip.robots.cassie.kinematics import I_HEEL, I_TOE

    s = kin.update_state(qpos, qvel)
    for sides in (["left"], ["right"], ["left", "right"]):
        rows, acc = [], []
        for side in sides:
            it, ih = I_TOE[side], I_HEEL[side]
            a = s.p_points_m[it] - s.p_points_m[ih]
            lat = np.array([-a[1], a[0], 0.0]) / np.linalg.norm(a[:2])
            Pm = np.vstack([[0.0, 0.0, 1.0], lat])
            rows += [s.jac_points[it], Pm @ s.jac_points[ih]]
            acc += [s.jdqd_points_m_s2[it], Pm @ s.jdqd_points_m_s2[ih]]
        jac, jd, pts = s.contact_rows(sides)
        np.testing.assert_allclose(jac, np.vstack(rows), rtol=0, atol=1e-12)
        np.testing.assert_allclose(jd, np.concatenate(acc), rtol=0, atol=1e-10)
        assert pts == [(5 * k + o, kind) for k in range(len(sides)) for o, kind in ((0, 3), (3, 2))]
