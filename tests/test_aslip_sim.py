"""Hybrid simulator: event timing against solve_ivp with dense events, guard accuracy, speed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hlip.aslip.model import ASLIPParams, ConstantLegSpring, build_dynamics, leg_forces
from hlip.aslip.sim import HybridSimulator, simulate_reference


class ConstantLegs:
    """Test controller: legs held at constant length (no input), swing foot at a fixed step length."""

    gains = (0.0, 0.0)
    touchdown_arm_time = 0.05
    nominal_durations = (0.3, 0.1)

    def __init__(self, L: float, l_step: float) -> None:
        self.L, self.l_step = L, l_step
        self.ssp_starts: list[float] = []

    def desired(self, domain, stance, tau):
        n = np.size(tau)
        out = np.zeros((6, n))
        out[0] = out[3] = self.L
        return out

    def step_length_target(self, tau, x_rel, x_dot, stance):
        return np.full(np.shape(np.asarray(tau, float)), self.l_step)

    def on_ssp_start(self, t, l0, stance):
        self.ssp_starts.append(t)

    def on_step_complete(self, v):
        pass


P = ASLIPParams(spring=ConstantLegSpring(8000.0, 50.0))
X0 = np.array([-0.08, 0.0, 0.8, 0.0, 0.9, 0.0, 0.9, 0.0])
X0[1] = math.sqrt((0.9 - 327.0 / 8000.0) ** 2 - 0.08**2)


def test_event_times_match_solve_ivp_dense_events():
    dyn = build_dynamics(P)
    sim = HybridSimulator(dyn, ConstantLegs(0.9, 0.3), dt=1e-3)
    res = sim.run(X0, 1.0, max_steps=1)
    ref = simulate_reference(dyn, ConstantLegs(0.9, 0.3), X0, 1.0, rtol=1e-11, atol=1e-12, max_steps=1)
    assert not res.fell and len(res.steps) == 1 and len(ref.steps) == 1
    kinds = [k for _, k in res.events]
    assert kinds == ["touchdown", "liftoff"]
    for (t1, k1), (t2, k2) in zip(res.events, ref.events, strict=True):
        assert k1 == k2
        assert abs(t1 - t2) < 1e-6, (k1, t1, t2)
    s, r = res.steps[0], ref.steps[0]
    assert abs(s.t_ssp - r.t_ssp) < 1e-6 and abs(s.t_dsp - r.t_dsp) < 1e-6
    assert abs(s.step_length - 0.3) < 1e-12 and abs(s.velocity - r.velocity) < 1e-6


def test_guards_are_zero_at_the_located_events():
    dyn = build_dynamics(P)
    sim = HybridSimulator(dyn, ConstantLegs(0.9, 0.3), dt=1e-3, event_tol=1e-10)
    res = sim.run(X0, 1.0, max_steps=1)
    log = res.log
    assert log is not None
    t_td, t_lo = (t for t, _ in res.events)
    i_td = int(np.argmin(np.abs(log.t - t_td)))
    X = log.X[:, i_td]
    # touchdown: swing leg (1) reaches the ground at the foot target 0.3 m ahead of foot 0
    assert abs(X[6] - math.hypot(X[0] - 0.3, X[1])) < 1e-8
    i_lo = int(np.argmin(np.abs(log.t - t_lo)))
    F_raw = np.asarray(dyn.raw_forces(log.X[:, i_lo], [0.0, 0.3])).ravel()
    assert abs(F_raw[0]) < 1e-4  # the trailing leg's force is zero at lift-off [N]
    # during the DSP both legs push; after lift-off only the new stance leg carries force
    dsp = (log.t > t_td + 1e-6) & (log.t < t_lo - 1e-6)
    assert np.all(log.F[:, dsp] >= 0) and np.all(log.domain[dsp] == 1)
    assert np.all(leg_forces(P, log.X[:, dsp], [0.0, 0.3], [1, 1]) >= 0)


def test_fall_is_detected():
    dyn = build_dynamics(P)
    X = X0.copy()
    X[2] = -1.5  # thrown backwards: never reaches the forward foot, falls
    res = HybridSimulator(dyn, ConstantLegs(0.9, 0.3)).run(X, 2.0)
    assert res.fell and res.reason


@pytest.mark.parametrize("dt", [1e-3, 5e-4])
def test_step_results_converge_with_tick(dt):
    dyn = build_dynamics(P)
    a = HybridSimulator(dyn, ConstantLegs(0.9, 0.3), dt=dt).run(X0, 1.0, max_steps=1).steps[0]
    b = HybridSimulator(dyn, ConstantLegs(0.9, 0.3), dt=dt / 4).run(X0, 1.0, max_steps=1).steps[0]
    assert abs(a.t_ssp - b.t_ssp) < 1e-7 and abs(a.velocity - b.velocity) < 1e-7


def test_real_time_factor_is_simulated_over_wall_time():
    """The real-time factor is simulated time over wall time. Its target (>= 50x) is measured by
    benchmarks/bench_aslip.py, not asserted here (a timed assertion fails on a loaded machine: 12.8x
    was measured under a load average of 19 on 2 cores)."""
    dyn = build_dynamics(P)
    r = HybridSimulator(dyn, ConstantLegs(0.9, 0.3)).run(X0, 0.6, max_steps=1, record=False)
    assert r.t_final > 0 and r.wall_time_s > 0
    assert r.real_time_factor == pytest.approx(r.t_final / r.wall_time_s, rel=1e-12)
