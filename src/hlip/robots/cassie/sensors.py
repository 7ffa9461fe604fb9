"""Cassie's sensors as the robot has them: read only from the model's ``<sensor>`` block.

The Menagerie model declares the real robot's sensor set (``agility_cassie/cassie.xml``): ten motor
encoders (``actuatorpos``, motor side, ``user`` = absolute encoder bits: 13, the feet 18), the shin,
tarsus and foot joint encoders (``jointpos``, ``user`` bits 18, 18, 13; shin and tarsus with
``noise="2e-4"``) and the pelvis IMU (``framequat``, ``gyro`` ``noise="5e-4"``, ``accelerometer``
``noise="1e-2"``, ``magnetometer``). MuJoCo does not apply the ``noise`` attribute; this module does:

* ``noisy``: each sample gets zero-mean Gaussian noise of the declared std (a numpy ``Generator``
  seeded from :attr:`SensorConfig.seed`: the same seed gives the same noise), then each encoder is
  quantised to ``2 pi / 2^bits`` per revolution of its own shaft (a motor encoder on the motor side,
  i.e. ``2 pi / (2^bits gear)`` at the joint);
* ``ideal``: the exact ``sensordata``.

Joint velocities come from a per-encoder steady-state Kalman filter of a constant-velocity model
(an alpha-beta filter): white joint acceleration of density ``velocity_filter_accel_density``
[rad/s^2/sqrt(Hz)] and the encoder's noise plus quantisation variance ``noise^2 + step^2 / 12``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.errors import InvalidParameter
from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.closed_chain import MEASURED_JOINTS

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = ["CassieSensors", "SensorConfig", "SensorFrame", "alpha_beta_gains", "read_encoders"]

FloatArray = NDArray[np.float64]
MOTOR_JOINTS = ("hip-roll", "hip-yaw", "hip-pitch", "knee", "foot")  # the actuatorpos sensors
JOINT_ENCODERS = ("shin", "tarsus")  # jointpos sensors used for the chain (the foot has a motor encoder)


@dataclass(frozen=True)
class SensorConfig:
    """Sensor model.

    Attributes:
        mode: ``"noisy"`` (declared noise and quantisation) or ``"ideal"`` (exact sensordata).
        seed: Seed of the noise generator.
        velocity_filter_accel_density: Process noise of the joint-velocity filter [rad/s^2/sqrt(Hz)].
    """

    mode: Literal["ideal", "noisy"] = "noisy"
    seed: int = 0
    velocity_filter_accel_density: float = 60.0

    def __post_init__(self) -> None:
        if self.mode not in ("ideal", "noisy"):
            raise InvalidParameter("sensors", self.mode, "'ideal' or 'noisy'")
        q = self.velocity_filter_accel_density
        if not (math.isfinite(q) and q > 0):
            raise InvalidParameter("velocity_filter_accel_density", q, "a finite number > 0")


@dataclass
class SensorFrame:
    """One processed sensor sample (arrays owned by :class:`CassieSensors`).

    Attributes:
        t_s: Sample time [s].
        q_measured_rad: (14,) joint-side positions, left then right leg in
            :data:`~hlip.robots.cassie.closed_chain.MEASURED_JOINTS` order [rad].
        qd_measured_rad_s: (14,) their filtered velocities [rad/s].
        var_measured_rad2: (14,) per-encoder position variance (noise + quantisation) [rad^2].
        foot_output_rad: (2,) foot joint encoders (left, right) [rad] (redundant with the foot motors).
        quat_wxyz: (4,) IMU orientation (framequat, normalised).
        gyro_rad_s: (3,) IMU angular velocity, IMU frame [rad/s].
        accel_m_s2: (3,) IMU specific force, IMU frame [m/s^2].
        magnetometer: (3,) magnetic field in the IMU frame (model units).
    """

    t_s: float
    q_measured_rad: FloatArray
    qd_measured_rad_s: FloatArray
    var_measured_rad2: FloatArray
    foot_output_rad: FloatArray
    quat_wxyz: FloatArray
    gyro_rad_s: FloatArray
    accel_m_s2: FloatArray
    magnetometer: FloatArray


def alpha_beta_gains(dt_s: float, accel_density: float, meas_var: float) -> tuple[float, float]:
    """Steady-state Kalman gains (alpha, beta / dt) of ``x = (q, qd)``, ``q_k+1 = q_k + dt qd_k``,
    white acceleration of density ``accel_density`` [rad/s^2/sqrt(Hz)], measurement variance
    ``meas_var`` [rad^2]; the discrete Riccati recursion iterated to convergence."""
    F = np.array([[1.0, dt_s], [0.0, 1.0]])
    q = accel_density**2
    Q = q * np.array([[dt_s**3 / 3, dt_s**2 / 2], [dt_s**2 / 2, dt_s]])
    P = np.eye(2)
    K = np.zeros(2)
    for _ in range(100000):
        Pp = F @ P @ F.T + Q
        K_new = Pp[:, 0] / (Pp[0, 0] + meas_var)
        P = Pp - np.outer(K_new, Pp[0, :])
        if np.allclose(K_new, K, rtol=1e-12, atol=0.0):
            break
        K = K_new
    return float(K[0]), float(K[1])


@njit(cache=True)
def read_encoders(
    sd: FloatArray,
    adr: NDArray[np.int64],
    gear: FloatArray,
    std: FloatArray,
    step: FloatArray,
    foot_adr: NDArray[np.int64],
    foot_std: FloatArray,
    foot_step: FloatArray,
    w: FloatArray,
    noisy: bool,
    started: bool,
    x: FloatArray,
    xd: FloatArray,
    alpha: FloatArray,
    beta: FloatArray,
    dt: float,
    q_out: FloatArray,
    qd_out: FloatArray,
    foot_out: FloatArray,
) -> None:
    """Encoder readings (shaft side, noise ``std w`` then quantised to ``step``, divided by the gear)
    and their alpha-beta filter (predict, correct with the innovation); ``w`` standard normal."""
    n = adr.shape[0]
    for i in range(n):
        v = sd[adr[i]]
        if noisy:
            v = np.rint((v + std[i] * w[i]) / step[i]) * step[i]
        q = v / gear[i]
        q_out[i] = q
        if not started:
            x[i] = q
            xd[i] = 0.0
        else:
            xp = x[i] + dt * xd[i]
            e = q - xp
            x[i] = xp + alpha[i] * e
            xd[i] = xd[i] + beta[i] * e
        qd_out[i] = xd[i]
    for k in range(foot_adr.shape[0]):
        v = sd[foot_adr[k]]
        if noisy:
            v = np.rint((v + foot_std[k] * w[n + k]) / foot_step[k]) * foot_step[k]
        foot_out[k] = v


class CassieSensors:
    """Reads ``data.sensordata`` and returns :class:`SensorFrame` samples.

    Args:
        model: The Cassie model (its sensor block is read; the model is not modified).
        config: Noise mode, seed and velocity-filter setting.
    """

    def __init__(self, model: mujoco.MjModel, config: SensorConfig) -> None:
        self.cfg = config
        self.noisy = config.mode == "noisy"
        self.rng = np.random.default_rng(config.seed)
        self.dt_s = float(model.opt.timestep)
        adr, scale, std, step = [], [], [], []
        for s in cst.SIDES:
            for j in MEASURED_JOINTS:
                if j in MOTOR_JOINTS:
                    sid = model.sensor(f"{s}-{j}-input").id
                    gear = float(model.actuator_gear[model.sensor_objid[sid], 0])
                else:
                    sid = model.sensor(f"{s}-{j}-output").id
                    gear = 1.0
                adr.append(int(model.sensor_adr[sid]))
                scale.append(gear)
                std.append(float(model.sensor_noise[sid]))
                step.append(2.0 * math.pi / 2.0 ** float(model.sensor_user[sid, 0]))
        self.adr = np.array(adr, dtype=np.int64)
        self.gear = np.array(scale)  # shaft-side = gear x joint-side
        self.std = np.array(std)  # shaft side [rad]
        self.step = np.array(step)  # shaft side [rad]
        foot = [model.sensor(f"{s}-foot-output").id for s in cst.SIDES]
        self.foot_adr = np.array([model.sensor_adr[i] for i in foot], dtype=np.int64)
        self.foot_std = np.array([model.sensor_noise[i] for i in foot])
        self.foot_step = np.array([2.0 * math.pi / 2.0 ** float(model.sensor_user[i, 0]) for i in foot])
        imu = {
            k: model.sensor(n).id
            for k, n in (
                ("quat", cst.SENSOR_PELVIS_QUAT),
                ("gyro", cst.SENSOR_PELVIS_GYRO),
                ("accel", cst.SENSOR_PELVIS_ACCEL),
                ("mag", "pelvis-magnetometer"),
            )
        }
        self.imu_adr = {k: int(model.sensor_adr[i]) for k, i in imu.items()}
        self.imu_std = {k: float(model.sensor_noise[i]) for k, i in imu.items()}
        for k in ("quat", "mag"):
            if self.imu_std[k] != 0.0:  # read() adds noise to the gyro and accelerometer only
                raise InvalidParameter(f"{k} sensor noise", self.imu_std[k], "0 (not modelled)")
        # joint-side variance of each encoder and its velocity-filter gains
        if self.noisy:
            var = (self.std**2 + self.step**2 / 12.0) / self.gear**2
        else:
            var = np.full(self.adr.size, 1e-18)
        self.var = var
        gains = [alpha_beta_gains(self.dt_s, config.velocity_filter_accel_density, v) for v in var]
        self.alpha = np.array([g[0] for g in gains])
        self.beta = np.array([g[1] for g in gains])
        self._x = np.zeros(self.adr.size)
        self._xd = np.zeros(self.adr.size)
        self._started = False
        self._n_noise = self.adr.size + 8  # encoders, foot joint encoders, gyro, accelerometer
        self._zeros = np.zeros(self._n_noise)
        n = self.adr.size
        self.frame = SensorFrame(
            t_s=0.0,
            q_measured_rad=np.zeros(n),
            qd_measured_rad_s=np.zeros(n),
            var_measured_rad2=self.var,
            foot_output_rad=np.zeros(2),
            quat_wxyz=np.zeros(4),
            gyro_rad_s=np.zeros(3),
            accel_m_s2=np.zeros(3),
            magnetometer=np.zeros(3),
        )

    def reset(self) -> None:
        """Restart the velocity filters (the next sample initialises them at zero velocity)."""
        self._started = False

    def read(self, data: mujoco.MjData) -> SensorFrame:
        """The sample of ``data``'s current ``sensordata`` (call once per tick, after ``mj_step``)."""
        sd = data.sensordata
        f = self.frame
        ia = self.imu_adr
        w = self.rng.standard_normal(self._n_noise) if self.noisy else self._zeros
        read_encoders(
            sd, self.adr, self.gear, self.std, self.step, self.foot_adr, self.foot_std, self.foot_step,
            w, self.noisy, self._started, self._x, self._xd, self.alpha, self.beta, self.dt_s,
            f.q_measured_rad, f.qd_measured_rad_s, f.foot_output_rad,
        )  # fmt: skip
        self._started = True
        gyro = sd[ia["gyro"] : ia["gyro"] + 3] + self.imu_std["gyro"] * w[-6:-3]
        accel = sd[ia["accel"] : ia["accel"] + 3] + self.imu_std["accel"] * w[-3:]
        f.t_s = float(data.time)
        quat = sd[ia["quat"] : ia["quat"] + 4]  # no declared noise (nor on the magnetometer)
        f.quat_wxyz[:] = quat / math.sqrt(float(quat @ quat))
        f.gyro_rad_s[:] = gyro
        f.accel_m_s2[:] = accel
        f.magnetometer[:] = sd[ia["mag"] : ia["mag"] + 3]
        return f
