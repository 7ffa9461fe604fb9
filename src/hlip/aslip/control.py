"""aSLIP walking control (seed Sec. III-B/C): leg-length tracking of the optimized gait and H-LIP stepping.

* Leg length: every leg tracks the optimized ``L^d(t)`` of its role (SSP: stance / swing; DSP: trailing /
  leading). ``indexing="step"``: indexed by the time since the step began (lift-off), the DSP
  continuing the gait from the event-timed T_SSP, so every step replays the gait's leg trajectories and
  T_SSP + T_DSP stays the gait's period (seed Sec. III-C; :meth:`GaitReference.desired_step`).
  Default ``indexing="touchdown"``: the same, except that the DSP's trailing (push-off) leg starts the
  gait's DSP trajectory at touchdown, as the landing leg starts loading then (with an early touchdown
  the step clock kept it on its stance trajectory while the landing leg loaded: both legs loaded at
  once and threw the mass up, docs/aslip.md). ``indexing="domain"``: by the time since the domain
  began. Past the gait's domain duration the leg follows the gait's next domain (or holds the end
  value, option ``overrun="hold"``, domain indexing; see :class:`GaitReference`). The input is the
  seed's linear feedback (Sec. III-B, Eq. 20)::

      L_ddot_i = L_ddot^d_i - Kp (L_i - L^d_i) - Kd (L_dot_i - L_dot^d_i)

  evaluated by the simulator at every tick (zero-order hold over the tick). With ``pushoff="vertical"``
  (default) the *trailing* leg of the DSP (the push-off leg) tracks ``L^d`` with its vertical length
  ``L - (r - z)`` instead of ``L`` (:func:`hlip.aslip.model._tracked_output`): in place ``r = z`` and
  nothing changes; walking, the inclined push-off leg is extended by its excess ``r - z`` over the mass
  height, so its spring deflection and push-off force follow the gait's instead of unloading early
  (docs/aslip.md, *Mismatch*); the corrected target is limited to the leg range (``leg_max``: the leg
  is held there, :func:`hlip.aslip.model.build_dynamics`). ``pushoff="length"`` is the plain replay of
  the actuated length.
* Swing/landing leg: with ``swing="vertical"`` (default) the swing leg tracks ``L^d`` with its vertical
  extent (its length is ``L^d + r_sw - z`` to the planned foot point, limited to the leg range), so it
  touches down when the gait's swing length reaches the ground below the mass, and the DSP's leading
  leg keeps the vertical output; the simulator reads ``swing_output`` (touchdown guard, the leg state at
  the events, :class:`hlip.aslip.sim.HybridSimulator`). T_SSP then falls with speed (seed Fig. 5(e);
  docs/aslip.md). ``swing="length"``: the actuated length (touchdown at ``L_sw = |p - foot|``).
* P2 boundary: ``x_minus_rule="reach"`` (default) replaces an orbit beyond the gait leg's reach by the
  nearest reachable P2 orbit (:func:`hlip.aslip.matching.reachable_x_minus_left`); ``"fixed"`` uses
  ``x_minus_left`` as given.
* Swing foot: the aSLIP swing leg is massless, so its foot is placed directly at the step length
  (seed Eq. 21) ``l(t) = (1 - c(t)) l_0 + c(t) l^d(t)`` measured from the stance foot,
  where ``l_0`` is the swing foot's position relative to the stance foot at the start of the SSP (minus
  the previous step length), ``c`` a smoothstep from 0 to 1 over ``smoothing_fraction * T_SSP`` and
  ``l^d(t)`` the H-LIP step length (seed Theorems 2.1 / 2.2: Eq. 13 for P1, Eq. 19 for P2)
  evaluated continuously from the current ``(x - a_stance, x_dot)`` through the closed-form
  predicted pre-impact state (:meth:`hlip.stepping.SteppingController.step_length_continuous`).
* The H-LIP's ``z0``, ``T_SSP``, ``T_DSP`` come from the gait; the aSLIP's durations are set by its events.
* Command: ``v^d = 0`` (the H-LIP origin) before ``t_command``, then ``velocity`` (optionally ramped at
  ``ramp`` [m/s^2]); the command of a step is sampled at its SSP start. For P2 the boundary position
  ``x_minus_left`` applies once the command is non-zero (before, P2 at the origin is used).
* H-LIP: ``hlip="matched"`` (default) uses the aSLIP's step-to-step map linearised about the gait
  (:class:`hlip.aslip.matching.GaitLinearization`, its P1/P2 orbits and deadbeat gain,
  :class:`hlip.aslip.matching.MatchedStepping`); ``hlip="gait"`` the H-LIP with the gait's z0, T_SSP,
  T_DSP (:func:`hlip_params_from_gait`, seed Eqs. 13, 19). With the matched map, ``timing="realised"``
  (default) predicts with each stance's last realised T_SSP and T_DSP (recorded at every lift-off,
  :meth:`WalkingController.on_ssp_start`; docs/aslip.md, P2); ``timing="gait"`` with the gait's.
  ``flow="realised"`` (default) takes each stance's SSP flow and the DSP flow after it from the last
  realised step of that stance: ``lam^2 = F / (m r)`` of its legs at the simulator's ticks
  (:meth:`on_ssp_profile`, :meth:`on_dsp_profile`, :meth:`GaitLinearization.with_ssp_profile`,
  ``with_dsp_profile``), the linear time-varying map of the walking gait instead of the in-place one;
  ``flow="gait"``: the gait's (the gain stays the gait map's deadbeat gain either way).
* Optional Raibert-style derivative term (seed Sec. III-C comparison): ``+ K_d (v_i - v_{i-1})`` with
  ``v_i`` the mean velocity of the last completed step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hlip.aslip.matching import GaitLinearization, MatchedStepping, reach_limit, reachable_x_minus_left
from hlip.aslip.trajopt import DomainTrajectory, Gait
from hlip.errors import InvalidParameter
from hlip.orbits import Stance
from hlip.params import HLIPParams
from hlip.stepping import P1Stepping, P2Stepping, SteppingController

__all__ = [
    "DEFAULT_X_MINUS_LEFT",
    "GaitReference",
    "LegTrajectory",
    "WalkingController",
    "hlip_params_from_gait",
    "smoothstep",
]

FloatArray = NDArray[np.float64]

DEFAULT_X_MINUS_LEFT = 0.05  # [m], P2 left pre-impact position (seed: -0.05 m; docs/aslip.md, P2)


def smoothstep(s: ArrayLike) -> FloatArray:
    """``c = 3 s^2 - 2 s^3`` on ``s`` clipped to [0, 1] (C1, 0 -> 1)."""
    sa = np.clip(np.asarray(s, float), 0.0, 1.0)
    return sa * sa * (3.0 - 2.0 * sa)


@dataclass(frozen=True)
class LegTrajectory:
    """A leg length that is piecewise quadratic in time (constant ``L_ddot`` per interval).

    Attributes:
        t: knot times (n + 1) [s]; L, L_dot: values at the knots [m], [m/s]; L_ddot: per interval [m/s^2].
    """

    t: FloatArray
    L: FloatArray
    L_dot: FloatArray
    L_ddot: FloatArray

    def __call__(self, tau: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(L^d, L_dot^d, L_ddot^d) at times ``tau`` [s] since the domain began; held after the end."""
        ta = np.asarray(tau, float)
        n = len(self.L_ddot)
        k = np.clip(np.searchsorted(self.t, ta, side="right") - 1, 0, n - 1)
        dt = np.clip(ta, self.t[0], None) - self.t[k]
        a = self.L_ddot[k]
        L = self.L[k] + self.L_dot[k] * dt + 0.5 * a * dt * dt
        Ld = self.L_dot[k] + a * dt
        past = ta >= self.t[-1]
        L = np.where(past, self.L[-1], L)
        Ld = np.where(past, 0.0, Ld)
        a = np.where(past, 0.0, a)
        return L, Ld, a

    @staticmethod
    def concat(parts: list[LegTrajectory]) -> LegTrajectory:
        """The trajectories one after the other, each from its own start values (each junction knot
        takes the next part's start; the last part is held after its end)."""
        T = 0.0
        ts, Ls, Lds, Us = [], [], [], []
        for i, p in enumerate(parts):
            last = i == len(parts) - 1
            ts.append(T + (p.t if last else p.t[:-1]))
            Ls.append(p.L if last else p.L[:-1])
            Lds.append(p.L_dot if last else p.L_dot[:-1])
            Us.append(p.L_ddot)
            T += float(p.t[-1])
        return LegTrajectory(np.concatenate(ts), np.concatenate(Ls), np.concatenate(Lds), np.concatenate(Us))


