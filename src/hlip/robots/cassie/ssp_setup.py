"""The SSP tick's scalars ahead of the fused call as one compiled call (issue 12, eleventh round).

:meth:`hlip.robots.cassie.controller.CassieController._ssp_setup` needs, per SSP tick, the aSLIP
profile's stance leg ``(L, Ldot, Lddot)`` (:meth:`hlip.planner.leg_profile.AslipLegProfile.stance`:
the spline of the physical leg, time-mapped, blended from the measured length at lift-off) and,
every ``planner.decimation``-th tick, the H-LIP state about the stance foot, the step law
(:func:`hlip.planner.step_law.step_law`, seed Eq. 3 and the P1 / P2 laws) into the plan and, with
``step_rate_model="previous"``, the late drift's rate and window samples. In Python these cost ~1
us a tick and ~3.5 us on the ticks of the step law; :func:`ssp_scalars` does them in one call on
the controller's arrays, passed as one address table (:func:`hlip.robots.cassie.kernels.array_table`,
the slots :data:`SLOTS`), with the same operations in the same order as the Python evaluators, so
the same floats (tests/test_ssp_setup.py, tolerance 0).

Table slots (float64, C-contiguous, owned by the controller for its whole life):

* ``leg`` (:data:`N_LEG`,): the stance leg's constants (:data:`LEG_ON` ... :data:`LEG_LAST`; from
  :meth:`~hlip.planner.leg_profile.AslipLegProfile.stance_table`); ``LEG_ON`` 0: no compiled leg
  (the call returns zeros), ``knots`` (n,) and ``coef`` (n, 4) the spline's knots and its per-interval
  ``h^3, h^2, h, 1`` coefficients;
* the kinematic state's ``P`` (points, (n_points, 3) [m]), ``ankle`` ((2, 3) [m]), ``com`` [m],
  ``vcom`` [m/s], ``angmom`` (about the COM [kg m^2/s]; read when ``HL_ANGMOM`` is 1);
* ``hl`` (:data:`N_HL`,): per stance the (toe, heel, ankle) rows, the mass [kg], z0 [m], the
  angular-momentum flag;
* ``law``: the planner's ``law_table`` (written in place by the planner); ``plan`` (2,), ``rate``
  (2,), ``state`` (4,): the H-LIP state (x, vx, y, vy) of the last evaluation;
* ``drift`` (:data:`N_DRIFT`,): the late drift's per-stance rates, its window start and its first and
  last samples in the window of this SSP (:data:`DR_RATE` ... :data:`DR_LAST`).
"""

from __future__ import annotations

import math

from numba import njit

from hlip import numba_cache
from hlip.planner.step_law import step_law
from hlip.robots.cassie.kernels import view1, view2

numba_cache.ensure_fresh()  # stale callers of edited kernels (hlip.numba_cache)

__all__ = [
    "DR_FIRST",
    "DR_LAST",
    "DR_ON",
    "DR_RATE",
    "DR_STANCE",
    "DR_WINDOW",
    "HL_ANGMOM",
    "HL_MASS",
    "HL_ROWS",
    "HL_Z0",
    "LEG_ON",
    "N_DRIFT",
    "N_HL",
    "N_LEG",
    "SLOTS",
    "hlip_state",
    "ssp_scalars",
    "stance_leg",
]

SLOTS = (
    "leg",
    "knots",
    "coef",
    "P",
    "ankle",
    "com",
    "vcom",
    "angmom",
    "hl",
    "law",
    "plan",
    "rate",
    "state",
    "drift",
)
(
    _LEG, _KNOTS, _COEF, _P, _ANKLE, _COM, _VCOM, _ANGMOM, _HL, _LAW, _PLAN, _RATE, _STATE, _DRIFT,
) = range(len(SLOTS))  # fmt: skip

