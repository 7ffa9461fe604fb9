"""Cassie's sensor model: only sensordata, declared noise (seeded), encoder quantisation, the
velocity filter."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.linalg import solve_discrete_are

from hlip.errors import InvalidParameter
from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.closed_chain import MEASURED_JOINTS
from hlip.robots.cassie.model import load_model
from hlip.robots.cassie.sensors import CassieSensors, SensorConfig, alpha_beta_gains


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return load_model()


@pytest.fixture(scope="module")
def data(model: mujoco.MjModel) -> mujoco.MjData:
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key(cst.KEYFRAME_HOME).id)
    d.qvel[6:] = np.random.default_rng(0).normal(0, 0.5, model.nv - 6)
    mujoco.mj_forward(model, d)
    return d


def _joint_q(model: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    return np.array(
        [
            d.qpos[model.jnt_qposadr[model.joint(cst.joint(s, j)).id]]
            for s in cst.SIDES
            for j in MEASURED_JOINTS
        ]
    )


def test_ideal_reads_the_joints_through_the_sensor_block(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Motor encoders report gear x joint angle (actuatorpos); the sensor model divides it back."""
    f = CassieSensors(model, SensorConfig(mode="ideal")).read(data)
    assert np.allclose(f.q_measured_rad, _joint_q(model, data), atol=1e-12)
    adr = model.sensor_adr[model.sensor(cst.SENSOR_PELVIS_GYRO).id]
    assert np.array_equal(f.gyro_rad_s, data.sensordata[adr : adr + 3])


def test_noise_is_reproducible_with_a_seed(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    a = [CassieSensors(model, SensorConfig(seed=7)) for _ in range(2)]
    b = CassieSensors(model, SensorConfig(seed=8))
    for _ in range(5):
        fa = [s.read(data) for s in a]
        fb = b.read(data)
        assert np.array_equal(fa[0].q_measured_rad, fa[1].q_measured_rad)
        assert np.array_equal(fa[0].gyro_rad_s, fa[1].gyro_rad_s)
        assert np.array_equal(fa[0].accel_m_s2, fa[1].accel_m_s2)
        assert not np.array_equal(fa[0].gyro_rad_s, fb.gyro_rad_s)


def test_declared_noise_and_quantisation(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Noisy readings: motor encoders on the grid 2 pi / (2^bits gear); shin and tarsus with the
    declared std 2e-4 rad (within 10 % over 4000 samples), gyro 5e-4 rad/s, accelerometer 1e-2 m/s^2."""
    s = CassieSensors(model, SensorConfig(seed=1))
    q_true = _joint_q(model, data)
    gadr = model.sensor_adr[model.sensor(cst.SENSOR_PELVIS_GYRO).id]
    aadr = model.sensor_adr[model.sensor(cst.SENSOR_PELVIS_ACCEL).id]
    n = 4000
    q = np.zeros((n, q_true.size))
    g = np.zeros((n, 3))
    a = np.zeros((n, 3))
    for i in range(n):
        f = s.read(data)
        q[i], g[i], a[i] = f.q_measured_rad, f.gyro_rad_s, f.accel_m_s2
    motor = [i for i, j in enumerate(MEASURED_JOINTS * 2) if j not in ("shin", "tarsus")]
    grid = q[:, motor] * s.gear[motor] / s.step[motor]
    assert np.allclose(grid, np.rint(grid), atol=1e-6)
    assert np.all(np.abs(q[:, motor] - q_true[motor]) <= 0.5 * s.step[motor] / s.gear[motor] + 1e-12)
    spring = [i for i, j in enumerate(MEASURED_JOINTS * 2) if j in ("shin", "tarsus")]
    std = (q[:, spring] - q_true[spring]).std(axis=0)
    assert np.allclose(std, 2e-4, rtol=0.1)
    assert np.allclose((g - data.sensordata[gadr : gadr + 3]).std(axis=0), 5e-4, rtol=0.1)
    assert np.allclose((a - data.sensordata[aadr : aadr + 3]).std(axis=0), 1e-2, rtol=0.1)


def test_alpha_beta_filter_tracks_a_ramp_and_is_the_riccati_fixed_point() -> None:
    dt, qa, r = 5e-4, 300.0, (2e-4) ** 2
    alpha, beta = alpha_beta_gains(dt, qa, r)
    # the steady-state Kalman gain from scipy's discrete algebraic Riccati solver
    F = np.array([[1.0, dt], [0.0, 1.0]])
    H = np.array([[1.0, 0.0]])
    Q = qa**2 * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    Pp = solve_discrete_are(F.T, H.T, Q, np.array([[r]]))
    K = Pp @ H.T / (H @ Pp @ H.T + r)
    assert math.isclose(alpha, float(K[0, 0]), rel_tol=1e-6)
    assert math.isclose(beta, float(K[1, 0]), rel_tol=1e-5)
    x = xd = 0.0
    for k in range(1, 4000):  # a 1.5 rad/s ramp: zero steady-state velocity error
        z = 1.5 * k * dt
        xp = x + dt * xd
        x, xd = xp + alpha * (z - xp), xd + beta * (z - xp)
    assert abs(xd - 1.5) < 1e-9


def test_config_errors() -> None:
    with pytest.raises(InvalidParameter, match="sensors"):
        SensorConfig(mode="perfect")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameter, match="velocity_filter_accel_density"):
        SensorConfig(velocity_filter_accel_density=0.0)
