"""The H-LIP matched to the aSLIP gait (hlip.aslip.matching) and the mismatch split (hlip.aslip.mismatch)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hlip.aslip.matching import (
    GaitLinearization,
    MatchedStepping,
    orbit_reach,
    reach_limit,
    reachable_x_minus_left,
)
from hlip.aslip.mismatch import (
    finite_difference_step_map,
    leg_energy_per_step,
    step_mismatch,
    velocity_error_terms,
)
from hlip.aslip.trajopt import optimize_stepping_in_place
from hlip.aslip.walking import walk
from hlip.dynamics import step_to_step_matrices
from hlip.errors import InvalidParameter
from hlip.orbits import Stance
from hlip.params import HLIPParams
from hlip.robots.cassie.leg_spring import cassie_aslip_params
from hlip.stepping import P1Stepping, P2Stepping

Z0, TS, TD, G = 0.97, 0.32, 0.03, 9.81


def test_synthetic_hlip_gait_gives_the_hlip_map_gain_and_laws():
    """Known answer: a gait with lam^2 = g / z0 in SSP and no DSP force is the H-LIP."""
    lin = GaitLinearization.from_profiles([0.0, 0.1, TS], [G / Z0] * 3, [0.0, TD], [0.0, 0.0], [0.0, 0.0])
    H = HLIPParams(Z0, TS, TD, G)
    A, B = step_to_step_matrices(H)
    assert np.allclose(lin.A, A, atol=1e-11) and np.allclose(lin.B, B.ravel(), atol=1e-11)
    # deadbeat gain on (x, v): the seed's l = x + T_DSP v + v / sigma1 + K* (v - v*)
    K = lin.deadbeat_gain()
    assert pytest.approx([1.0, TD + 1.0 / H.sigma1 + H.deadbeat_gain], abs=1e-9) == K
    rng = np.random.default_rng(0)
    x, v, tau = rng.uniform(-0.1, 0.2, 5), rng.uniform(0.0, 1.0, 5), rng.uniform(0.0, TS, 5)
    for vd in (0.0, 0.4, 0.9):
        m1, h1 = MatchedStepping(lin, "p1", vd), P1Stepping(H, vd)
        assert np.allclose(m1.step_length(x, v), h1.step_length(x, v), atol=1e-9)
        # Phi_s(T, t) is interpolated linearly on a 1 ms grid: ~1e-6 m
        assert np.allclose(
            m1.step_length_continuous(x, v, tau), h1.step_length_continuous(x, v, tau), atol=2e-6
        )
        for xm in (-0.05, 0.05):
            m2, h2 = MatchedStepping(lin, "p2", vd, xm), P2Stepping(H, vd, xm)
            for st in (Stance.LEFT, Stance.RIGHT):
                assert np.allclose(m2.desired_pre_impact(st), h2.desired_pre_impact(st), atol=1e-9)
                assert np.allclose(m2.step_length(x, v, st), h2.step_length(x, v, st), atol=1e-9)
    assert pytest.approx(A, abs=1e-11) == GaitLinearization.hlip(Z0, TS, TD, G).A


def test_synthetic_dsp_forces_closed_form():
    """Constant lam_t^2 = a, lam_l^2 = b in the DSP: xi'' = (a + b) xi - b u in closed form."""
    a, b, T = 4.0, 6.0, 0.05
    lin = GaitLinearization.from_profiles([0.0, TS], [G / Z0] * 2, [0.0, T], [a, a], [b, b])
    c = math.sqrt(a + b)
    xi0, v0, u = 0.08, 0.6, 0.25
    p = b / (a + b) * u  # particular solution
    xi = p + (xi0 - p) * math.cosh(c * T) + v0 * math.sinh(c * T) / c
    vT = (xi0 - p) * c * math.sinh(c * T) + v0 * math.cosh(c * T)
    assert lin.dsp([xi0, v0], u) == pytest.approx([xi - u, vT], abs=1e-10)


def test_invalid_profiles_and_orbit():
    with pytest.raises(InvalidParameter):
        GaitLinearization.from_profiles([0.0, TS], [1.0], [0.0, TD], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(InvalidParameter):
        GaitLinearization.from_profiles([0.0, TS], [1.0, math.nan], [0.0, TD], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(InvalidParameter):
        MatchedStepping(GaitLinearization.hlip(Z0, TS, TD), "p3", 0.1)


@pytest.fixture(scope="module")
def setup():
    params = cassie_aslip_params()  # the identified leg spring, as the sweep runs
    return optimize_stepping_in_place(params).gait, params


def test_gait_linearization_predicts_the_slow_aslip_step(setup):
    """First-order exact: at 0.1 m/s the matched map's step-to-step residual is a few percent of the
    H-LIP's (which misses the DSP forces and the SSP's lam^2 profile), and both split exactly."""
    gait, params = setup
    matched = GaitLinearization.from_gait(gait)
    hlip = GaitLinearization.hlip(gait.z0, gait.t_ssp, gait.t_dsp, params.g)
    r = walk(gait, params, "p1", 0.1, hlip="matched")
    w_m = step_mismatch(r.sim, matched)
    w_h = step_mismatch(r.sim, hlip)
    assert abs(w_m.total[1]) < 0.2 * abs(w_h.total[1])
    assert abs(w_m.total[1]) < 3e-4 and abs(w_m.total[0]) < 1e-4  # [m/s], [m]
    # the split is exact: the terms add up to X_{k+1} - (A X_k + B u_k) (last step)
    s, s2 = r.sim.steps[-2], r.sim.steps[-1]
    one = step_mismatch(r.sim, matched, last=1)
    resid = np.array([s2.x_pre, s2.v_pre]) - matched.step(np.array([s.x_pre, s.v_pre]), s.step_length)
    assert one.total == pytest.approx(resid, abs=1e-12)
    # the first-order velocity-error attribution reproduces the measured error at low speed
    te = velocity_error_terms(w_m, matched, 0.1)
    assert te["predicted"] == pytest.approx(r.summary.velocity_error, abs=2e-3)
    e = leg_energy_per_step(r.sim, params)
    assert e["actuator"] > 0 and e["damping"] > 0


def test_vertical_pushoff_changes_nothing_in_place(setup):
    """In place the foot is under the mass (r = z): the vertical output is the actuated length."""
    gait, params = setup
    a = walk(gait, params, "p1", 0.0, duration=2.0, pushoff="vertical", record=False)
    b = walk(gait, params, "p1", 0.0, duration=2.0, pushoff="length", record=False)
    assert len(a.sim.steps) == len(b.sim.steps) > 3
    for sa, sb in zip(a.sim.steps, b.sim.steps, strict=True):
        assert sa.t_ssp == pytest.approx(sb.t_ssp, abs=1e-9) and sa.t_dsp == pytest.approx(sb.t_dsp, abs=1e-9)


def test_vertical_swing_changes_nothing_in_place(setup):
    """In place the swing foot lands under the mass (r = z): the vertical swing/landing output is the
    actuated length, so the steps are the same; walking, touchdown comes earlier (T_SSP falls)."""
    gait, params = setup
    a = walk(gait, params, "p1", 0.0, duration=2.0, swing="vertical", record=False)
    b = walk(gait, params, "p1", 0.0, duration=2.0, swing="length", record=False)
    assert len(a.sim.steps) == len(b.sim.steps) > 3
    for sa, sb in zip(a.sim.steps, b.sim.steps, strict=True):
        assert sa.t_ssp == pytest.approx(sb.t_ssp, abs=1e-9) and sa.t_dsp == pytest.approx(sb.t_dsp, abs=1e-9)
    dur = 6.0
    fast = walk(gait, params, "p1", 0.6, duration=dur, swing="vertical", record=True)
    slow = walk(gait, params, "p1", 0.6, duration=dur, swing="length", record=False)
    assert fast.sim.steps[-1].t_ssp < slow.sim.steps[-1].t_ssp - 3e-3
    # at every touchdown the landing leg's state is its physical length (spring deflection 0)
    log = fast.sim.log
    assert log is not None
    tds = [t for t, kind in fast.sim.events if kind == "touchdown"][-4:]
    for t in tds:
        k = int(np.flatnonzero(np.isclose(log.t, t, atol=1e-12))[-1])
        k = min(k + 1, len(log.t) - 1)  # the first sample after the event (DSP)
        X, feet = log.X[:, k], log.feet[:, k]
        r = [float(np.hypot(X[0] - feet[i], X[1])) for i in (0, 1)]
        s = [X[4] - r[0], X[6] - r[1]]
        assert min(abs(s[0]), abs(s[1])) < 2e-3  # the landing leg: barely compressed one tick later


def test_p2_reach_rule_on_the_hlip_map():
    """The P2 boundary rule (reachable_x_minus_left) on the H-LIP map (z0 0.97, T 0.32/0.03 s)."""
    lin = GaitLinearization.hlip(0.97, 0.32, 0.03)
    reach = 0.2
    # within reach: the commanded boundary
    assert reachable_x_minus_left(lin, 0.3, -0.05, reach) == -0.05
    assert orbit_reach(lin, 0.3, -0.05) < reach
    # beyond: the boundary moved toward P1 until the orbit's reach is the limit
    assert orbit_reach(lin, 0.7, -0.05) > reach
    x = reachable_x_minus_left(lin, 0.7, -0.05, reach)
    x_p1 = MatchedStepping(lin, "p1", 0.7).targets[Stance.LEFT][0][0]
    assert -0.05 < x < x_p1
    assert orbit_reach(lin, 0.7, x) == pytest.approx(reach, abs=1e-6)
    assert orbit_reach(lin, 0.7, x - 1e-3) > reach  # the closest such boundary
    # from the other side (+0.3 m beyond P1) it comes down to the same limit
    y = reachable_x_minus_left(lin, 0.7, 0.3, reach)
    assert x_p1 < y < 0.3 and orbit_reach(lin, 0.7, y) == pytest.approx(reach, abs=1e-6)
    # P1 itself beyond the reach: the P1 boundary
    assert reachable_x_minus_left(lin, 0.7, -0.05, 0.01) == pytest.approx(x_p1, abs=1e-12)


def test_reach_limit_of_the_gait(setup):
    gait, _ = setup
    L_g = max(float(np.max(d.X[[4, 6]])) for d in (gait.ssp, gait.dsp))
    assert reach_limit(gait) == pytest.approx(math.sqrt(L_g**2 - gait.z0**2), rel=1e-12)
    assert 0.15 < reach_limit(gait) < 0.3


def test_finite_difference_step_map_in_place_is_the_gait_linearization(setup):
    """The simulated step map, linearised by finite differences about stepping in place, is the
    matched map (to the finite-difference and continuous-evaluation error), not the H-LIP's."""
    gait, params = setup
    matched = GaitLinearization.from_gait(gait)
    hlip = GaitLinearization.hlip(gait.z0, gait.t_ssp, gait.t_dsp, params.g)
    r = walk(gait, params, "p1", 0.0, duration=3.0)
    sm = finite_difference_step_map(r, gait, params, matched)
    assert pytest.approx(sm.A_model, rel=0.01, abs=0.005) == sm.A
    assert pytest.approx(sm.B_model, rel=0.01, abs=0.005) == sm.B
    sh = finite_difference_step_map(r, gait, params, hlip)
    assert (
        abs(sh.A[1, 0] - sh.A_model[1, 0]) > 0.3 and abs(sh.B[1] - sh.B_model[1]) > 0.15
    )  # the H-LIP misses
    assert max(abs(sm.closed_loop)) < 0.5 * max(abs(sh.closed_loop))