# leg: on, k0 (T_gait / T_SSP), T_SSP / 2, T_gait, retime "measured", blend on, blend time [s],
# the spline's end time [s] and held end value [m], L0 [m], scale, mean [m], last interval, 2.0
LEG_ON, LEG_K0, LEG_HALF, LEG_TG, LEG_MEASURED, LEG_BLEND, LEG_BLEND_S = range(7)
LEG_T_END, LEG_END, LEG_L0, LEG_SCALE, LEG_MEAN, LEG_LAST, LEG_TWO = range(7, 14)
N_LEG = 14
# hl: (toe, heel, ankle) rows of the left then the right stance, mass, z0, angular-momentum flag
HL_ROWS, HL_MASS, HL_Z0, HL_ANGMOM = 0, 6, 7, 8
N_HL = 9
# drift: on, per stance (x, y) rate [m/s], the window's start [s], the stance of the samples,
# first sample set + (ts, plan x, plan y), last sample set + (ts, plan x, plan y)
DR_ON, DR_RATE, DR_WINDOW, DR_STANCE, DR_FIRST, DR_LAST = 0, 1, 5, 6, 7, 11
N_DRIFT = 15


@njit(cache=True)
def _smooth_blend(s, duration, two):  # pragma: no cover (compiled)
    """:func:`hlip.planner.trajectories.smooth_blend`'s floats (the quintic smoothstep c, dc/ds,
    d2c/ds2): its squares ``y ** 2`` as libm's ``pow(y, two)`` with ``two`` (2.0) read at run time,
    as CPython evaluates them; a literal 2.0 lets LLVM fold ``pow`` into ``y * y``, which differs
    from libm's ``pow`` in the last bit for ~1e-3 of the arguments."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= duration:
        return 1.0, 0.0, 0.0
    x = s / duration
    c = math.pow(x, 3.0) * (10 - 15 * x + 6 * x * x)
    dc = 30 * x * x * math.pow(1 - x, two) / duration
    ddc = 60 * x * (1 - x) * (1 - 2 * x) / math.pow(duration, two)
    return c, dc, ddc


@njit(cache=True)
def stance_leg(leg, xs, cs, t, start_m, t_meas):  # pragma: no cover (compiled)
    """The stance leg (L [m], Ldot [m/s], Lddot [m/s^2]) at ``t`` [s] in SSP:
    ``AslipLegProfile.stance_evaluator(gp)(t, start_m, t_meas)`` of a spline leg, the same floats
    (the time map ``k``, the spline segment by bisection (``bisect_right``), Horner's scheme, the
    map ``L0 + a (r - mean)``, the blend from ``start_m``)."""
    k = leg[LEG_K0]
    if leg[LEG_MEASURED] != 0.0 and t_meas > leg[LEG_HALF]:
        k = leg[LEG_TG] / t_meas
    tau = t * k
    if tau >= leg[LEG_T_END]:
        r, rd, rdd = leg[LEG_END], 0.0, 0.0
    else:
        ta = max(tau, 0.0)
        lo, hi = 0, xs.shape[0]  # bisect_right(xs, ta)
        while lo < hi:
            mid = (lo + hi) // 2
            if ta < xs[mid]:
                hi = mid
            else:
                lo = mid + 1
        i = lo - 1
        last = int(leg[LEG_LAST])
        if i < 0:
            i = 0
        elif i > last:
            i = last
        h = ta - xs[i]
        c3, c2, c1, c0 = cs[i, 0], cs[i, 1], cs[i, 2], cs[i, 3]
        r = ((c3 * h + c2) * h + c1) * h + c0
        rd, rdd = (3.0 * c3 * h + 2.0 * c2) * h + c1, 6.0 * c3 * h + 2.0 * c2
    a = leg[LEG_SCALE]
    L, Ld, Ldd = leg[LEG_L0] + a * (r - leg[LEG_MEAN]), a * rd * k, a * rdd * k * k
    if leg[LEG_BLEND] == 0.0:
        return L, Ld, Ldd
    c, dc, ddc = _smooth_blend(t, leg[LEG_BLEND_S], leg[LEG_TWO])
    e = L - start_m
    return start_m + c * e, dc * e + c * Ld, ddc * e + 2 * dc * Ld + c * Ldd


@njit(cache=True)
def hlip_state(P, ankle, com, vcom, angmom, hl, side, state):  # pragma: no cover (compiled)
    """The H-LIP state (x, vx, y, vy) of stance ``side`` (0 left, 1 right) into ``state``:
    ``CassieController._hlip_state``'s floats (x about the ankle, y about the foot centre; the
    velocity from the angular momentum about the pivot, ``vx = L_y / (m z0)``, ``vy = -L_x / (m
    z0)``, when ``hl[HL_ANGMOM]`` is 1, else the COM's)."""
    it, ih, ia = int(hl[3 * side]), int(hl[3 * side + 1]), int(hl[3 * side + 2])
    fc_y = 0.5 * (P[it, 1] + P[ih, 1])
    fc_z = 0.5 * (P[it, 2] + P[ih, 2])
    x, y = com[0] - ankle[ia, 0], com[1] - fc_y
    cvx, cvy, cvz = vcom[0], vcom[1], vcom[2]
    vx, vy = cvx, cvy
    if hl[HL_ANGMOM] != 0.0:
        rx, ry, rz = x, y, com[2] - fc_z
        m = hl[HL_MASS]
        Lx = angmom[0] + m * (ry * cvz - rz * cvy)
        Ly = angmom[1] + m * (rz * cvx - rx * cvz)
        vx = Ly / (m * hl[HL_Z0])
        vy = -Lx / (m * hl[HL_Z0])
    state[0], state[1], state[2], state[3] = x, vx, y, vy


