"""aSLIP walking with H-LIP stepping from the single stepping-in-place gait (seed Sec. III-C)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from hlip.aslip.control import GaitReference, LegTrajectory, WalkingController, smoothstep
from hlip.aslip.matching import GaitLinearization, MatchedStepping
from hlip.aslip.sim import HybridSimulator
from hlip.aslip.trajopt import optimize_stepping_in_place
from hlip.aslip.walking import converged, default_duration, dynamics_for, sweep, walk
from hlip.errors import InvalidParameter
from hlip.orbits import Stance
from hlip.robots.cassie.leg_spring import cassie_aslip_params


@pytest.fixture(scope="module")
def setup():
    params = cassie_aslip_params()
    return optimize_stepping_in_place(params).gait, params


@pytest.mark.parametrize("v", [0.2, 0.5, 0.8])
def test_p1_converges_within_2_percent(setup, v):
    """Issue 14's P1 bound: 10 s after the ramp, the last 3 steps within 2 % of the command."""
    gait, params = setup
    r = walk(gait, params, "p1", v, record=False)
    assert not r.sim.fell
    assert r.summary.n == 3
    assert abs(r.summary.velocity_error) < 0.02, r.summary
    # converged: the last steps agree with each other (a P1 orbit)
    last = r.sim.steps[-4:]
    assert np.ptp([s.step_length for s in last]) < 2e-3
    assert abs(r.summary.step_length - r.summary.velocity * (r.summary.t_ssp + r.summary.t_dsp)) < 2e-3


@pytest.mark.parametrize("x_minus", [-0.05, 0.05])
@pytest.mark.parametrize("v", [0.1, 0.3, 0.6])
def test_p2_converges_within_3_percent_and_alternates(setup, v, x_minus):
    """Issue 14's P2 bound at three speeds, for the seed's and the default boundary (the default law:
    each stance's realised durations and flow, touchdown indexing; docs/aslip.md, P2: within 0.05 %
    measured)."""
    gait, params = setup
    r = walk(gait, params, "p2", v, x_minus_left=x_minus, record=False)
    assert not r.sim.fell
    assert r.summary.n == 4
    assert abs(r.summary.velocity_error) < 0.03, r.summary
    assert r.summary.spread < 3.5e-3  # converged: each stance repeats its step (3.1 mm at -0.05, 0.6)
    last = r.sim.steps[-4:]
    left = [s.step_length for s in last if s.stance == 0]
    right = [s.step_length for s in last if s.stance == 1]
    # a genuine P2: the two stances' steps differ as on the stepping law's (matched) P2 orbit, with the
    # boundary the reach rule gave (the commanded one, except -0.05 m at 0.6 m/s: moved toward P1)
    xm = r.x_minus_left_used
    assert (xm == x_minus) == (x_minus > 0 or v < 0.5)
    orbit = MatchedStepping(GaitLinearization.from_gait(gait), "p2", v, xm).targets
    du = orbit[Stance.LEFT][1] - orbit[Stance.RIGHT][1]
    assert abs(du) > 0.005
    assert np.mean(left) - np.mean(right) == pytest.approx(du, abs=0.2 * abs(du) + 2e-3)
    # the left-stance pre-impact position approaches the boundary
    x_left = [s.x_pre for s in last if s.stance == 0]
    assert abs(np.mean(x_left) - xm) < 0.02


def test_trends_with_speed_parallel_sweep(setup):
    """The default controller beats the plain one (the gait's H-LIP, the replayed leg length) at every
    speed; both show the seed's falling T_SSP (Fig. 5(e)); the previous default (actuated swing leg)
    keeps T_SSP within 2 ms of the gait's (flat, issue 14)."""
    gait, params = setup
    vs = [0.1, 0.5, 0.9]
    jobs = [{"orbit": "p1", "velocity": v, "record": False} for v in vs]
    jobs += [
        {
            "orbit": "p1",
            "velocity": v,
            "hlip": "gait",
            "pushoff": "length",
            "swing": "length",
            "indexing": "step",
            "record": False,
        }
        for v in vs
    ]
    prev = {"swing": "length", "indexing": "step", "flow": "gait", "record": False}
    jobs += [{"orbit": "p1", "velocity": v, **prev} for v in vs]
    res = sweep(gait, params, jobs, processes=2)
    assert not any(r.sim.fell for r in res)
    new, plain, flat = res[:3], res[3:6], res[6:]
    for a, b in zip(new, plain, strict=True):
        assert abs(a.summary.velocity_error) < abs(b.summary.velocity_error)
    for group in (new, plain):
        lengths = [r.summary.step_length for r in group]
        assert lengths[0] < lengths[1] < lengths[2]
        t = [r.summary.t_ssp for r in group]
        assert t[0] > t[1] > t[2] and t[0] - t[2] > 2e-3  # seed Fig. 5(e)
    assert new[0].summary.t_ssp - new[2].summary.t_ssp > 5e-3
    assert all(abs(r.summary.t_ssp - gait.t_ssp) < 2e-3 for r in flat)
    # step indexing with the replayed length: T_SSP + T_DSP stays the gait's period (seed Sec. III-C);
    # the default's within 6 ms (3.3 ms measured: the push-off leg starts unloading at touchdown)
    period = gait.t_ssp + gait.t_dsp
    assert all(abs(r.summary.t_ssp + r.summary.t_dsp - period) < 1.5e-3 for r in plain)
    assert all(abs(r.summary.t_ssp + r.summary.t_dsp - period) < 6e-3 for r in new)
    assert plain[2].summary.velocity_error < -0.05  # the bias issue 14 is about


