"""The aSLIP leg spring identified from the Cassie model (the authors' "leg spring approximation").

The aSLIP of Xiong & Ames (IROS 2019, Sec. III) has a prismatic leg spring whose stiffness and damping
depend on the leg length ``L``.  On Cassie, the leg's compliance comes from two leaf springs, the shin
(knee) spring and the heel spring, seen through the closed-chain kinematics of the leg (the achilles
rod and the plantar rod close two loops).  This module identifies ``K(L)`` and ``D(L)`` from the MuJoCo
model at run time and fits polynomials in ``L`` that the aSLIP dynamics evaluate, also on CasADi symbols.

Leg length (definition used throughout, see ``docs/leg_spring.md``)
    Left leg, hip roll and hip yaw at 0, springs undeflected (shin = heel-spring = 0), both loops closed.
    The *foot point* is the midpoint of the foot's toe and heel contact points when the foot is flat:
    the centre of the foot capsule moved by its radius away from the hip.  The foot joint is set so that
    the foot capsule axis is perpendicular to the leg (a vertical leg stands on a flat foot); the knee
    motor sets the leg length.  ``L`` is the distance from the hip-pitch joint axis to the foot point,
    measured in the leg's sagittal plane (the plane normal to the hip-pitch axis).

Stiffness
    With the actuated joints (hip pitch, knee, foot) held fixed, the leg has two elastic coordinates,
    the shin spring ``q_s`` and the heel spring ``q_h``; every other passive joint (achilles-rod ball,
    tarsus, foot crank, plantar rod) follows from the loop closure.  With ``a_j = dr/dq_j`` the
    derivative of the leg length along the constraint manifold, a force ``F`` along the leg loads the
    springs with ``tau_j = a_j F``, so the leg compliance is ``c = sum_j a_j**2 / k_j`` and the leg
    stiffness ``K = 1/c`` [N/m] (linearised about the undeflected springs; gravity and link masses play
    no part: the aSLIP leg is massless).

Damping
    The model's joint damping (0.1 N m s/rad on the shin, 0.1 on the tarsus, 0.01 on the achilles ball,
    none on the heel spring) acts in parallel on the moving joints.  Its low-frequency equivalent along
    the leg is ``D_model = K**2 * a K^-1 B K^-1 a^T`` [N s/m], with ``B`` the damping matrix reduced onto
    the two spring coordinates.  It is tiny (a few N s/m at most), so the aSLIP's damping is a *modelling
    choice*: ``D(L) = 2 zeta sqrt(K(L) m)`` with ``m`` the robot's total mass and ``zeta`` the leg mode's
    damping ratio (default 0.1, the ratio of the authors' later constant leg: 100 N s/m on 8000 N/m with
    32 kg).  The identified model damping stays available as :attr:`LegSpringFit.model_spring`.

Validation
    :func:`leg_compliance_static` and :func:`leg_damping_static` recompute ``K`` and ``D_model`` from
    MuJoCo's own static equilibria (``qfrc_spring``, equality rows ``efc_J``/``efc_pos``, ``mj_applyFT``,
    ``qfrc_damper``), independently of the formulas above.  ``identify_leg_spring(load=...)`` fits the
    secant stiffness under a finite load instead (the leg softens with deflection).

Size: about 790 lines, over the ~600 guideline: the closed-chain leg model, the sampling along the
constraint manifold, the polynomial fits and the two independent static validations are one
identification pipeline whose parts share the private leg model (``_Leg``); splitting them would
export that model only to re-import it.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Final, TypeVar

import mujoco
import numpy as np
from numpy.typing import NDArray

from hlip.aslip.model import ASLIPParams
from hlip.aslip.walking import default_params
from hlip.errors import InvalidParameter, ModelLoadError
from hlip.robots.cassie.spec import FOOT_BODY, HIP_PITCH_BODY, KEYFRAME_HOME, Side, body, joint

__all__ = [
    "DEFAULT_DAMPING_RATIO",
    "DEFAULT_L_RANGE",
    "LEG_LENGTH_DEFINITION",
    "SPRINGS",
    "LegSample",
    "LegSpring",
    "LegSpringFit",
    "cassie_aslip_params",
    "identify_leg_spring",
    "leg_compliance_static",
    "leg_damping_static",
    "sample_leg",
    "static_leg_length",
]

# --- local, private Cassie names (joints of one leg not yet exported as constants; see LEG_JOINTS) ---
_SIDE: Final[Side] = "left"
_HIP_ROLL: Final = "hip-roll"
_HIP_YAW: Final = "hip-yaw"
_HIP_PITCH: Final = "hip-pitch"
_KNEE: Final = "knee"
_FOOT: Final = "foot"
_TARSUS: Final = "tarsus"
_SPRING_JOINTS: Final = ("shin", "heel-spring")  # elastic coordinates, in this order
_DEPENDENT_JOINTS: Final = ("achilles-rod", "tarsus", "foot-crank", "plantar-rod")  # follow the loops
# Bodies whose `connect` equalities close the leg's loops (achilles rod -> heel spring, plantar rod -> foot).
_LOOP_BODIES: Final = ("achilles-rod", "plantar-rod")

DEFAULT_L_RANGE: Final = (0.5, 1.0)
"""Leg-length range [m] identified by default (the knee's travel gives about 0.32-1.03 m)."""
DEFAULT_DAMPING_RATIO: Final = 0.1
"""Damping ratio of the leg's spring-mass mode used for the aSLIP damping (modelling choice)."""

LEG_LENGTH_DEFINITION: Final = (
    "L = distance in the leg's sagittal plane (normal to the hip-pitch axis) from the hip-pitch joint "
    "axis to the foot point, the midpoint of the toe and heel contact points of the flat foot (foot "
    "capsule centre + capsule radius away from the hip); left leg, hip roll/yaw 0, springs undeflected, "
    "loops closed, foot joint set so that the foot capsule is perpendicular to the leg, knee sets L."
)

T = TypeVar("T")


def _horner(coeffs: Sequence[float], x: T) -> T:
    """``sum_i coeffs[i] * x**i`` by Horner's rule, plain arithmetic only (floats, arrays, CasADi)."""
    acc: Any = 0.0
    for c in reversed(coeffs):
        acc = acc * x + c
    result: T = acc
    return result


@dataclass(frozen=True)
class LegSpring:
    """Leg-length dependent leg spring of the aSLIP: ``F = K(L) s + D(L) s_dot``.

    ``s`` is the spring compression [m] (rest length minus actual length), ``L`` the actuated (rest) leg
    length [m].  Stiffness and damping are polynomials in the normalised length
    ``x = (L - L_center) / L_scale`` with coefficients in *ascending* powers:
    ``K(L) = k[0] + k[1] x + k[2] x**2 + ...`` (``L_center`` 0 and ``L_scale`` 1 give plain powers of
    ``L``; the fit uses the centre and half-width of its range, which keeps the coefficients well
    conditioned).  Evaluation uses Horner's rule with plain arithmetic, so
    ``L`` may be a float, a numpy array or a CasADi ``SX``/``MX`` expression.  No range check is done on
    evaluation (symbols cannot be checked); ``L_range`` says where the fit is valid.

    Attributes:
        stiffness_coeffs: Coefficients of ``K`` in powers of ``x`` [N/m].
        damping_coeffs: Coefficients of ``D`` in powers of ``x`` [N s/m].
        L_range: ``(L_min, L_max)`` [m] where the polynomials were fitted.
        L_center: Centre of the normalisation [m].
        L_scale: Scale of the normalisation [m] (positive).
    """

    stiffness_coeffs: tuple[float, ...]
    damping_coeffs: tuple[float, ...]
    L_range: tuple[float, float] = (0.0, math.inf)
    L_center: float = 0.0
    L_scale: float = 1.0

    def __post_init__(self) -> None:
        if not self.stiffness_coeffs or not self.damping_coeffs:
            raise ValueError("LegSpring needs at least one stiffness and one damping coefficient")
        object.__setattr__(self, "stiffness_coeffs", tuple(float(c) for c in self.stiffness_coeffs))
        object.__setattr__(self, "damping_coeffs", tuple(float(c) for c in self.damping_coeffs))
        lo, hi = (float(v) for v in self.L_range)
        if not lo < hi:
            raise ValueError(f"L_range must be increasing, got {self.L_range}")
        object.__setattr__(self, "L_range", (lo, hi))
        if not (math.isfinite(self.L_scale) and self.L_scale > 0):
            raise ValueError(f"L_scale must be positive, got {self.L_scale}")
        object.__setattr__(self, "L_center", float(self.L_center))
        object.__setattr__(self, "L_scale", float(self.L_scale))

    def _x(self, L: T) -> T:
        if self.L_center == 0.0 and self.L_scale == 1.0:
            return L
        v: Any = L
        x: T = (v - self.L_center) * (1.0 / self.L_scale)
        return x

    @classmethod
    def constant(cls, k: float, d: float) -> LegSpring:
        """A leg spring of constant stiffness ``k`` [N/m] and damping ``d`` [N s/m], valid for every L."""
        return cls((float(k),), (float(d),))

    def stiffness(self, L: T) -> T:
        """Leg stiffness ``K(L)`` [N/m] at leg length ``L`` [m] (float, array or CasADi symbol)."""
        return _horner(self.stiffness_coeffs, self._x(L))

    def damping(self, L: T) -> T:
        """Leg damping ``D(L)`` [N s/m] at leg length ``L`` [m] (float, array or CasADi symbol)."""
        return _horner(self.damping_coeffs, self._x(L))

    def force(self, L: T, s: Any, s_dot: Any) -> T:
        """Spring force along the leg [N], positive pushing the mass away from the foot."""
        k: Any = self.stiffness(L)
        result: T = k * s + self.damping(L) * s_dot
        return result


FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class LegSpringFit:
    """Result of :func:`identify_leg_spring`.

    Attributes:
        spring: The aSLIP leg spring: fitted ``K(L)`` and the chosen damping ``2 zeta sqrt(K m)``.
        model_spring: Same stiffness, damping fitted to the model's own joint damping (``D_model``).
        mass: Total mass of the model [kg] (sum of the body masses).
        damping_ratio: ``zeta`` used for ``spring.damping``.
        L: Sampled leg lengths [m].
        K: Leg stiffness at the samples [N/m] (the values fitted: linearised, or secant under ``load``).
        K_linear: Linearised leg stiffness about the undeflected springs at the samples [N/m].
        D_model: Model joint damping seen along the leg at the samples [N s/m].
        D: Chosen aSLIP damping at the samples [N s/m].
        knee: Knee joint angle at the samples [rad].
        foot: Foot joint angle at the samples (flat foot) [rad].
        ratio_shin: Share of the compliance due to the shin spring (the rest is the heel spring) [-].
        stiffness_degree: Polynomial degree chosen for ``K`` (by held-out error).
        damping_degree: Polynomial degree chosen for ``D``.
        model_damping_degree: Polynomial degree chosen for ``D_model``.
        stiffness_residual: Max relative error of the ``K`` fit over the samples [-].
        damping_residual: Max relative error of the ``D`` fit over the samples [-].
        model_damping_residual: Max relative error of the ``D_model`` fit over the samples [-].
        stiffness_heldout: Held-out max relative error of the chosen ``K`` degree [-].
        load: ``None`` for the linearised stiffness, else the compressive load [N] of the secant one.
        definition: The leg-length definition (text).
    """

    spring: LegSpring
    model_spring: LegSpring
    mass: float
    damping_ratio: float
    L: FloatArray
    K: FloatArray
    K_linear: FloatArray
    D_model: FloatArray
    D: FloatArray
    knee: FloatArray
    foot: FloatArray
    ratio_shin: FloatArray
    stiffness_degree: int
    damping_degree: int
    model_damping_degree: int
    stiffness_residual: float
    damping_residual: float
    model_damping_residual: float
    stiffness_heldout: float
    load: float | None = None
    definition: str = field(default=LEG_LENGTH_DEFINITION)


@dataclass(frozen=True)
class LegSample:
    """The leg at one knee angle (springs undeflected, loops closed, foot flat).

    Attributes:
        knee: Knee angle [rad]. foot: Foot angle [rad]. L: Leg length [m].
        a: ``dr/dq`` of the leg length w.r.t. the (shin, heel-spring) coordinates along the loops [m/rad].
        K: Leg stiffness [N/m]. D_model: Model damping along the leg [N s/m].
        qpos: The full configuration (for validation and plots).
    """

    knee: float
    foot: float
    L: float
    a: FloatArray
    K: float
    D_model: float
    qpos: FloatArray


class _Leg:
    """Kinematics of one Cassie leg on a private MjData (indices, loop closure, leg length, Jacobians)."""

    def __init__(self, model: mujoco.MjModel, side: Side = _SIDE) -> None:
        self.m = model
        self.d = mujoco.MjData(model)
        key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, KEYFRAME_HOME)
        if key >= 0:
            mujoco.mj_resetDataKeyframe(model, self.d, key)

        def jid(name: str) -> int:
            i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint(side, name))
            if i < 0:
                raise ValueError(f"joint {joint(side, name)!r} not in the model")
            return int(i)

        def bid(name: str) -> int:
            i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body(side, name))
            if i < 0:
                raise ValueError(f"body {body(side, name)!r} not in the model")
            return int(i)

        def dofs(name: str) -> list[int]:
            j = jid(name)
            n = {0: 6, 1: 3}.get(int(model.jnt_type[j]), 1)
            a = int(model.jnt_dofadr[j])
            return list(range(a, a + n))

        self.q_roll = int(model.jnt_qposadr[jid(_HIP_ROLL)])
        self.q_yaw = int(model.jnt_qposadr[jid(_HIP_YAW)])
        self.q_knee = int(model.jnt_qposadr[jid(_KNEE)])
        self.q_foot = int(model.jnt_qposadr[jid(_FOOT)])
        self.q_tarsus = int(model.jnt_qposadr[jid(_TARSUS)])
        self.tarsus_range = tuple(float(v) for v in model.jnt_range[jid(_TARSUS)])
        self.foot_range = tuple(float(v) for v in model.jnt_range[jid(_FOOT)])
        self.knee_range = tuple(float(v) for v in model.jnt_range[jid(_KNEE)])
        self.hip_joint = jid(_HIP_PITCH)
        self.hip_body = bid(HIP_PITCH_BODY)
        self.foot_body = bid(FOOT_BODY)
        self.spring_q = [int(model.jnt_qposadr[jid(n)]) for n in _SPRING_JOINTS]
        self.spring_ref = np.array([model.qpos_spring[q] for q in self.spring_q])
        self.spring_dofs = [dofs(n)[0] for n in _SPRING_JOINTS]
        self.spring_k = np.array([model.jnt_stiffness[jid(n)] for n in _SPRING_JOINTS], dtype=float)
        self.dep_dofs = [i for n in _DEPENDENT_JOINTS for i in dofs(n)]
        self.passive_dofs = self.spring_dofs + self.dep_dofs
        # The loop-closing `connect` equalities of this leg (body1 = achilles rod / plantar rod).
        loop_bodies = {bid(n) for n in _LOOP_BODIES}
        self.eqs = [
            e
            for e in range(model.neq)
            if model.eq_type[e] == mujoco.mjtEq.mjEQ_CONNECT
            and model.eq_objtype[e] == mujoco.mjtObj.mjOBJ_BODY
            and int(model.eq_obj1id[e]) in loop_bodies
        ]
        if len(self.eqs) != 2:
            raise ValueError(f"expected 2 loop-closing connect equalities on the {side} leg")
        # The foot capsule (the contact geometry of the foot).
        caps = [
            g
            for g in range(
                int(model.body_geomadr[self.foot_body]),
                int(model.body_geomadr[self.foot_body]) + int(model.body_geomnum[self.foot_body]),
            )
            if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE
        ]
        if len(caps) != 1:
            raise ValueError("expected one capsule geom on the foot body")
        self.foot_geom = caps[0]
        self.foot_radius = float(model.geom_size[self.foot_geom][0])
        self._jp = np.zeros((3, model.nv))
        self._jp2 = np.zeros((3, model.nv))

    # -- kinematics -------------------------------------------------------------------------------
    def forward(self) -> None:
        mujoco.mj_kinematics(self.m, self.d)
        mujoco.mj_comPos(self.m, self.d)

    def _jac(self, point: FloatArray, body_id: int) -> FloatArray:
        mujoco.mj_jac(self.m, self.d, self._jp, None, point, body_id)
        out: FloatArray = self._jp.copy()
        return out

    def loop_residual(self) -> tuple[FloatArray, FloatArray]:
        """Connect residuals (6,) [m] and their Jacobian (6, nv), from eq_data (anchors in both bodies)."""
        res = np.zeros(3 * len(self.eqs))
        jac = np.zeros((3 * len(self.eqs), self.m.nv))
        for i, e in enumerate(self.eqs):
            b1, b2 = int(self.m.eq_obj1id[e]), int(self.m.eq_obj2id[e])
            p1 = self.d.xpos[b1] + self.d.xmat[b1].reshape(3, 3) @ self.m.eq_data[e, 0:3]
            p2 = self.d.xpos[b2] + self.d.xmat[b2].reshape(3, 3) @ self.m.eq_data[e, 3:6]
            res[3 * i : 3 * i + 3] = p1 - p2
            jac[3 * i : 3 * i + 3] = self._jac(p1, b1) - self._jac(p2, b2)
        return res, jac

    def close_loops(self, tol: float = 1e-12, max_iter: int = 50) -> float:
        """Gauss-Newton on the dependent joints until both loops close; returns the residual norm [m]."""
        dq = np.zeros(self.m.nv)
        for _ in range(max_iter):
            self.forward()
            res, jac = self.loop_residual()
            nrm = float(np.linalg.norm(res))
            if nrm < tol:
                return nrm
            step = np.linalg.lstsq(jac[:, self.dep_dofs], -res, rcond=1e-10)[0]
            dq[:] = 0.0
            dq[self.dep_dofs] = step
            mujoco.mj_integratePos(self.m, self.d.qpos, dq, 1.0)
        self.forward()
        return float(np.linalg.norm(self.loop_residual()[0]))

    def hip(self) -> tuple[FloatArray, FloatArray]:
        """Hip-pitch axis point and unit axis (world)."""
        n = self.d.xaxis[self.hip_joint].copy()
        return self.d.xanchor[self.hip_joint].copy(), n / np.linalg.norm(n)

    def leg_vector(self) -> tuple[float, FloatArray, FloatArray, FloatArray]:
        """(L, u, foot point, capsule axis): sagittal leg length, unit leg direction hip -> foot."""
        h, n = self.hip()
        c = self.d.geom_xpos[self.foot_geom]
        v = c - h
        v = v - (v @ n) * n
        u = v / np.linalg.norm(v)
        p = c + self.foot_radius * u  # toe/heel contact midpoint of a flat foot
        w = p - h
        w = w - (w @ n) * n
        axis = self.d.geom_xmat[self.foot_geom].reshape(3, 3)[:, 2]
        return float(np.linalg.norm(w)), w / np.linalg.norm(w), p, axis

    def leg_gradient(self, p: FloatArray, u: FloatArray) -> FloatArray:
        """dL/dq (nv,) of the sagittal distance hip axis -> body point ``p`` fixed on the foot."""
        _, n = self.hip()
        mujoco.mj_jac(self.m, self.d, self._jp, None, p, self.foot_body)
        h = self.d.xanchor[self.hip_joint]
        mujoco.mj_jac(self.m, self.d, self._jp2, None, h, self.hip_body)
        u_s = u - (u @ n) * n
        grad: FloatArray = u_s @ (self._jp - self._jp2)
        return grad

    # -- configuration ---------------------------------------------------------------------------
    def set_pose(self, knee: float, foot: float, springs: FloatArray | None = None) -> float:
        self.d.qpos[self.q_roll] = 0.0
        self.d.qpos[self.q_yaw] = 0.0
        self.d.qpos[self.q_knee] = knee
        self.d.qpos[self.q_foot] = foot
        s = self.spring_ref if springs is None else self.spring_ref + springs
        for q, v in zip(self.spring_q, s, strict=True):
            self.d.qpos[q] = v
        return self.close_loops()

    def flat_foot(self, knee: float, foot0: float) -> float:
        """Foot angle that makes the foot capsule perpendicular to the leg (secant iterations)."""

        def f(q: float) -> float:
            self.set_pose(knee, q)
            _, u, _, axis = self.leg_vector()
            return float(axis @ u)

        x0, x1 = foot0, foot0 + 1e-3
        f0, f1 = f(x0), f(x1)
        for _ in range(30):
            if abs(f1) < 1e-13 or f1 == f0:
                break
            x0, x1, f0 = x1, x1 - f1 * (x1 - x0) / (f1 - f0), f1
            f1 = f(x1)
        self.set_pose(knee, x1)
        return x1

    def tangent(self) -> FloatArray:
        """(nv, 2): joint motion per unit shin / heel-spring deflection along the closed loops."""
        _, G = self.loop_residual()
        T = np.zeros((self.m.nv, len(self.spring_dofs)))
        T[self.spring_dofs, :] = np.eye(len(self.spring_dofs))
        T[self.dep_dofs, :] = -np.linalg.pinv(G[:, self.dep_dofs], rcond=1e-10) @ G[:, self.spring_dofs]
        return T