def test_realised_durations_rule_on_the_hlip_map():
    """The per-stance timing rule (issue 14): with the H-LIP's own map, a step of realised durations
    (T_DSP, next T_SSP) is the H-LIP's map with those durations (seed Eqs. 2-4), including an SSP longer
    than the gait's; the gait's durations give the gait-timed law; the P2 orbit closes on the per-stance
    maps with the step sum v^d (T_L + T_R)."""
    z0, ts, td = 0.97, 0.32, 0.03
    lin = GaitLinearization.hlip(z0, ts, td)
    for t_dsp, t_ssp in ((0.06, 0.30), (0.02, 0.325), (0.03, 0.32)):
        A, B = lin.step_matrices(t_dsp, t_ssp)
        A_h, B_h = step_to_step_matrices(HLIPParams(z0=z0, t_ssp=t_ssp, t_dsp=t_dsp))
        np.testing.assert_allclose(A, A_h, atol=2e-6)
        np.testing.assert_allclose(B, np.ravel(B_h), atol=2e-6)
    gait_timed = MatchedStepping(lin, "p2", 0.4, -0.05)
    same = MatchedStepping(lin, "p2", 0.4, -0.05, {Stance.LEFT: (ts, td), Stance.RIGHT: (ts, td)})
    for s in (Stance.LEFT, Stance.RIGHT):
        np.testing.assert_allclose(same.targets[s][0], gait_timed.targets[s][0], atol=1e-9)
        assert same.targets[s][1] == pytest.approx(gait_timed.targets[s][1], abs=1e-9)
    tau = np.linspace(0.0, ts, 7)
    np.testing.assert_allclose(
        same.step_length_continuous(0.02 + 0 * tau, 0.3 + 0 * tau, tau),
        gait_timed.step_length_continuous(0.02 + 0 * tau, 0.3 + 0 * tau, tau),
        atol=2e-6,
    )
    dur = {Stance.LEFT: (0.322, 0.024), Stance.RIGHT: (0.301, 0.060)}
    m = MatchedStepping(lin, "p2", 0.5, -0.05, dur)
    (XL, uL), (XR, uR) = m.targets[Stance.LEFT], m.targets[Stance.RIGHT]
    AL, BL = lin.step_matrices(0.024, 0.301)
    AR, BR = lin.step_matrices(0.060, 0.322)
    np.testing.assert_allclose(AL @ XL + BL * uL, XR, atol=1e-12)
    np.testing.assert_allclose(AR @ XR + BR * uR, XL, atol=1e-12)
    assert uL + uR == pytest.approx(0.5 * (0.322 + 0.024 + 0.301 + 0.060), abs=1e-12)
    assert XL[0] == pytest.approx(-0.05, abs=1e-12)
    # continuous law: predicted to the stance's realised T_SSP (the right one ends at 0.301 s)
    P = lin.phi_between(np.array([0.1]), 0.301)[0]
    expected = lin.ssp_transition(0.301) @ np.linalg.inv(lin.ssp_transition(0.1))
    np.testing.assert_allclose(P, expected, atol=1e-9)
    np.testing.assert_allclose(lin.phi_between(np.array([0.31]), 0.301)[0], np.eye(2), atol=1e-9)
    x, v = 0.05, 0.6
    u = m.step_length_continuous(x, v, 0.1, Stance.RIGHT)
    Xp = P @ np.array([x, v])
    assert float(u) == pytest.approx(float(m.step_length(Xp[0], Xp[1], Stance.RIGHT)), abs=1e-12)
    with pytest.raises(InvalidParameter):
        MatchedStepping(lin, "p2", 0.5, -0.05, {Stance.LEFT: (0.3, 0.03)})
