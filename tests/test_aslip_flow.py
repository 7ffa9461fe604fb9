"""The realised-flow rule (issue 14, docs/aslip.md): the matched map's SSP and DSP flows taken from the
last realised step of each stance (``lam^2 = F / (m r)`` of its legs), on synthetic profiles and on
the aSLIP."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hlip.aslip.control import WalkingController
from hlip.aslip.matching import GaitLinearization, MatchedStepping
from hlip.aslip.sim import HybridSimulator
from hlip.aslip.trajopt import optimize_stepping_in_place
from hlip.aslip.walking import dynamics_for, walk
from hlip.dynamics import step_to_step_matrices
from hlip.errors import InvalidParameter
from hlip.orbits import Stance
from hlip.params import HLIPParams
from hlip.robots.cassie.leg_spring import cassie_aslip_params

Z0, TS, TD, G = 0.97, 0.32, 0.03, 9.81


def _ticks(T: float, dt: float = 1e-3) -> np.ndarray:
    """Sample times like the simulator's: the ticks, then the event at ``T``."""
    return np.append(np.arange(0.0, T - 1e-12, dt), T)


def _lam2(t: np.ndarray) -> np.ndarray:
    """A synthetic stance profile [1/s^2]: a load that sags early and builds late (the long step's)."""
    return 10.0 - 3.0 * np.sin(math.pi * t / 0.31) + 4.0 * t


def test_constant_profile_is_the_hlip_ssp():
    """Known answer: ``lam^2 = g / z0`` at every tick gives the H-LIP's SSP (cosh / sinh) and, with
    the H-LIP's DSP, its step-to-step map for the realised durations (seed Eqs. 2-4)."""
    base = GaitLinearization.hlip(Z0, TS, TD, G)
    T = 0.3037  # not a whole number of ticks
    t = _ticks(T)
    m = base.with_ssp_profile(t, np.full(len(t), G / Z0))
    lam = math.sqrt(G / Z0)
    c, s = math.cosh(lam * T), math.sinh(lam * T)
    np.testing.assert_allclose(m.ssp_transition(T), [[c, s / lam], [lam * s, c]], atol=1e-12)
    assert m.t_ssp == pytest.approx(T, abs=1e-15) and m.t_dsp == TD
    A, B = step_to_step_matrices(HLIPParams(Z0, T, TD, G))
    np.testing.assert_allclose(m.A, A, atol=1e-11)
    np.testing.assert_allclose(m.B, np.ravel(B), atol=1e-11)


def test_measured_ssp_profile_reproduces_the_ssp():
    """A time-varying profile: the flow from the samples reproduces the ODE ``xi'' = lam^2(t) xi``
    (solve_ivp, rtol 1e-11) from a lift-off state to the pre-impact one, and ``phi_between`` from any
    time in the SSP (the continuous law's prediction) to its end."""
    T = 0.31
    t = _ticks(T)
    m = GaitLinearization.hlip(Z0, TS, TD, G).with_ssp_profile(t, _lam2(t))
    X0 = np.array([-0.14, 0.45])
    sol = solve_ivp(
        lambda tt, y: [y[1], float(_lam2(np.array(tt))) * y[0]],
        (0.0, T),
        X0,
        rtol=1e-11,
        atol=1e-13,
        dense_output=True,
    )
    XT = sol.y[:, -1]
    np.testing.assert_allclose(m.ssp_transition(T) @ X0, XT, atol=2e-6)
    for tm in (0.05, 0.1234, 0.3):
        P = m.phi_between(np.array([tm]), T)[0]
        np.testing.assert_allclose(P @ sol.sol(tm), XT, atol=2e-6)
    # the gait's constant flow misses it by millimetres: the test can fail
    gait_flow = GaitLinearization.hlip(Z0, TS, TD, G).ssp_transition(T) @ X0
    assert np.max(np.abs(gait_flow - XT)) > 5e-3
    with pytest.raises(InvalidParameter):
        m.with_ssp_profile([0.0], [1.0])
    with pytest.raises(InvalidParameter):
        m.with_ssp_profile([0.0, 0.1, 0.05], [1.0, 1.0, 1.0])


def test_measured_dsp_profile_closed_form():
    """Constant DSP profiles ``lam_t^2 = a``, ``lam_l^2 = b`` over the realised T: the closed form of
    ``xi'' = (a + b) xi - b u`` with the support switch; its duration becomes the map's T_DSP, so the
    realised-duration step has no extra drift."""
    a, b, T = 4.0, 6.0, 0.047
    t = _ticks(T)
    m = GaitLinearization.hlip(Z0, TS, TD, G).with_dsp_profile(t, np.full(len(t), a), np.full(len(t), b))
    c = math.sqrt(a + b)
    xi0, v0, u = 0.08, 0.6, 0.25
    p = b / (a + b) * u
    xi = p + (xi0 - p) * math.cosh(c * T) + v0 * math.sinh(c * T) / c
    vT = (xi0 - p) * c * math.sinh(c * T) + v0 * math.cosh(c * T)
    assert m.dsp([xi0, v0], u) == pytest.approx([xi - u, vT], abs=1e-9)
    assert m.t_dsp == pytest.approx(T)
    A, B = m.step_matrices(T, TS)
    full = m.ssp_transition(TS) @ m.dsp_map
    np.testing.assert_allclose(A, full[:, :2], atol=1e-14)
    np.testing.assert_allclose(B, full[:, 2], atol=1e-14)