def _sample(leg: _Leg, knee: float, foot0: float) -> LegSample:
    foot = leg.flat_foot(knee, foot0)
    residual = leg.close_loops()
    if residual > 1e-9:
        raise RuntimeError(f"leg loops do not close at knee {math.degrees(knee):.1f} deg ({residual:.2e} m)")
    L, u, p, _ = leg.leg_vector()
    T = leg.tangent()
    a = leg.leg_gradient(p, u) @ T  # dL/d(shin, heel) along the loops [m/rad]
    kinv = 1.0 / leg.spring_k
    c = float(np.sum(a**2 * kinv))
    B = T.T @ np.diag(leg.m.dof_damping) @ T  # reduced damping matrix [N m s/rad]
    w = a * kinv
    d_model = float(w @ B @ w) / c**2
    return LegSample(knee=knee, foot=foot, L=L, a=a, K=1.0 / c, D_model=d_model, qpos=leg.d.qpos.copy())


def _continuation(leg: _Leg, step: float = math.radians(2.0)) -> list[tuple[float, float, FloatArray, float]]:
    """(knee, foot, qpos, L) from the home keyframe's knee angle out to both ends of the knee's range
    in small steps, each solve warm-started from its neighbour (keeps the four-bar on its branch);
    stops where the tarsus would leave its joint range.  Sorted by knee angle."""
    q_home = leg.d.qpos.copy()
    k_home, f_home = float(q_home[leg.q_knee]), float(q_home[leg.q_foot])
    table: list[tuple[float, float, FloatArray, float]] = []
    lo, hi = leg.knee_range
    for end, sign in ((hi, 1.0), (lo, -1.0)):
        leg.d.qpos[:] = q_home
        foot = f_home
        n = int(abs(end - k_home) // step)
        knees = [k_home + sign * i * step for i in range(0 if sign > 0 else 1, n + 1)] + [end]
        for knee in knees:
            foot = leg.flat_foot(knee, foot)
            tarsus = float(leg.d.qpos[leg.q_tarsus])
            if not leg.tarsus_range[0] <= tarsus <= leg.tarsus_range[1]:
                break
            table.append((knee, foot, leg.d.qpos.copy(), leg.leg_vector()[0]))
    table.sort(key=lambda t: t[0])
    return table


def _warm(leg: _Leg, table: list[tuple[float, float, FloatArray, float]], knee: float) -> float:
    """Load the table configuration nearest to ``knee``; returns its foot angle (a warm start)."""
    i = int(np.argmin([abs(t[0] - knee) for t in table]))
    leg.d.qpos[:] = table[i][2]
    return table[i][1]


def _knee_for_length(
    leg: _Leg, table: list[tuple[float, float, FloatArray, float]], L_target: float
) -> float:
    """Knee angle [rad] giving leg length ``L_target`` [m] (bisection inside the bracketing table step)."""
    knees = np.array([t[0] for t in table])
    lengths = np.array([t[3] for t in table]) - L_target
    idx = np.nonzero(np.sign(lengths[:-1]) != np.sign(lengths[1:]))[0]
    if idx.size == 0:
        raise ValueError(
            f"leg length {L_target:.3f} m is out of reach (the knee's range gives "
            f"{lengths.min() + L_target:.3f}-{lengths.max() + L_target:.3f} m)"
        )

    def length(knee: float) -> float:
        leg.flat_foot(knee, _warm(leg, table, knee))
        return leg.leg_vector()[0] - L_target

    a, b = float(knees[idx[0]]), float(knees[idx[0] + 1])
    fa = float(lengths[idx[0]])
    while b - a > 1e-12:
        mid = 0.5 * (a + b)
        fm = length(mid)
        if np.sign(fm) == np.sign(fa):
            a, fa = mid, fm
        else:
            b = mid
    return 0.5 * (a + b)


def sample_leg(
    model: mujoco.MjModel | None = None,
    *,
    n_samples: int = 41,
    L_range: tuple[float, float] = DEFAULT_L_RANGE,
) -> list[LegSample]:
    """Leg length, stiffness and model damping at knee angles evenly spread between the knee angles that
    give ``L_range`` [m]; sorted by leg length."""
    if model is None:
        from hlip.robots.cassie.model import load_model

        model = load_model()
    if n_samples < 4:
        raise ValueError("n_samples must be at least 4")
    if not L_range[0] < L_range[1]:
        raise ValueError(f"L_range must be increasing, got {L_range}")
    leg = _Leg(model)
    table = _continuation(leg)
    k_lo = _knee_for_length(leg, table, L_range[0])
    k_hi = _knee_for_length(leg, table, L_range[1])
    samples = []
    for knee in np.linspace(k_lo, k_hi, n_samples):
        s = _sample(leg, float(knee), _warm(leg, table, float(knee)))
        samples.append(s)
    samples.sort(key=lambda s: s.L)
    return samples


def _polyfit(
    L: FloatArray, y: FloatArray, max_degree: int, tol: float, center: float, scale: float
) -> tuple[tuple[float, ...], int, float, float]:
    """Fit ``y(L)``; the degree is the lowest whose held-out max relative error is below ``tol``, else
    the one with the least held-out error (train on even samples, test on odd ones).  Returns
    (ascending coefficients in ``(L - center) / scale`` refitted on all samples, degree, in-sample and
    held-out max relative errors)."""
    x = (L - center) / scale
    ref = np.maximum(np.abs(y), 1e-300)  # pointwise relative errors
    train, test = slice(0, None, 2), slice(1, None, 2)
    best: tuple[float, int] | None = None
    chosen: tuple[float, int] | None = None
    for deg in range(0, max_degree + 1):
        if deg + 1 > L[train].size:
            break
        p = np.polynomial.Polynomial.fit(x[train], y[train], deg)
        err = float(np.max(np.abs(p(x[test]) - y[test]) / ref[test]))
        if best is None or err < best[0]:
            best = (err, deg)
        if err < tol:
            chosen = (err, deg)
            break
    assert best is not None
    held, deg = chosen if chosen is not None else best
    p = np.polynomial.Polynomial.fit(x, y, deg).convert()
    coef = tuple(float(c) for c in p.coef)
    fit = _horner(coef, x)
    resid = float(np.max(np.abs(fit - y) / ref))
    return coef, deg, resid, held


def _fingerprint(model: mujoco.MjModel) -> str:
    h = hashlib.sha1()
    for arr in (
        model.body_mass, model.body_pos, model.body_quat, model.jnt_stiffness, model.dof_damping,
        model.qpos_spring, model.eq_data, model.geom_size, model.geom_pos, model.geom_quat,
        model.jnt_axis, model.jnt_pos, model.qpos0, model.key_qpos,
    ):  # fmt: skip
        h.update(np.ascontiguousarray(arr).tobytes())
    return h.hexdigest()


_CACHE: dict[tuple[Any, ...], LegSpringFit] = {}


def identify_leg_spring(
    model: mujoco.MjModel | None = None,
    *,
    n_samples: int = 41,
    damping_ratio: float = DEFAULT_DAMPING_RATIO,
    L_range: tuple[float, float] = DEFAULT_L_RANGE,
    max_degree: int = 10,
    fit_tol: float = 1e-3,
    load: float | None = None,
) -> LegSpringFit:
    """Identify the aSLIP leg spring ``K(L)``, ``D(L)`` from the Cassie model.

    Args:
        model: The Cassie model (default: :func:`hlip.cassie.load_model`).  Never modified.
        n_samples: Knee angles sampled across ``L_range``.
        damping_ratio: ``zeta`` of the leg's spring-mass mode; the aSLIP damping is
            ``D(L) = 2 zeta sqrt(K(L) m)`` [N s/m] with ``m`` the total mass (a modelling choice: the
            model's own damping, in ``model_spring``, is negligible).
        L_range: Leg-length interval [m] to identify and fit over.
        max_degree: Highest polynomial degree tried for the fits.
        fit_tol: Held-out max relative error that stops the degree search [-].
        load: ``None`` (default): ``K`` is the linearised stiffness about the undeflected springs.  A force
            [N] (e.g. ``m g``): ``K`` is the *secant* stiffness ``load / s(load)`` of MuJoCo's static
            equilibrium under that compressive load (:func:`static_leg_length`); the leg softens with
            deflection, so this is 10-35 % lower at ``m g``.  ``K_linear`` keeps the linearised values.

    Results are cached by a fingerprint of the model's relevant arrays and the arguments, so repeated
    calls are cheap.
    """
    if model is None:
        from hlip.robots.cassie.model import load_model

        model = load_model()
    if damping_ratio < 0:
        raise ValueError("damping_ratio must be non-negative")
    if load is not None and not load > 0:
        raise ValueError("load must be a positive force [N] or None")
    key = (_fingerprint(model), n_samples, float(damping_ratio), tuple(L_range), max_degree, fit_tol, load)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    samples = sample_leg(model, n_samples=n_samples, L_range=L_range)
    L = np.array([s.L for s in samples])
    K_linear = np.array([s.K for s in samples])
    if load is None:
        K = K_linear
    else:
        K = np.array([load / (s.L - static_leg_length(model, s, load)) for s in samples])
    D_model = np.array([s.D_model for s in samples])
    mass = float(np.sum(model.body_mass))
    D = 2.0 * damping_ratio * np.sqrt(K * mass)
    leg_k = _Leg(model).spring_k
    shin_share = np.array([(s.a[0] ** 2 / leg_k[0]) / np.sum(s.a**2 / leg_k) for s in samples])
    rng = (float(L[0]), float(L[-1]))
    c, h = 0.5 * (rng[0] + rng[1]), 0.5 * (rng[1] - rng[0])
    k_coef, k_deg, k_res, k_held = _polyfit(L, K, max_degree, fit_tol, c, h)
    d_coef, d_deg, d_res, _ = _polyfit(L, D, max_degree, fit_tol, c, h)
    m_coef, m_deg, m_res, _ = _polyfit(L, D_model, max_degree, fit_tol, c, h)
    fit = LegSpringFit(
        spring=LegSpring(k_coef, d_coef, rng, c, h),
        model_spring=LegSpring(k_coef, m_coef, rng, c, h),
        mass=mass,
        damping_ratio=float(damping_ratio),
        L=L,
        K=K,
        K_linear=K_linear,
        D_model=D_model,
        D=D,
        knee=np.array([s.knee for s in samples]),
        foot=np.array([s.foot for s in samples]),
        ratio_shin=shin_share,
        stiffness_degree=k_deg,
        damping_degree=d_deg,
        model_damping_degree=m_deg,
        stiffness_residual=k_res,
        damping_residual=d_res,
        model_damping_residual=m_res,
        stiffness_heldout=k_held,
        load=None if load is None else float(load),
    )
    for arr in (fit.L, fit.K, fit.K_linear, fit.D_model, fit.D, fit.knee, fit.foot, fit.ratio_shin):
        arr.setflags(write=False)  # the result is cached and shared
    _CACHE[key] = fit
    return fit


def static_leg_length(model: mujoco.MjModel, sample: LegSample, force: float, *, tol: float = 1e-11) -> float:
    """Leg length [m] in MuJoCo's static equilibrium under a compressive ``force`` [N] along the leg.

    The actuated joints stay at the sample's values; the passive joints (springs, achilles rod, tarsus,
    foot crank, plantar rod) are solved with Newton's method so that MuJoCo's spring forces
    (``qfrc_spring`` from ``mj_forward``), the force applied at the foot point (``mj_applyFT``; fixed
    direction, the unloaded leg axis, pointing from the foot to the hip for ``force > 0``) and the
    equality-constraint forces (MuJoCo's ``efc_J`` rows of the leg's ``connect`` equalities) balance,
    with MuJoCo's ``efc_pos`` residuals at zero.  Gravity is excluded (massless-leg statics) and joint
    limits are not enforced.  The secant stiffness is ``force / (sample.L - length)``.
    """
    return _static_lengths(model, sample, (force,), tol)[0]


def leg_compliance_static(
    model: mujoco.MjModel, sample: LegSample, force: float = 5.0, *, tol: float = 1e-11
) -> float:
    """Leg stiffness [N/m] at ``sample`` from MuJoCo static equilibria (:func:`static_leg_length`) under
    ``+force`` and ``-force`` [N]: the central difference ``2 force / (L(-force) - L(+force))``.

    Independent of the analytic compliance of :func:`sample_leg` (MuJoCo's own constraint rows and
    spring forces, nonlinear, finite forces); agrees with it up to ``O(force**2)``.
    """
    lo, hi = _static_lengths(model, sample, (force, -force), tol)
    return 2.0 * force / (hi - lo)


def _static_lengths(
    model: mujoco.MjModel, sample: LegSample, forces: Sequence[float], tol: float
) -> list[float]:
    return [length for length, _ in _static_solve(model, sample, forces, tol)]


def _static_solve(
    model: mujoco.MjModel, sample: LegSample, forces: Sequence[float], tol: float
) -> list[tuple[float, FloatArray]]:
    """(leg length, qpos) of the static equilibrium under each compressive force (see static_leg_length)."""
    leg = _Leg(model)
    d = leg.d
    passive = leg.passive_dofs
    out: list[tuple[float, FloatArray]] = []
    d.qpos[:] = sample.qpos
    leg.forward()
    _, u0, p0, _ = leg.leg_vector()
    # The foot point as a point fixed on the foot body (local coordinates).
    xf, Rf = d.xpos[leg.foot_body].copy(), d.xmat[leg.foot_body].reshape(3, 3).copy()
    p_local = Rf.T @ (p0 - xf)
    for f in forces:
        d.qpos[:] = sample.qpos
        lam = np.zeros(0)
        for _ in range(100):
            mujoco.mj_forward(model, d)
            rows = [
                r
                for r in range(d.nefc)
                if d.efc_type[r] == mujoco.mjtConstraint.mjCNSTR_EQUALITY and int(d.efc_id[r]) in leg.eqs
            ]
            G = np.asarray(d.efc_J).reshape(d.nefc, model.nv)[rows][:, passive]
            res = np.asarray(d.efc_pos)[rows]
            if lam.size != len(rows):
                lam = np.zeros(len(rows))
            p = d.xpos[leg.foot_body] + d.xmat[leg.foot_body].reshape(3, 3) @ p_local
            qf = np.zeros(model.nv)
            # Compressive force on the foot, pointing from the foot to the hip.
            mujoco.mj_applyFT(model, d, -f * u0, np.zeros(3), p, leg.foot_body, qf)
            grad = d.qfrc_spring[passive] + qf[passive] + G.T @ lam
            n = len(passive)
            Kq = np.zeros((n, n))
            for i, dof in enumerate(leg.spring_dofs):
                Kq[i, i] = leg.spring_k[i]
                assert passive[i] == dof
            A = np.block([[-Kq, G.T], [G, np.zeros((len(rows), len(rows)))]])
            rhs = -np.concatenate([grad, res])
            if np.linalg.norm(rhs) < tol * max(1.0, abs(f)):
                break
            if _ == 99:
                raise RuntimeError(
                    f"static equilibrium under {f} N did not converge ({np.linalg.norm(rhs):.2e})"
                )
            step = np.linalg.lstsq(A, rhs, rcond=1e-12)[0]
            dq = np.zeros(model.nv)
            dq[passive] = step[:n]
            lam = lam + step[n:]
            mujoco.mj_integratePos(model, d.qpos, dq, 1.0)
        leg.forward()
        h, nrm = leg.hip()
        p = d.xpos[leg.foot_body] + d.xmat[leg.foot_body].reshape(3, 3) @ p_local
        w = p - h
        w = w - (w @ nrm) * nrm
        out.append((float(np.linalg.norm(w)), d.qpos.copy()))
    return out


def leg_damping_static(
    model: mujoco.MjModel, sample: LegSample, force: float = 1.0, *, tol: float = 1e-11
) -> float:
    """Model damping along the leg [N s/m] at ``sample`` from MuJoCo, independent of the analytic formula.

    The quasi-static motion per unit force rate is the difference of the static equilibria under
    ``+-force`` (:func:`static_leg_length`), divided by ``2 force``.  With that joint velocity, MuJoCo's
    ``qfrc_damper`` gives the dissipated power ``P``; the leg's velocity is ``r_dot``; the equivalent
    leg damper dissipates the same power: ``D = P / r_dot**2`` (exact for ``force -> 0``).
    """
    (l_plus, q_plus), (l_minus, q_minus) = _static_solve(model, sample, (force, -force), tol)
    d = mujoco.MjData(model)
    qvel = np.zeros(model.nv)
    mujoco.mj_differentiatePos(model, qvel, 2.0 * force, q_plus, q_minus)  # per unit d(-F)/dt
    d.qpos[:] = sample.qpos
    d.qvel[:] = qvel
    mujoco.mj_forward(model, d)
    power = -float(np.asarray(d.qfrc_damper) @ qvel)
    r_dot = (l_minus - l_plus) / (2.0 * force)
    return power / r_dot**2


SPRINGS: Final = ("identified", "constant")  # the aSLIP leg springs a command line can choose


def cassie_aslip_params(spring: str = "identified") -> ASLIPParams:
    """aSLIP parameters with the leg spring ``spring``:

    * ``"identified"`` (default): Cassie's K(L), D(L) and total mass 33.31 kg
      (:func:`identify_leg_spring`), the leg-length range limited to the identified one. Without the
      model (``MENAGERIE_ROOT`` unset and no download) this raises
      :class:`~hlip.errors.ModelLoadError` instead of changing the physics silently.
    * ``"constant"``: the aSLIP's constant 8000 N/m, 100 N s/m spring and 33.31 kg
      (:func:`hlip.aslip.walking.default_params`; the authors' later planar aSLIP; needs no model).
    """
    if spring == "constant":
        return default_params()
    if spring != "identified":
        raise InvalidParameter("spring", spring, " or ".join(repr(s) for s in SPRINGS))
    try:
        fit = identify_leg_spring()
    except Exception as exc:  # the model did not load (ModelLoadError, or the package's own errors)
        cause = " ".join(str(exc).split()).split("; set MENAGERIE_ROOT")[0][:300]  # without its --model hint
        raise ModelLoadError(
            f"the identified aSLIP leg spring needs the Cassie model: {cause}; set MENAGERIE_ROOT to a "
            "folder holding agility_cassie/, or pass --spring constant"
        ) from None
    return default_params(fit.spring, float(fit.mass), fit.spring.L_range)
