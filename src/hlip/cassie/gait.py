"""Desired output trajectories of the walking gait and the H-LIP step planner (seed Sec. IV-B, IV-C).

* Leg lengths: a simple periodic profile (the fallback of the brief; the aSLIP optimized gait is not
  used yet). Stance leg at the nominal length ``L0`` with a small push-off extension at the end of
  SSP; swing leg retracting by ``swing_retraction_m`` at mid-swing (``sin^2`` bump) and blended from
  its lift-off length to ``L0 + touchdown_extension_m`` at the end of SSP; past the nominal SSP end it
  keeps extending at ``late_extension_m_s`` until touchdown is detected.
* Swing leg length, default (``swing_target="foot-height"``): the swing leg length is the output, and
  its target is the length that puts the swing foot at a desired height above the stance foot given
  the current horizontal hip-to-foot distance, ``L_d = sqrt(d_h^2 + (z_hip - z_d(t))^2)``, so touchdown
  happens at T_SSP whatever the step size (with a pure length profile a wide step lands late and a
  narrow one early, which breaks the fixed-duration assumption of the H-LIP).
* Step length (sagittal, x) and step width (coronal, y): the seed's smoothing construction
  ``l(t) = (1 - c(t)) l0 + c(t) l^d(t)`` with ``c`` a smoothstep from 0 to 1 over the first
  ``blend_fraction`` of SSP, ``l0`` the value at the start of SSP and ``l^d(t)`` the H-LIP stepping
  law evaluated continuously on the predicted pre-impact state.
* Coronal P1 (``cP1``): the P1 orbit has equal step widths ``v_y T`` on both stances (zero when
  stepping in place), which would put the feet on one line and make the legs collide. The cP1 law is
  applied to the coronal H-LIP state taken about a *virtual stance point* offset by
  ``cp1_virtual_offset_m`` toward the other foot (left stance: the left foot minus the offset in y);
  the actual foot placement adds the offset back on both ends, so the feet keep a nominal separation
  of twice the offset. The real COM dynamics pivot about the real foot, so the H-LIP model is off by
  a constant lateral acceleration ``lambda^2 * offset`` alternating with the stance; the deadbeat P1
  feedback absorbs it (measured: see docs/cassie.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hlip.errors import InvalidParameter
from hlip.orbits import Stance, p2_orbit_from_step_width
from hlip.params import HLIPParams
from hlip.stepping import P1Stepping, P2Stepping, SteppingController

__all__ = ["GaitParams", "StepPlanner", "leg_length_targets", "smoothstep", "swing_height_target"]


@dataclass(frozen=True)
class GaitParams:
    """Gait constants (SI units). Defaults: T_SSP 0.35 s, T_DSP 0.05 s (peer values)."""

    t_ssp_s: float = 0.35
    t_dsp_s: float = 0.05
    leg_length_m: float = 0.84  # nominal leg length L0 (hip-pitch joint to foot centre)
    z0_m: float = 0.8  # H-LIP height (COM height at L0, measured ~0.80 m)
    swing_retraction_m: float = 0.13
    push_off_m: float = 0.0
    touchdown_extension_m: float = 0.04
    late_extension_m_s: float = 0.4
    blend_fraction: float = 0.85
    coronal_step_width_m: float = 0.22  # cP2 nominal step width w (l_L = v T - w, l_R = v T + w)
    sagittal_p2_asymmetry_m: float = 0.05  # sP2 "step width" (l_L = v T - a, l_R = v T + a)
    cp1_virtual_offset_m: float = 0.11
    swing_target: str = "foot-height"  # "foot-height" or "profile" (see swing_height_target)
    swing_apex_m: float = 0.12
    touchdown_height_m: float = 0.0  # swing foot height target at the end of SSP
    late_descent_m_s: float = 0.3
    min_step_width_m: float = 0.1
    cp1_mode: str = "virtual-point"  # or "offset-step": state about the real foot, offset on the step only
    cp1_predict_about_foot: bool = False  # True: predict about the real foot (tried: falls)
    coronal_gain_scale: float = 1.0  # extra factor on the coronal gain
    gain_scale: float = 1.0  # stepping gain K = gain_scale * K* (K* deadbeat, seed Eq. 15)

    def hlip(self) -> HLIPParams:
        """The H-LIP parameters of both planes."""
        return HLIPParams(z0=self.z0_m, t_ssp=self.t_ssp_s, t_dsp=self.t_dsp_s)


def smoothstep(s: float, duration: float) -> tuple[float, float, float]:
    """Quintic smoothstep c(s) from 0 at s=0 to 1 at s=duration, and dc/ds, d^2c/ds^2."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= duration:
        return 1.0, 0.0, 0.0
    x = s / duration
    c = x**3 * (10 - 15 * x + 6 * x * x)
    dc = 30 * x * x * (1 - x) ** 2 / duration
    ddc = 60 * x * (1 - x) * (1 - 2 * x) / duration**2
    return c, dc, ddc


