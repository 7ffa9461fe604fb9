"""Controlled outputs of Cassie (seed Sec. IV-B): value, Jacobian and ``Jdot qdot`` of each.

Every output is a function of the configuration only, ``y = h(q)``, so
``ydot = J(q) qdot`` and ``yddot = J(q) qddot + Jdot qdot``. All rows are evaluated from one
:class:`~hlip.robots.cassie.kinematics.KinematicState` (point Jacobians from the model's motion subspaces,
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

import numpy as np
from numpy.typing import NDArray

from hlip.robots.cassie import kernels
from hlip.robots.cassie.kinematics import I_HEEL, I_HIP, I_TOE, KinematicState
from hlip.robots.cassie.spec import Side
from hlip.wbc.tasks import OutputRows, stack

__all__ = [
    "DSP_OUTPUTS",
    "SSP_OUTPUTS",
    "dsp_outputs",
    "dsp_outputs_reference",
    "foot_pitch_yaw",
    "leg_length",
    "pelvis_euler_zyx",
    "pelvis_over_feet",
    "ssp_outputs",
    "ssp_outputs_reference",
    "step_vector",
]

FloatArray = NDArray[np.float64]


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
# ssp_outputs / dsp_outputs evaluate the same rows as stacking the functions above in one compiled
# kernel each (kernels.ssp_outputs / kernels.dsp_outputs: every position-type output is a function of
# a linear combination of the named points -- foot centre - hip per leg, toe - heel, toe - toe, mean
# of the feet). tests/test_cassie_outputs.py checks them against the stacked reference functions.


def _other(side: Side) -> Side:
    return "right" if side == "left" else "left"


_EULER_NAMES = ("pelvis-roll", "pelvis-pitch", "pelvis-yaw")
# the output set, by name, in the row order of the compiled kernels (per SSP stance leg; DSP)
SSP_OUTPUTS: dict[str, tuple[str, ...]] = {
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
DSP_OUTPUTS: tuple[str, ...] = (
    "left-leg-length",
    "right-leg-length",
    *_EULER_NAMES,
    "pelvis-x-over-feet",
    "pelvis-y-over-feet",
)


def _rows(s: KinematicState, key: str, names: tuple[str, ...]) -> OutputRows:
    """The state's output block of the set ``key`` (its arrays reused at every update)."""
    rows = s.output_buffers.get(key)
    if rows is None:
        ny, nv = len(names), s.qvel.shape[0]
        rows = s.output_buffers[key] = OutputRows(names, np.empty(ny), np.empty((ny, nv)), np.empty(ny))
    return rows


def ssp_outputs(s: KinematicState, stance: Side) -> OutputRows:
    """SSP outputs (9): stance and swing leg length, pelvis roll/pitch/yaw, swing foot pitch/yaw,
    step length and step width (the same rows as stacking :func:`leg_length` (stance, swing),
    :func:`pelvis_euler_zyx`, :func:`foot_pitch_yaw` (swing) and :func:`step_vector`). The arrays
    are the state's (overwritten at the next evaluation of the same set: copy them to keep them)."""
    rows = _rows(s, stance, SSP_OUTPUTS[stance])
    kernels.ssp_outputs(
        s.p_points_m, s.jac_points, s.jdqd_points_m_s2, s.rot_pelvis, s.qvel,
        0 if stance == "left" else 1, rows.y, rows.jac, rows.jdqd,
    )  # fmt: skip
    return rows


def dsp_outputs(s: KinematicState, *, standing: bool) -> OutputRows:
    """DSP outputs: both leg lengths and pelvis roll/pitch/yaw; standing adds the pelvis x, y over
    the feet (7 outputs, else 5). The same rows as stacking :func:`leg_length` (left, right),
    :func:`pelvis_euler_zyx` and :func:`pelvis_over_feet`. The arrays are the state's, as with
    :func:`ssp_outputs`."""
    rows = _rows(s, "dsp-standing" if standing else "dsp", DSP_OUTPUTS if standing else DSP_OUTPUTS[:5])
    kernels.dsp_outputs(
        s.p_points_m, s.jac_points, s.jdqd_points_m_s2, s.rot_pelvis, s.qvel, s.qpos[0:2],
        standing, rows.y, rows.jac, rows.jdqd,
    )  # fmt: skip
    return rows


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
