"""The H-LIP matched to the aSLIP gait: the aSLIP's step-to-step map linearised about stepping in place.

The H-LIP stepping (seed Sec. II-C) assumes ``x_ddot = lam^2 x`` with a constant ``lam^2 = g / z0`` in
the SSP and a constant velocity in the DSP. The aSLIP's horizontal dynamics are (model.py)::

    x_ddot = sum_i c_i F_i (x - a_i) / (m r_i).

About the stepping-in-place gait (``x = a_i``, forces ``F_i^g(t)``, lengths ``r_i^g(t)``) the first-order
perturbation of the horizontal motion is *exactly* linear and time-varying: a force perturbation
multiplies ``x - a_i = 0`` and the leg-length/height perturbations are of second order by the fore-aft
symmetry, so are the domain durations (touchdown at ``L_swing = r_stance``, lift-off at ``F = 0``).
With ``xi`` the mass relative to the stance (SSP) or trailing (DSP) foot and ``u`` the step length::

    SSP:  xi_ddot = lam_s^2(t) xi,                          lam_s^2 = F_stance^g / (m r_stance^g)
    DSP:  xi_ddot = lam_t^2(t) xi + lam_l^2(t) (xi - u),    lam_t^2, lam_l^2 of the trailing / leading leg

over the gait's T_SSP and T_DSP, the support switching to the leading foot at lift-off (``xi -> xi - u``).
The step-to-step map of pre-impact states ``X = (x, v)`` is then ``X_{k+1} = A X_k + B u_k`` with ``A``,
``B`` from the two transition matrices (:class:`GaitLinearization`). With ``lam_s^2 = g / z0`` and no DSP
forces it is the H-LIP's map (seed Eqs. 2-4; tests/test_aslip_matching.py).

:class:`MatchedStepping` is the seed's stepping law on that map: the P1 / P2 orbits of the matched map
with the commanded mean velocity (P1: ``u* = v^d T``; P2: the 2-periodic orbit with the left pre-impact
position ``x^-_L`` and ``u_L + u_R = 2 v^d T``), the deadbeat gain of ``(A, B)`` (both eigenvalues of
``A + B K`` at 0; the H-LIP's K* when the map is the H-LIP's) and ``u = u* + K (X^- - X^-*)``, evaluated
continuously with the pre-impact state predicted by the matched SSP flow ``Phi_s(T_SSP, t)``. Nothing
depends on the command except the orbit (the rule above); the map is computed once from the gait.

Per-stance timing (issue 14, docs/aslip.md): the aSLIP's durations are set by its events and differ
between P2's stances, so :class:`MatchedStepping` optionally takes each stance's realised
``(T_SSP, T_DSP)``: the step from stance ``s`` is ``Phi_s(T_SSP,s') [[1, T_DSP,s - T_DSP], [0, 1]]
D_M`` (:meth:`GaitLinearization.step_matrices`: the gait's DSP forces, the duration difference at the
lift-off velocity as in the H-LIP's DSP, seed Eq. 3), the orbit's step sum is ``v^d`` times the
realised periods and the continuous law predicts to the stance's realised T_SSP
(:meth:`GaitLinearization.phi_between`).

Realised flow (issue 14): the linearisation above is exact about the in-place gait; walking, the legs'
``lam_i^2 = F_i / (m r_i)`` differ from the gait's (after a long step the landing leg's load builds
later, docs/aslip.md), and the horizontal law ``x_ddot = sum F_i (x - a_i) / (m r_i)`` is *linear* in
``xi`` for given ``lam_i^2(t)``. :meth:`GaitLinearization.with_ssp_profile` and
:meth:`GaitLinearization.with_dsp_profile` build the same map on measured profiles (the stance's last
realised SSP, the DSP after it; :class:`hlip.aslip.profiles.DomainProfile`), so it reproduces that
step exactly; :class:`MatchedStepping` takes one such map per stance (``ssp_maps``).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hlip.aslip.trajopt import DomainTrajectory, Gait
from hlip.errors import InvalidParameter
from hlip.orbits import Stance

__all__ = [
    "GaitLinearization",
    "MatchedStepping",
    "lam2_profile",
    "orbit_reach",
    "reach_limit",
    "reachable_x_minus_left",
]

FloatArray = NDArray[np.float64]

_SUBSTEP = 2e-4  # [s], RK4 step of the transition-matrix integration (error ~1e-12 per knot interval)


def lam2_profile(domain: DomainTrajectory, leg: int, mass: float) -> FloatArray:
    """``F_i / (m r_i)`` [1/s^2] of gait leg ``leg`` at the domain's knots (the foot under the mass in
    place, so ``r_i`` is the distance from the knot's foot position; the gait's feet are at x = 0)."""
    X = domain.X
    r = np.hypot(X[0], X[1])
    return np.asarray(domain.F[leg] / (mass * r), float)


def _transition(t: FloatArray, a: FloatArray, b: FloatArray, grid: FloatArray) -> FloatArray:
    """Transition matrices (3 x 3 per grid time) of ``[xi, v, u]`` under ``xi_ddot = a(t) xi + b(t) u``
    (``a``, ``b`` piecewise linear on the knots ``t``), from 0 to each time of ``grid`` (ascending)."""

    def f(tt: float, M: FloatArray) -> FloatArray:
        ai = float(np.interp(tt, t, a))
        bi = float(np.interp(tt, t, b))
        return np.array([M[1], ai * M[0] + bi * M[2], np.zeros(3)])

    out = np.empty((len(grid), 3, 3))
    M = np.eye(3)
    tt = 0.0
    for k, tg in enumerate(grid):
        while tt < tg - 1e-15:
            h = min(_SUBSTEP, tg - tt)
            k1 = f(tt, M)
            k2 = f(tt + h / 2, M + h / 2 * k1)
            k3 = f(tt + h / 2, M + h / 2 * k2)
            k4 = f(tt + h, M + h * k3)
            M = M + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            tt += h
        out[k] = M
    return out


@dataclass(frozen=True)
class GaitLinearization:
    """The aSLIP's horizontal step-to-step map linearised about the stepping-in-place gait (module doc).

    Attributes:
        t_ssp, t_dsp: the gait's domain durations [s].
        A (2 x 2), B (2,): ``X_{k+1} = A X_k + B u_k`` on pre-impact states ``X = (x [m], v [m/s])``.
        ssp_grid: times [s] of ``ssp_phi``; ssp_phi: ``Phi_s(T_SSP, t)`` (n x 2 x 2), the SSP transition
            from ``t`` to the end of the SSP (continuous evaluation of the stepping law); ssp_phi0:
            ``Phi_s(t, 0)`` (n x 2 x 2), from the SSP start to ``t``.
        dsp_map: ``(xi^+, v^+) = dsp_map @ (x^-, v^-, u)`` (2 x 3), the DSP with the support switch.
        lam2_ssp: mean of ``lam_s^2`` over the SSP [1/s^2] (``g / lam2_ssp``: the effective height).
    """

    t_ssp: float
    t_dsp: float
    A: FloatArray
    B: FloatArray
    ssp_grid: FloatArray
    ssp_phi: FloatArray
    ssp_phi0: FloatArray
    dsp_map: FloatArray
    lam2_ssp: float
    lam2_end: float

    @staticmethod
    def from_profiles(
        t_ssp_knots: ArrayLike,
        lam2_stance: ArrayLike,
        t_dsp_knots: ArrayLike,
        lam2_trailing: ArrayLike,
        lam2_leading: ArrayLike,
        dt: float = 1e-3,
    ) -> GaitLinearization:
        """Build the map from ``lam^2`` profiles [1/s^2] at knot times [s] (each domain from 0)."""
        ts, ls = np.asarray(t_ssp_knots, float), np.asarray(lam2_stance, float)
        td = np.asarray(t_dsp_knots, float)
        lt, ll = np.asarray(lam2_trailing, float), np.asarray(lam2_leading, float)
        bad_dsp = td.shape != lt.shape or td.shape != ll.shape
        if ts.ndim != 1 or ts.shape != ls.shape or len(ts) < 2 or bad_dsp:
            raise InvalidParameter("lam2 profiles", (ts.shape, ls.shape, td.shape), "matching 1-D knots")
        if not (np.all(np.isfinite(ls)) and np.all(np.isfinite(lt)) and np.all(np.isfinite(ll))):
            raise InvalidParameter("lam2 profiles", "non-finite", "finite")
        T_s, T_d = float(ts[-1] - ts[0]), float(td[-1] - td[0]) if len(td) else 0.0
        if T_s <= 0:
            raise InvalidParameter("t_ssp", T_s, "> 0 s")
        ts, td = ts - ts[0], td - (td[0] if len(td) else 0.0)
        grid = np.append(np.arange(0.0, T_s, dt), T_s)
        Ms = _transition(ts, ls, np.zeros_like(ls), grid)
        Phi_T = Ms[-1][:2, :2]
        ssp_phi = np.array([Phi_T @ np.linalg.inv(M[:2, :2]) for M in Ms])
        Md = _transition(td, lt + ll, -ll, np.array([T_d]))[0] if T_d > 0 else np.eye(3)
        shift = np.array([[1.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # xi -> xi - u at the support switch
        dsp_map = shift @ Md
        full = Phi_T @ dsp_map
        lam2 = float(np.trapezoid(ls, ts) / T_s)
        phi0 = np.array([M[:2, :2] for M in Ms])
        return GaitLinearization(
            T_s, T_d, full[:, :2], full[:, 2], grid, ssp_phi, phi0, dsp_map, lam2, float(ls[-1])
        )

    @staticmethod
    def hlip(z0: float, t_ssp: float, t_dsp: float, g: float = 9.81, dt: float = 1e-3) -> GaitLinearization:
        """The H-LIP (constant ``lam^2 = g / z0`` in the SSP, no DSP force) in the same form: its ``A``,
        ``B`` equal :func:`hlip.dynamics.step_to_step_matrices` (seed Eqs. 2-4)."""
        lam2 = g / z0
        return GaitLinearization.from_profiles(
            [0.0, t_ssp], [lam2, lam2], [0.0, t_dsp], [0.0, 0.0], [0.0, 0.0], dt
        )

    @staticmethod
    def from_gait(gait: Gait, dt: float = 1e-3) -> GaitLinearization:
        """The map of the optimized gait (gait leg 0 = SSP stance / DSP trailing, leg 1 = leading);
        memoized by the gait's knot data (building it integrates the transition matrices, ~0.2 s)."""
        key = hashlib.sha1(
            b"".join(np.ascontiguousarray(a, float).tobytes() for a in _gait_arrays(gait)) + repr(dt).encode()
        ).hexdigest()
        hit = _FROM_GAIT_CACHE.get(key)
        if hit is None:
            hit = _FROM_GAIT_CACHE[key] = GaitLinearization._build(gait, dt)
        return hit

    @staticmethod
    def _build(gait: Gait, dt: float) -> GaitLinearization:
        m = gait.mass
        return GaitLinearization.from_profiles(
            gait.ssp.t,
            lam2_profile(gait.ssp, 0, m),
            gait.dsp.t,
            lam2_profile(gait.dsp, 0, m),
            lam2_profile(gait.dsp, 1, m),
            dt,
        )

    @property
    def period(self) -> float:
        """T_SSP + T_DSP [s]."""
        return self.t_ssp + self.t_dsp

    def deadbeat_gain(self) -> FloatArray:
        """K (2,) placing both eigenvalues of ``A + B K`` at 0 (Ackermann's formula)."""
        A, B = self.A, self.B.reshape(2, 1)
        ctrb = np.hstack([B, A @ B])
        return -(np.array([[0.0, 1.0]]) @ np.linalg.solve(ctrb, A @ A)).ravel()

    def phi_to_end(self, t_in_ssp: ArrayLike) -> FloatArray:
        """``Phi_s(T_SSP, t)`` (... x 2 x 2) at SSP times ``t`` [s] (identity at and past T_SSP)."""
        ta = np.clip(np.asarray(t_in_ssp, float), 0.0, self.t_ssp)
        out = np.empty((*ta.shape, 2, 2))
        for i in range(2):
            for j in range(2):
                out[..., i, j] = np.interp(ta, self.ssp_grid, self.ssp_phi[:, i, j])
        return out

    def ssp_transition(self, t: float) -> FloatArray:
        """``Phi_s(t, 0)`` (2 x 2) for an SSP of duration ``t`` [s]; past T_SSP the flow continues with
        the last knot's ``lam^2`` (for measured SSPs longer than the gait's)."""
        if t <= self.t_ssp:
            return np.array(
                [[np.interp(t, self.ssp_grid, self.ssp_phi0[:, i, j]) for j in range(2)] for i in range(2)]
            )
        lam = math.sqrt(max(self.lam2_end, 1e-12))
        h = t - self.t_ssp
        c, sh = math.cosh(lam * h), math.sinh(lam * h)
        return np.array([[c, sh / lam], [lam * sh, c]]) @ self.ssp_phi0[-1]

    def _phi0_many(self, t: FloatArray) -> FloatArray:
        """``Phi_s(t, 0)`` (... x 2 x 2) at SSP times ``t`` >= 0 [s], continued past T_SSP like
        :meth:`ssp_transition` (vectorized)."""
        ta = np.asarray(t, float)
        tin = np.clip(ta, 0.0, self.t_ssp)
        out = np.empty((*ta.shape, 2, 2))
        for i in range(2):
            for j in range(2):
                out[..., i, j] = np.interp(tin, self.ssp_grid, self.ssp_phi0[:, i, j])
        h = np.maximum(ta - self.t_ssp, 0.0)
        if np.any(h > 0):
            lam = math.sqrt(max(self.lam2_end, 1e-12))
            c, sh = np.cosh(lam * h), np.sinh(lam * h)
            ext = np.empty((*ta.shape, 2, 2))
            ext[..., 0, 0], ext[..., 0, 1], ext[..., 1, 0], ext[..., 1, 1] = c, sh / lam, lam * sh, c
            out = np.where((h > 0)[..., None, None], ext @ self.ssp_phi0[-1], out)
        return out

    def phi_between(self, t_in_ssp: ArrayLike, t_end: float) -> FloatArray:
        """``Phi_s(t_end, t)`` (... x 2 x 2): the SSP flow from ``t`` to an SSP end at ``t_end`` [s]
        (:meth:`ssp_transition` continues past the gait's T_SSP); identity for ``t >= t_end``.
        ``Phi_s(t, 0)`` has determinant 1 (``xi_ddot = lam^2(t) xi`` has no damping), so its inverse
        is the adjugate."""
        ta = np.minimum(np.asarray(t_in_ssp, float), float(t_end))
        P0 = self._phi0_many(ta)
        inv = np.empty_like(P0)
        det = P0[..., 0, 0] * P0[..., 1, 1] - P0[..., 0, 1] * P0[..., 1, 0]
        inv[..., 0, 0], inv[..., 1, 1] = P0[..., 1, 1] / det, P0[..., 0, 0] / det
        inv[..., 0, 1], inv[..., 1, 0] = -P0[..., 0, 1] / det, -P0[..., 1, 0] / det
        return np.asarray(self.ssp_transition(float(t_end)) @ inv, float)

    def step_matrices(self, t_dsp: float, t_ssp_next: float) -> tuple[FloatArray, FloatArray]:
        """``(A, B)`` of one step with realised durations: the DSP of duration ``t_dsp`` [s] after the
        pre-impact state, then the next SSP of duration ``t_ssp_next`` [s]. The DSP's forces act as in
        the gait (``dsp_map``); the DSP lasting ``t_dsp - T_DSP`` longer (or shorter) than the gait's
        moves the mass at its lift-off velocity (the H-LIP's DSP, seed Eq. 3), and the SSP flow runs for
        ``t_ssp_next`` (:meth:`ssp_transition`). With the gait's durations it is ``(A, B)``."""
        drift = np.array([[1.0, float(t_dsp) - self.t_dsp], [0.0, 1.0]])
        full = self.ssp_transition(float(t_ssp_next)) @ drift @ self.dsp_map
        return np.asarray(full[:, :2], float), np.asarray(full[:, 2], float)

    def dsp(self, X: ArrayLike, u: float) -> FloatArray:
        """State relative to the new stance foot at lift-off, ``(xi^+, v^+)``, from a pre-impact state."""
        Xa = np.asarray(X, float)
        return np.asarray(self.dsp_map @ np.array([Xa[0], Xa[1], float(u)]), float)

    def step(self, X: ArrayLike, u: float) -> FloatArray:
        """Next pre-impact state of the linear map."""
        return np.asarray(self.A @ np.asarray(X, float) + self.B * float(u), float)

    def with_dsp_profile(
        self, t: ArrayLike, lam2_trailing: ArrayLike, lam2_leading: ArrayLike
    ) -> GaitLinearization:
        """This map with its DSP replaced by a measured one (the DSP of ``from_profiles`` on the
        trailing / leading legs' ``lam^2 = F / (m r)`` [1/s^2] at times ``t`` [s] from the DSP's
        start, e.g. the simulator's ticks over the last realised DSP, whose duration becomes
        ``t_dsp``); the SSP stays this map's."""
        ta = np.asarray(t, float)
        lt, ll = np.asarray(lam2_trailing, float), np.asarray(lam2_leading, float)
        if ta.ndim != 1 or ta.shape != lt.shape or ta.shape != ll.shape or len(ta) < 2:
            raise InvalidParameter(
                "dsp profile", (ta.shape, lt.shape, ll.shape), "matching 1-D samples, >= 2"
            )
        if not (np.all(np.isfinite(lt)) and np.all(np.isfinite(ll))):
            raise InvalidParameter("dsp profile", "non-finite", "finite")
        if np.any(np.diff(ta) < -1e-12):
            raise InvalidParameter("dsp profile times", "not ascending", "ascending times [s]")
        keep = np.concatenate([[True], np.diff(ta) > 1e-12])
        ta, lt, ll = ta[keep] - ta[0], lt[keep], ll[keep]
        T_d = float(ta[-1])
        # per interval xi'' = a xi + b u with a = lam_t^2 + lam_l^2 >= 0, b = -lam_l^2 at the interval's
        # mean: the exact flow of [xi, v, u] (the u column: b (cosh - 1) / a, b sinh / sqrt(a))
        h = np.diff(ta)
        a = np.maximum(0.5 * ((lt + ll)[1:] + (lt + ll)[:-1]), 0.0)
        b = -0.5 * (ll[1:] + ll[:-1])
        r = np.sqrt(a)
        x = r * h
        small = x < 1e-4
        ch, sh = np.cosh(x), np.sinh(x)
        rs = np.where(small, 1.0, r)
        f1 = np.where(small, h * (1 + x * x / 6), sh / rs)  # sinh(r h) / r
        f2 = np.where(small, h * h / 2 * (1 + x * x / 12), (ch - 1.0) / np.where(small, 1.0, a))
        Md = np.eye(3)
        for k in range(len(h)):
            Mk = np.array(
                [[ch[k], f1[k], b[k] * f2[k]], [a[k] * f1[k], ch[k], b[k] * f1[k]], [0.0, 0.0, 1.0]]
            )
            Md = Mk @ Md
        return self.with_dsp_map(np.array([[1.0, 0.0, -1.0], [0.0, 1.0, 0.0]]) @ Md, T_d)

    def with_dsp_map(self, dsp_map: ArrayLike, t_dsp: float) -> GaitLinearization:
        """This map with the DSP map ``dsp_map`` (2 x 3, :attr:`dsp_map`) of duration ``t_dsp`` [s]."""
        D = np.asarray(dsp_map, float).reshape(2, 3)
        full = self.ssp_transition(self.t_ssp) @ D
        return GaitLinearization(
            self.t_ssp,
            float(t_dsp),
            full[:, :2],
            full[:, 2],
            self.ssp_grid,
            self.ssp_phi,
            self.ssp_phi0,
            D,
            self.lam2_ssp,
            self.lam2_end,
        )

    def with_ssp_profile(self, t: ArrayLike, lam2: ArrayLike) -> GaitLinearization:
        """This map with its SSP replaced by a measured one: ``xi_ddot = lam^2(t) xi`` with ``lam^2``
        [1/s^2] sampled at the times ``t`` [s] from the SSP's start (ascending, e.g. the stance's
        ``F / (m r)`` at the simulator's ticks over its last realised SSP, whose duration becomes
        ``t_ssp``); the DSP (``dsp_map``, ``t_dsp``) stays this map's. Over each sample interval the
        flow is the exact constant-``lam^2`` one at the interval's mean (``cosh``/``sinh``; second
        order in the interval, ~1e-7 relative at 1 ms). The realised-flow rule (issue 14,
        docs/aslip.md): the SSP flow of the stepping law's map is the one the aSLIP had on that
        stance's last SSP, which for ``xi_ddot = F xi / (m r)`` (the aSLIP's SSP, exactly) reproduces
        that SSP's pre-impact state from its lift-off state."""
        ta, la = np.asarray(t, float), np.asarray(lam2, float)
        if ta.ndim != 1 or ta.shape != la.shape or len(ta) < 2 or not np.all(np.isfinite(la)):
            raise InvalidParameter("ssp profile", (ta.shape, la.shape), "matching finite 1-D samples, >= 2")
        if np.any(np.diff(ta) < -1e-12):
            raise InvalidParameter("ssp profile times", "not ascending", "ascending times [s]")
        keep = np.concatenate([[True], np.diff(ta) > 1e-12])  # a tick end at the event: once
        ta, la = ta[keep] - ta[0], la[keep]
        if len(ta) < 2:
            raise InvalidParameter("ssp profile times", "one instant", "a duration > 0 s")
        h = np.diff(ta)
        lm = 0.5 * (la[1:] + la[:-1])
        s = np.sqrt(np.abs(lm))
        hyper = lm >= 0
        c = np.where(hyper, np.cosh(s * h), np.cos(s * h))
        sn = np.where(hyper, np.sinh(s * h), np.sin(s * h))
        safe = np.where(s > 1e-12, s, 1.0)
        m01 = np.where(s > 1e-12, sn / safe, h)
        m10 = np.where(hyper, s * sn, -s * sn)
        phi0 = _cumulative_2x2(c, m01, m10, c)
        Phi_T = phi0[-1]
        adj = np.empty_like(phi0)  # the inverse: det Phi = 1 (each factor has cosh^2 - sinh^2 = 1)
        adj[:, 0, 0], adj[:, 1, 1] = phi0[:, 1, 1], phi0[:, 0, 0]
        adj[:, 0, 1], adj[:, 1, 0] = -phi0[:, 0, 1], -phi0[:, 1, 0]
        ssp_phi = np.einsum("ij,njk->nik", Phi_T, adj)
        full = Phi_T @ self.dsp_map
        T_s = float(ta[-1])
        lam2_mean = float(np.trapezoid(la, ta) / T_s)
        return GaitLinearization(
            T_s,
            self.t_dsp,
            full[:, :2],
            full[:, 2],
            ta,
            ssp_phi,
            phi0,
            self.dsp_map,
            lam2_mean,
            float(la[-1]),
        )


