"""Swing-foot and leg-length trajectories of one step (seed Sec. IV-C), robot-agnostic.

* Leg lengths (``gait_source="simple"``, and a bare controller config): stance leg at the nominal
  length ``L0`` with a small push-off extension at the end of SSP; swing leg retracting by
  ``swing_retraction_m`` at mid-swing (``sin^2`` bump) and blended from its lift-off length to
  ``L0 + touchdown_extension_m`` at the end of SSP; past the nominal SSP end it keeps extending at
  ``late_extension_m_s`` until touchdown is detected.
* Swing foot height (``swing_target="foot-height"``, default): the height above the stance foot
  that the swing leg length is servoed to, so that touchdown happens at T_SSP whatever the step
  size (with a pure length profile a wide step lands late and a narrow one early, which breaks the
  fixed-duration assumption of the H-LIP).
* :func:`swing_length_target`: the swing leg length (hip to foot centre) that puts the foot at the
  height target, with its first and second time derivatives.
* :func:`level_hip_length`: a leg-length target that keeps the hip at the profile's height whatever
  the leg's sagittal angle (``leg_target="height"``, the H-LIP's constant COM height at speed).
* :func:`smooth_blend`: the quintic blend ``c(t)`` of the seed's smoothing construction
  ``l(t) = (1 - c(t)) l0 + c(t) l^d(t)``.
"""

from __future__ import annotations

import math

from hlip.planner.gait_params import GaitParams

__all__ = [
    "leg_length_targets",
    "level_hip_length",
    "smooth_blend",
    "swing_bump",
    "swing_height_target",
    "swing_length_target",
]


def smooth_blend(s: float, duration: float) -> tuple[float, float, float]:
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
    c, dc, ddc = smooth_blend(t_in_ssp - 0.7 * T, 0.3 * T)
    stance = (L0 + gp.push_off_m * c, gp.push_off_m * dc, gp.push_off_m * ddc)
    if t_in_ssp >= T:
        late = t_in_ssp - T
        L_end = L0 + gp.touchdown_extension_m
        return stance, (L_end + gp.late_extension_m_s * late, gp.late_extension_m_s, 0.0)
    c, dc, ddc = smooth_blend(t_in_ssp, T)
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


def swing_bump(t_in_ssp: float, T: float, smooth: bool) -> tuple[float, float, float]:
    """The swing height's bump ``b(t)`` and its first two derivatives (apex 1 at T/2, 0 at 0 and T).

    ``smooth=False`` (``swing_liftoff="sin2"``): ``sin^2(pi t / T)``, whose acceleration jumps to
    ``2 (pi / T)^2`` at lift-off. ``smooth=True`` (``"smooth"``): on the rising half the quintic
    ``r(s) = a3 s^3 + a4 s^4 + a5 s^5`` in ``s = 2 t / T`` with ``r(0) = r'(0) = r''(0) = 0`` and
    ``r, r', r''`` equal to ``sin^2``'s at T/2 (1, 0, ``-pi^2 / 2`` in s): ``a3 = 10 - pi^2/4``,
    ``a4 = -15 + pi^2/2``, ``a5 = 6 - pi^2/4`` (the smoothstep plus ``pi^2/2`` times ``(s^3 - 2 s^4 +
    s^5) / 2``, which carries ``r''(1)``); ``sin^2`` on the falling half, so the apex and the
    touchdown are unchanged and the bump is C2. The upward acceleration then rises from 0 to its
    maximum (the same 19 m/s^2 with the default apex) over ~0.04 s instead of at the first tick
    (docs/cassie.md, (g))."""
    w = math.pi / T
    if smooth and t_in_ssp < 0.5 * T:
        q = math.pi * math.pi / 4.0
        a3, a4, a5 = 10.0 - q, -15.0 + 2.0 * q, 6.0 - q
        u = 2.0 * t_in_ssp / T
        k = 2.0 / T
        b = u**3 * (a3 + u * (a4 + u * a5))
        db = k * u**2 * (3 * a3 + u * (4 * a4 + u * 5 * a5))
        ddb = k * k * u * (6 * a3 + u * (12 * a4 + u * 20 * a5))
        return b, db, ddb
    sn, cs = math.sin(w * t_in_ssp), math.cos(w * t_in_ssp)
    return sn * sn, 2 * w * sn * cs, 2 * w * w * (cs * cs - sn * sn)


