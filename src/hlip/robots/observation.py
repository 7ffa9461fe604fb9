"""What the controller sees and what it sends: :class:`Observation` and :class:`Command`.

The observation holds only what Cassie senses or what an on-board estimator provides:

* joint encoders of every leg joint, including the spring deflections (shin = knee spring, heel spring)
  and the passive rods. The real robot measures the motors, shin, tarsus, foot and heel spring; the
  rod angles (achilles ball joint, foot crank, plantar rod) follow from the closed kinematic loops and
  are taken from the simulator for now (an estimator placeholder, like the pelvis velocity);
* the IMU: pelvis orientation quaternion and body-frame angular rates (the model's IMU sensors);
* the pelvis linear velocity in the world frame (an estimator's output; taken from the simulator);
* the foot contact estimate (an estimator's output: the InEKF's contact detector, from the measured
  joints and torques, no ground height; the truth estimator's samples carry none), which the
  controller's domain switch reads (``CassieController._touchdown``).

It does not hold the pelvis position, contact lists or contact forces: the controller works in a
frame whose origin is the pelvis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Command", "Observation"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Observation:
    """One sensor sample.

    Attributes:
        t_s: Time [s] of the sample.
        q_joints_rad: Leg joint positions [rad], MuJoCo qpos order after the free joint (nq - 7 = 28
            entries; the achilles-rod ball joints are quaternions).
        qd_joints_rad_s: Leg joint velocities [rad/s] (nv - 6 = 26 entries).
        quat_pelvis_wxyz: Pelvis orientation in the world (IMU), unit quaternion (w, x, y, z).
        omega_pelvis_in_pelvis_rad_s: Pelvis angular velocity in the pelvis frame (IMU gyro) [rad/s].
        v_pelvis_in_world_m_s: Pelvis linear velocity in the world frame (estimator) [m/s].
        foot_contact: (2,) bool, left and right foot in contact (the estimator's contact estimate);
            None where the sample carries none (the backend's, i.e. the truth estimator's, and
            hand-built samples: the controller then uses its flat-ground rule,
            ``CassieController._touchdown``).
    """

    t_s: float
    q_joints_rad: FloatArray
    qd_joints_rad_s: FloatArray
    quat_pelvis_wxyz: FloatArray
    omega_pelvis_in_pelvis_rad_s: FloatArray
    v_pelvis_in_world_m_s: FloatArray
    foot_contact: NDArray[np.bool_] | None = None


@dataclass(frozen=True)
class Command:
    """Joint-side motor torques [N m] in actuator order (``constants.ACTUATORS``)."""

    torques_nm: FloatArray