def _cumulative_2x2(a: FloatArray, b: FloatArray, c: FloatArray, d: FloatArray) -> FloatArray:
    """``P_k = M_k ... M_1`` (with ``P_0 = I``; n + 1 x 2 x 2) of the 2 x 2 factors ``M_k = [[a, b],
    [c, d]]_k`` (a plain-float loop: ~0.3 ms for 320 factors)."""
    out = np.empty((len(a) + 1, 2, 2))
    p00, p01, p10, p11 = 1.0, 0.0, 0.0, 1.0
    out[0] = ((p00, p01), (p10, p11))
    for k, (ak, bk, ck, dk) in enumerate(zip(a.tolist(), b.tolist(), c.tolist(), d.tolist(), strict=True)):
        p00, p01, p10, p11 = (
            ak * p00 + bk * p10,
            ak * p01 + bk * p11,
            ck * p00 + dk * p10,
            ck * p01 + dk * p11,
        )
        out[k + 1] = ((p00, p01), (p10, p11))
    return out


_FROM_GAIT_CACHE: dict[str, GaitLinearization] = {}


def _gait_arrays(gait: Gait) -> tuple[FloatArray, ...]:
    return (gait.ssp.t, gait.ssp.X, gait.ssp.F, gait.dsp.t, gait.dsp.X, gait.dsp.F, np.array([gait.mass]))


