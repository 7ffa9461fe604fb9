"""Simulator backends behind one interface (upkie style): ``reset() -> Observation``,
``step(torques) -> Observation``, ``observe() -> Observation``.

:class:`MujocoBackend` simulates the Menagerie model as shipped (compliant springs, the four
``connect`` loop closures, 0.5 ms timestep). Torques are joint-side [N m]; they are converted to the
motor-side ``ctrl`` through the gear and clipped to ``ctrlrange`` (joint-side limit = ctrlrange x gear).
"""

from __future__ import annotations

import math
from typing import Protocol

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from hlip.robots.cassie import spec as cst
from hlip.robots.observation import Observation

__all__ = ["Backend", "MujocoBackend"]

FloatArray = NDArray[np.float64]


class Backend(Protocol):
    """A simulator or a robot: reset, apply torques for one tick, observe."""

    dt_s: float

    def reset(self) -> Observation: ...

    def step(self, torques_nm: ArrayLike) -> Observation: ...

    def observe(self) -> Observation: ...


class MujocoBackend:
    """MuJoCo simulation of Cassie.

    Args:
        model: The compiled model (``hlip.robots.cassie.load_model()``); not modified.
        keyframe: Initial keyframe name (``home``); the pelvis is lowered so that the lower foot
            capsule touches the floor.
    """

    def __init__(self, model: mujoco.MjModel, keyframe: str = cst.KEYFRAME_HOME) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.dt_s = float(model.opt.timestep)
        self._key = model.key(keyframe).id
        self._gear = model.actuator_gear[:, 0].copy()
        self._ctrl_lo = model.actuator_ctrlrange[:, 0].copy()
        self._ctrl_hi = model.actuator_ctrlrange[:, 1].copy()
        self._adr_quat = model.sensor_adr[model.sensor(cst.SENSOR_PELVIS_QUAT).id]
        self._adr_gyro = model.sensor_adr[model.sensor(cst.SENSOR_PELVIS_GYRO).id]
        self._foot_geoms = [cst.foot_collision_geom(model, s) for s in cst.SIDES]
        self.n_substeps = 1
        self._jac_com = np.zeros((3, model.nv))
        # views of the MjData arrays read every tick (an attribute access builds a new view, ~0.5
        # us); self.data is never replaced, so they stay valid
        d = self.data
        self._quat = d.sensordata[self._adr_quat : self._adr_quat + 4]
        self._gyro = d.sensordata[self._adr_gyro : self._adr_gyro + 3]
        self._q_joints, self._qd_joints, self._v_pelvis = d.qpos[7:], d.qvel[6:], d.qvel[0:3]
        self._ctrl = d.ctrl
        self._ctrl_buf = np.zeros(model.nu)

    def reset(self) -> Observation:
        """Keyframe ``home`` with the feet put on the floor; returns the first observation."""
        m, d = self.model, self.data
        mujoco.mj_resetDataKeyframe(m, d, self._key)
        mujoco.mj_forward(m, d)
        z_min = min(float(d.geom_xpos[g, 2]) for g in self._foot_geoms) - cst.FOOT_CAPSULE_RADIUS_M
        d.qpos[2] -= z_min
        mujoco.mj_forward(m, d)
        return self.observe()

    def step(self, torques_nm: ArrayLike) -> Observation:
        """Apply joint-side torques [N m] (clipped to the limits) for one timestep (:meth:`advance`,
        inlined: one call less a tick), then the sample."""
        ctrl = np.divide(torques_nm, self._gear, out=self._ctrl_buf)
        np.minimum(np.maximum(ctrl, self._ctrl_lo, out=ctrl), self._ctrl_hi, out=self._ctrl)
        mujoco.mj_step(self.model, self.data)
        return self.observe()

    def advance(self, torques_nm: ArrayLike) -> None:
        """:meth:`step` without the sample: for an estimator that reads the simulation's
        ``sensordata`` itself (:func:`hlip.sim.loop.run_loop` uses it then; the sample's five
        copies cost about 6 us a tick)."""
        ctrl = np.divide(torques_nm, self._gear, out=self._ctrl_buf)
        np.minimum(np.maximum(ctrl, self._ctrl_lo, out=ctrl), self._ctrl_hi, out=self._ctrl)
        mujoco.mj_step(self.model, self.data)

    def observe(self) -> Observation:
        """Sensor sample of the current state (see :class:`Observation` for what is measured)."""
        quat = self._quat.copy()
        quat /= math.sqrt(float(quat @ quat))
        return Observation(
            t_s=float(self.data.time),
            q_joints_rad=self._q_joints.copy(),
            qd_joints_rad_s=self._qd_joints.copy(),
            quat_pelvis_wxyz=quat,
            omega_pelvis_in_pelvis_rad_s=self._gyro.copy(),
            v_pelvis_in_world_m_s=self._v_pelvis.copy(),
        )

    # Ground truth for logging (never passed to the controller).
    def com_in_world_m(self) -> FloatArray:
        """Whole-robot COM position [m] (logging only)."""
        return self.data.subtree_com[1].copy()

    def com_velocity_in_world_m_s(self) -> FloatArray:
        """Whole-robot COM velocity [m/s] (logging only), from the COM Jacobian."""
        jac = self._jac_com
        mujoco.mj_jacSubtreeCom(self.model, self.data, jac, 1)
        return jac @ self.data.qvel
