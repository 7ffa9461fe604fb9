"""Cassie's state estimation from its sensors: sensors -> closed chain -> contact -> InEKF, per tick
(in ``sim`` rather than ``robots.cassie``: the layers let ``sim`` use the robot, not the reverse).

:class:`CassieEstimator` is what would sit behind the estimator seam: ``tick(data, foot_torques)``
reads ``data.sensordata`` only (:class:`~hlip.robots.cassie.sensors.CassieSensors`), reconstructs the
passive joints (:class:`~hlip.robots.cassie.closed_chain.ClosedChainSolver`), detects contact
(:class:`~hlip.robots.cassie.contact.ContactDetector`) and runs the contact-aided InEKF
(:class:`~hlip.sim.estimators.inekf.InEKF`) on the IMU site; it returns an
:class:`~hlip.robots.observation.Observation` whose pelvis orientation and velocity are the filter's.

Timing: after ``mj_step`` MuJoCo's ``sensordata`` holds the sample of the state the step started from
(time ``t - dt``), and its accelerometer the acceleration that carried that state to ``t``. A tick
therefore updates the filter with that sample's leg kinematics and then propagates it with that
sample's IMU over ``dt``: the estimate is for ``data.time``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.chain_kernels import foot_covariances
from hlip.robots.cassie.closed_chain import ClosedChainSolver
from hlip.robots.cassie.contact import ContactConfig, ContactDetector
from hlip.robots.cassie.sensors import CassieSensors, SensorConfig
from hlip.robots.observation import Observation
from hlip.sim.estimators.inekf import InEKF, InEKFConfig
from hlip.sim.estimators.lie import skew

__all__ = ["CassieEstimator", "EstimatorConfig", "quat_to_matrix"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class EstimatorConfig:
    """Sensors, contact detection and filter settings of :class:`CassieEstimator`."""

    sensors: SensorConfig = field(default_factory=SensorConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    inekf: InEKFConfig = field(default_factory=InEKFConfig)


def quat_to_matrix(q: FloatArray) -> FloatArray:
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3)


class CassieEstimator:
    """Per-tick estimation from the sensors (see the module docstring).

    Args:
        model: The Cassie model (sensor block, kinematics; not modified).
        config: Settings.
        data: The simulation's data at the start (its sensordata initialise the filter: orientation
            from the IMU quaternion, zero velocity); ``position_m`` anchors the estimator's world frame.
        position_m: Pelvis position the estimate starts from [m] (the robot's start frame).
    """

    def __init__(
        self, model: mujoco.MjModel, config: EstimatorConfig, data: mujoco.MjData, position_m: FloatArray
    ) -> None:
        self.cfg = config
        self.dt_s = float(model.opt.timestep)
        self.sensors = CassieSensors(model, config.sensors)
        self.chain = ClosedChainSolver(model)
        self.contact = ContactDetector(model, config.contact, in_contact=True)
        self.r_imu = model.site_pos[model.site(cst.IMU_SITE).id].copy()  # in the pelvis frame
        f = self.sensors.read(data)
        self.chain.solve(f.q_measured_rad, f.qd_measured_rad_s)
        R = quat_to_matrix(f.quat_wxyz)
        self.filter = InEKF(config.inekf, R, np.zeros(3), np.asarray(position_m) + R @ self.r_imu)
        self._cov = np.zeros((2, 3, 3))
        self.q_joints_rad = self.chain.sol.q_joints_rad

    def tick(self, data: mujoco.MjData, foot_torques_nm: FloatArray) -> Observation:
        """One tick: the observation at ``data.time`` (call right after ``mj_step``).

        Args:
            foot_torques_nm: (2,) the foot torques commanded for the step just taken [N m].
        """
        f = self.sensors.read(data)
        sol = self.chain.solve(f.q_measured_rad, f.qd_measured_rad_s)
        ekf = self.filter
        contact = self.contact.update(sol, f.q_measured_rad, ekf.R, foot_torques_nm)
        foot_covariances(sol.foot_jac_measured, f.var_measured_rad2, self._cov)
        ekf.update(contact, sol.foot_in_pelvis_m, self._cov)
        ekf.propagate(f.gyro_rad_s, f.accel_m_s2, self.dt_s)
        R = ekf.R
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, R.reshape(-1))
        return Observation(
            t_s=float(data.time),
            q_joints_rad=sol.q_joints_rad.copy(),
            qd_joints_rad_s=sol.qd_joints_rad_s.copy(),
            quat_pelvis_wxyz=quat,
            omega_pelvis_in_pelvis_rad_s=f.gyro_rad_s.copy(),
            v_pelvis_in_world_m_s=ekf.v - R @ (skew(f.gyro_rad_s) @ self.r_imu),
        )

    def pelvis_position_m(self) -> FloatArray:
        """Estimated pelvis origin in the world [m]."""
        return self.filter.p - self.filter.R @ self.r_imu

    def pelvis_rotation(self) -> FloatArray:
        """Estimated pelvis orientation (body to world)."""
        return self.filter.R.copy()