class MatchedStepping:
    """The seed's P1 / P2 stepping law on the matched map (module docstring).

    Args:
        lin: The gait's linearised step-to-step map.
        orbit: ``"p1"`` or ``"p2"``.
        velocity: Commanded mean velocity v^d [m/s].
        x_minus_left: P2 left pre-impact position [m] (P2 only).
        durations: Per stance ``(T_SSP, T_DSP)`` [s] of its step (SSP on that stance, then the DSP); None:
            the gait's for both (module docstring). P1 uses the two stances' mean durations. The gain
            is the gait map's deadbeat gain either way.
        ssp_maps: Per stance the map whose SSP flow that stance's SSP uses and whose DSP the DSP after
            it uses (e.g. :meth:`GaitLinearization.with_ssp_profile` / ``with_dsp_profile`` of its
            last realised step); None: ``lin`` for both. The durations still set where each flow
            ends.
    """

    def __init__(
        self,
        lin: GaitLinearization,
        orbit: str,
        velocity: float,
        x_minus_left: float = 0.0,
        durations: dict[Stance, tuple[float, float]] | None = None,
        ssp_maps: dict[Stance, GaitLinearization] | None = None,
    ) -> None:
        if orbit not in ("p1", "p2"):
            raise InvalidParameter("orbit", orbit, "'p1' or 'p2'")
        if not (math.isfinite(velocity) and math.isfinite(x_minus_left)):
            raise InvalidParameter("velocity, x_minus_left", (velocity, x_minus_left), "finite")
        if durations is not None:
            vals = list(durations.values())
            bad = [d for d in vals if not (len(d) == 2 and d[0] > 0 and d[1] >= 0)]
            if set(durations) != {Stance.LEFT, Stance.RIGHT} or bad or not np.all(np.isfinite(vals)):
                raise InvalidParameter("durations", durations, "(T_SSP > 0, T_DSP >= 0) [s] for both stances")
        if ssp_maps is not None and set(ssp_maps) != {Stance.LEFT, Stance.RIGHT}:
            raise InvalidParameter("ssp_maps", sorted(ssp_maps), "a map for both stances")
        self.lin = lin
        self.kind = orbit
        self.velocity = float(velocity)
        self.gain = lin.deadbeat_gain()
        if ssp_maps is not None and durations is None:
            durations = {Stance.LEFT: (lin.t_ssp, lin.t_dsp), Stance.RIGHT: (lin.t_ssp, lin.t_dsp)}
        self.durations = durations
        self.ssp_maps = {Stance.LEFT: lin, Stance.RIGHT: lin} if ssp_maps is None else dict(ssp_maps)
        maps = self.ssp_maps
        eye = np.eye(2)
        if durations is None:
            A_L, B_L, A_R, B_R = lin.A, lin.B, lin.A, lin.B
            T_L = T_R = lin.period
            self.t_end = {Stance.LEFT: lin.t_ssp, Stance.RIGHT: lin.t_ssp}
        else:
            (ts_L, td_L), (ts_R, td_R) = durations[Stance.LEFT], durations[Stance.RIGHT]
            if orbit == "p1":  # one orbit for both stances: the stances' mean durations
                ts_L = ts_R = 0.5 * (ts_L + ts_R)
                td_L = td_R = 0.5 * (td_L + td_R)
            A_L, B_L = _step_matrices(maps[Stance.LEFT], maps[Stance.RIGHT], td_L, ts_R)  # left -> right
            A_R, B_R = _step_matrices(maps[Stance.RIGHT], maps[Stance.LEFT], td_R, ts_L)
            T_L, T_R = ts_L + td_L, ts_R + td_R
            self.t_end = {Stance.LEFT: ts_L, Stance.RIGHT: ts_R}
        if orbit == "p1":
            u = self.velocity * T_L
            X = np.linalg.solve(eye - A_L, B_L * u)
            self.targets = {Stance.LEFT: (X, u), Stance.RIGHT: (X, u)}
        else:
            # unknowns [X_L (2), X_R (2), u_L, u_R]: X_R = A_L X_L + B_L u_L, X_L = A_R X_R + B_R u_R,
            # x_L = x^-_L, u_L + u_R = v^d (T_L + T_R)
            M = np.zeros((6, 6))
            rhs = np.zeros(6)
            M[0:2, 0:2], M[0:2, 2:4], M[0:2, 4] = A_L, -eye, B_L
            M[2:4, 2:4], M[2:4, 0:2], M[2:4, 5] = A_R, -eye, B_R
            M[4, 0], rhs[4] = 1.0, float(x_minus_left)
            M[5, 4:6], rhs[5] = 1.0, self.velocity * (T_L + T_R)
            s = np.linalg.solve(M, rhs)
            self.targets = {Stance.LEFT: (s[0:2], float(s[4])), Stance.RIGHT: (s[2:4], float(s[5]))}

    def desired_pre_impact(self, stance: Stance = Stance.LEFT) -> tuple[float, float]:
        """Target pre-impact state (x*, v*) of ``stance`` on the matched orbit."""
        X, _ = self.targets[Stance(stance)]
        return float(X[0]), float(X[1])

    def step_length(self, x: ArrayLike, v: ArrayLike, stance: Stance = Stance.LEFT) -> FloatArray:
        """``u = u* + K (X^- - X^-*)`` [m] from the pre-impact state (x [m], v [m/s])."""
        X, u = self.targets[Stance(stance)]
        xa, va = np.asarray(x, float), np.asarray(v, float)
        return np.asarray(u + self.gain[0] * (xa - X[0]) + self.gain[1] * (va - X[1]), float)

    def step_length_continuous(
        self, x: ArrayLike, v: ArrayLike, t_in_ssp: ArrayLike, stance: Stance = Stance.LEFT
    ) -> FloatArray:
        """The law on the pre-impact state predicted by the matched SSP flow from time ``t_in_ssp`` to
        the SSP's end (the gait's T_SSP, or the stance's realised one when ``durations`` are given)."""
        if self.durations is None:
            P = self.lin.phi_to_end(t_in_ssp)
        else:
            P = self.ssp_maps[Stance(stance)].phi_between(t_in_ssp, self.t_end[Stance(stance)])
        xa, va = np.asarray(x, float), np.asarray(v, float)
        xp = P[..., 0, 0] * xa + P[..., 0, 1] * va
        vp = P[..., 1, 0] * xa + P[..., 1, 1] * va
        return self.step_length(xp, vp, stance)