def test_p2_orbit_closes_on_the_per_stance_maps():
    """On a synthetic gait whose two stances have different SSPs and DSPs, the P2 orbit of the law is
    the 2-periodic orbit of the composed per-stance maps (left: its DSP, then the right SSP), with
    ``x_L = x^-_L`` and the step sum ``v^d (T_L + T_R)``; the same map for both stances is the law
    without ``ssp_maps``."""
    base = GaitLinearization.hlip(Z0, TS, TD, G)
    tl, tr = _ticks(0.322), _ticks(0.301)
    dl, dr = _ticks(0.024), _ticks(0.060)
    left = base.with_ssp_profile(tl, _lam2(tl)).with_dsp_profile(dl, 8.0 - 300 * dl, 2.0 + 300 * dl)
    right = base.with_ssp_profile(tr, 9.0 + 0 * tr).with_dsp_profile(dr, 7.0 - 100 * dr, 3.0 + 100 * dr)
    dur = {Stance.LEFT: (0.322, 0.024), Stance.RIGHT: (0.301, 0.060)}
    law = MatchedStepping(base, "p2", 0.5, -0.05, dur, {Stance.LEFT: left, Stance.RIGHT: right})
    (XL, uL), (XR, uR) = law.targets[Stance.LEFT], law.targets[Stance.RIGHT]
    np.testing.assert_allclose(right.ssp_transition(0.301) @ left.dsp(XL, uL), XR, atol=1e-12)
    np.testing.assert_allclose(left.ssp_transition(0.322) @ right.dsp(XR, uR), XL, atol=1e-12)
    assert XL[0] == pytest.approx(-0.05, abs=1e-12)
    assert uL + uR == pytest.approx(0.5 * (0.322 + 0.024 + 0.301 + 0.060), abs=1e-12)
    # the continuous law predicts with the stance's own flow
    x, v, tau = -0.1, 0.5, 0.08
    Xp = right.phi_between(np.array([tau]), 0.301)[0] @ np.array([x, v])
    u = law.step_length_continuous(x, v, tau, Stance.RIGHT)
    assert float(u) == pytest.approx(float(law.step_length(Xp[0], Xp[1], Stance.RIGHT)), abs=1e-12)
    same = MatchedStepping(base, "p2", 0.5, -0.05, dur, {Stance.LEFT: base, Stance.RIGHT: base})
    plain = MatchedStepping(base, "p2", 0.5, -0.05, dur)
    for s in (Stance.LEFT, Stance.RIGHT):
        np.testing.assert_allclose(same.targets[s][0], plain.targets[s][0], atol=1e-12)
    with pytest.raises(InvalidParameter):
        MatchedStepping(base, "p2", 0.5, -0.05, dur, {Stance.LEFT: left})


@pytest.fixture(scope="module")
def setup():
    params = cassie_aslip_params()
    return optimize_stepping_in_place(params).gait, params


def test_realised_flow_is_the_aslip_step(setup):
    """On the aSLIP (P2, the seed's boundary, 0.3 m/s): the controller's maps are the simulator's last
    step of each stance, and they reproduce it: the SSP flow from the lift-off state over the realised
    T_SSP gives the measured pre-impact state to 0.1 mm, 1 mm/s (the gait's flow misses it by mm);
    ``flow="gait"`` keeps the gait's map."""
    gait, params = setup
    ctrl = WalkingController(gait, "p2", 0.3, x_minus_left=-0.05, ramp=0.3)
    res = HybridSimulator(dynamics_for(params), ctrl).run(gait.initial_state, 6.0)
    assert not res.fell and res.log is not None
    lin = GaitLinearization.from_gait(gait)
    for s in res.steps[-2:]:
        m = ctrl._ssp_maps[Stance(s.stance)] if ctrl._ssp_maps is not None else None
        assert m is not None and m.t_ssp == pytest.approx(s.t_ssp, abs=1e-12)
        i = int(np.argmin(np.abs(res.log.t - s.t)))
        Xp = np.array([res.log.X[0, i] - res.log.feet[s.stance, i], res.log.X[2, i]])
        Xm = np.array([s.x_pre, s.v_pre])
        err = m.ssp_transition(s.t_ssp) @ Xp - Xm
        assert abs(err[0]) < 1e-4 and abs(err[1]) < 1e-3, err
        # the gait's flow over the same realised T_SSP misses it by an order of magnitude more
        err_gait = lin.ssp_transition(s.t_ssp) @ Xp - Xm
        assert np.max(np.abs(err_gait / [1e-4, 1e-3])) > 5, (err, err_gait)
    off = WalkingController(gait, "p2", 0.3, x_minus_left=-0.05, flow="gait")
    off.on_ssp_profile(0, [0.0, 0.1, 0.3], [9.0, 9.0, 9.0])
    off.on_ssp_profile(1, [0.0, 0.1, 0.3], [9.0, 9.0, 9.0])
    assert off._ssp_maps is None
    with pytest.raises(InvalidParameter):
        WalkingController(gait, "p2", 0.3, flow="bogus")


def test_realised_flow_with_and_without(setup):
    """The seed's boundary at 0.4 m/s (issue 14's last gap): within 3 % with the realised flow (default,
    measured +0.02 %); with the gait's flow and the same touchdown indexing the in-place map's residual
    remains (measured -0.31 %); the recorded JSON says which."""
    gait, params = setup
    on = walk(gait, params, "p2", 0.4, x_minus_left=-0.05, record=False)
    off = walk(gait, params, "p2", 0.4, x_minus_left=-0.05, flow="gait", record=False)
    assert on.to_json()["flow"] == "realised" and off.to_json()["flow"] == "gait"
    assert abs(on.summary.velocity_error) < 0.005, on.summary
    assert on.summary.spread < 1e-3
    assert abs(off.summary.velocity_error) > 2 * abs(on.summary.velocity_error)
