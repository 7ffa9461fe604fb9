"""The backend's compiled per-tick calls (issue 12, tenth round): the sample (``observe``) and the
torque conversion (``step`` / ``advance``) against the numpy code they replace, on the states of a
short closed-loop walk, on random quaternions and on torques past the limits."""

from __future__ import annotations

import decimal
import math

import mujoco
import numpy as np
import pytest

from hlip.robots.cassie import load_model
from hlip.robots.cassie.controller import CassieController
from hlip.robots.observation import Observation
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators import TruthEstimator
from hlip.sim.loop import LoopHooks, run_loop
from hlip.sim.walk import WalkConfig, controller_config


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return load_model()


def _reference_sample(be: MujocoBackend) -> Observation:
    """The numpy sample the compiled one replaces (hlip.sim.backend before the tenth round)."""
    d = be.data
    quat = d.sensordata[be._iq : be._iq + 4].copy()
    quat /= math.sqrt(float(quat @ quat))
    return Observation(
        t_s=float(d.time),
        q_joints_rad=d.qpos[7:].copy(),
        qd_joints_rad_s=d.qvel[6:].copy(),
        quat_pelvis_wxyz=quat,
        omega_pelvis_in_pelvis_rad_s=d.sensordata[be._iv : be._iv + 3].copy(),
        v_pelvis_in_world_m_s=d.qvel[0:3].copy(),
    )


def _fields(o: Observation) -> list[np.ndarray]:
    return [
        o.q_joints_rad,
        o.qd_joints_rad_s,
        o.omega_pelvis_in_pelvis_rad_s,
        o.v_pelvis_in_world_m_s,
    ]


def test_sample_is_the_numpy_sample_on_a_walk(model: mujoco.MjModel) -> None:
    """Every tick of a 1.2 s walk (standing, the sway, the first step): the joints, the gyro and the pelvis
    velocity bit for bit, the quaternion within 1 ulp (numpy's ``q @ q`` is the BLAS's ``ddot``;
    the kernel's order is OpenBLAS's, so here the same bits: counted, not assumed), the samples'
    arrays their own (a later tick does not change a kept sample)."""
    be = MujocoBackend(model)
    ctl = CassieController(model, controller_config(WalkConfig(velocity=(0.3, 0.0), command_time=1.5)))
    kept: list[tuple[Observation, Observation]] = []
    differ = 0

    def after(i: int, obs: Observation) -> bool:
        nonlocal differ
        ref = _reference_sample(be)
        assert obs.t_s == ref.t_s
        for a, b in zip(_fields(obs), _fields(ref), strict=True):
            assert a.shape == b.shape and a.dtype == np.float64
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_max_ulp(obs.quat_pelvis_wxyz, ref.quat_pelvis_wxyz, maxulp=1)
        differ += not np.array_equal(obs.quat_pelvis_wxyz, ref.quat_pelvis_wxyz)
        assert obs.foot_contact is None
        if i % 500 == 0:
            kept.append((obs, ref))
        return False

    n, _ = run_loop(be, TruthEstimator(), ctl, 2400, LoopHooks(after_step=after))
    assert n == 2400 and len(kept) == 5
    for obs, ref in kept:  # unchanged by the ticks after them
        for a, b in zip(_fields(obs), _fields(ref), strict=True):
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_max_ulp(obs.quat_pelvis_wxyz, ref.quat_pelvis_wxyz, maxulp=1)
    print(f"quaternion samples not bit-identical to numpy's: {differ} of {n}")


def _fma_exact(a: float, b: float, c: float) -> float:
    """``a * b + c`` rounded once (what a fused multiply-add returns), by exact decimal arithmetic."""
    with decimal.localcontext() as ctx:
        ctx.prec = 400  # the exact product and sum of doubles of moderate exponent
        return float(decimal.Decimal(a) * decimal.Decimal(b) + decimal.Decimal(c))  # correctly rounded


def test_quaternion_normalisation_random(model: mujoco.MjModel) -> None:
    """Random (unnormalised) quaternions written into the IMU's sensor data: the sample is the
    kernel's documented arithmetic bit for bit (``w^2``, then one fused multiply-add per component in
    order, the square root, the division: here emulated by exact decimal arithmetic), within 2 ulp
    of the exact ``q / |q|`` and of numpy's ``q / sqrt(q @ q)`` (whose ``ddot`` is the BLAS's: its
    order depends on the CPU's OpenBLAS kernel, the same bits on some machines, 1-2 ulp off on
    others), and of unit norm to 4 ulp."""
    be = MujocoBackend(model)
    be.reset()
    rng = np.random.default_rng(7)
    n_numpy_equal = 0
    for q in rng.standard_normal((3000, 4)) * rng.uniform(0.2, 3.0, (3000, 1)):
        be.data.sensordata[be._iq : be._iq + 4] = q
        got = be.observe().quat_pelvis_wxyz
        w, x, y, z = (float(c) for c in q)
        s = math.sqrt(_fma_exact(z, z, _fma_exact(y, y, _fma_exact(x, x, w * w))))
        np.testing.assert_array_equal(got, [w / s, x / s, y / s, z / s])
        with decimal.localcontext() as ctx:
            ctx.prec = 60
            norm = sum(decimal.Decimal(c) ** 2 for c in (w, x, y, z)).sqrt()
            exact = np.array([float(decimal.Decimal(c) / norm) for c in (w, x, y, z)])
        np.testing.assert_array_max_ulp(got, exact, maxulp=2)
        ref = q / math.sqrt(float(q @ q))
        np.testing.assert_array_max_ulp(got, ref, maxulp=2)
        n_numpy_equal += np.array_equal(got, ref)
        assert abs(float(got @ got) - 1.0) < 4 * np.finfo(float).eps
    print(f"random quaternions bit-identical to numpy's: {n_numpy_equal} of 3000")


def test_ctrl_is_numpys_clip(model: mujoco.MjModel) -> None:
    """The compiled torque conversion writes numpy's ``min(max(tau / gear, lo), hi)`` into
    ``data.ctrl``, bit for bit, for torques inside and past the limits, NaN included; a list and an
    integer array take numpy's path (the same values); a vector of the wrong length is refused."""
    be = MujocoBackend(model)
    be.reset()
    rng = np.random.default_rng(3)
    gear, lo, hi = be._gear, be._ctrl_lo, be._ctrl_hi
    for scale in (1.0, 50.0, 500.0):
        tau = rng.standard_normal(model.nu) * scale
        tau[0] = np.nan
        be._set_ctrl(tau)
        ref = np.minimum(np.maximum(tau / gear, lo), hi)
        np.testing.assert_array_equal(be.data.ctrl, ref)
        assert np.isnan(be.data.ctrl[0])
        be._set_ctrl(z := np.zeros(model.nu))
        np.testing.assert_array_equal(be.data.ctrl, z / gear)
    tau = rng.standard_normal(model.nu) * 100.0
    ref = np.minimum(np.maximum(tau / gear, lo), hi)
    be._set_ctrl(tau.tolist())
    np.testing.assert_array_equal(be.data.ctrl, ref)
    be._set_ctrl(np.arange(model.nu))
    np.testing.assert_array_equal(be.data.ctrl, np.minimum(np.maximum(np.arange(model.nu) / gear, lo), hi))
    with pytest.raises(ValueError):
        be._set_ctrl(np.zeros(model.nu + 1))
