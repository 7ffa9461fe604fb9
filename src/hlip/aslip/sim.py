"""Hybrid simulator of the aSLIP walking (seed Sec. III-A, Appendix): SSP <-> DSP with event location.

Integration: fixed-step RK4 (default ``dt`` = 1 ms) of the compiled CasADi model
(:func:`hlip.aslip.model.build_dynamics`), several ticks per call (the chunk length is chosen from the
controller's nominal domain durations); the leg-length controller is evaluated at the start of every
tick and held over it (zero-order hold, as a digital controller). Domains start at an event and their
ticks fall at ``tau = k dt``, so the desired leg trajectories are tabulated once per domain and stance.

Guards (checked at every tick end, vectorized over the chunk, then refined inside the tick by the
Illinois variant of regula falsi on the sub-step length, to ``event_tol`` seconds):

* SSP -> DSP (touchdown): the swing foot, placed at ``a_stance + l(t)`` by the controller, reaches the
  ground: ``g = L_swing - |p - (a_stance + l(t), 0)|`` crosses 0 upwards (armed after
  ``controller.touchdown_arm_time`` into the SSP). The impact map is the identity on the state (mass
  velocity and L_dot continuous; the new spring rate ``s_dot^+ = L_dot - r_dot^+`` follows). With a
  controller whose ``swing_output`` is ``"vertical"`` the swing leg's state is its vertical extent ``y``
  (its length is ``y + r - z``, at most ``leg_max``): ``g = min(L_swing - z, leg_max - r)``, and the
  events change the leg's coordinates, continuous in the physical leg: at touchdown ``L := r``,
  ``L_dot := L_dot + r_dot - z_dot``; at lift-off the trailing leg's ``L := L - e``, ``L_dot := L_dot -
  e_dot`` (``e`` the limited extension, :func:`hlip.aslip.model.limited_extension`).
* DSP -> SSP (lift-off): the trailing leg's (unclipped) force ``K s + D s_dot`` reaches 0.
* Failure ("fell"): the stance leg's force reaches 0 in SSP (flight, not modelled), the mass height drops
  below ``z_min``, a domain lasts longer than ``max_domain_time`` or the state is not finite.

:func:`simulate_reference` is the plain ``scipy.integrate.solve_ivp`` baseline (continuous control,
terminal events) used by the benchmark and the event-timing tests.

Size: about 600 lines, at the guideline: the event loop (chunks, guards, event refinement, the legs'
coordinate changes, the recorder and the controller's hooks) is one function sharing its state.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from hlip.aslip.model import NX, Dynamics, leg_kinematics, limited_extension
from hlip.aslip.profiles import DomainProfile, contact_flags
from hlip.errors import InvalidParameter

__all__ = [
    "ASLIPController",
    "HybridSimulator",
    "SimLog",
    "SimResult",
    "StepRecord",
    "simulate_reference",
]

FloatArray = NDArray[np.float64]


class ASLIPController(Protocol):
    """What the simulator needs from a controller (see :class:`hlip.aslip.control.WalkingController`)."""

    gains: tuple[float, float]
    touchdown_arm_time: float
    nominal_durations: tuple[float, float]  # (T_SSP, T_DSP) [s], used to size the chunks

    def desired(self, domain: str, stance: int, tau: ArrayLike) -> FloatArray:
        """Desired leg trajectories (6 x n); must depend on (domain, stance, tau) only, except that the
        DSP's may change at a touchdown when the optional ``on_touchdown(t_ssp) -> bool`` hook returns
        True (the simulator then tabulates them again; step indexing of the controller)."""
        ...

    def step_length_target(
        self, tau: ArrayLike, x_rel: ArrayLike, x_dot: ArrayLike, stance: int
    ) -> FloatArray: ...

    def on_ssp_start(self, t: float, l0: float, stance: int) -> None:
        """A new SSP on leg ``stance`` begins at ``t`` [s]; the swing foot is ``l0`` [m] from the stance
        foot."""
        ...

    def on_step_complete(self, mean_velocity: float) -> None: ...

    # Optional: ``on_ssp_profile(stance, tau, lam2)`` at touchdown (before ``on_touchdown``) and
    # ``on_dsp_profile(trailing, tau, lam2_trailing, lam2_leading)`` at lift-off: the domain's
    # ``lam^2 = F / (m r)`` [1/s^2] at its tick ends and events ``tau`` [s] (:mod:`hlip.aslip.profiles`).
    # Optional: ``output_weights(domain, stance) -> (w_0, w_1)``, the weights of the vertical correction
    # of each physical leg's tracked output in that domain (:func:`hlip.aslip.model._tracked_output`);
    # without it both are 0 (every leg tracks its actuated length).


@dataclass(frozen=True)
class StepRecord:
    """One step: an SSP and the DSP after it (from lift-off to the next lift-off).

    Attributes:
        index: Step number from 0. t: start time (SSP start) [s]. t_ssp, t_dsp: durations [s].
        step_length: landing-foot minus stance-foot position [m]. velocity: mean forward velocity over
        the step [m/s]. stance: SSP stance leg (0 left, 1 right). x_pre, v_pre: mass position relative
        to the stance foot and velocity at touchdown [m], [m/s]. max_force: largest leg force [N].
    """

    index: int
    t: float
    t_ssp: float
    t_dsp: float
    step_length: float
    velocity: float
    stance: int
    x_pre: float
    v_pre: float
    max_force: float

    def as_dict(self) -> dict[str, float | int]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass
class SimLog:
    """Time series at the tick ends and events: ``t`` [s], ``X`` (8 x n), ``F`` (2 x n) leg forces [N],
    ``domain`` (0 SSP, 1 DSP), ``stance`` (SSP stance / DSP trailing leg), ``feet`` (2 x n) [m]."""

    t: FloatArray
    X: FloatArray
    F: FloatArray
    domain: NDArray[np.int8]
    stance: NDArray[np.int8]
    feet: FloatArray


@dataclass
class SimResult:
    """Outcome of a simulation."""

    steps: list[StepRecord]
    fell: bool
    reason: str
    t_final: float
    wall_time_s: float
    log: SimLog | None
    events: list[tuple[float, str]] = field(default_factory=list)

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.t_final / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def __repr__(self) -> str:
        end = f"fell ({self.reason})" if self.fell else "no fall"
        return (
            f"SimResult({len(self.steps)} steps, t_final = {self.t_final:.3f} s, {end}, "
            f"{self.real_time_factor:.0f}x real time, log {'kept' if self.log is not None else 'not kept'})"
        )


class _Recorder:
    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.t: list[FloatArray] = []
        self.X: list[FloatArray] = []
        self.F: list[FloatArray] = []
        self.dom: list[FloatArray] = []
        self.st: list[FloatArray] = []
        self.feet: list[FloatArray] = []

    def add(self, t: FloatArray, X: FloatArray, F: FloatArray, dom: int, st: int, feet: FloatArray) -> None:
        if not self.enabled or len(t) == 0:
            return
        n = len(t)
        self.t.append(t)
        self.X.append(X)
        self.F.append(F)
        self.dom.append(np.full(n, dom, np.int8))
        self.st.append(np.full(n, st, np.int8))
        self.feet.append(np.repeat(feet.reshape(2, 1), n, axis=1))

    def log(self) -> SimLog | None:
        if not self.enabled or not self.t:
            return None
        return SimLog(
            np.concatenate(self.t),
            np.hstack(self.X),
            np.hstack(self.F),
            np.concatenate(self.dom).astype(np.int8),
            np.concatenate(self.st).astype(np.int8),
            np.hstack(self.feet),
        )


def _illinois(g: Callable[[float], float], a: float, b: float, ga: float, gb: float, tol: float) -> float:
    """Root of ``g`` in [a, b] with ``ga`` and ``gb`` of opposite sign (or ``gb == 0``)."""
    side = 0
    for _ in range(60):
        if gb == 0.0 or abs(b - a) < tol:
            break
        c = (a * gb - b * ga) / (gb - ga)
        gc = g(c)
        if gc == 0.0:
            return c
        if (gc > 0) == (gb > 0):
            b, gb = c, gc
            if side == -1:
                ga *= 0.5
            side = -1
        else:
            a, ga = c, gc
            if side == 1:
                gb *= 0.5
            side = 1
    return b


class HybridSimulator:
    """Fixed-step RK4 hybrid simulator with event location (module docstring).

    Args:
        dynamics: Compiled model (:func:`hlip.aslip.model.build_dynamics`).
        controller: The walking controller.
        dt: Tick / RK4 step [s].
        event_tol: Event-time tolerance [s].
        z_min: Mass height under which the robot has fallen [m].
        max_domain_time: Longest admissible SSP or DSP [s].
    """

    def __init__(
        self,
        dynamics: Dynamics,
        controller: ASLIPController,
        *,
        dt: float = 1e-3,
        event_tol: float = 1e-9,
        z_min: float = 0.4,
        max_domain_time: float = 1.0,
    ) -> None:
        if not (math.isfinite(dt) and 0 < dt <= 0.01):
            raise InvalidParameter("dt", dt, "in (0, 0.01] [s]")
        self.dyn = dynamics
        self.ctrl = controller
        self.dt = float(dt)
        self.event_tol = float(event_tol)
        self.z_min = float(z_min)
        self.max_domain_time = float(max_domain_time)
        self._swing_vertical = getattr(controller, "swing_output", "length") == "vertical"

    # -- guards ---------------------------------------------------------------------------------
    def _touchdown_guard(self, tau: FloatArray, X: FloatArray, feet: FloatArray, stance: int) -> FloatArray:
        a = feet[stance]
        step = self.ctrl.step_length_target(tau, X[0] - a, X[2], stance)
        dx = X[0] - (a + step)
        r = np.sqrt(dx * dx + X[1] * X[1])
        L = X[4 + 2 * (1 - stance)]
        if self._swing_vertical:
            # the swing state is the leg's vertical extent y; its length y + (r - z), at most leg_max
            return np.asarray(np.minimum(L - X[1], self.dyn.params.leg_max - r), float)
        return np.asarray(L - r, float)

    def _to_length(self, X: FloatArray, foot: float, leg: int) -> None:
        """Touchdown of a vertical-output swing leg: its state becomes the actual length ``r`` (the
        vertical extent plus ``c = r - z``) and rate ``L_dot + c_dot`` (0 when held at ``leg_max``)."""
        r, _, _, r_dot, _, _ = leg_kinematics(X, foot, leg)
        i = 4 + 2 * leg
        held = X[i] + (r - X[1]) > self.dyn.params.leg_max + 1e-9
        X[i], X[i + 1] = r, (0.0 if held else X[i + 1] + r_dot - X[3])

    def _to_vertical(self, X: FloatArray, foot: float, leg: int, Ld: float, Ld_dot: float) -> None:
        """Lift-off of a vertical-output leg: its state becomes the tracked output ``y = L - e`` with
        ``e`` the limited excess (:func:`hlip.aslip.model._tracked_output`) and rate ``y_dot``."""
        r, _, _, r_dot, _, _ = leg_kinematics(X, foot, leg)
        e, de_dc, de_dm = limited_extension(r - X[1], self.dyn.params.leg_max - Ld)
        i = 4 + 2 * leg
        X[i] -= e
        X[i + 1] -= de_dc * (r_dot - X[3]) - de_dm * Ld_dot

    def run(
        self,
        X0: ArrayLike,
        t_end: float,
        *,
        feet: tuple[float, float] = (0.0, 0.0),
        stance: int = 0,
        record: bool = True,
        progress: Callable[[float], None] | None = None,
        max_steps: int | None = None,
    ) -> SimResult:
        """Simulate from the start of an SSP with ``stance`` on the ground, for ``t_end`` [s].

        ``X0`` is the state (8), ``feet`` the ground positions of legs 0 and 1 [m] (the swing foot's
        value is where it lifted off). Stops early after ``max_steps`` completed steps.
        """
        wall0 = time.perf_counter()
        X = np.asarray(X0, float).reshape(NX).copy()
        if not np.all(np.isfinite(X)):
            raise InvalidParameter("X0", X.tolist(), "finite")
        if stance not in (0, 1):
            raise InvalidParameter("stance", stance, "0 or 1")
        ft = np.array(feet, float)
        dt = self.dt
        sizes = self.dyn.chunk_sizes
        n_max = sizes[-1]
        kp, kd = self.ctrl.gains
        weights = getattr(self.ctrl, "output_weights", None)
        out_w = {
            (d, s): (tuple(weights(d, s)) if weights is not None else (0.0, 0.0))
            for d in ("ssp", "dsp")
            for s in (0, 1)
        }
        k_table = math.ceil(self.max_domain_time / dt) + n_max + 2
        tables = {
            (d, s): self.ctrl.desired(d, s, dt * np.arange(k_table)) for d in ("ssp", "dsp") for s in (0, 1)
        }
        nominal = {"ssp": self.ctrl.nominal_durations[0], "dsp": self.ctrl.nominal_durations[1]}
        rec = _Recorder(record)
        profile_hook = getattr(self.ctrl, "on_ssp_profile", None)
        dsp_hook = getattr(self.ctrl, "on_dsp_profile", None)
        prof = DomainProfile(self.dyn.params.m) if profile_hook is not None or dsp_hook else None
        steps: list[StepRecord] = []
        events: list[tuple[float, str]] = []
        t, tau, domain = 0.0, 0.0, "ssp"
        self.ctrl.on_ssp_start(0.0, float(ft[1 - stance] - ft[stance]), stance)
        self._start_profile(prof, X, ft, "ssp", stance)
        g_prev = float(self._touchdown_guard(np.array([0.0]), X.reshape(NX, 1), ft, stance)[0])
        step_t0, step_x0, t_ssp, l_step, x_pre, v_pre, fmax = 0.0, X[0], 0.0, 0.0, 0.0, 0.0, 0.0
        fell, reason = False, ""
        rec.add(np.array([0.0]), X.reshape(NX, 1), np.zeros((2, 1)), 0, stance, ft)
        ar = np.arange(n_max, dtype=float)
        next_progress = 1.0
        while t < t_end - 1e-12:
            if progress is not None and t >= next_progress:
                progress(t)
                next_progress += 1.0
            k0 = round(tau / dt)
            need = math.ceil((nominal[domain] - tau) / dt) + 2
            n = next((c for c in sizes if c >= need), n_max)
            taus = k0 * dt + dt * ar[:n]
            des = tables[(domain, stance)][:, k0 : k0 + n]
            contact = contact_flags(domain, stance)
            const = np.array([ft[0], ft[1], contact[0], contact[1], kp, kd, *out_w[(domain, stance)], dt])
            Xc_dm, Fc_dm = self.dyn.chunks[n](X, des, const)
            Xc, Fc = np.asarray(Xc_dm), np.asarray(Fc_dm)
            tau_end = taus + dt
            m = n
            left = math.ceil((t_end - t) / dt - 1e-9)
            if left < n:
                m = max(left, 1)
            Fclip = np.maximum(Fc, 0.0) * np.array(contact).reshape(2, 1)
            if domain == "ssp":
                g = self._touchdown_guard(tau_end, Xc, ft, stance)
                prev = np.concatenate([[g_prev], g[:-1]])
                hit = (tau_end >= self.ctrl.touchdown_arm_time) & (prev < 0) & (g >= 0)
                fail = Fc[stance] < 0
            else:
                g = Fc[stance]
                prev = np.concatenate([[g_prev], g[:-1]])
                hit = g <= 0
                fail = np.zeros(n, bool)
            bad = fail | (Xc[1] < self.z_min) | ~np.all(np.isfinite(Xc), axis=0)
            bad |= tau_end > self.max_domain_time
            hit[m:] = False
            bad[m:] = False
            k_hit = int(np.argmax(hit)) if hit.any() else n
            k_bad = int(np.argmax(bad)) if bad.any() else n
            if k_bad < k_hit:
                rec.add(
                    t - tau + tau_end[: k_bad + 1],
                    Xc[:, : k_bad + 1],
                    Fclip[:, : k_bad + 1],
                    int(domain == "dsp"),
                    stance,
                    ft,
                )
                t = t - tau + float(tau_end[k_bad])
                fell = True
                reason = self._reason(domain, Xc[:, k_bad], Fc[:, k_bad], stance, float(tau_end[k_bad]))
                break
            if k_hit == n:
                rec.add(t - tau + tau_end[:m], Xc[:, :m], Fclip[:, :m], int(domain == "dsp"), stance, ft)
                if prof is not None:
                    prof.add(tau_end[:m], Xc[:, :m], Fclip[:, :m])
                fmax = max(fmax, float(np.max(Fclip[:, :m])))
                X = Xc[:, m - 1].copy()
                t += m * dt
                tau += m * dt
                g_prev = float(g[m - 1])
                continue
            # -- event inside tick k_hit: refine -------------------------------------------------
            k = k_hit
            rec.add(t - tau + tau_end[:k], Xc[:, :k], Fclip[:, :k], int(domain == "dsp"), stance, ft)
            if prof is not None:
                prof.add(tau_end[:k], Xc[:, :k], Fclip[:, :k])
            if k:
                fmax = max(fmax, float(np.max(Fclip[:, :k])))
            Xs = X if k == 0 else Xc[:, k - 1]
            flat = np.concatenate([Xs, des[:, k], const])
            tau_s = float(taus[k])

            memo: dict[float, tuple[FloatArray, FloatArray]] = {}

            def sub(h: float, flat: FloatArray = flat, memo: dict = memo) -> tuple[FloatArray, FloatArray]:
                hit = memo.get(h)
                if hit is None:
                    flat[-1] = h
                    out = np.asarray(self.dyn.step(flat)).ravel()
                    hit = memo[h] = (out[:NX], out[NX:])
                return hit

            if domain == "ssp":

                def gfun(h: float, tau_s: float = tau_s, st: int = stance) -> float:
                    Xh, _ = sub(h)
                    return float(self._touchdown_guard(np.array([tau_s + h]), Xh.reshape(NX, 1), ft, st)[0])
            else:

                def gfun(h: float, tau_s: float = tau_s, st: int = stance) -> float:
                    _, Fh = sub(h)
                    return float(Fh[st])

            h_e = _illinois(gfun, 0.0, dt, float(prev[k]), float(g[k]), self.event_tol)
            if domain == "dsp" and prev[k] <= 0:  # already unloaded at the DSP start
                h_e = 0.0
            Xe, Fe = sub(h_e) if h_e > 0 else (Xs.copy(), np.asarray(self.dyn.raw_forces(Xs, ft[:2])).ravel())
            tau_e = tau_s + h_e
            t = t - tau + tau_e
            if prof is not None:  # the event instant, before any leg's coordinate change
                Fe_c = (np.maximum(Fe, 0.0) * np.array(contact)).reshape(2, 1)
                prof.add(np.array([tau_e]), Xe.reshape(NX, 1), Fe_c)
            rec.add(
                np.array([t]),
                Xe.reshape(NX, 1),
                (np.maximum(Fe, 0.0) * np.array(contact)).reshape(2, 1),
                int(domain == "dsp"),
                stance,
                ft,
            )
            X = Xe
            if domain == "ssp":
                a = ft[stance]
                l_step = float(self.ctrl.step_length_target(np.array(tau_e), Xe[0] - a, Xe[2], stance))
                ft[1 - stance] = a + l_step
                if self._swing_vertical:
                    X = Xe = Xe.copy()
                    self._to_length(Xe, float(ft[1 - stance]), 1 - stance)
                t_ssp, x_pre, v_pre = tau_e, float(Xe[0] - a), float(Xe[2])
                events.append((t, "touchdown"))
                if prof is not None:
                    if profile_hook is not None:
                        tau_p, lam_p = prof.arrays()
                        profile_hook(stance, tau_p, lam_p[stance])
                    self._start_profile(prof, Xe, ft, "dsp", stance)
                hook = getattr(self.ctrl, "on_touchdown", None)
                if hook is not None and hook(t_ssp):  # DSP reference depends on the SSP's duration
                    tables[("dsp", stance)] = self.ctrl.desired("dsp", stance, dt * np.arange(k_table))
                domain, tau = "dsp", 0.0
                g_prev = float(np.asarray(self.dyn.raw_forces(Xe, ft)).ravel()[stance])
            else:
                v_mean = float((Xe[0] - step_x0) / (t - step_t0))
                steps.append(
                    StepRecord(len(steps), step_t0, t_ssp, tau_e, l_step, v_mean, stance, x_pre, v_pre, fmax)
                )
                events.append((t, "liftoff"))
                self.ctrl.on_step_complete(v_mean)
                if prof is not None and dsp_hook is not None:
                    tau_p, lam_p = prof.arrays()
                    dsp_hook(stance, tau_p, lam_p[stance], lam_p[1 - stance])
                if self._swing_vertical:
                    X = Xe = Xe.copy()
                    Ld, Ld_dot = float(des[3 * stance, k]), float(des[3 * stance + 1, k])
                    self._to_vertical(Xe, float(ft[stance]), stance, Ld, Ld_dot)
                stance = 1 - stance
                domain, tau = "ssp", 0.0
                step_t0, step_x0, fmax = t, float(Xe[0]), 0.0
                self.ctrl.on_ssp_start(t, float(ft[1 - stance] - ft[stance]), stance)
                self._start_profile(prof, Xe, ft, "ssp", stance)
                g_prev = float(self._touchdown_guard(np.array([0.0]), Xe.reshape(NX, 1), ft, stance)[0])
                if max_steps is not None and len(steps) >= max_steps:
                    break
        return SimResult(steps, fell, reason, t, time.perf_counter() - wall0, rec.log(), events)

    def _start_profile(
        self, prof: DomainProfile | None, X: FloatArray, ft: FloatArray, d: str, st: int
    ) -> None:
        if prof is not None:
            prof.start(X, ft, np.asarray(self.dyn.raw_forces(X, ft)).ravel(), contact_flags(d, st))

    def _reason(self, domain: str, X: FloatArray, F: FloatArray, stance: int, tau: float) -> str:
        if not np.all(np.isfinite(X)):
            return "state not finite"
        if X[1] < self.z_min:
            return f"mass height {X[1]:.3f} m below z_min = {self.z_min} m"
        if tau > self.max_domain_time:
            return f"{domain.upper()} longer than {self.max_domain_time} s"
        return f"stance leg {stance} unloaded in SSP (flight) at z = {X[1]:.3f} m"


def simulate_reference(
    dynamics: Dynamics,
    controller: ASLIPController,
    X0: ArrayLike,
    t_end: float,
    *,
    feet: tuple[float, float] = (0.0, 0.0),
    stance: int = 0,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    max_steps: int | None = None,
) -> SimResult:
    """Baseline: ``scipy.integrate.solve_ivp`` (RK45) per domain with terminal events, the controller
    evaluated continuously inside the right-hand side (no zero-order hold). Same guards and maps as
    :class:`HybridSimulator`; no failure detection besides non-finite states. Logs only the events."""
    wall0 = time.perf_counter()
    X = np.asarray(X0, float).reshape(NX).copy()
    ft = np.array(feet, float)
    kp, kd = controller.gains
    f = dynamics.f
    t = 0.0
    steps: list[StepRecord] = []
    events: list[tuple[float, str]] = []
    controller.on_ssp_start(0.0, float(ft[1 - stance] - ft[stance]), stance)
    step_t0, step_x0 = 0.0, float(X[0])
    fmax = 0.0
    while t < t_end - 1e-12:
        for domain in ("ssp", "dsp"):
            t_dom0 = t
            contact = np.array([1.0, 1.0]) if domain == "dsp" else np.eye(2)[stance]
            ftc = ft.copy()
            st = stance

            def rhs(
                tt: float,
                y: FloatArray,
                domain: str = domain,
                t_dom0: float = t_dom0,
                contact: FloatArray = contact,
                ftc: FloatArray = ftc,
                st: int = st,
            ) -> Any:
                d = controller.desired(domain, st, np.array([tt - t_dom0]))[:, 0]
                u = [
                    d[3 * i + 2] - kp * (y[4 + 2 * i] - d[3 * i]) - kd * (y[5 + 2 * i] - d[3 * i + 1])
                    for i in range(2)
                ]
                lim = dynamics.params.max_leg_accel
                u = [min(max(ui, -lim), lim) for ui in u]
                return np.asarray(f(y, u, ftc, contact)[0]).ravel()

            if domain == "ssp":

                def ev(
                    tt: float, y: FloatArray, t_dom0: float = t_dom0, ftc: FloatArray = ftc, st: int = st
                ) -> float:
                    tau = tt - t_dom0
                    a = ftc[st]
                    step = float(controller.step_length_target(np.array(tau), y[0] - a, y[2], st))
                    r = math.hypot(y[0] - a - step, y[1])
                    gv = y[4 + 2 * (1 - st)] - r
                    return gv if tau >= controller.touchdown_arm_time else min(gv, -1e-3)

                ev.direction = 1.0  # type: ignore[attr-defined]
            else:

                def ev(
                    tt: float, y: FloatArray, t_dom0: float = t_dom0, ftc: FloatArray = ftc, st: int = st
                ) -> float:
                    _, _, _, _, s, sd = leg_kinematics(y, ftc[st], st)
                    L = y[4 + 2 * st]
                    sp = dynamics.params.spring
                    return float(sp.stiffness(L) * s + sp.damping(L) * sd)

                ev.direction = -1.0  # type: ignore[attr-defined]
            ev.terminal = True  # type: ignore[attr-defined]
            sol = solve_ivp(rhs, (t, t + 2.0), X, method="RK45", events=ev, rtol=rtol, atol=atol)
            if sol.t_events[0].size == 0:
                return SimResult(
                    steps, True, f"no {domain} event", t, time.perf_counter() - wall0, None, events
                )
            t = float(sol.t_events[0][0])
            X = np.asarray(sol.y_events[0][0], float)
            if domain == "ssp":
                a = ft[stance]
                l_step = float(controller.step_length_target(np.array(t - t_dom0), X[0] - a, X[2], stance))
                ft[1 - stance] = a + l_step
                t_ssp, x_pre, v_pre = t - t_dom0, float(X[0] - a), float(X[2])
                events.append((t, "touchdown"))
                hook = getattr(controller, "on_touchdown", None)
                if hook is not None:
                    hook(t_ssp)
            else:
                v_mean = (X[0] - step_x0) / (t - step_t0)
                steps.append(
                    StepRecord(
                        len(steps),
                        step_t0,
                        t_ssp,
                        t - t_dom0,
                        l_step,
                        float(v_mean),
                        stance,
                        x_pre,
                        v_pre,
                        fmax,
                    )
                )
                events.append((t, "liftoff"))
                controller.on_step_complete(float(v_mean))
                stance = 1 - stance
                step_t0, step_x0 = t, float(X[0])
                controller.on_ssp_start(t, float(ft[1 - stance] - ft[stance]), stance)
        if max_steps is not None and len(steps) >= max_steps:
            break
    return SimResult(steps, False, "", t, time.perf_counter() - wall0, None, events)
