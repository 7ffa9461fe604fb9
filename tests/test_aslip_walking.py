"""aSLIP walking with H-LIP stepping from the single stepping-in-place gait (seed Sec. III-C)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from hlip.aslip.control import GaitReference, LegTrajectory, WalkingController, smoothstep
from hlip.aslip.trajopt import optimize_stepping_in_place
from hlip.aslip.walking import converged, sweep, walk
from hlip.errors import InvalidParameter
from hlip.robots.cassie.leg_spring import cassie_aslip_params


@pytest.fixture(scope="module")
def setup():
    params = cassie_aslip_params()
    return optimize_stepping_in_place(params).gait, params


@pytest.mark.parametrize("v", [0.2, 0.5, 0.8])
def test_p1_converges_within_10_percent(setup, v):
    gait, params = setup
    r = walk(gait, params, "p1", v, record=False)
    assert not r.sim.fell
    assert r.summary.n == 6
    assert abs(r.summary.velocity_error) < 0.10, r.summary
    # converged: the last steps agree with each other (a P1 orbit)
    last = r.sim.steps[-4:]
    assert np.ptp([s.step_length for s in last]) < 2e-3
    assert abs(r.summary.step_length - r.summary.velocity * (r.summary.t_ssp + r.summary.t_dsp)) < 2e-3


@pytest.mark.parametrize("v", [0.1, 0.3])
def test_p2_converges_within_10_percent_and_alternates(setup, v):
    gait, params = setup
    r = walk(gait, params, "p2", v, x_minus_left=-0.05, record=False)
    assert not r.sim.fell
    assert abs(r.summary.velocity_error) < 0.10, r.summary
    last = r.sim.steps[-4:]
    left = [s.step_length for s in last if s.stance == 0]
    right = [s.step_length for s in last if s.stance == 1]
    assert abs(np.mean(left) - np.mean(right)) > 0.01  # a genuine P2: the two stances differ
    # the left-stance pre-impact position approaches the commanded boundary -0.05 m
    x_left = [s.x_pre for s in last if s.stance == 0]
    assert abs(np.mean(x_left) - (-0.05)) < 0.02


def test_trends_with_speed_parallel_sweep(setup):
    gait, params = setup
    vs = [0.1, 0.5, 0.9]
    res = sweep(gait, params, [{"orbit": "p1", "velocity": v, "record": False} for v in vs], processes=2)
    assert not any(r.sim.fell for r in res)
    lengths = [r.summary.step_length for r in res]
    assert lengths[0] < lengths[1] < lengths[2]
    t_ssp = [r.summary.t_ssp for r in res]
    assert t_ssp[0] > t_ssp[1] > t_ssp[2]  # T_SSP falls with speed (seed Fig. 5(e))
    assert t_ssp[0] - t_ssp[2] > 2e-3
    # step indexing: T_SSP + T_DSP stays the gait's period (seed Sec. III-C), T_DSP takes up the rest
    period = gait.t_ssp + gait.t_dsp
    assert all(abs(r.summary.t_ssp + r.summary.t_dsp - period) < 1.5e-3 for r in res)
    assert all(abs(r.summary.velocity_error) < 0.10 for r in res)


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
    c = WalkingController(gait, "p1", 0.3)
    assert c.indexing == "step" and c.on_touchdown(gait.t_ssp - 0.01)
    assert np.allclose(c.desired("dsp", 0, early), d_early)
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


def test_full_p1_sweep_and_p2_speeds_within_10_percent(setup):
    """The acceptance sweep: P1 at 0.1 ... 0.9 m/s, P2 with the default x^-_L = +0.05 m at 0.2 ... 0.6 m/s
    and backwards, and with the seed's x^-_L = -0.05 m at 0.1 ... 0.4 m/s, all converged within 10 % of
    the command, no fall."""
    gait, params = setup
    jobs = [{"orbit": "p1", "velocity": round(0.1 * k, 1), "record": False} for k in range(1, 10)]
    jobs += [{"orbit": "p2", "velocity": v, "record": False} for v in (0.2, 0.4, 0.6, -0.3)]
    jobs += [{"orbit": "p2", "velocity": v, "x_minus_left": -0.05, "record": False} for v in (0.1, 0.3, 0.4)]
    res = sweep(gait, params, jobs, processes=2)
    for r in res:
        assert not r.sim.fell, (r.orbit, r.velocity, r.sim.reason)
        assert abs(r.summary.velocity_error) < 0.10, (r.orbit, r.velocity, r.summary.velocity_error)
    p1 = res[:9]
    assert all(a.summary.step_length < b.summary.step_length for a, b in itertools.pairwise(p1))
    # T_SSP falls with speed over the whole sweep (seed Fig. 5(e)); 0.1 -> 0.2 m/s differ by ~2e-5 s
    assert all(a.summary.t_ssp > b.summary.t_ssp - 5e-6 for a, b in itertools.pairwise(p1))
    assert p1[0].summary.t_ssp - p1[-1].summary.t_ssp > 3e-3