def leg_length_targets(
    gp: GaitParams, t_in_ssp: float, swing_start_m: float
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Stance and swing leg length targets ``(L, Ldot, Lddot)`` at ``t_in_ssp`` [s]."""
    T = gp.t_ssp_s
    L0 = gp.leg_length_m
    # stance: push-off over the last 30 % of SSP
    c, dc, ddc = smoothstep(t_in_ssp - 0.7 * T, 0.3 * T)
    stance = (L0 + gp.push_off_m * c, gp.push_off_m * dc, gp.push_off_m * ddc)
    if t_in_ssp >= T:
        late = t_in_ssp - T
        L_end = L0 + gp.touchdown_extension_m
        return stance, (L_end + gp.late_extension_m_s * late, gp.late_extension_m_s, 0.0)
    c, dc, ddc = smoothstep(t_in_ssp, T)
    L_end = L0 + gp.touchdown_extension_m
    base = (1 - c) * swing_start_m + c * L_end
    dbase = dc * (L_end - swing_start_m)
    ddbase = ddc * (L_end - swing_start_m)
    w = math.pi / T
    h = gp.swing_retraction_m
    sn, cs = math.sin(w * t_in_ssp), math.cos(w * t_in_ssp)
    bump = h * sn * sn
    dbump = 2 * h * w * sn * cs
    ddbump = 2 * h * w * w * (cs * cs - sn * sn)
    return stance, (base - bump, dbase - dbump, ddbase - ddbump)


def swing_height_target(gp: GaitParams, t_in_ssp: float, z_start_m: float) -> tuple[float, float, float]:
    """Swing foot height above the stance foot ``(z, zdot, zddot)`` [m, m/s, m/s^2]: blended from its
    lift-off value to ``touchdown_height_m`` at T_SSP, plus an ``swing_apex_m`` ``sin^2`` bump; past
    T_SSP it keeps descending at ``late_descent_m_s`` until touchdown is detected."""
    T = gp.t_ssp_s
    z_end = gp.touchdown_height_m
    if t_in_ssp >= T:
        return z_end - gp.late_descent_m_s * (t_in_ssp - T), -gp.late_descent_m_s, 0.0
    c, dc, ddc = smoothstep(t_in_ssp, T)
    w = math.pi / T
    h = gp.swing_apex_m
    sn, cs = math.sin(w * t_in_ssp), math.cos(w * t_in_ssp)
    # arrival term: g(T) = 0 with g'(T) = -late_descent (the foot meets the floor at T_SSP moving down)
    v = -gp.late_descent_m_s
    t = t_in_ssp
    g = v * (t - T) * t**3 / T**3
    dg = v * (t**3 + 3 * (t - T) * t**2) / T**3
    ddg = v * (6 * t**2 + 6 * (t - T) * t) / T**3
    z = (1 - c) * z_start_m + c * z_end + h * sn * sn + g
    dz = dc * (z_end - z_start_m) + 2 * h * w * sn * cs + dg
    ddz = ddc * (z_end - z_start_m) + 2 * h * w * w * (cs * cs - sn * sn) + ddg
    return z, dz, ddz


def _plane_controller(
    kind: str, params: HLIPParams, velocity: float, p2_width: float, gain_scale: float
) -> SteppingController:
    gain = gain_scale * params.deadbeat_gain
    if kind == "p1":
        return P1Stepping(params, velocity, gain)
    if kind == "p2":
        orbit = p2_orbit_from_step_width(params, velocity, p2_width)
        return P2Stepping(params, velocity, gain=gain, orbit=orbit)
    raise InvalidParameter("orbit", kind, "'p1' or 'p2'")


class StepPlanner:
    """H-LIP stepping in both planes: desired step length (x) and step width (y) from the COM state.

    The sagittal state is ``x = COM_x - stance foot centre_x``; the coronal one is
    ``y = COM_y - stance point_y`` with the stance point the foot centre (cP2) or the virtual stance
    point (cP1, see the module docstring).
    """

    def __init__(self, gp: GaitParams, sagittal: str, coronal: str, velocity: tuple[float, float]) -> None:
        self.gp = gp
        self.sagittal_kind = sagittal
        self.coronal_kind = coronal
        self.params = gp.hlip()
        self.set_velocity(velocity)

    def set_velocity(self, velocity: tuple[float, float]) -> None:
        """Switch both planes to the orbits of ``velocity`` = (vx, vy) [m/s]."""
        self.velocity = (float(velocity[0]), float(velocity[1]))
        gp = self.gp
        self.sagittal = _plane_controller(
            self.sagittal_kind, self.params, self.velocity[0], gp.sagittal_p2_asymmetry_m, gp.gain_scale
        )
        self.coronal = _plane_controller(
            self.coronal_kind,
            self.params,
            self.velocity[1],
            gp.coronal_step_width_m,
            gp.gain_scale * gp.coronal_gain_scale,
        )

    def coronal_offset_m(self, stance: Stance) -> float:
        """Virtual stance point minus the stance foot centre in y [m] (0 for cP2)."""
        if self.coronal_kind != "p1":
            return 0.0
        sgn = 1.0 if stance is Stance.LEFT else -1.0
        return -sgn * self.gp.cp1_virtual_offset_m

    def coronal_state(self, com_y_rel_stance_m: float, stance: Stance) -> float:
        """Coronal H-LIP position (COM minus the (virtual) stance point) [m]."""
        if self.gp.cp1_mode == "offset-step":
            return com_y_rel_stance_m
        return com_y_rel_stance_m - self.coronal_offset_m(stance)

    def desired_steps(
        self,
        x_m: float,
        vx_m_s: float,
        y_m: float,
        vy_m_s: float,
        t_in_ssp_s: float,
        stance: Stance,
    ) -> tuple[float, float]:
        """Desired (step length x, step width y) [m], swing foot minus stance foot, from the COM state
        relative to the stance foot centre (x, y [m]; vx, vy [m/s]) at ``t_in_ssp_s``."""
        lx = float(self.sagittal.step_length_continuous(x_m, vx_m_s, t_in_ssp_s, stance))
        if self.coronal_kind == "p1" and self.gp.cp1_predict_about_foot:
            # predict the pre-impact state with the real pivot (the foot), then apply the P1 law to
            # it expressed about the virtual stance point
            yp, vp = self.coronal.predict_pre_impact(y_m, vy_m_s, t_in_ssp_s)
            yv_pre = self.coronal_state(float(yp), stance)
            ly_virtual = float(self.coronal.step_length(yv_pre, float(vp), stance))
        else:
            yv = self.coronal_state(y_m, stance)
            ly_virtual = float(self.coronal.step_length_continuous(yv, vy_m_s, t_in_ssp_s, stance))
        # foot-to-foot = virtual-to-virtual + offset(stance) - offset(next stance)
        ly = ly_virtual + self.coronal_offset_m(stance) - self.coronal_offset_m(stance.other)
        # kinematic safety: the swing foot never lands closer than min_step_width_m to the stance
        # foot's side (legs must not cross); inactive on the converged orbits, it acts in transients
        w = self.gp.min_step_width_m
        ly = min(ly, -w) if stance is Stance.LEFT else max(ly, w)
        return lx, ly