def _step_matrices(
    dsp: GaitLinearization, ssp: GaitLinearization, t_dsp: float, t_ssp_next: float
) -> tuple[FloatArray, FloatArray]:
    """:meth:`GaitLinearization.step_matrices` with the DSP of ``dsp`` and the next SSP's flow of
    ``ssp`` (the same map: exactly that method)."""
    drift = np.array([[1.0, float(t_dsp) - dsp.t_dsp], [0.0, 1.0]])
    full = ssp.ssp_transition(float(t_ssp_next)) @ drift @ dsp.dsp_map
    return np.asarray(full[:, :2], float), np.asarray(full[:, 2], float)


def reach_limit(gait: Gait) -> float:
    """The gait leg's horizontal reach [m]: the foot-to-mass distance at which a leg at the longest
    length the gait uses, ``L_g`` (both legs, both domains), touches the ground from the gait's mean
    height ``z0``: ``sqrt(L_g^2 - z0^2)`` (0.225 m for the identified leg: L_g = 0.9957 m, z0 = 0.970 m).
    Beyond it a leg reaches the ground only by an extension the gait never used (the vertical outputs'
    extension is limited to the leg range, docs/aslip.md, P2)."""
    L_g = max(float(np.max(d.X[[4, 6]])) for d in (gait.ssp, gait.dsp))
    if not L_g > gait.z0:
        raise InvalidParameter("gait", f"longest leg {L_g:.4f} m", f"> its mean height z0 = {gait.z0:.4f} m")
    return math.sqrt(L_g * L_g - gait.z0 * gait.z0)