@njit(cache=True)
def ssp_scalars(tab, t, start_m, t_meas, plan_due, rate_zero, side):  # pragma: no cover (compiled)
    """One SSP tick's scalars: returns the stance leg (L, Ldot, Lddot) (zeros without a compiled
    leg) at ``t`` [s] in SSP (``start_m`` [m]: the leg's length at lift-off, ``t_meas`` [s]: the
    last SSP's duration); with ``plan_due`` also the H-LIP state of stance ``side`` into ``state``
    and the step law into ``plan``; then, with ``rate_zero`` (the rate is (0, 0): before its onset),
    the rate set to zero plus the late drift's rate, and the drift window's samples (the caller does
    the rate and the drift itself otherwise: ``CassieController._late_drift_sample``)."""
    leg = view1(tab, _LEG)
    if leg[LEG_ON] != 0.0:
        L, Ld, Ldd = stance_leg(leg, view1(tab, _KNOTS), view2(tab, _COEF), t, start_m, t_meas)
    else:
        L, Ld, Ldd = 0.0, 0.0, 0.0
    if plan_due:
        state = view1(tab, _STATE)
        hlip_state(
            view2(tab, _P), view2(tab, _ANKLE), view1(tab, _COM), view1(tab, _VCOM), view1(tab, _ANGMOM),
            view1(tab, _HL), side, state,
        )  # fmt: skip
        plan = view1(tab, _PLAN)
        step_law(view1(tab, _LAW), state[0], state[1], state[2], state[3], t, side, plan)
        if rate_zero:
            rate = view1(tab, _RATE)
            rate[0], rate[1] = 0.0, 0.0
            drift = view1(tab, _DRIFT)
            if drift[DR_ON] != 0.0:
                late_drift_sample(drift, rate, plan, t, side)
    return L, Ld, Ldd


@njit(cache=True)
def late_drift_sample(drift, rate, plan, t, side):  # pragma: no cover (compiled)
    """``CassieController._late_drift_sample`` on the drift array: the stance's drift rate added to
    ``rate``, and past the window's start this SSP's first (once) and latest sample (ts, plan)."""
    r = DR_RATE + 2 * side
    rate[0], rate[1] = rate[0] + drift[r], rate[1] + drift[r + 1]
    if t >= drift[DR_WINDOW]:
        if drift[DR_FIRST] == 0.0:
            drift[DR_FIRST], drift[DR_FIRST + 1] = 1.0, t
            drift[DR_FIRST + 2], drift[DR_FIRST + 3] = plan[0], plan[1]
        drift[DR_LAST], drift[DR_LAST + 1] = 1.0, t
        drift[DR_LAST + 2], drift[DR_LAST + 3] = plan[0], plan[1]
        drift[DR_STANCE] = float(side)
