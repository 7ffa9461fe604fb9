"""Desired output trajectories of the walking gait and the H-LIP step planner (seed Sec. IV-B, IV-C).

* Leg lengths: by default (``WalkConfig.gait_source="aslip"``) the stance and DSP legs follow the
  aSLIP optimized gait's physical leg (:class:`AslipLegProfile`; measured in docs/cassie.md); with
  ``gait_source="simple"`` (and for a bare ``ControllerConfig``) a simple periodic profile. Stance
  leg at the nominal length ``L0`` with a small push-off extension at the end of SSP; swing leg
  retracting by ``swing_retraction_m`` at mid-swing (``sin^2`` bump) and blended from its lift-off
  length to ``L0 + touchdown_extension_m`` at the end of SSP; past the nominal SSP end it keeps
  extending at ``late_extension_m_s`` until touchdown is detected.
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

import bisect
import dataclasses
import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hlip.dynamics import step_to_step_matrices
from hlip.errors import InvalidParameter
from hlip.orbits import Stance, p2_orbit_from_step_width
from hlip.params import HLIPParams
from hlip.stepping import P1Stepping, P2Stepping, SteppingController

if TYPE_CHECKING:
    from hlip.aslip.trajopt import DomainTrajectory, Gait

_Traj = Callable[[float], tuple[float, float, float]]

__all__ = [
    "AslipLegProfile",
    "AslipMapping",
    "GaitParams",
    "StepPlanner",
    "leg_length_targets",
    "smoothstep",
    "swing_height_target",
]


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
    # cP1 pivot model: "virtual" (the law's H-LIP pivots about the virtual stance point) or "foot"
    # (the COM pivots about the real foot: the prediction is about the foot and the known pivot bias
    # moves the law's fixed point, StepPlanner.pivot_bias; see docs/cassie.md)
    cp1_pivot: str = "foot"
    coronal_gain_scale: float = 1.0  # extra factor on the coronal gain
    gain_scale: float = 1.0  # stepping gain K = gain_scale * K* (K* deadbeat, seed Eq. 15)
    # step-to-step model-error compensation (StepPlanner.record_touchdown): "off", "w" (dynamics
    # residual w per stance) or "w+step" (w and the swing-foot placement error d per stance)
    model_error: str = "w+step"
    model_error_window: int = 3  # residuals averaged per stance (the last N steps of each stance)
    model_error_average: str = "median"  # or "mean", over the window (the median ignores one push)
    # rate of the planned step fed forward to the swing foot before T_SSP (StepPlanner.desired_step_rates):
    # "hlip" (the law's own model: 0) or "pivot" (cp1_pivot="virtual" only: the drift of the virtual-
    # point prediction along the flow about the real foot; a diagnosis variant: gait 2 falls, docs)
    step_rate_model: str = "hlip"

    def hlip(self) -> HLIPParams:
        """The H-LIP parameters of both planes."""
        return HLIPParams(z0=self.z0_m, t_ssp=self.t_ssp_s, t_dsp=self.t_dsp_s)


@dataclass(frozen=True)
class AslipMapping:
    """How the aSLIP gait's leg lengths are mapped onto Cassie's (see :class:`AslipLegProfile`).

    Attributes:
        leg: "actuated" (the aSLIP's actuated rest length ``L``, its input) or "physical" (the aSLIP's
            physical leg ``r = L - s``, mass to foot, spring compression ``s`` included). Cassie's
            leg-length output is the physical hip-to-foot distance (springs deflected).
        scale: factor on the deviation from the mean (1: offset map; 0 would be the simple profile).
        dsp: "gait" (both DSP legs follow the aSLIP DSP trailing / leading legs) or "constant" (the
            trailing leg holds the SSP stance leg's mapped end value, the leading leg the mapped start
            value of the next SSP stance leg: continuous with the SSP targets, no DSP length change).
        touchdown_blend: fraction of T_SSP over which the SSP stance target blends from the leg's
            measured length at the start of SSP into the mapped profile, ``L = (1 - c) L_start + c
            L_map(t)`` (the seed's smoothing, Eq. 21's construction; 0: the mapped profile from the start).
        retime: "nominal" (the aSLIP SSP time is scaled to T_SSP) or "measured" (to the previous SSP's
            measured duration, so the profile ends when the robot's SSP does).
        anchor: which aSLIP value maps onto Cassie's ``L0``: "ssp-mean" (the time mean of the SSP stance
            leg) or "touchdown" (the SSP stance leg at its start, i.e. the DSP end).
    """

    leg: str = "physical"
    scale: float = 1.0
    dsp: str = "gait"
    touchdown_blend: float = 0.0
    retime: str = "nominal"
    anchor: str = "ssp-mean"

    def __post_init__(self) -> None:
        if self.leg not in ("actuated", "physical"):
            raise InvalidParameter("leg", self.leg, "'actuated' or 'physical'")
        if self.dsp not in ("gait", "constant"):
            raise InvalidParameter("dsp", self.dsp, "'gait' or 'constant'")
        if self.retime not in ("nominal", "measured"):
            raise InvalidParameter("retime", self.retime, "'nominal' or 'measured'")
        if self.anchor not in ("ssp-mean", "touchdown"):
            raise InvalidParameter("anchor", self.anchor, "'ssp-mean' or 'touchdown'")
        if not (0.0 <= self.scale <= 2.0):
            raise InvalidParameter("scale", self.scale, "a number in [0, 2]")
        if not (0.0 <= self.touchdown_blend <= 1.0):
            raise InvalidParameter("touchdown_blend", self.touchdown_blend, "a number in [0, 1]")


def _physical_leg(d: DomainTrajectory) -> tuple[np.ndarray, np.ndarray]:
    """Knot times and the aSLIP's physical leg length ``r = L - s`` [m] over a domain.

    Stepping in place, both feet stand under the mass (foot x = 0 within the optimization's tolerance),
    so both legs have ``r = sqrt(x^2 + z^2)`` of the mass position (seed Appendix: ``r_i = |p - f_i|``;
    the spring compression ``s = L - r`` included)."""
    X = np.asarray(d.X, float)
    return np.asarray(d.t, float), np.hypot(X[0], X[1])


class _SplineTraj:
    """``(r, r_dot, r_ddot)`` of a natural cubic spline through the knots, held after the end.

    Called with an array it evaluates the scipy spline; :meth:`scalar` evaluates the same piecewise
    cubic on Python floats (the controller calls it at every tick: ~1 us instead of ~40 us)."""

    def __init__(self, t: np.ndarray, r: np.ndarray) -> None:
        from scipy.interpolate import CubicSpline

        self._cs = CubicSpline(t, r, bc_type="natural")
        self._x: list[float] = self._cs.x.tolist()
        self._c: list[list[float]] = self._cs.c.T.tolist()  # per interval: h^3, h^2, h, 1 coefficients
        self.T = float(t[-1])
        a, b, c, d = self._c[-1]
        h = self._x[-1] - self._x[-2]
        self._end = ((a * h + b) * h + c) * h + d

    def __call__(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        cs = self._cs
        ta = np.clip(np.asarray(tau, float), 0.0, self.T)
        past = np.asarray(tau, float) >= self.T
        return cs(ta), np.where(past, 0.0, cs(ta, 1)), np.where(past, 0.0, cs(ta, 2))

    def scalar(self, tau: float) -> tuple[float, float, float]:
        """The same at one time ``tau`` [s]."""
        if tau >= self.T:
            return self._end, 0.0, 0.0
        ta = max(tau, 0.0)
        i = min(max(bisect.bisect_right(self._x, ta) - 1, 0), len(self._c) - 1)
        h = ta - self._x[i]
        a, b, c, d = self._c[i]
        return ((a * h + b) * h + c) * h + d, (3.0 * a * h + 2.0 * b) * h + c, 6.0 * a * h + 2.0 * b


@dataclass(frozen=True)
class AslipLegProfile:
    """The aSLIP optimized gait's leg-length trajectories, mapped onto Cassie's leg length.

    The aSLIP leg runs from a point mass at ~0.97 m to the ground contact point; Cassie's output is
    hip-pitch joint to foot centre, springs deflected, with nominal ``L0`` ~0.84 m. The map keeps the
    *variation* of the trajectory around an anchor value of the aSLIP SSP stance leg (``mean_m``: its
    time mean, or its start value): ``L = L0 + scale (l_aslip(tau) - mean_m)`` (``scale`` 1: offset
    only), the time scaled to the controller's domain durations (``tau = t T_gait / T``; identity when
    the H-LIP timing is the gait's). ``l_aslip`` is by default the aSLIP's physical leg ``r = L - s``
    (seed Appendix: ``r_i = |p - f_i|``, ``s`` the spring compression), the counterpart of Cassie's
    output; the actuated ``L`` (the seed's "leg length actuation", Sec. III-B, tracked by Eq. 20 on the
    aSLIP) is selectable. Used for the SSP stance leg (``stance``) and both DSP legs (``dsp``:
    trailing = the SSP stance leg that ends, leading = the leg that landed); the swing leg keeps the
    foot-height target. ``mapping`` selects the leg, the anchor, the DSP treatment, the touchdown blend
    (seed Eq. 21's smoothing) and the re-timing (:class:`AslipMapping`).
    """

    ssp_stance: _Traj
    dsp_trailing: _Traj
    dsp_leading: _Traj
    mean_m: float
    t_ssp_s: float
    t_dsp_s: float
    scale: float = 1.0
    mapping: AslipMapping = AslipMapping()

    @staticmethod
    def from_gait(
        gait: Gait, scale: float | None = None, mapping: AslipMapping | None = None
    ) -> AslipLegProfile:
        """The profile of an optimized gait (:func:`hlip.aslip.get_gait` / :func:`hlip.aslip.load_gait`).

        ``scale`` (if given) overrides ``mapping.scale``."""
        from hlip.aslip.control import GaitReference

        m = mapping if mapping is not None else AslipMapping()
        if scale is not None:
            m = dataclasses.replace(m, scale=float(scale))
        st_f: Callable[..., tuple[np.ndarray, np.ndarray, np.ndarray]]
        tr_f: Callable[..., tuple[np.ndarray, np.ndarray, np.ndarray]]
        ld_f: Callable[..., tuple[np.ndarray, np.ndarray, np.ndarray]]
        if m.leg == "physical":
            # stepping in place both legs have the same r: the SSP stance leg's and both DSP legs'
            st_f = _SplineTraj(*_physical_leg(gait.ssp))
            tr_f = ld_f = _SplineTraj(*_physical_leg(gait.dsp))
        else:
            ref = GaitReference.from_gait(gait, overrun="hold")
            st_f, tr_f, ld_f = ref.ssp_stance, ref.dsp_trailing, ref.dsp_leading
        ts = np.asarray(gait.ssp.t, float)
        if m.anchor == "touchdown":
            mean = float(st_f(ts[:1])[0][0])
        else:
            mean = float(np.trapezoid(st_f(ts)[0], ts) / ts[-1])

        def wrap(tr: Callable[..., tuple[np.ndarray, np.ndarray, np.ndarray]]) -> _Traj:
            if isinstance(tr, _SplineTraj):
                return tr.scalar

            def f(tau: float) -> tuple[float, float, float]:
                L, Ld, Ldd = tr(np.array([tau]))
                return float(np.ravel(L)[0]), float(np.ravel(Ld)[0]), float(np.ravel(Ldd)[0])

            return f

        return AslipLegProfile(wrap(st_f), wrap(tr_f), wrap(ld_f), mean, gait.t_ssp, gait.t_dsp, m.scale, m)

    def _map(self, tr: _Traj, L0: float, t: float, k: float) -> tuple[float, float, float]:
        L, Ld, Ldd = tr(t * k)
        a = self.scale
        return L0 + a * (L - self.mean_m), a * Ld * k, a * Ldd * k * k

    def stance(
        self,
        gp: GaitParams,
        t_in_ssp: float,
        start_m: float | None = None,
        t_ssp_measured_s: float | None = None,
    ) -> tuple[float, float, float]:
        """SSP stance leg ``(L, Ldot, Lddot)`` at ``t_in_ssp`` [s] (held after the end).

        ``start_m``: the stance leg's measured length at the start of SSP (used with
        ``mapping.touchdown_blend``); ``t_ssp_measured_s``: the previous SSP's measured duration (used
        with ``mapping.retime="measured"``)."""
        m = self.mapping
        T = gp.t_ssp_s
        if m.retime == "measured" and t_ssp_measured_s is not None and t_ssp_measured_s > 0.5 * T:
            T = float(t_ssp_measured_s)
        L, Ld, Ldd = self._map(self.ssp_stance, gp.leg_length_m, t_in_ssp, self.t_ssp_s / T)
        if start_m is None or m.touchdown_blend <= 0.0:
            return L, Ld, Ldd
        c, dc, ddc = smoothstep(t_in_ssp, m.touchdown_blend * gp.t_ssp_s)
        e = L - start_m
        return start_m + c * e, dc * e + c * Ld, ddc * e + 2 * dc * Ld + c * Ldd

    def dsp(
        self, gp: GaitParams, t_in_dsp: float
    ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """DSP (trailing, leading) leg ``(L, Ldot, Lddot)`` at ``t_in_dsp`` [s]."""
        L0 = gp.leg_length_m
        if self.mapping.dsp == "constant":
            end = self._map(self.ssp_stance, L0, 1e9, 1.0)[0]  # held end value of the SSP stance leg
            start = self._map(self.ssp_stance, L0, 0.0, 1.0)[0]
            return (end, 0.0, 0.0), (start, 0.0, 0.0)
        k = self.t_dsp_s / gp.t_dsp_s
        return self._map(self.dsp_trailing, L0, t_in_dsp, k), self._map(self.dsp_leading, L0, t_in_dsp, k)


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
        if gp.model_error not in ("off", "w", "w+step"):
            raise InvalidParameter("model_error", gp.model_error, "'off', 'w' or 'w+step'")
        if gp.model_error_average not in ("mean", "median"):
            raise InvalidParameter("model_error_average", gp.model_error_average, "'mean' or 'median'")
        if gp.cp1_pivot not in ("virtual", "foot"):
            raise InvalidParameter("cp1_pivot", gp.cp1_pivot, "'virtual' or 'foot'")
        if gp.step_rate_model not in ("hlip", "pivot"):
            raise InvalidParameter("step_rate_model", gp.step_rate_model, "'hlip' or 'pivot'")
        A, B = step_to_step_matrices(self.params)
        self._A, self._B = A, B[:, 0]
        eye = np.eye(2)
        # period-2 fixed-point shift: [X_L; X_R] with X_R = A X_L + B u_L + w_R, X_L = A X_R + B u_R + w_L
        self._M = np.block([[-A, eye], [eye, -A]])
        n = max(int(gp.model_error_window), 1)
        self._w: dict[Stance, deque[np.ndarray]] = {s: deque(maxlen=n) for s in Stance}
        self._d: dict[Stance, deque[np.ndarray]] = {s: deque(maxlen=n) for s in Stance}
        self._last_td: tuple[Stance, np.ndarray, np.ndarray] | None = None
        self._corr = {s: np.zeros(2) for s in Stance}
        self._shift = {s: np.zeros(2) for s in Stance}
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
        # the laws are affine in the pre-impact state: u = u*_s + Kv (X - X*_s); Kv per plane
        self._kv = np.array(
            [
                [
                    float(c.step_length(1.0, 0.0) - c.step_length(0.0, 0.0)),
                    float(c.step_length(0.0, 1.0) - c.step_length(0.0, 0.0)),
                ]
                for c in (self.sagittal, self.coronal)
            ]
        )
        self._corr = {s: self._correction(s) for s in Stance}

    # ------------------------------------------------------------ model-error compensation
    def record_touchdown(
        self,
        stance: Stance,
        state: tuple[float, float, float, float],
        realised_step: tuple[float, float],
        commanded_step: tuple[float, float],
    ) -> None:
        """Feed one touchdown (end of ``stance``'s SSP) to the model-error estimate.

        ``state`` = (x, vx, y, vy): the measured pre-impact H-LIP state (as :meth:`desired_steps` takes
        it, y about the stance foot centre); ``realised_step``: the new pivot minus the old one (x: ankle
        to ankle, y: foot centre to foot centre) at touchdown; ``commanded_step``: the desired step of
        the swing-foot output at touchdown. Both steps foot to foot [m].

        The robot's step-to-step map is the H-LIP's plus an error (Xiong & Ames 2021):
        ``X_{k+1} = A X_k + B u_k + w``. The residual ``w = X_{k+1} - A X_k - B u_k`` (realised u_k) is
        kept per plane and per stance of the SSP that produced ``X_{k+1}``; ``d = realised -
        commanded`` per stance of the step. See :meth:`correction`.
        """
        off = self.coronal_offset_m(stance) - self.coronal_offset_m(stance.other)
        X = np.array([[state[0], state[1]], [self.coronal_state(state[2], stance), state[3]]])
        u = np.array([realised_step[0], realised_step[1] - off])  # coronal: virtual to virtual
        uc = np.array([commanded_step[0], commanded_step[1] - off])
        last = self._last_td
        if last is not None and last[0] is stance.other:
            _, X0, u0 = last
            w = X - X0 @ self._A.T - np.outer(u0, self._B)
            self._w[stance].append(w)
        self._d[stance].append(u - uc)
        self._last_td = (stance, X, u)
        self._corr = {s: self._correction(s) for s in Stance}

    def reset_model_error(self) -> None:
        """Forget the model-error estimates."""
        for q in (*self._w.values(), *self._d.values()):
            q.clear()
        self._last_td = None
        self._corr = {s: self._correction(s) for s in Stance}

    def model_error(self) -> dict[str, list[float]]:
        """Current estimates (for logging): w per stance (per plane: [position, velocity]) and d."""
        out: dict[str, list[float]] = {}
        for st in Stance:
            name = "left" if st is Stance.LEFT else "right"
            w = np.mean(self._w[st], axis=0) if self._w[st] else np.zeros((2, 2))
            d = np.mean(self._d[st], axis=0) if self._d[st] else np.zeros(2)
            out[f"w_{name}"] = [float(x) for x in w.ravel()]
            out[f"d_{name}"] = [float(x) for x in d]
        return out

    @property
    def foot_pivot(self) -> bool:
        """Whether the cP1 law accounts for the COM pivoting about the real foot (``cp1_pivot="foot"``)."""
        return self.coronal_kind == "p1" and self.gp.cp1_pivot == "foot"

    def pivot_bias(self, stance: Stance) -> np.ndarray:
        """Known coronal step-to-step bias (y [m], vy [m/s]) of ``stance``'s SSP in the law's (virtual
        point) coordinates: the COM falls about the real foot, ``y = y_v + o`` with ``o`` the virtual
        point minus the foot (:meth:`coronal_offset_m`), so ``yddot_v = lam^2 (y_v + o)`` and over T_SSP
        the pre-impact state gains
        ``w = o (cosh(lam T) - 1, lam sinh(lam T))`` (seed Eq. 3 with a constant forcing). Zero for cP2
        and for ``cp1_pivot="virtual"``."""
        if not self.foot_pivot:
            return np.zeros(2)
        lam, T = self.params.lam, self.params.t_ssp
        o = self.coronal_offset_m(stance)
        return o * np.array([math.cosh(lam * T) - 1.0, lam * math.sinh(lam * T)])

    def fixed_point_shift(self, stance: Stance) -> np.ndarray:
        """(dy, dvy) of the coronal pre-impact fixed point of ``stance`` moved by the known pivot bias
        (:meth:`pivot_bias`) and, when the compensation is on, the estimated residuals."""
        return self._shift[stance]

    def correction(self, stance: Stance) -> np.ndarray:
        """The current step correction (x, y) [m] for a step from ``stance`` (see :meth:`_correction`;
        updated at each :meth:`record_touchdown`)."""
        return self._corr[stance]

    def _correction(self, stance: Stance) -> np.ndarray:
        """Step correction (x, y) [m] of the model-error compensation for a step from ``stance``.

        With the per-stance window averages (``model_error_average``) of the residuals ``w_L, w_R``
        the robot's period-2 fixed point under the H-LIP orbit steps ``u*_L, u*_R`` moves by ``dX``
        solving ``dX_R = A dX_L + w_R``, ``dX_L = A dX_R + w_L``; the stepping law about the moved
        fixed point is ``u = u*_s + Kv (X - X*_s - dX_s) = law(X) - Kv dX_s``, which makes the
        realised steps (hence the mean velocity, = sum of steps / time) those of the orbit.
        ``"w+step"`` also subtracts the average placement error ``d_s`` so that the realised step,
        not the commanded one, is ``u``.
        Zero until both stances have two residuals, except for cP1 with ``cp1_pivot="foot"``, where
        the known pivot bias (:meth:`pivot_bias`) stands in for w before that and with ``"off"`` (it
        is the law's model of the real pivot, not an estimate).
        """
        mode = self.gp.model_error
        avg = np.median if self.gp.model_error_average == "median" else np.mean
        # prior: the known pivot bias (zero unless cp1_pivot="foot"); the measured residuals include it
        wl = np.zeros((2, 2))
        wr = np.zeros((2, 2))
        wl[1], wr[1] = self.pivot_bias(Stance.LEFT), self.pivot_bias(Stance.RIGHT)
        estimated = mode != "off" and len(self._w[Stance.LEFT]) >= 2 and len(self._w[Stance.RIGHT]) >= 2
        if estimated:
            wl = avg(np.array(self._w[Stance.LEFT]), axis=0)
            wr = avg(np.array(self._w[Stance.RIGHT]), axis=0)
        elif not self.foot_pivot:
            self._shift[stance] = np.zeros(2)
            return np.zeros(2)
        corr = np.zeros(2)
        for p in range(2):
            z = np.linalg.solve(self._M, np.concatenate([wr[p], wl[p]]))
            dX = z[:2] if stance is Stance.LEFT else z[2:]
            corr[p] = -float(self._kv[p] @ dX)
            if p == 1:
                self._shift[stance] = dX.copy()
        if estimated and mode == "w+step" and self._d[stance]:
            corr -= avg(np.array(self._d[stance]), axis=0)
        return corr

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

    def desired_step_rates(
        self,
        x_m: float,
        vx_m_s: float,
        y_m: float,
        vy_m_s: float,
        t_in_ssp_s: float,
        stance: Stance,
        steps: tuple[float, float] | None = None,
    ) -> tuple[float, float]:
        """Time derivative (x, y) [m/s] of :meth:`desired_steps` along the H-LIP flow (seed Eq. 3).

        Before the nominal end of SSP the law is evaluated on the closed-form pre-impact prediction,
        which is constant along the LIP flow it predicts with: rate 0 (``step_rate_model="pivot"``
        with ``cp1_pivot="virtual"``: the drift of the virtual-point prediction along the flow about
        the real foot, ``Kv Phi(T - t) (0, lambda^2 o)``). Past it (a late touchdown) the law is
        evaluated on the current state, ``u = u*_s + Kv (X - X*_s)``, whose derivative along the flow
        ``Xdot = (v, lambda^2 p)`` is ``Kv (v, lambda^2 p)`` per plane, p about the pivot the COM falls
        about in the law's model: x about the ankle; y about the foot centre (cP2, and cP1 with
        ``cp1_pivot="foot"``) or the virtual stance point (``cp1_pivot="virtual"``).
        ``steps``: the value of :meth:`desired_steps` at the same state; a plane whose step sits on
        the leg-crossing limit gets rate 0.
        """
        lam2 = self.params.lam**2
        if t_in_ssp_s < self.params.t_ssp:
            if self.gp.step_rate_model != "pivot" or self.foot_pivot:
                return 0.0, 0.0
            # the law's prediction assumes the COM falls about the (virtual) stance point; it falls
            # about the real foot, so the prediction drifts at Phi(T - t) (0, lam^2 (p - p_virtual))
            a = lam2 * (y_m - self.coronal_state(y_m, stance))
            tau = self.params.t_ssp - t_in_ssp_s
            lam = self.params.lam
            ry = float(self._kv[1] @ (math.sinh(lam * tau) / lam * a, math.cosh(lam * tau) * a))
            if steps is not None and abs(abs(steps[1]) - self.gp.min_step_width_m) < 1e-12:
                ry = 0.0
            return 0.0, ry
        rx = float(self._kv[0] @ (vx_m_s, lam2 * x_m))
        yl = y_m if self.foot_pivot else self.coronal_state(y_m, stance)
        ry = float(self._kv[1] @ (vy_m_s, lam2 * yl))
        if steps is not None and abs(abs(steps[1]) - self.gp.min_step_width_m) < 1e-12:
            ry = 0.0
        return rx, ry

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
        if self.foot_pivot or (self.coronal_kind == "p1" and self.gp.cp1_predict_about_foot):
            # predict the pre-impact state with the real pivot (the foot), then apply the P1 law to
            # it expressed about the virtual stance point
            yp, vp = self.coronal.predict_pre_impact(y_m, vy_m_s, t_in_ssp_s)
            yv_pre = self.coronal_state(float(yp), stance)
            ly_virtual = float(self.coronal.step_length(yv_pre, float(vp), stance))
        else:
            yv = self.coronal_state(y_m, stance)
            ly_virtual = float(self.coronal.step_length_continuous(yv, vy_m_s, t_in_ssp_s, stance))
        corr = self.correction(stance)
        lx += float(corr[0])
        ly_virtual += float(corr[1])
        # foot-to-foot = virtual-to-virtual + offset(stance) - offset(next stance)
        ly = ly_virtual + self.coronal_offset_m(stance) - self.coronal_offset_m(stance.other)
        # kinematic safety: the swing foot never lands closer than min_step_width_m to the stance
        # foot's side (legs must not cross); inactive on the converged orbits, it acts in transients
        w = self.gp.min_step_width_m
        ly = min(ly, -w) if stance is Stance.LEFT else max(ly, w)
        return lx, ly
