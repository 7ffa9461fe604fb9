"""Stepping stabilization of seed Sec. II-C (Theorems 2.1, 2.2, Eqs. 13-19)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from _hlip_ref import ssp_ivp, step_ivp
from hlip import (
    HLIPParams,
    InvalidParameter,
    LinearStepping,
    P1Stepping,
    P2Stepping,
    Stance,
    closed_loop_matrix,
    deadbeat_gain_vector,
    lqr_gain,
    make_controller,
    p1_orbit,
    p2_orbit,
    rollout,
    seed_gain_as_vector,
    ssp_flow,
    step_to_step_matrices,
)

params_st = st.builds(
    HLIPParams, z0=st.floats(0.4, 1.2), t_ssp=st.floats(0.15, 0.5), t_dsp=st.floats(0.0, 0.15)
)
gain_factor_st = st.floats(0.05, 1.95)  # K / K*, inside (0, 2 K*)


def _factor(p: HLIPParams, K: float) -> float:
    """Velocity error factor of Eq. 17: 1 - K lam sinh(lam T_SSP)."""
    return 1.0 - K * p.lam * math.sinh(p.lam * p.t_ssp)


def _controllers(p: HLIPParams, K: float | str, vd: float = 0.3, xl: float = 0.03) -> dict[str, object]:
    return {"p1": P1Stepping(p, vd, K), "p2": P2Stepping(p, vd, xl, K)}  # type: ignore[arg-type]


def _rand_states(seed: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.3, 0.3, n), rng.uniform(-1.5, 1.5, n)])


@settings(max_examples=25, deadline=None)
@given(p=params_st, f=st.floats(-1.0, 3.0), x=st.floats(-0.3, 0.3), v=st.floats(-1.5, 1.5))
def test_one_step_error_maps(p: HLIPParams, f: float, x: float, v: float) -> None:
    """Eqs. 17, 18 (P1) and their P2 counterparts with the sign flip, through the integrated dynamics."""
    K = f * p.deadbeat_gain
    c = _factor(p, K)
    # P1
    ctrl1 = P1Stepping(p, 0.4, K)
    xs, vs = ctrl1.desired_pre_impact()
    xn, vn = step_ivp(p.lam, p.t_ssp, p.t_dsp, x, v, float(ctrl1.step_length(x, v)))
    scale = 1.0 + abs(v - vs)
    assert vn - vs == pytest.approx(c * (v - vs), abs=1e-9 * scale)
    assert xn - xs == pytest.approx(
        (1 / p.sigma1 - K * math.cosh(p.lam * p.t_ssp)) * (v - vs), abs=1e-9 * scale
    )
    # P2 (left stance -> right stance)
    ctrl2 = P2Stepping(p, 0.4, 0.03, K)
    _xl, vl = ctrl2.desired_pre_impact(Stance.LEFT)
    xr, vr = ctrl2.desired_pre_impact(Stance.RIGHT)
    xn, vn = step_ivp(p.lam, p.t_ssp, p.t_dsp, x, v, float(ctrl2.step_length(x, v, Stance.LEFT)))
    scale = 1.0 + abs(v - vl)
    assert vn - vr == pytest.approx(-c * (v - vl), abs=1e-9 * scale)
    assert xn - xr == pytest.approx(
        -(1 / p.sigma2 - K * math.cosh(p.lam * p.t_ssp)) * (v - vl), abs=1e-9 * scale
    )


@settings(max_examples=25, deadline=None)
@given(p=params_st, f=st.floats(-1.0, 3.0))
def test_closed_loop_eigenvalues(p: HLIPParams, f: float) -> None:
    """Seed laws as 2-vector gains: eig(A + B K) = {0, c} for P1 and {0, -c} for P2."""
    K = f * p.deadbeat_gain
    c = _factor(p, K)
    for kind, expected in (("p1", c), ("p2", -c)):
        M = closed_loop_matrix(p, seed_gain_as_vector(p, kind, K))  # type: ignore[arg-type]
        ev = np.sort_complex(np.linalg.eigvals(M))
        assert np.allclose(ev, np.sort_complex(np.array([0.0, expected], complex)), atol=1e-9)


@pytest.mark.parametrize("kind", ["p1", "p2"])
@pytest.mark.parametrize(
    "p", [HLIPParams(), HLIPParams(z0=1.1, t_ssp=0.45, t_dsp=0.0), HLIPParams(z0=0.5, t_ssp=0.2, t_dsp=0.12)]
)
def test_deadbeat_velocity_one_step_position_two_steps(kind: str, p: HLIPParams) -> None:
    """Theorems 2.1/2.2 with K*: velocity on the orbit after 1 step, position after 2, from any state."""
    ctrl = _controllers(p, "deadbeat")[kind]
    for x0, v0 in _rand_states(1 if kind == "p1" else 2, 20):
        r = rollout(p, x0, v0, ctrl, 3)  # type: ignore[arg-type]
        targets = [ctrl.desired_pre_impact(Stance(int(s))) for s in r.stance]  # type: ignore[attr-defined]
        assert abs(r.v[1] - targets[1][1]) < 1e-9
        assert abs(r.x[2] - targets[2][0]) < 1e-9 and abs(r.v[2] - targets[2][1]) < 1e-9
        assert abs(r.x[3] - targets[3][0]) < 1e-9 and abs(r.v[3] - targets[3][1]) < 1e-9


@settings(max_examples=15, deadline=None)
@given(p=params_st, f=gain_factor_st)
def test_gains_inside_the_range_converge(p: HLIPParams, f: float) -> None:
    K = f * p.deadbeat_gain
    c = abs(_factor(p, K))
    n = int(min(400, max(20, math.ceil(math.log(1e-8) / math.log(max(c, 1e-3))) + 5)))
    for kind, ctrl in _controllers(p, K).items():
        r = rollout(p, 0.1, -0.2, ctrl, n)  # type: ignore[arg-type]
        xs, vs = ctrl.desired_pre_impact(Stance(int(r.stance[-1])))  # type: ignore[attr-defined]
        e0 = abs(r.v[0] - ctrl.desired_pre_impact(Stance.LEFT)[1])  # type: ignore[attr-defined]
        assert abs(r.v[-1] - vs) <= 1e-6 * max(e0, 1.0), kind
        assert abs(r.x[-1] - xs) <= 1e-6 * max(e0, 1.0), kind


@pytest.mark.parametrize("f", [-0.3, 2.2, 3.0])
@pytest.mark.parametrize("kind", ["p1", "p2"])
def test_gains_outside_the_range_diverge(kind: str, f: float) -> None:
    p = HLIPParams()
    K = f * p.deadbeat_gain
    c = abs(_factor(p, K))
    assert c > 1.0
    ctrl = _controllers(p, K)[kind]
    r = rollout(p, 0.05, 0.1, ctrl, 30)  # type: ignore[arg-type]
    errs = [abs(r.v[k] - ctrl.desired_pre_impact(Stance(int(r.stance[k])))[1]) for k in range(31)]  # type: ignore[attr-defined]
    ratios = np.array(errs[1:]) / np.array(errs[:-1])
    assert np.allclose(ratios, c, rtol=1e-6)
    assert errs[-1] > 10 * errs[0]


@pytest.mark.parametrize("f", [0.0, 2.0])
def test_range_boundaries_are_marginal(f: float) -> None:
    """At K = 0 and K = 2K* the velocity error neither decays nor grows (|c| = 1)."""
    p = HLIPParams()
    for ctrl in _controllers(p, f * p.deadbeat_gain).values():
        r = rollout(p, 0.05, 0.1, ctrl, 12)  # type: ignore[arg-type]
        errs = [abs(r.v[k] - ctrl.desired_pre_impact(Stance(int(r.stance[k])))[1]) for k in range(13)]  # type: ignore[attr-defined]
        assert np.allclose(errs, errs[0], rtol=1e-8)


@settings(max_examples=25, deadline=None)
@given(p=params_st)
def test_seed_laws_at_optimal_gain_equal_deadbeat_vector(p: HLIPParams) -> None:
    """K_vec(P1, K*) = K_vec(P2, K*) = the unique deadbeat 2-vector (1/sigma1 + K* = 1/sigma2 - K*)."""
    kd = deadbeat_gain_vector(p)
    assert np.allclose(seed_gain_as_vector(p, "p1", p.deadbeat_gain), kd, atol=1e-9)
    assert np.allclose(seed_gain_as_vector(p, "p2", p.deadbeat_gain), kd, atol=1e-9)
    M = closed_loop_matrix(p, kd)
    assert np.allclose(M @ M, 0.0, atol=1e-9)  # nilpotent: deadbeat in two steps
    # same step lengths from random states
    X = _rand_states(3, 10)
    for ctrl, orbit in (
        (P1Stepping(p, 0.5), p1_orbit(p, 0.5)),
        (P2Stepping(p, 0.5, 0.02), p2_orbit(p, 0.5, 0.02)),
    ):
        lin = LinearStepping(orbit)
        for s in (Stance.LEFT, Stance.RIGHT):
            assert np.allclose(
                ctrl.step_length(X[:, 0], X[:, 1], s), lin.step_length(X[:, 0], X[:, 1], s), atol=1e-9
            )


def _lqr_cost(p: HLIPParams, K: np.ndarray, Q: np.ndarray, R: float, e0: np.ndarray) -> float:
    A, B = step_to_step_matrices(p)
    M = A + B @ K.reshape(1, 2)
    # J = sum e^T (Q + K^T R K) e = e0^T P e0 with P = M^T P M + Q + K^T R K
    P = scipy.linalg.solve_discrete_lyapunov(M.T, Q + R * np.outer(K, K))
    return float(e0 @ P @ e0)


@pytest.mark.parametrize("p", [HLIPParams(), HLIPParams(z0=1.0, t_ssp=0.4, t_dsp=0.0)])
def test_lqr_gain_stabilizes_and_is_optimal(p: HLIPParams) -> None:
    Q, R = np.diag([10.0, 1.0]), 0.5
    K = lqr_gain(p, Q, R)
    rho = max(abs(np.linalg.eigvals(closed_loop_matrix(p, K))))
    assert rho < 1.0
    r = rollout(p, 0.2, -0.5, LinearStepping(p1_orbit(p, 0.4), K), 60)
    o = p1_orbit(p, 0.4).states
    assert abs(r.x[-1] - o.x_pre) < 1e-8 and abs(r.v[-1] - o.v_pre) < 1e-8
    e0 = np.array([0.2, -0.5])
    j = _lqr_cost(p, K, Q, R, e0)
    assert j <= _lqr_cost(p, deadbeat_gain_vector(p), Q, R, e0) + 1e-12
    rng = np.random.default_rng(5)
    for _ in range(10):
        Kp = K + 0.02 * rng.normal(size=2)
        if max(abs(np.linalg.eigvals(closed_loop_matrix(p, Kp)))) < 1:
            assert j <= _lqr_cost(p, Kp, Q, R, e0) + 1e-12
    with pytest.raises(InvalidParameter):
        lqr_gain(p, np.eye(3))
    with pytest.raises(InvalidParameter):
        lqr_gain(p, R=0.0)


@settings(max_examples=20, deadline=None)
@given(p=params_st, f=gain_factor_st, t_frac=st.floats(0.0, 1.0), x=st.floats(-0.2, 0.2), v=st.floats(-1, 1))
def test_continuous_evaluation_equals_per_step(
    p: HLIPParams, f: float, t_frac: float, x: float, v: float
) -> None:
    """step_length_continuous at any time of SSP equals step_length at the pre-impact state."""
    t = t_frac * p.t_ssp
    x_pre, v_pre = ssp_flow(p, x, v, p.t_ssp)
    xt, vt = ssp_flow(p, x, v, t)
    K = f * p.deadbeat_gain
    for ctrl in (*_controllers(p, K).values(), LinearStepping(p2_orbit(p, 0.2, 0.05))):
        for s in (Stance.LEFT, Stance.RIGHT):
            got = float(ctrl.step_length_continuous(xt, vt, t, s))  # type: ignore[attr-defined]
            want = float(ctrl.step_length(x_pre, v_pre, s))  # type: ignore[attr-defined]
            assert got == pytest.approx(want, abs=1e-9 * (1 + abs(want)))
    # past the end of SSP the current state is used as is
    ctrl = P1Stepping(p, 0.2, K)
    assert float(ctrl.step_length_continuous(x, v, p.t_ssp + 0.1)) == pytest.approx(
        float(ctrl.step_length(x, v))
    )


def test_gain_arguments_and_factory() -> None:
    p = HLIPParams()
    assert P1Stepping(p, 0.1).gain == pytest.approx(p.deadbeat_gain)
    assert make_controller(p, "p2", 0.1, x_minus_left=0.02, gain=0.1).gain == pytest.approx(0.1)  # type: ignore[attr-defined]
    for bad in ("fast", float("nan"), None):
        with pytest.raises(InvalidParameter):
            P1Stepping(p, 0.1, bad)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameter):
        make_controller(p, "p3", 0.1)
    with pytest.raises(InvalidParameter):
        LinearStepping(p1_orbit(p, 0.1), [1.0, 2.0, 3.0])


@settings(max_examples=15, deadline=None)
@given(p=params_st, t_frac=st.floats(0.0, 1.0), x=st.floats(-0.2, 0.2), v=st.floats(-1, 1))
def test_pre_impact_prediction_matches_integration(p: HLIPParams, t_frac: float, x: float, v: float) -> None:
    """X^- = Phi(T_SSP - t) X(t), the closed form behind the continuous evaluation, vs solve_ivp."""
    t = t_frac * p.t_ssp
    xp, vp = P1Stepping(p, 0.3).predict_pre_impact(x, v, t)
    xr, vr = ssp_ivp(p.lam, x, v, p.t_ssp - t)
    assert float(xp) == pytest.approx(xr, abs=1e-9) and float(vp) == pytest.approx(vr, abs=1e-9)


@pytest.mark.parametrize("orbit_kind", ["p1", "p2"])
def test_general_deadbeat_law_on_both_orbits(orbit_kind: str) -> None:
    """u = u* + K_db (X - X*): the whole state is on the orbit after two steps, both stances."""
    p = HLIPParams(z0=0.95, t_ssp=0.4, t_dsp=0.08)
    orbit = p1_orbit(p, -0.3) if orbit_kind == "p1" else p2_orbit(p, -0.3, 0.04)
    ctrl = LinearStepping(orbit)
    for x0, v0 in _rand_states(11, 10):
        r = rollout(p, x0, v0, ctrl, 4)
        for k in (2, 3, 4):
            b = orbit.stance(Stance(int(r.stance[k])))
            assert abs(r.x[k] - b.x_pre) < 1e-9 and abs(r.v[k] - b.v_pre) < 1e-9
            assert abs(r.step_length[k] - b.step_length) < 1e-9