def test_step_indexing_continues_the_gait_from_the_event_timed_ssp(setup):
    gait, _ = setup
    ref = GaitReference.from_gait(gait)
    tau = np.linspace(0.0, gait.t_dsp, 7)[:-1]  # (at the DSP's end domain indexing holds: rate 0)
    rows = [0, 1, 3, 4]  # L, L_dot of both legs (L_ddot jumps at the knots)
    for stance in (0, 1):
        # touchdown on time: the gait's DSP, as with domain indexing
        d = ref.desired_step("dsp", stance, tau, gait.t_ssp)
        assert np.allclose(d[rows], ref.desired("dsp", stance, tau)[rows], atol=1e-9)
        # late touchdown: the DSP reference starts part-way into the gait's DSP
        d_late = ref.desired_step("dsp", stance, tau[:3], gait.t_ssp + 0.01)
        assert np.allclose(d_late[rows], ref.desired("dsp", stance, tau[:3] + 0.01)[rows], atol=1e-9)
    # early touchdown: the legs first finish the gait's SSP trajectories (stance 0: leg 0 = stance)
    early = np.array([0.0, 0.004])
    d_early = ref.desired_step("dsp", 0, early, gait.t_ssp - 0.01)
    assert np.allclose(d_early[0], ref.ssp_stance(early + gait.t_ssp - 0.01)[0])
    assert np.allclose(d_early[3], ref.ssp_swing(early + gait.t_ssp - 0.01)[0])
    c = WalkingController(gait, "p1", 0.3, indexing="step")
    assert c.on_touchdown(gait.t_ssp - 0.01)
    assert np.allclose(c.desired("dsp", 0, early), d_early)
    # touchdown indexing (default): the push-off (trailing) leg starts the gait's DSP at touchdown, the
    # landing leg keeps the step clock
    t = WalkingController(gait, "p1", 0.3)
    assert t.indexing == "touchdown" and t.on_touchdown(gait.t_ssp - 0.01)
    d_t = t.desired("dsp", 0, early)
    assert np.allclose(d_t[:3], ref.desired("dsp", 0, early)[:3])
    assert np.allclose(d_t[3:], d_early[3:])
    assert not np.allclose(d_t[:3], d_early[:3])
    assert not WalkingController(gait, "p1", 0.3, indexing="domain").on_touchdown(0.3)
    with pytest.raises(InvalidParameter):
        WalkingController(gait, "p1", 0.3, indexing="bogus")


def test_stepping_in_place_stays_at_origin(setup):
    gait, params = setup
    r = walk(gait, params, "p1", 0.0, duration=3.0, record=False)
    assert not r.sim.fell
    assert all(abs(s.step_length) < 1e-6 and abs(s.velocity) < 1e-6 for s in r.sim.steps)
    assert all(abs(s.t_ssp - gait.t_ssp) < 2e-3 for s in r.sim.steps)


def test_leg_trajectory_is_exact_piecewise_quadratic_and_held():
    t = np.array([0.0, 0.1, 0.2])
    U = np.array([2.0, -1.0])
    L = np.array([1.0, 1.0 + 0.5 * 2 * 0.01, 0.0])
    Ld = np.array([0.0, 0.2, 0.0])
    L[2] = L[1] + Ld[1] * 0.1 + 0.5 * U[1] * 0.01
    Ld[2] = 0.2 - 0.1
    traj = LegTrajectory(t, L, Ld, U)
    a, b, c = traj(np.array([0.05, 0.15, 0.3]))
    assert a[0] == pytest.approx(1.0 + 0.5 * 2 * 0.05**2)
    assert b[1] == pytest.approx(0.2 - 0.05)
    assert c[1] == -1.0
    assert a[2] == L[2] and b[2] == 0.0 and c[2] == 0.0  # held after the end


def test_reference_continuation_and_hold(setup):
    gait, _ = setup
    cont = GaitReference.from_gait(gait, "continue")
    hold = GaitReference.from_gait(gait, "hold")
    late = np.array([gait.t_dsp + 0.02])
    # after the DSP the trailing leg (stance 0 here) follows the SSP swing reference: it retracts
    d_c = cont.desired("dsp", 0, late)
    d_h = hold.desired("dsp", 0, late)
    assert d_c[0, 0] == pytest.approx(cont.ssp_swing(late - gait.t_dsp)[0][0])
    assert d_h[1, 0] == 0.0 and d_h[0, 0] == pytest.approx(gait.dsp.X[4, -1], abs=1e-9)
    with pytest.raises(InvalidParameter):
        GaitReference.from_gait(gait, "bogus")


