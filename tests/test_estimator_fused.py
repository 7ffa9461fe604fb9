"""The estimator's fused tick (:mod:`hlip.sim.estimators.cassie_fused`) against its stages, and the
MuJoCo calls from compiled code (:mod:`hlip.numba_ccall`, addresses from
:mod:`hlip.robots.mujoco_native`) against the bindings'."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from numba import njit
from numpy.typing import NDArray

from hlip.numba_ccall import call_p2, call_p2ip, call_p4, call_p5i
from hlip.robots import mujoco_native as mjn
from hlip.robots.cassie.contact import ContactConfig
from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.model import load_model
from hlip.robots.cassie.sensors import SensorConfig
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators.cassie_inekf import CassieEstimator
from hlip.sim.estimators.config import EstimatorConfig
from hlip.sim.walk import WalkConfig, controller_config

FloatArray = NDArray[np.float64]
_F = {name: i for i, name in enumerate(mjn.FUNCTIONS)}


@njit(cache=True)
def _native_calls(
    fns: NDArray[np.int64], m: int, d: int, bias: FloatArray, mv: FloatArray, vec: FloatArray,
    jacp: FloatArray, jacr: FloatArray, point: FloatArray, body: int, quat: FloatArray, mat: FloatArray,
) -> None:  # fmt: skip
    for k in range(5):  # kinematics, comPos, crb, comVel, passive
        call_p2(fns[k], m, d)
    call_p2ip(fns[5], m, d, 0, bias.ctypes.data)
    call_p4(fns[6], m, d, mv.ctypes.data, vec.ctypes.data)
    call_p5i(fns[7], m, d, jacp.ctypes.data, jacr.ctypes.data, point.ctypes.data, body)
    call_p2(fns[8], quat.ctypes.data, mat.ctypes.data)


def test_native_calls_equal_the_bindings() -> None:
    """Each C function called from compiled code writes exactly what the bindings' call writes, at a
    perturbed configuration and a nonzero velocity of the Cassie model."""
    assert _F["mj_rne"] == 5 and _F["mju_mat2Quat"] == 8
    model = load_model()
    rng = np.random.default_rng(4)
    data = [mujoco.MjData(model) for _ in range(2)]
    dq = 0.05 * rng.standard_normal(model.nq - 7)
    for d in data:
        mujoco.mj_resetDataKeyframe(model, d, 0)
        d.qpos[7:] += dq
        d.qvel[:] = np.linspace(-1.0, 1.0, model.nv)
    body = model.nbody - 1
    point = np.array([0.1, -0.2, 0.9])
    mat = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).ravel() @ np.eye(9)
    vec = np.cos(np.arange(model.nv, dtype=float))
    out = [
        {"bias": np.zeros(model.nv), "mv": np.zeros(model.nv), "jacp": np.zeros((3, model.nv)),
         "jacr": np.zeros((3, model.nv)), "quat": np.zeros(4)}
        for _ in range(2)
    ]  # fmt: skip
    d, o = data[0], out[0]
    for f in (mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_crb, mujoco.mj_comVel, mujoco.mj_passive):
        f(model, d)
    mujoco.mj_rne(model, d, 0, o["bias"])
    mujoco.mj_mulM(model, d, o["mv"], vec)
    mujoco.mj_jac(model, d, o["jacp"], o["jacr"], point, body)
    mujoco.mju_mat2Quat(o["quat"], mat)
    d, o = data[1], out[1]
    _native_calls(
        mjn.function_table(), model._address, d._address, o["bias"], o["mv"], vec, o["jacp"], o["jacr"],
        point, body, o["quat"], mat,
    )  # fmt: skip
    for key in out[0]:
        np.testing.assert_array_equal(out[1][key], out[0][key], err_msg=key)
    for name in ("xpos", "xmat", "xanchor", "qfrc_passive", "cdof", "crb"):
        np.testing.assert_array_equal(getattr(data[1], name), getattr(data[0], name), err_msg=name)
    assert np.abs(out[0]["jacp"]).max() > 0.1 and np.abs(out[0]["bias"]).max() > 1.0  # not trivially zero


def _fields(est: CassieEstimator, obs: object) -> dict[str, FloatArray]:
    f = est.filter
    return {
        "q": obs.q_joints_rad, "qd": obs.qd_joints_rad_s, "quat": obs.quat_pelvis_wxyz,  # type: ignore[attr-defined]
        "omega": obs.omega_pelvis_in_pelvis_rad_s, "v": obs.v_pelvis_in_world_m_s,  # type: ignore[attr-defined]
        "R": f.R, "p": f.p, "d": f.d, "P": f.P, "active": f.active,
        "contact": est.contact.contact, "load": est.contact.load_n,  # type: ignore[union-attr]
        "heel": est.chain.sol.heel_spring_rad, "foot": est.chain.sol.foot_in_pelvis_m,
        "iterations": np.array([est.chain.sol.iterations]), "residual": np.array([est.chain.sol.residual_m]),
    }  # fmt: skip


@pytest.mark.parametrize(("mode", "duration_s"), [("noisy", 2.0), ("ideal", 0.6)])
def test_fused_tick_equals_the_stages(mode: str, duration_s: float) -> None:
    """Gait 1 from rest, the controller on truth: two estimators on the same samples, one ticking
    fused (``tick``), one stage by stage (``tick_staged``, the pre-fusion code path). Every output
    and the filter's state are identical, bit for bit, on every tick (noisy: the block-drawn noise
    is the same stream as the per-tick draws; 2 s include the stand, the first steps and several
    contact switches, which the fused tick hands to ``InEKF.update``)."""
    model = load_model()
    backend = MujocoBackend(model)
    walk = WalkConfig(sagittal="p1", coronal="p2", velocity=(0.2, 0.0))
    ctl = CassieController(model, controller_config(walk))
    obs = backend.reset()
    d = backend.data
    mujoco.mj_forward(model, d)
    cfg = EstimatorConfig(sensors=SensorConfig(mode=mode))  # type: ignore[arg-type]
    fused = CassieEstimator(model, cfg, d, d.qpos[0:3].copy())
    staged = CassieEstimator(model, cfg, d, d.qpos[0:3].copy())
    assert fused.fused is not None
    gear = model.actuator_gear[:, 0]
    switches = 0
    for i in range(round(duration_s / backend.dt_s)):
        cmd, _ = ctl.step(obs)
        obs = backend.step(cmd.torques_nm)
        tau = d.ctrl * gear
        before = staged.filter.active.copy()
        a = _fields(fused, fused.tick(d, tau))
        b = _fields(staged, staged.tick_staged(d, tau))
        switches += int(np.any(before != staged.filter.active))
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=f"{key} at tick {i}")
    assert switches >= (4 if duration_s > 1.5 else 1)  # the switching path ran


def test_spring_detector_ticks_staged() -> None:
    """The fused tick covers the momentum detector only; with the spring detector ``tick`` is the
    stage-by-stage path."""
    model = load_model()
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, 0)
    mujoco.mj_forward(model, d)
    cfg = EstimatorConfig(contact=ContactConfig(method="spring"))
    assert CassieEstimator(model, cfg, d, d.qpos[0:3].copy()).fused is None
