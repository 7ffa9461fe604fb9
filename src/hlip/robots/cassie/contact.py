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
from typing import Literal

import mujoco
import numpy as np
from numba import njit
from numpy.typing import NDArray

from hlip import numba_cache
from hlip.errors import InvalidParameter
from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.closed_chain import MEASURED_JOINTS, ChainSolution

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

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
        liftoff_debounce_s: Time below ``load_off`` (``force_off``) before a lift-off is declared.
        method: ``"spring"`` (this module's spring-load and foot-impact cues) or ``"momentum"``
            (:class:`~hlip.robots.cassie.contact_momentum.MomentumContactDetector`: the foot load from
            a generalized-momentum observer).
        force_on_weight: Momentum detector: touchdown when the foot's vertical load estimate exceeds
            ``force_on_weight m g``.
        force_off_weight: Momentum detector: lift-off when it stays below ``force_off_weight m g``.
        force_liftoff_debounce_s: Momentum detector: time below ``force_off`` before a lift-off [s].
        observer_bandwidth_hz: Momentum observer gain ``K = 2 pi f`` of each stage [Hz].
        observer_order: Number of first-order observer stages on the inertial term (1: De Luca's
            observer; each further stage filters the previous one's output with the same ``K``).
        observer_torque_path: Momentum detector, where the commanded torque enters: "filtered"
            (``r_0 = i - tau``: the command passes the stages with the acceleration it causes, so a
            step of it on a foot in the air reads as no load), "direct" (``s - tau`` at once, ``H[i]``:
            right for a foot held by the ground, where the torque goes into the ground, but a step of
            the command in the air reads as a load for the stages' lag) or "by_contact" (default: the
            touchdown test, on a foot in the air, reads the filtered form; the lift-off test, on a
            held foot, the direct form; docs/estimation.md).
        stop_margin_rad: A leg's joint counts as at its stop within this margin of its range [rad].
        force_stop_weight: Momentum detector: touchdown threshold (times ``m g``) while a joint of
            the leg is at its stop, whose torque the 7-row fit reads as ground reaction.
        confidence_load_weight: Momentum detector, the filter's trust in a contact: a foot whose
            load ``F`` (the lower of the two forms') is below ``confidence_load_weight m g`` enters
            the InEKF's contact update with its kinematic covariance plus
            ``(confidence_noise_m (1 - w))^2 I``,
            ``w = clip((F - force_off) / (confidence_load - force_off), 0, 1)`` (a light or doubtful
            contact, e.g. a touchdown on a swinging foot, anchors the filter loosely; ``w = 0`` while
            a joint of the leg is at its stop, whose torque is in the load reading).
        confidence_noise_m: The added contact-position std at zero confidence [m] (0: off).
    """

    load_on_weight: float = 0.2
    load_off_weight: float = 0.05
    impact_on_weight: float = 0.2
    min_air_s: float = 0.1
    liftoff_debounce_s: float = 0.01
    method: Literal["spring", "momentum"] = "momentum"
    force_on_weight: float = 0.2
    force_off_weight: float = 0.1
    force_stop_weight: float = 0.5
    force_liftoff_debounce_s: float = 0.002
    observer_bandwidth_hz: float = 120.0
    observer_order: int = 3
    observer_torque_path: Literal["direct", "filtered", "by_contact"] = "by_contact"
    stop_margin_rad: float = 0.01
    confidence_load_weight: float = 0.5
    confidence_noise_m: float = 0.05

    def __post_init__(self) -> None:
        if self.method not in ("spring", "momentum"):
            raise InvalidParameter("contact.method", self.method, "'spring' or 'momentum'")
        for name in (
            "load_on_weight",
            "load_off_weight",
            "impact_on_weight",
            "min_air_s",
            "liftoff_debounce_s",
            "force_on_weight",
            "force_off_weight",
            "force_stop_weight",
            "force_liftoff_debounce_s",
            "observer_bandwidth_hz",
            "stop_margin_rad",
            "confidence_load_weight",
            "confidence_noise_m",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise InvalidParameter(name, v, "a finite number >= 0")
        if self.load_off_weight > self.load_on_weight:
            raise InvalidParameter(
                "load_off_weight", self.load_off_weight, f"<= load_on_weight ({self.load_on_weight})"
            )
        if self.force_off_weight > self.force_on_weight:
            raise InvalidParameter(
                "force_off_weight", self.force_off_weight, f"<= force_on_weight ({self.force_on_weight})"
            )
        if self.confidence_noise_m > 0 and self.confidence_load_weight <= self.force_off_weight:
            raise InvalidParameter(
                "confidence_load_weight",
                self.confidence_load_weight,
                f"> force_off_weight ({self.force_off_weight})",
            )
        if not (isinstance(self.observer_order, int) and 1 <= self.observer_order <= 5):
            raise InvalidParameter("observer_order", self.observer_order, "an integer in [1, 5]")
        if self.observer_torque_path not in ("direct", "filtered", "by_contact"):
            raise InvalidParameter(
                "observer_torque_path", self.observer_torque_path, "'direct', 'filtered' or 'by_contact'"
            )
        if self.observer_bandwidth_hz <= 0:
            raise InvalidParameter("observer_bandwidth_hz", self.observer_bandwidth_hz, "a finite number > 0")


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


@njit(cache=True)
def _detector_step(
    foot_jac: FloatArray,
    heel_jac: FloatArray,
    heel: FloatArray,
    q: FloatArray,
    k_shin: FloatArray,
    k_heel: FloatArray,
    up: FloatArray,
    tau_foot: FloatArray,
    i_foot: FloatArray,
    b_foot: FloatArray,
    hist: FloatArray,
    tau_hist: FloatArray,
    state: FloatArray,
    dt: float,
    params: FloatArray,
    load: FloatArray,
    impact: FloatArray,
    contact: NDArray[np.bool_],
) -> None:
    """One tick of both legs' state machines (see the module docstring); ``params`` = (load_on,
    load_off, impact_on, min_air_s, liftoff_debounce_s); ``state[leg]`` = (time in state, time below
    load_off, samples seen)."""
    _spring_loads(foot_jac, heel_jac, heel, q, k_shin, k_heel, up, load)
    n = foot_jac.shape[2]
    load_on, load_off, impact_on, min_air, debounce = params[0], params[1], params[2], params[3], params[4]
    for leg in range(2):
        hist[leg, 2] = hist[leg, 1]
        hist[leg, 1] = hist[leg, 0]
        hist[leg, 0] = q[n * leg + _FOOT]
        tau_hist[leg, 1] = tau_hist[leg, 0]
        tau_hist[leg, 0] = tau_foot[leg]
        state[leg, 2] += 1.0
        if state[leg, 2] >= 3.0:
            acc = (hist[leg, 0] - 2.0 * hist[leg, 1] + hist[leg, 2]) / (dt * dt)
            vel = (hist[leg, 0] - hist[leg, 1]) / dt
            impact[leg] = i_foot[leg] * acc + b_foot[leg] * vel - 0.5 * (tau_hist[leg, 0] + tau_hist[leg, 1])
        state[leg, 0] += dt
        if contact[leg]:
            state[leg, 1] = state[leg, 1] + dt if load[leg] < load_off else 0.0
            if state[leg, 1] >= debounce:
                contact[leg] = False
                state[leg, 0] = 0.0
        elif state[leg, 0] >= min_air and (load[leg] > load_on or abs(impact[leg]) > impact_on):
            contact[leg] = True
            state[leg, 0] = 0.0
            state[leg, 1] = 0.0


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
        # per leg: time in the current state [s], time below load_off while in contact [s], samples
        self._state = np.zeros((2, 3))
        self._foot_hist = np.zeros((2, 3))  # q_foot at k, k-1, k-2
        self._tau_hist = np.zeros((2, 2))  # commanded foot torque of the last two ticks
        self._params = np.array(
            [self.load_on, self.load_off, self.impact_on, config.min_air_s, config.liftoff_debounce_s]
        )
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
        _detector_step(
            sol.foot_jac_measured, sol.heel_jac_measured, sol.heel_spring_rad,
            np.ascontiguousarray(q_measured, dtype=float), self.k_shin, self.k_heel,
            np.ascontiguousarray(rotation[2], dtype=float), np.ascontiguousarray(foot_torque_nm, dtype=float),
            self.i_foot, self.b_foot, self._foot_hist, self._tau_hist, self._state, self.dt_s,
            self._params, self.load_n, self.impact_nm, self.contact,
        )  # fmt: skip
        return self.contact
