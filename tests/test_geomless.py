"""hlip.robots.geomless: the estimator's private models without geoms compute what the full model
computes, bit for bit, and place no geom but the kept bodies'."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.closed_chain import ClosedChainSolver
from hlip.robots.cassie.contact import ContactConfig
from hlip.robots.cassie.contact_momentum import MomentumContactDetector
from hlip.robots.cassie.model import load_model
from hlip.robots.geomless import without_geoms

_KINEMATICS = ("xpos", "xquat", "xmat", "xanchor", "xaxis", "xipos", "ximat", "site_xpos", "site_xmat")
_SMOOTH = (mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_crb, mujoco.mj_comVel, mujoco.mj_passive)
_DYNAMICS = ("subtree_com", "cinert", "cdof", "cvel", "cdof_dot", "qfrc_passive")


def _states(model: mujoco.MjModel, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` configurations (the home keyframe, perturbed; unit ball and free-joint quaternions) and
    velocities."""
    rng = np.random.default_rng(12)
    key = model.key(cst.KEYFRAME_HOME).id
    out = []
    for _ in range(n):
        q = model.key_qpos[key].copy()
        q[:3] += rng.normal(0.0, 0.2, 3)
        q[3:] += rng.normal(0.0, 0.3, model.nq - 3)
        for j in range(model.njnt):
            if model.jnt_type[j] in (mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL):
                a = model.jnt_qposadr[j] + (3 if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE else 0)
                q[a : a + 4] /= np.linalg.norm(q[a : a + 4])
        out.append((q, rng.normal(0.0, 1.0, model.nv)))
    return out


def test_kinematics_same_bits_without_geoms() -> None:
    """``mj_kinematics`` on the copy without geoms writes the bodies', joints' and site's frames of
    the full model to 0 ulp, and leaves every geom unplaced."""
    model = load_model()
    bare = without_geoms(model)
    assert int(bare.body_geomnum.sum()) == 0 and int(model.body_geomnum.sum()) == model.ngeom
    full, part = mujoco.MjData(model), mujoco.MjData(bare)
    for q, _ in _states(model, 200):
        full.qpos[:] = q
        part.qpos[:] = q
        mujoco.mj_kinematics(model, full)
        mujoco.mj_kinematics(bare, part)
        for name in _KINEMATICS:
            np.testing.assert_array_equal(getattr(part, name), getattr(full, name), err_msg=name)
    assert np.all(part.geom_xpos == 0.0) and np.abs(full.geom_xpos).max() > 0.1


def test_dynamics_same_bits_with_the_feet_geoms() -> None:
    """With only the feet's geoms kept (the momentum observer's model): kinematics, comPos, crb,
    comVel, passive, rne, mulM and the feet's Jacobians at their geom centres equal the full
    model's at 0 ulp; the feet's geoms are placed, no other."""
    model = load_model()
    geoms = [cst.foot_collision_geom(model, s) for s in cst.SIDES]
    feet = [int(model.geom_bodyid[g]) for g in geoms]
    kept = without_geoms(model, feet)
    full, part = mujoco.MjData(model), mujoco.MjData(kept)
    vec = np.cos(np.arange(model.nv, dtype=float))
    for q, qd in _states(model, 100):
        res = []
        for m, d in ((model, full), (kept, part)):
            d.qpos[:] = q
            d.qvel[:] = qd
            for f in _SMOOTH:
                f(m, d)
            bias, mv = np.zeros(m.nv), np.zeros(m.nv)
            mujoco.mj_rne(m, d, 0, bias)
            mujoco.mj_mulM(m, d, mv, vec)
            jacs = []
            for g, b in zip(geoms, feet, strict=True):
                jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
                mujoco.mj_jac(m, d, jp, jr, d.geom_xpos[g], b)
                jacs += [jp, jr, d.geom_xpos[g].copy()]
            res.append([bias, mv, *jacs, *(getattr(d, n).copy() for n in _KINEMATICS + _DYNAMICS)])
        for k, (a, b) in enumerate(zip(*res, strict=True)):
            np.testing.assert_array_equal(b, a, err_msg=str(k))
    placed = {g for g in range(model.ngeom) if np.any(part.geom_xpos[g] != 0.0)}
    assert set(geoms) <= placed and placed <= {g for g in range(model.ngeom) if model.geom_bodyid[g] in feet}


def test_estimator_models_are_geomless() -> None:
    """The closed-chain solver places no geom; the momentum observer only its feet's."""
    model = load_model()
    chain = ClosedChainSolver(model, compliant=True)
    assert int(chain.m.body_geomnum.sum()) == 0
    det = MomentumContactDetector(model, ContactConfig(), chain)
    kept = {b for b in range(model.nbody) if det.m.body_geomnum[b] > 0}
    assert kept == set(det.foot_body)
    assert int(model.body_geomnum.sum()) == model.ngeom  # the caller's model is untouched


def test_fluid_forces_refused() -> None:
    """A model with fluid forces (which read the geoms) keeps its geoms: refused."""
    model = load_model()
    model.opt.density = 1.2
    with pytest.raises(ValueError, match="fluid"):
        without_geoms(model)
