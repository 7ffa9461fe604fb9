"""Cassie's state estimation from its sensors: sensors -> closed chain -> contact -> InEKF, per tick
(in ``sim`` rather than ``robots.cassie``: the layers let ``sim`` use the robot, not the reverse).

:class:`CassieEstimator`: ``tick(data, foot_torques)``
reads ``data.sensordata`` only (:class:`~hlip.robots.cassie.sensors.CassieSensors`), reconstructs the
passive joints (:class:`~hlip.robots.cassie.closed_chain.ClosedChainSolver`), detects contact
(:class:`~hlip.robots.cassie.contact.ContactDetector`) and runs the contact-aided InEKF
(:class:`~hlip.sim.estimators.inekf.InEKF`) on the IMU site; it returns an
:class:`~hlip.robots.observation.Observation` whose pelvis orientation and velocity are the filter's,
and whose joints are the sensed ones with the passive joints reconstructed.
:class:`InekfEstimator` puts it behind the loop's estimator seam (``estimator.name = "inekf"``).

Timing: after ``mj_step`` MuJoCo's ``sensordata`` holds the sample of the state the step started from
(time ``t - dt``), and its accelerometer the acceleration that carried that state to ``t``. A tick
therefore updates the filter with that sample's leg kinematics and then propagates it with that
sample's IMU over ``dt``: the estimate is for ``data.time``.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.chain_kernels import foot_covariances
from hlip.robots.cassie.closed_chain import ChainSolution, ClosedChainSolver
from hlip.robots.cassie.contact import ContactDetector
from hlip.robots.cassie.contact_momentum import MomentumContactDetector, contact_confidence
from hlip.robots.cassie.sensors import CassieSensors, SensorFrame
from hlip.robots.observation import Observation
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators.cassie_fused import FusedTick, pelvis_velocity
from hlip.sim.estimators.config import EstimatorConfig
from hlip.sim.estimators.inekf import InEKF

__all__ = ["CassieEstimator", "EstimatorConfig", "InekfEstimator", "quat_to_matrix"]

FloatArray = NDArray[np.float64]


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
        self.chain = ClosedChainSolver(model, compliant=config.loops == "compliant")
        self.contact: ContactDetector | MomentumContactDetector
        if config.contact.method == "momentum":
            self.contact = MomentumContactDetector(model, config.contact, self.chain, in_contact=True)
        else:
            self.contact = ContactDetector(model, config.contact, in_contact=True)
        self._foot_act = np.array([cst.ACTUATORS.index(cst.joint(s, cst.FOOT_JOINT)) for s in cst.SIDES])
        self.r_imu = model.site_pos[model.site(cst.IMU_SITE).id].copy()  # in the pelvis frame
        f = self.sensors.read(data)
        self.chain.solve(f.q_measured_rad, f.qd_measured_rad_s)
        self.gyro0_rad_s = f.gyro_rad_s.copy()  # the first sample's gyro (the first observation)
        R = quat_to_matrix(f.quat_wxyz)
        self.filter = InEKF(config.inekf, R, np.zeros(3), np.asarray(position_m) + R @ self.r_imu)
        self._cov = np.zeros((2, 3, 3))
        self._quat = np.zeros(4)
        self._v_pelvis = np.zeros(3)
        self.q_joints_rad = self.chain.sol.q_joints_rad
        # the tick in one compiled call (momentum detector); the stages' arrays are its state
        self.fused = FusedTick(self, data) if isinstance(self.contact, MomentumContactDetector) else None

    def tick(self, data: mujoco.MjData, joint_torques_nm: FloatArray) -> Observation:
        """One tick: the observation at ``data.time`` (call right after ``mj_step``). With the
        momentum detector the fused tick (:class:`~hlip.sim.estimators.cassie_fused.FusedTick`),
        otherwise :meth:`tick_staged`; the two give identical outputs.

        Args:
            joint_torques_nm: (nu,) the actuator torques commanded for the step just taken (joint
                side, actuator order) [N m].
        """
        if self.fused is not None:
            return self.fused.tick(data, float(data.time), joint_torques_nm)
        return self.tick_staged(data, joint_torques_nm)

    def tick_staged(self, data: mujoco.MjData, joint_torques_nm: FloatArray) -> Observation:
        """:meth:`tick` stage by stage through the Python objects (sensors, chain, detector,
        filter): the reference of the fused tick, and what the cost benchmark times per stage. Use
        either this or :meth:`tick` on one estimator, not both (the fused tick keeps its own noise
        block and flags)."""
        f = self.sensors.read(data)
        sol = self.chain.solve(f.q_measured_rad, f.qd_measured_rad_s)
        ekf = self.filter
        contact = self.detect(f, sol, joint_torques_nm)
        foot_covariances(sol.foot_jac_measured, f.var_measured_rad2, self._cov)
        k = self.contact
        if isinstance(k, MomentumContactDetector):
            contact_confidence(
                self._cov,
                k.load_n,
                k.load_held_n,
                k.at_stop,
                k.force_off,
                k.force_conf,
                k.cfg.confidence_noise_m,
            )
        ekf.update(contact, sol.foot_in_pelvis_m, self._cov)
        ekf.propagate(f.gyro_rad_s, f.accel_m_s2, self.dt_s)
        return self.observation(float(data.time), f.gyro_rad_s)

    def detect(self, f: SensorFrame, sol: ChainSolution, joint_torques_nm: FloatArray) -> NDArray[np.bool_]:
        """The contact detector's step on this tick's sample (before the filter's update: the
        momentum observer runs at the previous estimate's pelvis orientation and velocity)."""
        tau = np.asarray(joint_torques_nm, dtype=float)
        if isinstance(self.contact, MomentumContactDetector):
            R = self.filter.R
            mujoco.mju_mat2Quat(self._quat, R.ravel())
            pelvis_velocity(R, self.filter.v, f.gyro_rad_s, self.r_imu, self._v_pelvis)
            return self.contact.update(
                sol.q_joints_rad, sol.qd_joints_rad_s, self._quat, self._v_pelvis, f.gyro_rad_s, tau
            )
        return self.contact.update(sol, f.q_measured_rad, self.filter.R, tau[self._foot_act])

    def observation(self, t_s: float, gyro_rad_s: FloatArray) -> Observation:
        """The estimate as an observation: the last chain solution's joints, the filter's pelvis
        orientation, the IMU velocity moved to the pelvis origin (v_pelvis = v_imu - R (w x r_imu)) and
        the contact detector's state (the controller's touchdown reads it)."""
        sol = self.chain.sol
        R = self.filter.R
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, R.ravel())
        omega = np.array(gyro_rad_s, dtype=float)
        v = np.zeros(3)
        pelvis_velocity(R, self.filter.v, omega, self.r_imu, v)
        return Observation(
            t_s=t_s,
            q_joints_rad=sol.q_joints_rad.copy(),
            qd_joints_rad_s=sol.qd_joints_rad_s.copy(),
            quat_pelvis_wxyz=quat,
            omega_pelvis_in_pelvis_rad_s=omega,
            v_pelvis_in_world_m_s=v,
            foot_contact=self.contact.contact.copy(),
        )

    def pelvis_position_m(self) -> FloatArray:
        """Estimated pelvis origin in the world [m]."""
        return self.filter.p - self.filter.R @ self.r_imu

    def pelvis_rotation(self) -> FloatArray:
        """Estimated pelvis orientation (body to world)."""
        return self.filter.R.copy()