def _leg_traj(d: DomainTrajectory, leg: int) -> LegTrajectory:
    # Re-integrate the knots from the first one with the piecewise-constant input, so the reference is
    # exactly consistent (the collocation already makes it exact up to the solver tolerance).
    t, U = d.t, d.U[leg]
    L = np.empty(len(t))
    Ld = np.empty(len(t))
    L[0], Ld[0] = d.X[4 + 2 * leg, 0], d.X[5 + 2 * leg, 0]
    for k in range(len(U)):
        h = t[k + 1] - t[k]
        L[k + 1] = L[k] + Ld[k] * h + 0.5 * U[k] * h * h
        Ld[k + 1] = Ld[k] + U[k] * h
    return LegTrajectory(t, L, Ld, np.asarray(U, float))


@dataclass(frozen=True)
class GaitReference:
    """The gait's leg-length references by role: SSP stance/swing, DSP trailing/leading.

    ``overrun`` says what a leg tracks when its domain lasts longer than in the gait: ``"hold"`` keeps
    the end value (zero rates); ``"continue"`` (default) follows the periodic continuation of the gait,
    i.e. the next domain's reference of the same leg (SSP stance -> DSP trailing, SSP swing -> DSP
    leading, DSP trailing -> SSP swing, DSP leading -> SSP stance) and holds after that one ends.
    Holding the DSP's end value can keep a trailing leg loaded forever (it only unloads by retracting),
    which is why the continuation is the default (docs/aslip.md).
    """

    ssp_stance: LegTrajectory
    ssp_swing: LegTrajectory
    dsp_trailing: LegTrajectory
    dsp_leading: LegTrajectory
    overrun: str = "continue"
    _step_legs: tuple[LegTrajectory, LegTrajectory] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.overrun not in ("hold", "continue"):
            raise InvalidParameter("overrun", self.overrun, "'hold' or 'continue'")
        # whole-step trajectories of the two legs for step indexing (one evaluation per leg)
        trailing = LegTrajectory.concat([self.ssp_stance, self.dsp_trailing, self.ssp_swing])
        leading = LegTrajectory.concat([self.ssp_swing, self.dsp_leading, self.ssp_stance])
        object.__setattr__(self, "_step_legs", (trailing, leading))

    @staticmethod
    def from_gait(gait: Gait, overrun: str = "continue") -> GaitReference:
        return GaitReference(
            _leg_traj(gait.ssp, 0),
            _leg_traj(gait.ssp, 1),
            _leg_traj(gait.dsp, 0),
            _leg_traj(gait.dsp, 1),
            overrun,
        )

    @staticmethod
    def _eval(first: LegTrajectory, then: LegTrajectory | None, tau: FloatArray) -> FloatArray:
        return GaitReference._chain([first] if then is None else [first, then], tau)

    @staticmethod
    def _chain(parts: list[LegTrajectory], tau: FloatArray) -> FloatArray:
        """The trajectories of ``parts`` one after the other (each from its own time 0), the last one
        held after its end, at times ``tau`` since the first began."""
        L, Ld, Ldd = parts[0](tau)
        T = parts[0].t[-1]
        for nxt in parts[1:]:
            late = tau >= T  # at the junction: the next part's start (its rate, not the held zero)
            if np.any(late):
                L2, Ld2, Ldd2 = nxt(tau - T)
                L, Ld, Ldd = np.where(late, L2, L), np.where(late, Ld2, Ld), np.where(late, Ldd2, Ldd)
            T = T + nxt.t[-1]
        return np.vstack([L, Ld, Ldd])

    def desired_step(
        self, domain: str, stance: int, tau: ArrayLike, t_ssp: float, t_ssp_trailing: float | None = None
    ) -> FloatArray:
        """Step-clock indexing: the desired ``(L, L_dot, L_ddot)`` of legs 0 and 1 (6 x n) at the time
        ``t`` since the step began (lift-off), ``t = tau`` in the SSP and ``t = t_ssp + tau`` in the DSP
        (``t_ssp``: the SSP's event-timed duration). Each leg follows its gait trajectory over the whole
        step (stance -> trailing -> next swing; swing -> leading -> next stance) whatever the domain,
        so every step repeats the gait's leg trajectory in time (seed Sec. III-C: the sum
        T_SSP + T_DSP stays consistent across orbits). ``t_ssp_trailing`` [s], if given, indexes the
        DSP's trailing leg instead (the gait's T_SSP: its push-off starts at touchdown, the controller's
        ``indexing="touchdown"``)."""
        ta = np.asarray(tau, float)
        if domain == "ssp":
            return self.desired("ssp", stance, ta)
        ts = ta + float(t_ssp)
        tt = ts if t_ssp_trailing is None else ta + float(t_ssp_trailing)
        trailing, leading = self._step_legs
        a, b = np.vstack(trailing(tt)), np.vstack(leading(ts))
        return np.vstack([a, b]) if stance == 0 else np.vstack([b, a])

    def desired(self, domain: str, stance: int, tau: ArrayLike) -> FloatArray:
        """Desired ``(L, L_dot, L_ddot)`` of physical legs 0 and 1 (6 x n) at domain times ``tau`` [s].

        ``stance`` is the SSP stance leg; in the DSP it is the trailing leg."""
        ta = np.asarray(tau, float)
        cont = self.overrun == "continue"
        if domain == "ssp":
            a = self._eval(self.ssp_stance, self.dsp_trailing if cont else None, ta)
            b = self._eval(self.ssp_swing, self.dsp_leading if cont else None, ta)
        else:
            a = self._eval(self.dsp_trailing, self.ssp_swing if cont else None, ta)
            b = self._eval(self.dsp_leading, self.ssp_stance if cont else None, ta)
        return np.vstack([a, b]) if stance == 0 else np.vstack([b, a])