def test_controller_command_ramp_and_smoothing(setup):
    gait, _ = setup
    c = WalkingController(gait, "p1", 0.6, t_command=2.0, ramp=0.3)
    assert c.command(1.0) == 0.0 and c.command(3.0) == pytest.approx(0.3) and c.command(9.0) == 0.6
    c2 = WalkingController(gait, "p1", -0.6, t_command=0.0, ramp=None)
    assert c2.command(0.1) == -0.6
    assert smoothstep(0.0) == 0.0 and smoothstep(1.0) == 1.0 and smoothstep(0.5) == 0.5
    with pytest.raises(InvalidParameter):
        WalkingController(gait, "p3")
    with pytest.raises(InvalidParameter):
        WalkingController(gait, "p1", math.nan)


def test_converged_summary():
    assert math.isnan(converged([], 0.5).velocity)


@pytest.mark.slow
def test_acceptance_sweep_p1_2_percent_p2_3_percent(setup):
    """Issue 14's sweep (docs/aslip.md, Results): P1 at 0.1 ... 0.9 m/s within 2 %, converged, T_SSP
    falling; P2 at 0.1 ... 0.6 m/s within 3 % for x^-_L = +0.05 m and for the seed's -0.05 m; no P2
    walk falls up to 0.9 m/s and every one converges (step spread < 3.5 mm: up to 3.1 mm measured at
    0.6-0.9 m/s, where the reach rule moves the boundary; 0.1 mm elsewhere)."""
    gait, params = setup
    vs = [round(0.1 * k, 1) for k in range(1, 10)]
    jobs = [{"orbit": "p1", "velocity": v, "record": False} for v in vs]
    jobs += [
        {"orbit": "p2", "velocity": v, "x_minus_left": xm, "record": False}
        for xm in (0.05, -0.05)
        for v in vs
    ]
    res = sweep(gait, params, jobs, processes=2)
    for r in res:
        key = (r.orbit, r.x_minus_left, r.velocity)
        assert not r.sim.fell, (key, r.sim.reason)
        assert r.summary.spread < 3.5e-3, (key, r.summary)
        if r.orbit == "p1":
            assert abs(r.summary.velocity_error) < 0.02, (key, r.summary)
        elif r.velocity <= 0.6 + 1e-9:
            assert abs(r.summary.velocity_error) < 0.03, (key, r.summary)
        else:
            assert abs(r.summary.velocity_error) < 0.06, (key, r.summary)
    p1 = res[:9]
    assert all(a.summary.step_length < b.summary.step_length for a, b in itertools.pairwise(p1))
    assert all(a.summary.t_ssp > b.summary.t_ssp for a, b in itertools.pairwise(p1))  # seed Fig. 5(e)


def test_realised_timing_closes_the_seed_boundary_at_half_a_metre_per_second(setup):
    """The diagnosis and the rule (issue 14, docs/aslip.md P2): on the seed's P2 (x^-_L = -0.05 m) at
    0.5 m/s the long step's SSP ends ~20 ms before the short one's; the gait-timed law (``timing="gait"``)
    converges 4-6 % low, the law predicting with each stance's last realised durations within 3 %. The
    controller's recorded durations are the simulator's last step of each stance."""
    gait, params = setup
    ctrl = WalkingController(gait, "p2", 0.5, x_minus_left=-0.05, ramp=0.3, indexing="step", flow="gait")
    res = HybridSimulator(dynamics_for(params), ctrl).run(gait.initial_state, default_duration(gait, 0.5))
    assert not res.fell
    last = {s.stance: s for s in res.steps[-2:]}
    assert abs(last[1].t_ssp - last[0].t_ssp) > 0.015  # the long (right) step's SSP ends early
    for stance, st in last.items():
        assert ctrl.durations[Stance(stance)][0] == pytest.approx(st.t_ssp, abs=1e-12)
        if st is not res.steps[-1]:  # the DSP of the very last step is recorded at the next lift-off
            assert ctrl.durations[Stance(stance)][1] == pytest.approx(st.t_dsp, abs=1e-9)
    # the timing rule alone (the previous round's law: step indexing, the gait's flow)
    kw = {"x_minus_left": -0.05, "record": False, "indexing": "step", "flow": "gait"}
    realised = walk(gait, params, "p2", 0.5, **kw)
    gait_timed = walk(gait, params, "p2", 0.5, timing="gait", **kw)
    assert realised.timing == "realised" and realised.to_json()["timing"] == "realised"
    assert abs(realised.summary.velocity_error) < 0.03, realised.summary
    assert -0.06 < gait_timed.summary.velocity_error < -0.04, gait_timed.summary
    with pytest.raises(InvalidParameter):
        WalkingController(gait, "p2", 0.5, timing="bogus")