def orbit_reach(lin: GaitLinearization, velocity: float, x_minus_left: float) -> float:
    """The largest foot-to-mass distance [m] of the P2 orbit of ``lin`` at ``velocity`` [m/s] with left
    boundary ``x_minus_left`` [m]: over both stances, the stance foot at the pre-impact ``|x^-|`` and the
    landing foot at ``|u - x^-|`` (the mass relative to the new foot at touchdown)."""
    m = MatchedStepping(lin, "p2", velocity, x_minus_left)
    return max(max(abs(float(X[0])), abs(u - float(X[0]))) for X, u in m.targets.values())


def reachable_x_minus_left(
    lin: GaitLinearization, velocity: float, x_minus_left: float, reach: float
) -> float:
    """The P2 boundary rule (issue 14): ``x_minus_left`` [m] if its orbit stays within ``reach`` [m]
    (:func:`orbit_reach`), else the boundary between it and the P1 boundary ``x^-*_P1(v)`` (the P2
    orbit that degenerates to P1, the most compact) closest to ``x_minus_left`` whose orbit's reach is
    ``reach`` (bisection to 1e-9 m). If even P1 exceeds ``reach``, the P1 boundary. The command changes
    the orbit only through this rule."""
    if orbit_reach(lin, velocity, x_minus_left) <= reach:
        return float(x_minus_left)
    x_p1 = float(MatchedStepping(lin, "p1", velocity).targets[Stance.LEFT][0][0])
    lo, hi = float(x_minus_left), x_p1  # lo: beyond the reach; hi: the P1 boundary
    if orbit_reach(lin, velocity, hi) > reach:
        return hi
    while abs(hi - lo) > 1e-9:
        mid = 0.5 * (lo + hi)
        if orbit_reach(lin, velocity, mid) <= reach:
            hi = mid
        else:
            lo = mid
    return hi
