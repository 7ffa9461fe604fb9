"""Touchdown and lift-off as the robot detects them: spring loads and the foot-joint torque balance,
with hysteresis; no assumption about the ground's height.

Two ground-reaction cues per leg, both from what the robot measures and commands:

* **Spring load** (quasi-static): the shin (knee) spring is measured and the heel spring is
  reconstructed from the loops (:class:`~hlip.robots.cassie.closed_chain.ClosedChainSolver`). With the
  leg at rest, the spring torques balance the foot force ``F`` through the leg Jacobian over the two
  unactuated coordinates ``u = (shin, tarsus)``:
  ``J_u^T F = k_shin q_shin e_shin + k_heel q_heel d q_heel / d q_u``; its minimum-norm solution, rotated
  to the world by the IMU orientation, gives the vertical load ``F_z`` [N].
* **Foot impact**: the foot joint's torque balance ``tau_res = I_foot qdd_foot + b_foot qd_foot - tau_foot``
  (encoder second difference of the 18-bit foot motor, the commanded foot torque; ``I_foot`` and
  ``b_foot`` from the model) is the ground reaction's moment about the ankle, which appears on the
  first tick of contact, before the springs load.

A leg is declared in contact when, after at least ``min_air_s`` in the air, ``F_z > load_on`` or
``|tau_res| > impact_on``; it is declared in the air when ``F_z < load_off`` for ``liftoff_debounce_s``.
The thresholds are fractions of the robot's weight ``m g`` (and of ``m g`` times the foot's half
length for the torque), the same for every command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip.cassie import constants as cst
from hlip.errors import InvalidParameter
from hlip.robots.cassie.closed_chain import MEASURED_JOINTS, ChainSolution

__all__ = ["ContactConfig", "ContactDetector"]

FloatArray = NDArray[np.float64]
_SHIN = MEASURED_JOINTS.index("shin")
_TARSUS = MEASURED_JOINTS.index("tarsus")
_FOOT = MEASURED_JOINTS.index("foot")


@dataclass(frozen=True)
class ContactConfig:
    """Contact-detector thresholds (fractions of the weight ``m g``; times in s).

    Attributes:
        load_on_weight: Spring-load touchdown threshold (``F_z > load_on_weight m g``).
        load_off_weight: Spring-load lift-off threshold (``F_z < load_off_weight m g``).
        impact_on_weight: Foot-impact threshold: ``|tau_res| > impact_on_weight m g l_foot`` with
            ``l_foot`` the half length of the foot capsule (toe or heel strike moment arm).
        min_air_s: Time in the air before a touchdown may be declared (debounce after lift-off).
        liftoff_debounce_s: Time below ``load_off`` before a lift-off is declared.
    """

    load_on_weight: float = 0.2
    load_off_weight: float = 0.05
    impact_on_weight: float = 0.2
    min_air_s: float = 0.1
    liftoff_debounce_s: float = 0.01

    def __post_init__(self) -> None:
        for name in (
            "load_on_weight",
            "load_off_weight",
            "impact_on_weight",
            "min_air_s",
            "liftoff_debounce_s",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise InvalidParameter(name, v, "a finite number >= 0")
        if self.load_off_weight > self.load_on_weight:
            raise InvalidParameter(
                "load_off_weight", self.load_off_weight, f"<= load_on_weight ({self.load_on_weight})"
            )


@njit(cache=True)
def _spring_loads(
    foot_jac: FloatArray,
    heel_jac: FloatArray,
    heel: FloatArray,
    q: FloatArray,
    k_shin: FloatArray,
    k_heel: FloatArray,
    up: FloatArray,
    out: FloatArray,
) -> None:
    """Per leg: ``F = J_u (J_u^T J_u)^-1 tau_u`` (minimum norm), ``out = up . F`` [N]."""
    n = foot_jac.shape[2]
    for leg in range(foot_jac.shape[0]):
        t0 = k_heel[leg] * heel[leg] * heel_jac[leg, _SHIN] + k_shin[leg] * q[n * leg + _SHIN]
        t1 = k_heel[leg] * heel[leg] * heel_jac[leg, _TARSUS]
        a00 = a01 = a11 = 0.0
        for r in range(3):
            j0, j1 = foot_jac[leg, r, _SHIN], foot_jac[leg, r, _TARSUS]
            a00 += j0 * j0
            a01 += j0 * j1
            a11 += j1 * j1
        det = a00 * a11 - a01 * a01
        x0 = (a11 * t0 - a01 * t1) / det
        x1 = (a00 * t1 - a01 * t0) / det
        s = 0.0
        for r in range(3):
            s += up[r] * (foot_jac[leg, r, _SHIN] * x0 + foot_jac[leg, r, _TARSUS] * x1)
        out[leg] = s


class ContactDetector:
    """Per-leg contact state machine (left, right).

    Args:
        model: The Cassie model (spring stiffnesses, foot inertia and damping, mass).
        config: Thresholds.
        in_contact: Initial state of both legs (standing: True).
    """

    def __init__(self, model: mujoco.MjModel, config: ContactConfig, in_contact: bool = True) -> None:
        self.cfg = config
        self.dt_s = float(model.opt.timestep)
        jid = {
            s: {n: model.joint(cst.joint(s, n)).id for n in ("shin", "heel-spring", "foot")}
            for s in cst.SIDES
        }
        self.k_shin = np.array([model.jnt_stiffness[jid[s]["shin"]] for s in cst.SIDES])
        self.k_heel = np.array([model.jnt_stiffness[jid[s]["heel-spring"]] for s in cst.SIDES])
        foot_dof = [int(model.jnt_dofadr[jid[s]["foot"]]) for s in cst.SIDES]
        d = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, d, model.key(cst.KEYFRAME_HOME).id)
        mujoco.mj_forward(model, d)
        M = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, d, M)
        self.i_foot = np.array([M[k, k] for k in foot_dof])  # incl. armature, at the keyframe
        self.b_foot = np.array([model.dof_damping[k] for k in foot_dof])
        weight = float(model.body_subtreemass[1]) * float(np.linalg.norm(model.opt.gravity))
        self.load_on = config.load_on_weight * weight
        self.load_off = config.load_off_weight * weight
        self.impact_on = config.impact_on_weight * weight * cst.FOOT_CAPSULE_HALF_LENGTH_M
        self.contact = np.full(2, in_contact)
        self._since = np.zeros(2)  # time in the current state [s]
        self._below = np.zeros(2)  # time below load_off while in contact [s]
        self._foot_hist = np.full((2, 3), np.nan)  # q_foot at k, k-1, k-2
        self._tau_hist = np.zeros((2, 2))  # commanded foot torque of the last two ticks
        self.load_n = np.zeros(2)
        self.impact_nm = np.zeros(2)

    def vertical_load_n(self, sol: ChainSolution, q_measured: FloatArray, rotation: FloatArray) -> FloatArray:
        """Quasi-static vertical ground reaction per leg from the springs [N] (world z, up > 0)."""
        out = np.zeros(2)
        _spring_loads(
            sol.foot_jac_measured, sol.heel_jac_measured, sol.heel_spring_rad,
            np.ascontiguousarray(q_measured, dtype=float), self.k_shin, self.k_heel,
            np.ascontiguousarray(rotation[2], dtype=float), out,
        )  # fmt: skip
        return out

    def update(
        self, sol: ChainSolution, q_measured: FloatArray, rotation: FloatArray, foot_torque_nm: FloatArray
    ) -> NDArray[np.bool_]:
        """Advance one tick; returns the contact flags (left, right).

        Args:
            sol: This tick's closed-chain solution.
            q_measured: (14,) measured joints (sensor frame).
            rotation: IMU orientation (body to world), (3, 3).
            foot_torque_nm: (2,) foot torques commanded for the tick that just ended [N m].
        """
        dt, cfg = self.dt_s, self.cfg
        n = len(MEASURED_JOINTS)
        self.load_n = self.vertical_load_n(sol, q_measured, rotation)
        h = self._foot_hist
        h[:, 2] = h[:, 1]
        h[:, 1] = h[:, 0]
        h[:, 0] = [q_measured[_FOOT], q_measured[n + _FOOT]]
        th = self._tau_hist
        th[:, 1] = th[:, 0]
        th[:, 0] = foot_torque_nm
        if np.all(np.isfinite(h)):
            acc = (h[:, 0] - 2.0 * h[:, 1] + h[:, 2]) / (dt * dt)
            vel = (h[:, 0] - h[:, 1]) / dt
            self.impact_nm = self.i_foot * acc + self.b_foot * vel - 0.5 * (th[:, 0] + th[:, 1])
        for leg in range(2):
            self._since[leg] += dt
            if self.contact[leg]:
                self._below[leg] = self._below[leg] + dt if self.load_n[leg] < self.load_off else 0.0
                if self._below[leg] >= cfg.liftoff_debounce_s:
                    self.contact[leg] = False
                    self._since[leg] = 0.0
            elif self._since[leg] >= cfg.min_air_s and (
                self.load_n[leg] > self.load_on or abs(self.impact_nm[leg]) > self.impact_on
            ):
                self.contact[leg] = True
                self._since[leg] = 0.0
                self._below[leg] = 0.0
        return self.contact