class InekfEstimator:
    """The ``inekf`` estimator of the loop's seam (:class:`~hlip.sim.estimators.Estimator`).

    Made with the backend it estimates (``make_estimator(config, backend)``): each tick it reads the
    backend's ``data.sensordata`` (through :class:`CassieSensors`; never ``qpos`` / ``qvel``) and the
    last command as the actuators applied it (``data.ctrl`` x gear, joint side [N m]: the foot
    torques of the step just taken, which the contact detector's impact cue uses). The backend's
    own sample (``update``'s argument) is not read. ``reset`` anchors the estimate's world frame at
    the pelvis position of the reset state (the robot's start frame) and starts from zero velocity.

    Args:
        config: The tree's ``estimator`` node (``sensors``, ``contact``, ``inekf``).
        backend: The MuJoCo backend of the run.
    """

    name = "inekf"

    def __init__(self, config: EstimatorConfig, backend: MujocoBackend) -> None:
        self.config = config
        self.backend = backend
        model = backend.model
        self._gear = model.actuator_gear[:, 0].copy()
        self._tau = np.zeros(model.nu)
        self._data = backend.data  # the backend's data is never replaced (MujocoBackend)
        self._ctrl = backend.data.ctrl  # a view, taken once
        self.core: CassieEstimator | None = None

    def reset(self, first: Observation) -> Observation:
        """A new filter on the backend's reset state; the controller's first observation."""
        d = self.backend.data
        self.core = CassieEstimator(self.backend.model, self.config, d, d.qpos[0:3].copy())
        return self.core.observation(first.t_s, self.core.gyro0_rad_s)

    def update(self, sample: Observation) -> Observation:
        """One tick after the backend's step: the estimate at ``sample.t_s`` (:meth:`sense`; the
        sample is not read)."""
        return self.sense()

    def sense(self) -> Observation:
        """One tick after the backend's step, from its data alone: the estimate at its time
        (:func:`hlip.sim.loop.run_loop` calls this instead of :meth:`update`, with no sample made)."""
        core = self.core
        if core is None:
            raise RuntimeError("InekfEstimator.update before reset")
        d = self._data
        fused = core.fused
        if fused is not None:  # the torques straight into the fused tick's buffer
            return fused.tick(d, d.time, np.multiply(self._ctrl, self._gear, out=fused.torques_nm))
        return core.tick(d, np.multiply(self._ctrl, self._gear, out=self._tau))
