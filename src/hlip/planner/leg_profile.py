"""The aSLIP optimized gait's leg lengths mapped onto a biped's leg-length outputs (seed Sec. III-IV).

By default (``gait_source="aslip"``) the stance and DSP legs follow the aSLIP optimized gait's
physical leg (:class:`AslipLegProfile`, measured in docs/cassie.md); :class:`AslipMapping` selects the
leg, anchor, DSP treatment and retiming.
"""

from __future__ import annotations

import bisect
import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from hlip.errors import InvalidParameter
from hlip.planner.gait_params import GaitParams
from hlip.planner.trajectories import smooth_blend

if TYPE_CHECKING:
    from hlip.aslip.trajopt import DomainTrajectory, Gait

_Traj = Callable[[float], tuple[float, float, float]]
_StanceFn = Callable[[float, float | None, float | None], tuple[float, float, float]]

__all__ = ["AslipLegProfile", "AslipMapping"]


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
        dsp_lead: "profile" (the DSP leading leg follows the profile from its start) or "touchdown"
            (the profile plus its offset at touchdown, ``L_meas - L_lead(0)`` taken through the level
            hip's inverse ``L_p = sqrt(L^2 - dx^2 + c^2)``: the hip keeps the height the trailing leg
            holds it at, over the measured feet, whatever their heights; with ``touchdown_blend`` the
            SSP stance target then blends from the measured length into the profile, so a step up or
            down raises or lowers the hip over that blend instead of within the 50 ms DSP).
        touchdown_blend: fraction of T_SSP over which the SSP stance target blends from the leg's
            measured length at the start of SSP into the mapped profile, ``L = (1 - c) L_start + c
            L_map(t)`` (the seed's smoothing, Eq. 21's construction; 0: the mapped profile from the start).
        retime: "nominal" (the aSLIP SSP time is scaled to T_SSP) or "measured" (to the previous SSP's
            measured duration, so the profile ends when the robot's SSP does).
        anchor: which aSLIP value maps onto Cassie's ``L0``: "ssp-mean" (the time mean of the SSP stance
            leg) or "touchdown" (the SSP stance leg at its start, i.e. the DSP end).
    """

    leg: Literal["actuated", "physical"] = "physical"
    scale: float = 1.0
    dsp: Literal["gait", "constant"] = "gait"
    dsp_lead: Literal["profile", "touchdown"] = "profile"
    touchdown_blend: float = 0.0
    retime: Literal["nominal", "measured"] = "nominal"
    anchor: Literal["ssp-mean", "touchdown"] = "ssp-mean"

    def __post_init__(self) -> None:
        if self.leg not in ("actuated", "physical"):
            raise InvalidParameter("leg", self.leg, "'actuated' or 'physical'")
        if self.dsp not in ("gait", "constant"):
            raise InvalidParameter("dsp", self.dsp, "'gait' or 'constant'")
        if self.dsp_lead not in ("profile", "touchdown"):
            raise InvalidParameter("dsp_lead", self.dsp_lead, "'profile' or 'touchdown'")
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
        c, dc, ddc = smooth_blend(t_in_ssp, m.touchdown_blend * gp.t_ssp_s)
        e = L - start_m
        return start_m + c * e, dc * e + c * Ld, ddc * e + 2 * dc * Ld + c * Ldd

    def _map_evaluator(self, tr: _Traj, L0: float) -> Callable[[float, float], tuple[float, float, float]]:
        """``self._map(tr, L0, t, k)`` as one function of ``(t, k)``: for a spline its evaluation
        (:meth:`_SplineTraj.scalar`) inlined, its knots and coefficients and the map's constants
        bound once (the same operations in the same order, so the same floats)."""
        a, mean = self.scale, self.mean_m
        spline = getattr(tr, "__self__", None)
        if not isinstance(spline, _SplineTraj):  # (the actuated leg's GaitReference: its call)
            mapped = self._map
            return lambda t, k: mapped(tr, L0, t, k)
        xs, cs, t_end, end, last = spline._x, spline._c, spline.T, spline._end, len(spline._c) - 1
        bisect_right = bisect.bisect_right

        def evaluate(t: float, k: float) -> tuple[float, float, float]:
            tau = t * k
            if tau >= t_end:
                r, rd, rdd = end, 0.0, 0.0
            else:
                ta = max(tau, 0.0)
                i = bisect_right(xs, ta) - 1
                if i < 0:
                    i = 0
                elif i > last:
                    i = last
                h = ta - xs[i]
                c3, c2, c1, c0 = cs[i]
                r = ((c3 * h + c2) * h + c1) * h + c0
                rd, rdd = (3.0 * c3 * h + 2.0 * c2) * h + c1, 6.0 * c3 * h + 2.0 * c2
            return L0 + a * (r - mean), a * rd * k, a * rdd * k * k

        return evaluate

    def stance_evaluator(self, gp: GaitParams) -> _StanceFn:
        """:meth:`stance` for the gait ``gp`` as one function of ``(t_in_ssp, start_m,
        t_ssp_measured_s)``: the same operations in the same order, so the same floats
        (tests/test_leg_profile_evaluator.py), with the mapping's choices, the gait's constants and
        the spline's knots and coefficients bound once instead of looked up at every call (the
        controller's per-tick path: ~0.6 us against ~0.9 us)."""
        m = self.mapping
        T0, tg = gp.t_ssp_s, self.t_ssp_s
        half = 0.5 * T0
        k0 = tg / T0
        measured = m.retime == "measured"
        blend, blend_s = m.touchdown_blend > 0.0, m.touchdown_blend * gp.t_ssp_s
        mapped = self._map_evaluator(self.ssp_stance, gp.leg_length_m)

        def evaluate(
            t: float, start_m: float | None = None, t_meas: float | None = None
        ) -> tuple[float, float, float]:
            k = k0
            if measured and t_meas is not None and t_meas > half:
                k = tg / float(t_meas)
            L, Ld, Ldd = mapped(t, k)
            if start_m is None or not blend:
                return L, Ld, Ldd
            c, dc, ddc = smooth_blend(t, blend_s)
            e = L - start_m
            return start_m + c * e, dc * e + c * Ld, ddc * e + 2 * dc * Ld + c * Ldd

        return evaluate

    def stance_table(self, gp: GaitParams) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """:meth:`stance_evaluator`'s constants as arrays for a compiled evaluation
        (:func:`hlip.robots.cassie.ssp_setup.stance_leg`, the same floats): ``(par, knots, coef)``
        with ``par`` = (1, k0 = T_gait / T_SSP, T_SSP / 2, T_gait, retime "measured", blend on,
        blend time [s], the spline's end time [s] and held end value [m], L0 [m], scale, mean [m],
        last interval, 2.0: the blend's square exponent), ``knots`` (n,) [s] and ``coef`` (n - 1,
        4) per interval (``h^3, h^2, h, 1``); None where the stance leg is not a spline (the
        actuated leg's reference)."""
        spline = getattr(self.ssp_stance, "__self__", None)
        if not isinstance(spline, _SplineTraj):
            return None
        m = self.mapping
        T0, tg = gp.t_ssp_s, self.t_ssp_s
        par = np.array(
            [
                1.0, tg / T0, 0.5 * T0, tg, 1.0 if m.retime == "measured" else 0.0,
                1.0 if m.touchdown_blend > 0.0 else 0.0, m.touchdown_blend * gp.t_ssp_s, spline.T,
                spline._end, gp.leg_length_m, self.scale, self.mean_m, float(len(spline._c) - 1), 2.0,
            ]
        )  # fmt: skip
        return par, np.array(spline._x, dtype=np.float64), np.array(spline._c, dtype=np.float64)

    def dsp_evaluator(
        self, gp: GaitParams
    ) -> Callable[[float], tuple[tuple[float, float, float], tuple[float, float, float]]]:
        """:meth:`dsp` for the gait ``gp`` as one function of ``t_in_dsp`` (the same floats,
        tests/test_leg_profile_evaluator.py): the constant pair of ``mapping.dsp="constant"`` once,
        otherwise the two legs' maps by :meth:`_map_evaluator` (one evaluation where both legs are
        the same trajectory, as the physical leg's are)."""
        if self.mapping.dsp == "constant":
            pair = self.dsp(gp, 0.0)
            return lambda t: pair
        k = self.t_dsp_s / gp.t_dsp_s
        L0 = gp.leg_length_m
        trail = self._map_evaluator(self.dsp_trailing, L0)
        if self.dsp_leading == self.dsp_trailing:  # (the same bound method: the same values)

            def both(t: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
                v = trail(t, k)
                return v, v

            return both
        lead = self._map_evaluator(self.dsp_leading, L0)
        return lambda t: (trail(t, k), lead(t, k))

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