def swing_height_target(gp: GaitParams, t_in_ssp: float, z_start_m: float) -> tuple[float, float, float]:
    """Swing foot height above the stance foot ``(z, zdot, zddot)`` [m, m/s, m/s^2]: blended from its
    lift-off value to ``swing_touchdown_height_m`` at T_SSP, plus an ``swing_apex_m`` bump
    (:func:`swing_bump`); past
    T_SSP it keeps descending at ``late_descent_m_s`` until touchdown is detected."""
    T = gp.t_ssp_s
    z_end = gp.swing_touchdown_height_m
    if t_in_ssp >= T:
        return z_end - gp.late_descent_m_s * (t_in_ssp - T), -gp.late_descent_m_s, 0.0
    c, dc, ddc = smooth_blend(t_in_ssp, T)
    h = gp.swing_apex_m
    b, db, ddb = swing_bump(t_in_ssp, T, gp.swing_liftoff == "smooth")
    # arrival term: g(T) = 0 with g'(T) = -late_descent (the foot meets the floor at T_SSP moving down)
    v = -gp.late_descent_m_s
    t = t_in_ssp
    g = v * (t - T) * t**3 / T**3
    dg = v * (t**3 + 3 * (t - T) * t**2) / T**3
    ddg = v * (6 * t**2 + 6 * (t - T) * t) / T**3
    z = (1 - c) * z_start_m + c * z_end + h * b + g
    dz = dc * (z_end - z_start_m) + h * db + dg
    ddz = ddc * (z_end - z_start_m) + h * ddb + ddg
    return z, dz, ddz


def swing_length_target(
    d_m: tuple[float, float],
    v_m_s: tuple[float, float],
    a_m_s2: tuple[float, float],
    dv_m: float,
    dv_rate_m_s: float,
    z_ddot_m_s2: float,
    full: bool,
) -> tuple[float, float, float]:
    """Swing leg length target ``(L, Ldot, Lddot)`` [m, m/s, m/s^2] that puts the swing foot at the
    height target: ``L = sqrt(dx^2 + dy^2 + dv^2)`` with ``d`` = foot centre minus hip (horizontal,
    ``v_m_s`` its rate, ``a_m_s2`` its acceleration) and ``dv`` = hip height above the stance foot
    minus the foot's height target (``dv_rate_m_s`` its rate, the target's acceleration
    ``z_ddot_m_s2``; the hip's vertical acceleration is taken as 0, the LIP's constant height).

    ``Lddot`` is the exact second derivative ``(|v|^2 + dv'^2 - Ldot^2 + d . a - dv zddot) / L`` when
    ``full`` (``GaitParams.swing_length_ff="full"``), else only ``-dv zddot / L`` (the height target's
    own acceleration). The real leg length has the same horizontal terms, so without them the
    length row's PD absorbs them as a disturbance and the foot height error carries them: at speed
    the long, wide step's foot lands ~20 ms early and the other stance's late (docs/cassie.md,
    issue 9 (f))."""
    dx, dy = d_m
    vx, vy = v_m_s
    L = math.sqrt(dx * dx + dy * dy + dv_m * dv_m)
    Ld = (dx * vx + dy * vy + dv_m * dv_rate_m_s) / L
    Ldd = -dv_m * z_ddot_m_s2 / L
    if full:
        ax, ay = a_m_s2
        Ldd += (vx * vx + vy * vy + dv_rate_m_s * dv_rate_m_s - Ld * Ld + dx * ax + dy * ay) / L
    return L, Ld, Ldd


def level_hip_length(
    profile: tuple[float, float, float], dx: float, dx_dot: float, dx_ddot: float, dx_ref: float = 0.0
) -> tuple[float, float, float]:
    """Leg-length target ``(L, Ldot, Lddot)`` [m, m/s, m/s^2] that keeps the hip at the height the
    profile length ``L_p`` gives with the hip over the leg's sagittal pivot: ``L = sqrt(L_p^2 + dx^2 -
    dx_ref^2)``, ``dx`` [m] the sagittal hip-minus-foot offset (``dx_dot`` [m/s], ``dx_ddot`` [m/s^2]
    its rates) and ``dx_ref`` [m] the pivot-minus-foot offset (fixed while the foot stands; 0: the
    pivot is the foot point itself).

    The H-LIP (seed Sec. II) holds the COM at z0 in SSP and DSP; a leg held at the profile's length
    drops the hip by ``L_p - sqrt(L_p^2 - dx^2)`` (5 cm at dx = 0.3 m, i.e. 1 m/s on Cassie) and, in
    DSP, two such legs hold the hip midway between the feet. With the hip height h and the lateral
    offset fixed, ``L^2 - dx^2`` is constant, equal to ``L_p^2 - dx_ref^2`` (the profile's length with
    the hip over the pivot). Derivatives: ``L Ldot = L_p Ldot_p + dx dxdot`` and ``L Lddot + Ldot^2 =
    L_p Lddot_p + Ldot_p^2 + dx dxddot + dxdot^2``."""
    Lp, Lpd, Lpdd = profile
    L = math.sqrt(Lp * Lp + dx * dx - dx_ref * dx_ref)
    Ld = (Lp * Lpd + dx * dx_dot) / L
    Ldd = (Lp * Lpdd + Lpd * Lpd + dx * dx_ddot + dx_dot * dx_dot - Ld * Ld) / L
    return L, Ld, Ldd
