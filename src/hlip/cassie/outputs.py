"""Controlled outputs of Cassie (seed Sec. IV-B): value, Jacobian and ``Jdot qdot`` of each.

Every output is a function of the configuration only, ``y = h(q)``, so
``ydot = J(q) qdot`` and ``yddot = J(q) qddot + Jdot qdot``. All rows are evaluated from one
:class:`~hlip.cassie.kinematics.KinematicState` (point Jacobians from the model's motion subspaces,
point bias accelerations from MuJoCo's recursive Newton-Euler at zero joint acceleration).

Definitions (all in the pelvis-centred world frame; the commanded heading is yaw = 0, so the
sagittal plane is world x and the coronal plane world y):

* leg length [m]: distance from the hip-pitch joint to the foot centre (midpoint of the toe and heel
  sphere centres of the foot capsule);
* pelvis roll, pitch, yaw [rad]: intrinsic ZYX Euler angles of the pelvis;
* foot pitch, yaw [rad]: of the heel -> toe axis of the foot capsule;
* step vector [m]: swing toe minus stance toe, x (forward step length) and y (step width);
* pelvis over feet [m]: pelvis origin minus the mean of the four foot points, x and y (standing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hlip.cassie.constants import Side
from hlip.cassie.kinematics import I_HEEL, I_HIP, I_TOE, KinematicState

__all__ = [
    "OutputRows",
    "dsp_outputs",
    "dsp_outputs_reference",
    "foot_pitch_yaw",
    "leg_length",
    "pelvis_euler_zyx",
    "pelvis_over_feet",
    "ssp_outputs",
    "ssp_outputs_reference",
    "stack",
    "step_vector",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class OutputRows:
    """A block of outputs: names, values ``y``, Jacobian ``jac`` (n, nv) and ``jdqd`` (n,)."""

    names: tuple[str, ...]
    y: FloatArray
    jac: FloatArray
    jdqd: FloatArray

    def ydot(self, qvel: FloatArray) -> FloatArray:
        """Output velocities ``J qdot``."""
        return self.jac @ qvel


def stack(*blocks: OutputRows) -> OutputRows:
    """Concatenate output blocks (in order)."""
    return OutputRows(
        names=tuple(n for b in blocks for n in b.names),
        y=np.concatenate([b.y for b in blocks]),
        jac=np.vstack([b.jac for b in blocks]),
        jdqd=np.concatenate([b.jdqd for b in blocks]),
    )


def _foot_centre(s: KinematicState, side: Side) -> tuple[FloatArray, FloatArray, FloatArray]:
    it, ih = I_TOE[side], I_HEEL[side]
    p = 0.5 * (s.p_points_m[it] + s.p_points_m[ih])
    j = 0.5 * (s.jac_points[it] + s.jac_points[ih])
    a = 0.5 * (s.jdqd_points_m_s2[it] + s.jdqd_points_m_s2[ih])
    return p, j, a


def leg_length(s: KinematicState, side: Side) -> OutputRows:
    """Hip-pitch joint to foot centre distance [m] of ``side``."""
    pf, jf, af = _foot_centre(s, side)
    ih = I_HIP[side]
    d = pf - s.p_points_m[ih]
    jd = jf - s.jac_points[ih]
    ad = af - s.jdqd_points_m_s2[ih]
    length = math.sqrt(float(d @ d))
    u = d / length
    dd = jd @ s.qvel
    ud = float(u @ dd)
    bias = float(u @ ad) + (float(dd @ dd) - ud * ud) / length
    return OutputRows((f"{side}-leg-length",), np.array([length]), (u @ jd)[None, :], np.array([bias]))


def _euler_zyx(R: FloatArray) -> tuple[float, float, float]:
    roll = math.atan2(R[2, 1], R[2, 2])
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    yaw = math.atan2(R[1, 0], R[0, 0])
    return roll, pitch, yaw


def pelvis_euler_zyx(s: KinematicState) -> OutputRows:
    """Pelvis roll, pitch, yaw [rad] (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    R = s.rot_pelvis
    roll, pitch, yaw = _euler_zyx(R)
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    # omega_world = E [roll_dot, pitch_dot, yaw_dot]
    # its inverse in closed form (valid away from pitch = +-90 deg)
    Einv = np.array([[cy / cp, sy / cp, 0.0], [-sy, cy, 0.0], [sp * cy / cp, sp * sy / cp, 1.0]])
    nv = s.qvel.shape[0]
    jac = np.zeros((3, nv))
    jac[:, 3:6] = Einv @ R  # qvel[3:6] is the body-frame angular velocity
    rates = jac[:, 3:6] @ s.qvel[3:6]
    pd, yd = rates[1], rates[2]
    Edot = np.array(
        [
            [-sy * cp * yd - cy * sp * pd, -cy * yd, 0.0],
            [cy * cp * yd - sy * sp * pd, -sy * yd, 0.0],
            [-cp * pd, 0.0, 0.0],
        ]
    )
    # d/dt(E^-1) omega = -E^-1 Edot rates (R_dot omega_body = R [w]x w = 0)
    bias = -Einv @ (Edot @ rates)
    return OutputRows(("pelvis-roll", "pelvis-pitch", "pelvis-yaw"), np.array([roll, pitch, yaw]), jac, bias)


def _foot_angles_grad(a: FloatArray) -> tuple[FloatArray, FloatArray]:
    ax, ay, az = a
    rho2 = ax * ax + ay * ay
    rho = math.sqrt(rho2)
    n2 = rho2 + az * az
    G = np.array([[az * ax / (rho * n2), az * ay / (rho * n2), -rho / n2], [-ay / rho2, ax / rho2, 0.0]])
    return np.array([math.atan2(-az, rho), math.atan2(ay, ax)]), G


def foot_pitch_yaw(s: KinematicState, side: Side) -> OutputRows:
    """Pitch and yaw [rad] of ``side``'s foot (heel -> toe axis; pitch > 0 is toe down)."""
    it, ih = I_TOE[side], I_HEEL[side]
    a = s.p_points_m[it] - s.p_points_m[ih]
    ja = s.jac_points[it] - s.jac_points[ih]
    acc = s.jdqd_points_m_s2[it] - s.jdqd_points_m_s2[ih]
    y, G = _foot_angles_grad(a)
    adot = ja @ s.qvel
    # second-order term d/dt(G) adot by a central difference of the gradient along adot
    nrm = float(np.linalg.norm(adot))
    if nrm > 1e-12:
        h = 1e-5 / nrm
        Gp = _foot_angles_grad(a + h * adot)[1]
        Gm = _foot_angles_grad(a - h * adot)[1]
        curv = (Gp - Gm) @ adot / (2.0 * h)
    else:
        curv = np.zeros(2)
    return OutputRows((f"{side}-foot-pitch", f"{side}-foot-yaw"), y, G @ ja, G @ acc + curv)


def step_vector(s: KinematicState, stance: Side) -> OutputRows:
    """Swing toe minus stance toe, x (step length) and y (step width) [m]."""
    swing: Side = "right" if stance == "left" else "left"
    i_sw, i_st = I_TOE[swing], I_TOE[stance]
    d = s.p_points_m[i_sw, :2] - s.p_points_m[i_st, :2]
    jac = s.jac_points[i_sw, :2] - s.jac_points[i_st, :2]
    acc = s.jdqd_points_m_s2[i_sw, :2] - s.jdqd_points_m_s2[i_st, :2]
    return OutputRows(("step-length", "step-width"), d.copy(), jac, acc)


def pelvis_over_feet(s: KinematicState) -> OutputRows:
    """Pelvis origin minus the mean of the four foot points, x and y [m]."""
    idx = [I_TOE["left"], I_HEEL["left"], I_TOE["right"], I_HEEL["right"]]
    nv = s.qvel.shape[0]
    p = s.qpos[0:2] - s.p_points_m[idx, :2].mean(axis=0)
    jac = -s.jac_points[idx, :2].mean(axis=0)
    jac[0, 0] += 1.0  # qvel[0:3] is the pelvis linear velocity in the world frame
    jac[1, 1] += 1.0
    acc = -s.jdqd_points_m_s2[idx, :2].mean(axis=0)
    assert jac.shape == (2, nv)
    return OutputRows(("pelvis-x-over-feet", "pelvis-y-over-feet"), p, jac, acc)


# ---------------------------------------------------------------- the per-tick blocks (fast path)
#
# ssp_outputs / dsp_outputs evaluate the same rows as stacking the functions above, with a handful of
# array operations: every position-type output is a function of a few linear combinations of the
# named points ("combos": foot centre - hip per leg, toe - heel, toe - toe, mean of the feet), so
# the combos' values, Jacobians and bias accelerations come from one matrix product each, the
# scalar geometry (lengths, angles, gradients) is done on Python floats, and all Jacobian rows are
# one product of a (rows, combos x 3) projection with the stacked combo Jacobians.
# tests/test_cassie_outputs.py checks the fast blocks against the stacked reference functions.


def _combo_weights(rows: list[dict[int, float]]) -> FloatArray:
    W = np.zeros((len(rows), 14))
    for k, row in enumerate(rows):
        for i, w in row.items():
            W[k, i] += w
    W.flags.writeable = False
    return W


def _leg_combo(side: Side) -> dict[int, float]:
    return {I_TOE[side]: 0.5, I_HEEL[side]: 0.5, I_HIP[side]: -1.0}


def _other(side: Side) -> Side:
    return "right" if side == "left" else "left"


# SSP combos: stance leg, swing leg, swing toe - swing heel, swing toe - stance toe
_SSP_W = {
    st: _combo_weights(
        [
            _leg_combo(st),
            _leg_combo(_other(st)),
            {I_TOE[_other(st)]: 1.0, I_HEEL[_other(st)]: -1.0},
            {I_TOE[_other(st)]: 1.0, I_TOE[st]: -1.0},
        ]
    )
    for st in ("left", "right")
}
# DSP combos: left leg, right leg, mean of the four foot points
_DSP_W = _combo_weights(
    [
        _leg_combo("left"),
        _leg_combo("right"),
        {I_TOE["left"]: 0.25, I_HEEL["left"]: 0.25, I_TOE["right"]: 0.25, I_HEEL["right"]: 0.25},
    ]
)
_EULER_NAMES = ("pelvis-roll", "pelvis-pitch", "pelvis-yaw")
_SSP_NAMES = {
    st: (
        f"{st}-leg-length",
        f"{_other(st)}-leg-length",
        *_EULER_NAMES,
        f"{_other(st)}-foot-pitch",
        f"{_other(st)}-foot-yaw",
        "step-length",
        "step-width",
    )
    for st in ("left", "right")
}
_DSP_NAMES = (
    "left-leg-length",
    "right-leg-length",
    *_EULER_NAMES,
    "pelvis-x-over-feet",
    "pelvis-y-over-feet",
)


def _combos(
    s: KinematicState, W: FloatArray
) -> tuple[list[list[float]], FloatArray, list[list[float]], list[list[float]]]:
    """Values (as lists), stacked Jacobians (k x 3, nv), velocities and bias accelerations (lists)."""
    nv = s.qvel.shape[0]
    D = (W @ s.p_points_m).tolist()
    DJ = W @ s.jac_points.reshape(W.shape[1], 3 * nv)
    DJ = DJ.reshape(3 * W.shape[0], nv)
    DV = (DJ @ s.qvel).reshape(-1, 3).tolist()
    DA = (W @ s.jdqd_points_m_s2).tolist()
    return D, DJ, DV, DA


def _leg_scalar(d: list[float], v: list[float], a: list[float]) -> tuple[float, list[float], float]:
    """Length, unit vector and ``Jdot qdot`` of the length of vector ``d`` (velocity v, bias a)."""
    length = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    u = [d[0] / length, d[1] / length, d[2] / length]
    ud = u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    bias = u[0] * a[0] + u[1] * a[1] + u[2] * a[2] + (vv - ud * ud) / length
    return length, u, bias


def _foot_grad_scalar(ax: float, ay: float, az: float) -> tuple[list[float], list[float]]:
    """Rows of the gradient of (pitch, yaw) of the axis (ax, ay, az), as :func:`_foot_angles_grad`."""
    rho2 = ax * ax + ay * ay
    rho = math.sqrt(rho2)
    n2 = rho2 + az * az
    return [az * ax / (rho * n2), az * ay / (rho * n2), -rho / n2], [-ay / rho2, ax / rho2, 0.0]


def _foot_scalar(
    a: list[float], v: list[float], acc: list[float]
) -> tuple[list[float], list[list[float]], list[float]]:
    """Pitch and yaw of axis ``a``, their gradient G and ``G acc + dG/dt adot`` (as foot_pitch_yaw)."""
    g1, g2 = _foot_grad_scalar(a[0], a[1], a[2])
    y = [math.atan2(-a[2], math.sqrt(a[0] * a[0] + a[1] * a[1])), math.atan2(a[1], a[0])]
    bias = [
        g1[0] * acc[0] + g1[1] * acc[1] + g1[2] * acc[2],
        g2[0] * acc[0] + g2[1] * acc[1] + g2[2] * acc[2],
    ]
    nrm = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if nrm > 1e-12:
        h = 1e-5 / nrm
        p1, p2 = _foot_grad_scalar(a[0] + h * v[0], a[1] + h * v[1], a[2] + h * v[2])
        m1, m2 = _foot_grad_scalar(a[0] - h * v[0], a[1] - h * v[1], a[2] - h * v[2])
        k = 1.0 / (2.0 * h)
        bias[0] += ((p1[0] - m1[0]) * v[0] + (p1[1] - m1[1]) * v[1] + (p1[2] - m1[2]) * v[2]) * k
        bias[1] += ((p2[0] - m2[0]) * v[0] + (p2[1] - m2[1]) * v[1] + (p2[2] - m2[2]) * v[2]) * k
    return y, [g1, g2], bias


def _euler_block(s: KinematicState) -> tuple[list[float], FloatArray, list[float]]:
    """Pelvis roll/pitch/yaw, the (3, 3) block on the angular-velocity columns, and the bias (as
    :func:`pelvis_euler_zyx`, on Python floats)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = s.rot_pelvis.tolist()
    roll = math.atan2(r21, r22)
    pitch = math.asin(max(-1.0, min(1.0, -r20)))
    yaw = math.atan2(r10, r00)
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    # Einv = [[cy / cp, sy / cp, 0], [-sy, cy, 0], [sp cy / cp, sp sy / cp, 1]]; rows of Einv @ R
    a0, a1 = cy / cp, sy / cp
    c0, c1 = sp * a0, sp * a1
    e0 = [a0 * r00 + a1 * r10, a0 * r01 + a1 * r11, a0 * r02 + a1 * r12]
    e1 = [-sy * r00 + cy * r10, -sy * r01 + cy * r11, -sy * r02 + cy * r12]
    e2 = [c0 * r00 + c1 * r10 + r20, c0 * r01 + c1 * r11 + r21, c0 * r02 + c1 * r12 + r22]
    w0, w1, w2 = s.qvel[3:6].tolist()
    rates = [e[0] * w0 + e[1] * w1 + e[2] * w2 for e in (e0, e1, e2)]
    rd, pd, yd = rates
    # -E^-1 Edot rates, Edot as in pelvis_euler_zyx
    v0 = (-sy * cp * yd - cy * sp * pd) * rd - cy * yd * pd
    v1 = (cy * cp * yd - sy * sp * pd) * rd - sy * yd * pd
    v2 = -cp * pd * rd
    bias = [-(a0 * v0 + a1 * v1), -(-sy * v0 + cy * v1), -(c0 * v0 + c1 * v1 + v2)]
    return [roll, pitch, yaw], np.array([e0, e1, e2]), bias


def ssp_outputs(s: KinematicState, stance: Side) -> OutputRows:
    """SSP outputs (9): stance and swing leg length, pelvis roll/pitch/yaw, swing foot pitch/yaw,
    step length and step width (the same rows as stacking :func:`leg_length` (stance, swing),
    :func:`pelvis_euler_zyx`, :func:`foot_pitch_yaw` (swing) and :func:`step_vector`)."""
    D, DJ, DV, DA = _combos(s, _SSP_W[stance])
    L_st, u_st, b_st = _leg_scalar(D[0], DV[0], DA[0])
    L_sw, u_sw, b_sw = _leg_scalar(D[1], DV[1], DA[1])
    eul, ER, b_eul = _euler_block(s)
    y_ft, G, b_ft = _foot_scalar(D[2], DV[2], DA[2])
    z3 = [0.0, 0.0, 0.0]
    z12 = z3 * 4
    proj = np.array(
        [
            u_st + z3 * 3,
            z3 + u_sw + z3 * 2,
            z12,
            z12,
            z12,
            z3 * 2 + G[0] + z3,
            z3 * 2 + G[1] + z3,
            z3 * 3 + [1.0, 0.0, 0.0],
            z3 * 3 + [0.0, 1.0, 0.0],
        ]
    )
    jac = proj @ DJ
    jac[2:5, 3:6] = ER  # qvel[3:6] is the body-frame angular velocity
    return OutputRows(
        _SSP_NAMES[stance],
        np.array([L_st, L_sw, *eul, *y_ft, D[3][0], D[3][1]]),
        jac,
        np.array([b_st, b_sw, *b_eul, *b_ft, DA[3][0], DA[3][1]]),
    )


def dsp_outputs(s: KinematicState, *, standing: bool) -> OutputRows:
    """DSP outputs: both leg lengths and pelvis roll/pitch/yaw; standing adds the pelvis x, y over
    the feet (7 outputs, else 5). The same rows as stacking :func:`leg_length` (left, right),
    :func:`pelvis_euler_zyx` and :func:`pelvis_over_feet`."""
    D, DJ, DV, DA = _combos(s, _DSP_W)
    L_l, u_l, b_l = _leg_scalar(D[0], DV[0], DA[0])
    L_r, u_r, b_r = _leg_scalar(D[1], DV[1], DA[1])
    eul, ER, b_eul = _euler_block(s)
    z3 = [0.0, 0.0, 0.0]
    z9 = z3 * 3
    rows = [u_l + z3 * 2, z3 + u_r + z3, z9, z9, z9]
    y = [L_l, L_r, *eul]
    bias = [b_l, b_r, *b_eul]
    if standing:
        rows += [z3 * 2 + [-1.0, 0.0, 0.0], z3 * 2 + [0.0, -1.0, 0.0]]
        q = s.qpos
        y += [float(q[0]) - D[2][0], float(q[1]) - D[2][1]]
        bias += [-DA[2][0], -DA[2][1]]
    jac = np.array(rows) @ DJ
    jac[2:5, 3:6] = ER
    if standing:
        jac[5, 0] += 1.0  # qvel[0:3] is the pelvis linear velocity in the world frame
        jac[6, 1] += 1.0
    names = _DSP_NAMES if standing else _DSP_NAMES[:5]
    return OutputRows(names, np.array(y), jac, np.array(bias))


def ssp_outputs_reference(s: KinematicState, stance: Side) -> OutputRows:
    """:func:`ssp_outputs` as the plain stack of the per-output functions (reference for tests)."""
    swing: Side = "right" if stance == "left" else "left"
    return stack(
        leg_length(s, stance),
        leg_length(s, swing),
        pelvis_euler_zyx(s),
        foot_pitch_yaw(s, swing),
        step_vector(s, stance),
    )


def dsp_outputs_reference(s: KinematicState, *, standing: bool) -> OutputRows:
    """:func:`dsp_outputs` as the plain stack of the per-output functions (reference for tests)."""
    blocks = [leg_length(s, "left"), leg_length(s, "right"), pelvis_euler_zyx(s)]
    if standing:
        blocks.append(pelvis_over_feet(s))
    return stack(*blocks)
