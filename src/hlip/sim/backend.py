"""Simulator backends behind one interface (upkie style): ``reset() -> Observation``,
``step(torques) -> Observation``, ``observe() -> Observation``.

:class:`MujocoBackend` simulates the Menagerie model as shipped (compliant springs, the four
``connect`` loop closures, 0.5 ms timestep). Torques are joint-side [N m]; they are converted to the
motor-side ``ctrl`` through the gear and clipped to ``ctrlrange`` (joint-side limit = ctrlrange x gear).

Per tick the torque conversion and the sample are one compiled call each (:func:`_ctrl_into`,
:func:`_sample_into`: the same floats as numpy's ``divide`` / ``maximum`` / ``minimum`` and the
copies with the quaternion's normalisation; issue 12, docs/cassie.md *Performance*, tenth round).
"""

from __future__ import annotations

import math
from typing import Protocol

import mujoco
import numpy as np
from numba import njit, types
from numba.extending import intrinsic
from numpy.typing import ArrayLike, NDArray

from hlip import numba_cache
from hlip.robots.cassie import spec as cst
from hlip.robots.observation import Observation

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = ["Backend", "MujocoBackend"]

FloatArray = NDArray[np.float64]
_new = object.__new__  # (the sample built without the frozen dataclass's __init__, see observe)


@intrinsic
def _fma(typingctx, a, b, c):  # pragma: no cover (compiled)
    """``a * b + c`` rounded once (LLVM's ``fma``; exact on every CPU, in software where it has none)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return sig, codegen


# (explicit signatures: another argument type raises TypeError instead of compiling a variant)
@njit("void(float64[:], float64[:], float64[:], float64[:], float64[:])", cache=True)
def _ctrl_into(tau, gear, lo, hi, ctrl):  # pragma: no cover (compiled)
    """``ctrl = min(max(tau / gear, lo), hi)`` elementwise: numpy's ``divide``, ``maximum``,
    ``minimum`` (a NaN torque stays NaN, as there)."""
    n = gear.shape[0]
    if tau.shape[0] != n:
        raise ValueError("torques_nm: one torque per actuator expected")
    for i in range(n):
        c = tau[i] / gear[i]
        if c < lo[i]:  # (a NaN compares false: kept, as numpy's maximum / minimum propagate it)
            c = lo[i]
        if c > hi[i]:
            c = hi[i]
        ctrl[i] = c


@njit("void(float64[:], float64[:], float64[:], int64, int64, float64[:])", cache=True)
def _sample_into(qpos, qvel, sensordata, adr_quat, adr_gyro, out):  # pragma: no cover (compiled)
    """One sample into ``out``: the leg joints' positions ``qpos[7:]`` and velocities ``qvel[6:]``,
    the IMU's quaternion normalised, its gyro, the pelvis velocity ``qvel[0:3]``. The norm is
    accumulated as ``w^2``, then one fused multiply-add per component, in order (the order of
    OpenBLAS's Haswell ``ddot``, so numpy's ``q @ q`` bit for bit where numpy's OpenBLAS picks that
    kernel; within 2 ulp of it and of the exact norm elsewhere: tests/test_backend_sample.py), the
    division as numpy's."""
    nq, nv = qpos.shape[0] - 7, qvel.shape[0] - 6
    for i in range(nq):
        out[i] = qpos[7 + i]
    for i in range(nv):
        out[nq + i] = qvel[6 + i]
    q = adr_quat
    w, x, y, z = sensordata[q], sensordata[q + 1], sensordata[q + 2], sensordata[q + 3]
    s = math.sqrt(_fma(z, z, _fma(y, y, _fma(x, x, w * w))))  # type: ignore[call-arg]
    o = nq + nv
    out[o], out[o + 1], out[o + 2], out[o + 3] = w / s, x / s, y / s, z / s
    for i in range(3):
        out[o + 4 + i] = sensordata[adr_gyro + i]
        out[o + 7 + i] = qvel[i]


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
        self._qpos, self._qvel, self._sensordata = d.qpos, d.qvel, d.sensordata
        self._iq, self._iv = int(self._adr_quat), int(self._adr_gyro)
        # the sample's layout in its one buffer (observe): q, qd, quat, gyro, v_pelvis
        o1 = model.nq - 7
        o2 = o1 + model.nv - 6
        self._n_sample, self._o1, self._o2, self._o3, self._o4 = o2 + 10, o1, o2, o2 + 4, o2 + 7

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
        self._set_ctrl(torques_nm)
        mujoco.mj_step(self.model, self.data)
        return self.observe()

    def advance(self, torques_nm: ArrayLike) -> None:
        """:meth:`step` without the sample: for an estimator that reads the simulation's
        ``sensordata`` itself (:func:`hlip.sim.loop.run_loop` uses it then; the sample, one
        compiled call and its object, costs about 1.7 us a tick)."""
        self._set_ctrl(torques_nm)
        mujoco.mj_step(self.model, self.data)

    def _set_ctrl(self, torques_nm: ArrayLike) -> None:
        """``data.ctrl`` from joint-side torques [N m]: divided by the gear, clipped to
        ``ctrlrange`` (one compiled call, :func:`_ctrl_into`, for a float64 vector; numpy's
        ``divide`` / ``maximum`` / ``minimum``, the same floats, for anything else)."""
        if type(torques_nm) is np.ndarray:
            try:
                _ctrl_into(torques_nm, self._gear, self._ctrl_lo, self._ctrl_hi, self._ctrl)
                return
            except TypeError:  # another dtype or dimension: numpy's rules below
                pass
        ctrl = np.divide(torques_nm, self._gear, out=self._ctrl_buf)
        np.minimum(np.maximum(ctrl, self._ctrl_lo, out=ctrl), self._ctrl_hi, out=self._ctrl)

    def observe(self) -> Observation:
        """Sensor sample of the current state (see :class:`Observation` for what is measured).

        Its arrays are views of one buffer of its own, filled by one compiled call
        (:func:`_sample_into`: the copies of ``qpos[7:]``, ``qvel[6:]``, the IMU's quaternion
        normalised, its gyro and ``qvel[0:3]``; a fresh buffer per sample, so a sample kept by a
        caller never changes)."""
        buf = np.empty(self._n_sample)
        _sample_into(self._qpos, self._qvel, self._sensordata, self._iq, self._iv, buf)
        o1, o2, o3, o4 = self._o1, self._o2, self._o3, self._o4
        obs = _new(Observation)  # (the frozen dataclass's fields set at once: its __init__ ~0.5 us)
        obs.__dict__.update(
            t_s=self.data.time,
            q_joints_rad=buf[:o1],
            qd_joints_rad_s=buf[o1:o2],
            quat_pelvis_wxyz=buf[o2:o3],
            omega_pelvis_in_pelvis_rad_s=buf[o3:o4],
            v_pelvis_in_world_m_s=buf[o4:],
            foot_contact=None,
        )
        return obs

    # Ground truth for logging (never passed to the controller).
    def com_in_world_m(self) -> FloatArray:
        """Whole-robot COM position [m] (logging only)."""
        return self.data.subtree_com[1].copy()

    def com_velocity_in_world_m_s(self) -> FloatArray:
        """Whole-robot COM velocity [m/s] (logging only), from the COM Jacobian."""
        jac = self._jac_com
        mujoco.mj_jacSubtreeCom(self.model, self.data, jac, 1)
        return jac @ self.data.qvel