def hlip_params_from_gait(gait: Gait, g: float = 9.81) -> HLIPParams:
    """H-LIP parameters of the gait: ``z0`` = mean mass height, ``T_SSP``, ``T_DSP`` of the gait."""
    return HLIPParams(z0=gait.z0, t_ssp=gait.t_ssp, t_dsp=gait.t_dsp, g=g)


class WalkingController:
    """Leg tracking + H-LIP stepping for the aSLIP (module docstring).

    Args:
        gait: The optimized stepping-in-place gait.
        orbit: ``"p1"`` or ``"p2"`` (seed Theorem 2.1 or 2.2, deadbeat gain K*, Eq. 15).
        velocity: Commanded velocity v^d after ``t_command`` [m/s].
        x_minus_left: P2 left-stance pre-impact position [m] (default +0.05 m; the seed uses -0.05 m,
            which for forward walking gives a backward left step and loses accuracy above 0.4 m/s,
            docs/aslip.md).
        t_command: Time the command switches from 0 to ``velocity`` [s].
        ramp: If given, the command rises at this rate [m/s^2] instead of jumping.
        kp, kd: Leg-length tracking gains [1/s^2], [1/s].
        raibert_kd: Derivative gain K_d [s] of the Raibert-style comparison (0: pure H-LIP stepping).
        smoothing_fraction: ``c(t)`` reaches 1 at this fraction of the gait's T_SSP.
        overrun: Reference past a domain's gait duration (:class:`GaitReference`).
        indexing: ``"domain"``: ``L^d`` indexed by the time since the domain began (the DSP restarts the
            gait's DSP at touchdown); ``"step"``: by the time since the step began (lift-off), so the
            DSP continues the gait's leg trajectories from the event-timed T_SSP
            (:meth:`GaitReference.desired_step`); ``"touchdown"``: as ``"step"`` with the DSP's
            trailing leg from the gait's DSP start at touchdown (module docstring).
        hlip: ``"matched"``: the stepping law on the gait's linearised step-to-step map;
            ``"gait"``: the H-LIP with the gait's z0, T_SSP, T_DSP (module docstring).
        pushoff: ``"vertical"``: the DSP's trailing leg tracks its vertical length; ``"length"``: its
            actuated length (module docstring).
        swing: ``"vertical"``: the swing and DSP leading leg track their vertical extent; ``"length"``:
            the actuated length (module docstring).
        x_minus_rule: ``"reach"``: the P2 boundary moved toward P1 within the gait leg's reach;
            ``"fixed"``: as given (:meth:`p2_boundary`).
        timing: ``"realised"``: the matched law predicts with each stance's last realised durations
            (:attr:`durations`); ``"gait"``: with the gait's (module docstring; ``hlip="matched"`` only).
        flow: ``"realised"``: the matched law's SSP and DSP flows from each stance's last realised step
            (``lam^2 = F / (m r)`` measured); ``"gait"``: the gait's (module docstring).
        hlip_stepping: False places the swing foot at the stance foot (``l^d = 0``, open-loop stepping
            in place; used to re-simulate the optimized gait).
    """

    def __init__(
        self,
        gait: Gait,
        orbit: str = "p1",
        velocity: float = 0.0,
        *,
        x_minus_left: float = DEFAULT_X_MINUS_LEFT,
        t_command: float = 2.0,
        ramp: float | None = None,
        kp: float = 2500.0,
        kd: float = 100.0,
        raibert_kd: float = 0.0,
        smoothing_fraction: float = 0.8,
        hlip_stepping: bool = True,
        overrun: str = "continue",
        indexing: str = "touchdown",
        hlip: str = "matched",
        pushoff: str = "vertical",
        swing: str = "vertical",
        x_minus_rule: str = "reach",
        timing: str = "realised",
        flow: str = "realised",
        g: float = 9.81,
    ) -> None:
        if orbit not in ("p1", "p2"):
            raise InvalidParameter("orbit", orbit, "'p1' or 'p2'")
        for name, val in (("velocity", velocity), ("x_minus_left", x_minus_left), ("raibert_kd", raibert_kd)):
            if not math.isfinite(val):
                raise InvalidParameter(name, val, "finite")
        if ramp is not None and not (math.isfinite(ramp) and ramp > 0):
            raise InvalidParameter("ramp", ramp, "> 0 [m/s^2] or None")
        if indexing not in ("domain", "step", "touchdown"):
            raise InvalidParameter("indexing", indexing, "'domain', 'step' or 'touchdown'")
        if not 0 < smoothing_fraction <= 1:
            raise InvalidParameter("smoothing_fraction", smoothing_fraction, "in (0, 1]")
        self.gait = gait
        self.reference = GaitReference.from_gait(gait, overrun)
        self.hlip = hlip_params_from_gait(gait, g)
        self.orbit = orbit
        self.velocity = float(velocity)
        self.x_minus_left = float(x_minus_left)
        self.t_command = float(t_command)
        self.ramp = ramp
        self.gains = (float(kp), float(kd))
        self.raibert_kd = float(raibert_kd)
        self.smoothing_time = smoothing_fraction * gait.t_ssp
        self.touchdown_arm_time = 0.5 * gait.t_ssp
        self.nominal_durations = (gait.t_ssp, gait.t_dsp)
        self.hlip_stepping = bool(hlip_stepping)
        self.indexing = indexing
        if hlip not in ("matched", "gait"):
            raise InvalidParameter("hlip", hlip, "'matched' or 'gait'")
        self.hlip_model = hlip
        self.linearization = GaitLinearization.from_gait(gait) if hlip == "matched" else None
        if pushoff not in ("vertical", "length"):
            raise InvalidParameter("pushoff", pushoff, "'vertical' or 'length'")
        self.pushoff = pushoff
        if swing not in ("vertical", "length"):
            raise InvalidParameter("swing", swing, "'vertical' or 'length'")
        self.swing_output = swing  # read by the simulator (touchdown guard, leg state at the events)
        if x_minus_rule not in ("reach", "fixed"):
            raise InvalidParameter("x_minus_rule", x_minus_rule, "'reach' or 'fixed'")
        self.x_minus_rule = x_minus_rule
        if timing not in ("realised", "gait"):
            raise InvalidParameter("timing", timing, "'realised' or 'gait'")
        self.timing = timing
        if flow not in ("realised", "gait"):
            raise InvalidParameter("flow", flow, "'realised' or 'gait'")
        self.flow = flow
        # per stance: the map with the flows of its last realised SSP and the DSP after it
        # (flow="realised"); the gait's until both stances have one
        self._ssp_profiles: dict[Stance, tuple[FloatArray, FloatArray]] = {}
        self._dsp_maps: dict[Stance, GaitLinearization] = {}
        self._ssp_maps: dict[Stance, GaitLinearization] | None = None
        # last realised (T_SSP, T_DSP) [s] of each stance's step; the gait's until one is measured
        self.durations = {Stance.LEFT: self.nominal_durations, Stance.RIGHT: self.nominal_durations}
        self._step = (math.nan, -1)  # (start time [s], stance) of the current step
        self._boundary: dict[float, float] = {}
        self.reach = reach_limit(gait)
        self._reach_map = self.linearization or GaitLinearization.hlip(gait.z0, gait.t_ssp, gait.t_dsp, g)
        self._t_ssp = gait.t_ssp  # event-timed duration of the current step's SSP (step indexing)
        self._cache: dict[float, SteppingController | MatchedStepping] = {}
        self._stepper: SteppingController | MatchedStepping = self._controller(0.0)
        self._l0 = 0.0
        self._raibert = 0.0
        self.step_velocities: list[float] = []

    def __repr__(self) -> str:
        return (
            f"WalkingController(orbit={self.orbit!r}, velocity={self.velocity:g} m/s from "
            f"t = {self.t_command:g} s, x_minus_left={self.x_minus_left:g} m, indexing={self.indexing!r})"
        )

    def command(self, t: float) -> float:
        """Commanded velocity v^d(t) [m/s]."""
        if t < self.t_command:
            return 0.0
        if self.ramp is None:
            return self.velocity
        magnitude = min(abs(self.velocity), self.ramp * (t - self.t_command))
        return math.copysign(magnitude, self.velocity)

    def _controller(self, v: float) -> SteppingController | MatchedStepping:
        maps = self._ssp_maps if self.flow == "realised" else None
        if self.linearization is not None and (self.timing == "realised" or maps is not None):
            xm = self.p2_boundary(v)
            durations = dict(self.durations) if self.timing == "realised" else None
            return MatchedStepping(self.linearization, self.orbit, v, xm, durations, maps)
        key = round(v, 12)
        c: SteppingController | MatchedStepping | None = self._cache.get(key)
        if c is None:
            xm = self.p2_boundary(v)
            if self.linearization is not None:
                c = MatchedStepping(self.linearization, self.orbit, v, xm)
            elif self.orbit == "p1":
                c = P1Stepping(self.hlip, v)
            else:
                c = P2Stepping(self.hlip, v, xm)
            self._cache[key] = c
        return c

    def p2_boundary(self, v: float) -> float:
        """The P2 left boundary ``x^-_L`` [m] used at command ``v`` [m/s]: 0 at ``v = 0`` (P2 at the origin),
        else ``x_minus_left``, moved toward the P1 boundary just enough for the orbit to stay within the
        leg's reach when ``x_minus_rule="reach"`` (:func:`hlip.aslip.matching.reachable_x_minus_left`)."""
        if self.orbit != "p2" or v == 0.0:
            return 0.0
        if self.x_minus_rule == "fixed":
            return self.x_minus_left
        key = round(v, 12)
        if key not in self._boundary:
            self._boundary[key] = reachable_x_minus_left(self._reach_map, v, self.x_minus_left, self.reach)
        return self._boundary[key]

    @property
    def stepper(self) -> SteppingController | MatchedStepping:
        """The H-LIP stepping controller of the current step."""
        return self._stepper

    def on_ssp_start(self, t: float, l0: float, stance: int = 0) -> None:
        """A new SSP on leg ``stance`` begins at ``t`` [s]; the swing foot is at ``l0`` [m] from the stance
        foot. The step that just ended (lift-off at ``t``) gives its stance's realised durations."""
        t0, prev = self._step
        if prev >= 0 and math.isfinite(t0):
            self.durations[Stance(prev)] = (self._t_ssp, float(t - t0 - self._t_ssp))
        self._step = (float(t), int(stance))
        self._stepper = self._controller(self.command(t))
        self._l0 = float(l0)
        v = self.step_velocities
        self._raibert = self.raibert_kd * (v[-1] - v[-2]) if self.raibert_kd and len(v) >= 2 else 0.0

    def on_ssp_profile(self, stance: int, tau: ArrayLike, lam2: ArrayLike) -> None:
        """The SSP on leg ``stance`` ended; its stance ``lam^2 = F / (m r)`` [1/s^2] at times ``tau`` [s]
        (the simulator's ticks). With ``flow="realised"`` (and the matched map) that stance's SSP
        flow becomes this one (:meth:`GaitLinearization.with_ssp_profile`) from the next step on; P1
        uses the mean of the two stances' last profiles (one orbit for both, like the durations)."""
        if self.linearization is None or self.flow != "realised":
            return
        self._ssp_profiles[Stance(stance)] = (np.asarray(tau, float), np.asarray(lam2, float))
        self._update_maps(stance)

    def on_dsp_profile(
        self, trailing: int, tau: ArrayLike, lam2_trailing: ArrayLike, lam2_leading: ArrayLike
    ) -> None:
        """The DSP after the SSP on leg ``trailing`` ended (lift-off); the trailing / leading legs'
        ``lam^2`` [1/s^2] at times ``tau`` [s]. With ``flow="realised"`` the DSP after that stance
        becomes this one (:meth:`GaitLinearization.with_dsp_profile`)."""
        if self.linearization is None or self.flow != "realised":
            return
        self._dsp_maps[Stance(trailing)] = self.linearization.with_dsp_profile(
            tau, lam2_trailing, lam2_leading
        )
        self._update_maps(trailing)

    def _update_maps(self, stance: int) -> None:
        assert self.linearization is not None
        lin = self.linearization
        prof = self._ssp_profiles
        if len(prof) < 2:
            return  # the gait's flow until both stances have a measured SSP
        both = (Stance.LEFT, Stance.RIGHT)
        dsp = {k: self._dsp_maps.get(k, lin) for k in both}
        if self.orbit == "p1":
            (ta, la), (tb, lb) = prof[Stance.LEFT], prof[Stance.RIGHT]
            grid = ta if ta[-1] >= tb[-1] else tb
            grid = grid[grid <= 0.5 * (ta[-1] + tb[-1]) + 1e-12]
            mean = 0.5 * (np.interp(grid, ta, la) + np.interp(grid, tb, lb))
            D = 0.5 * (dsp[Stance.LEFT].dsp_map + dsp[Stance.RIGHT].dsp_map)
            T_d = 0.5 * (dsp[Stance.LEFT].t_dsp + dsp[Stance.RIGHT].t_dsp)
            m = lin.with_ssp_profile(grid, mean).with_dsp_map(D, T_d)
            self._ssp_maps = {Stance.LEFT: m, Stance.RIGHT: m}
        else:  # only the stance whose profile changed is rebuilt
            maps = dict(self._ssp_maps) if self._ssp_maps is not None else {}
            for k in both if len(maps) < 2 else (Stance(stance),):
                maps[k] = lin.with_ssp_profile(*prof[k]).with_dsp_map(dsp[k].dsp_map, dsp[k].t_dsp)
            self._ssp_maps = maps

    def on_touchdown(self, t_ssp: float) -> bool:
        """The SSP ended after ``t_ssp`` [s]. Returns True when the DSP's desired trajectories depend on
        it (step indexing), i.e. the simulator must tabulate them again."""
        self._t_ssp = float(t_ssp)
        return self.indexing in ("step", "touchdown")

    def on_step_complete(self, mean_velocity: float) -> None:
        """Record the mean velocity [m/s] of the step that just ended (for the derivative term)."""
        self.step_velocities.append(float(mean_velocity))

    def output_weights(self, domain: str, stance: int) -> tuple[float, float]:
        """Weights (legs 0, 1) of the vertical correction of the tracked output in ``domain`` with
        ``stance`` the SSP stance / DSP trailing leg: 1 for the DSP's trailing leg with
        ``pushoff="vertical"`` and for its leading leg with ``swing="vertical"`` (the landing leg keeps
        the vertical output it had as a swing leg), else 0."""
        if domain != "dsp":
            return (0.0, 0.0)
        trailing = 1.0 if self.pushoff == "vertical" else 0.0
        leading = 1.0 if self.swing_output == "vertical" else 0.0
        return (trailing, leading) if stance == 0 else (leading, trailing)

    def desired(self, domain: str, stance: int, tau: ArrayLike) -> FloatArray:
        """Desired leg trajectories (6 x n) of physical legs 0 and 1; see :meth:`GaitReference.desired`."""
        if self.indexing == "step" and domain == "dsp":
            return self.reference.desired_step(domain, stance, tau, self._t_ssp)
        if self.indexing == "touchdown" and domain == "dsp":
            return self.reference.desired_step(domain, stance, tau, self._t_ssp, self.gait.t_ssp)
        return self.reference.desired(domain, stance, tau)

    def step_length_target(
        self, tau: ArrayLike, x_rel: ArrayLike, x_dot: ArrayLike, stance: int
    ) -> FloatArray:
        """Swing-foot position relative to the stance foot, ``l(t)`` [m], at SSP times ``tau`` [s] for the
        mass state ``(x_rel, x_dot)`` relative to the stance foot (vectorized)."""
        tau_a = np.asarray(tau, float)
        if self.hlip_stepping:
            ld = self._stepper.step_length_continuous(x_rel, x_dot, tau_a, Stance(stance)) + self._raibert
        else:
            ld = np.zeros_like(tau_a)
        c = smoothstep(tau_a / self.smoothing_time)
        return (1.0 - c) * self._l0 + c * ld
