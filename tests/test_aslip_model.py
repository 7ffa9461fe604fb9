"""aSLIP model: Cartesian law vs the Appendix's polar equations, energy, impact map, unilateral forces."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hlip.aslip.model import (
    ASLIPParams,
    ConstantLegSpring,
    build_dynamics,
    energy,
    leg_forces,
    leg_kinematics,
    polar_accelerations,
)
from hlip.errors import InvalidParameter

P = ASLIPParams(spring=ConstantLegSpring(8000.0, 100.0))


def _cart_acc(dyn, X, U, feet, contact):
    xd, F = dyn.f(X, U, feet, contact)
    return np.asarray(xd).ravel(), np.asarray(F).ravel()


def _polar_state(X, foot):
    dx, z = X[0] - foot, X[1]
    r = math.hypot(dx, z)
    q = math.atan2(dx, z)  # from the vertical, positive with the mass ahead of the foot
    r_dot = (dx * X[2] + z * X[3]) / r
    q_dot = (z * X[2] - dx * X[3]) / r**2
    return r, q, r_dot, q_dot


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_cartesian_matches_appendix_polar_form_by_integration(seed):
    """Integrate the Appendix's polar ODE (DSP, legs' r, q, s with s_ddot = L_ddot - r_ddot) and the
    Cartesian law independently; the mass paths agree to integration accuracy."""
    rng = np.random.default_rng(seed)
    dyn = build_dynamics(P, compile=False)
    feet = np.array([-0.1, 0.12])
    x0 = np.array([0.0, 0.9, 0.3, -0.2, 0.95, 0.1, 0.93, -0.05]) + rng.normal(
        0, [0.01, 0.005, 0.05, 0.05, 0.005, 0.05, 0.005, 0.05]
    )
    U = np.array([1.5, -2.0])
    contact = np.array([1.0, 1.0])

    def cart(t, y):  # unclipped: the Appendix has no unilateral clip
        return np.asarray(dyn.f_raw(y, U, feet, contact)[0]).ravel()

    # polar state: r1, q1, r1dot, q1dot, r2, q2, r2dot, q2dot, L1, L1dot, L2, L2dot
    r1, q1, rd1, qd1 = _polar_state(x0, feet[0])
    r2, q2, rd2, qd2 = _polar_state(x0, feet[1])
    y0 = np.array([r1, q1, rd1, qd1, r2, q2, rd2, qd2, x0[4], x0[5], x0[6], x0[7]])
    sp = P.spring

    def polar(t, y):
        r1, q1, rd1, qd1, r2, q2, rd2, qd2, L1, Ld1, L2, Ld2 = y
        F1 = sp.stiffness(L1) * (L1 - r1) + sp.damping(L1) * (Ld1 - rd1)
        F2 = sp.stiffness(L2) * (L2 - r2) + sp.damping(L2) * (Ld2 - rd2)
        a = polar_accelerations(P, (r1, r2), (q1, q2), (rd1, rd2), (qd1, qd2), (F1, F2), dsp=True)
        return [rd1, qd1, a[0], a[1], rd2, qd2, a[2], a[3], Ld1, U[0], Ld2, U[1]]

    T = 0.15
    sc = solve_ivp(cart, (0, T), x0, rtol=1e-11, atol=1e-12, dense_output=True)
    sp_ = solve_ivp(polar, (0, T), y0, rtol=1e-11, atol=1e-12, dense_output=True)
    for t in np.linspace(0, T, 7):
        Xc = sc.sol(t)
        yp = sp_.sol(t)
        xp = feet[0] + yp[0] * math.sin(yp[1])
        zp = yp[0] * math.cos(yp[1])
        assert abs(Xc[0] - xp) < 1e-8 and abs(Xc[1] - zp) < 1e-8
        # second leg, from its own polar coordinates
        assert abs(Xc[0] - (feet[1] + yp[4] * math.sin(yp[5]))) < 1e-8
        # spring deflection s = L - r from both forms
        r1c = math.hypot(Xc[0] - feet[0], Xc[1])
        assert abs((Xc[4] - r1c) - (yp[8] - yp[0])) < 1e-8


def test_ssp_accelerations_match_appendix_pointwise():
    dyn = build_dynamics(P, compile=False)
    X = np.array([0.07, 0.88, 0.4, -0.1, 0.92, 0.2, 0.8, 0.0])
    feet = np.array([0.0, 0.3])
    xd, F = _cart_acc(dyn, X, np.zeros(2), feet, np.array([1.0, 0.0]))
    r, q, rd, qd = _polar_state(X, 0.0)
    rdd, qdd, _, _ = polar_accelerations(P, (r, 1.0), (q, 0.0), (rd, 0.0), (qd, 0.0), (F[0], 0.0), dsp=False)
    # Cartesian acceleration in the polar frame:
    # r_ddot = u.a + r q_dot^2, r q_ddot = e_q.a - 2 r_dot q_dot
    u = np.array([math.sin(q), math.cos(q)])
    e = np.array([math.cos(q), -math.sin(q)])
    a = xd[2:4]
    assert abs(u @ a + r * qd**2 - rdd) < 1e-9
    assert abs((e @ a - 2 * rd * qd) / r - qdd) < 1e-9
    assert F[1] == 0.0


@pytest.mark.parametrize("contact", [(1.0, 0.0), (1.0, 1.0)])
def test_energy_conserved_without_damping_at_constant_leg_length(contact):
    params = ASLIPParams(spring=ConstantLegSpring(9000.0, 0.0))
    dyn = build_dynamics(params, compile=False)
    feet = np.array([-0.08, 0.08]) if contact[1] else np.array([0.0, 0.0])
    L = 0.9 if contact[1] else 0.93
    X = np.array([0.0 if contact[1] else 0.02, 0.88, 0.05, -0.1, L, 0.0, L, 0.0])
    const = np.array([feet[0], feet[1], contact[0], contact[1], 0.0, 0.0, 0.0, 0.0, 1e-3])
    des = np.zeros((6, 128))
    des[0], des[3] = X[4], X[6]
    E0 = float(energy(params, X, feet, contact))
    Xs = np.asarray(dyn.chunks[128](X, des, const)[0])
    F = leg_forces(params, Xs, feet, contact)
    assert np.all(F[0] > 0) and (not contact[1] or np.all(F[1] > 0))  # stays compressed
    E = energy(params, Xs, feet, contact)
    assert np.max(np.abs(E - E0)) / E0 < 1e-8
    # with damping it dissipates
    pd = ASLIPParams(spring=ConstantLegSpring(9000.0, 200.0))
    Xd = np.asarray(build_dynamics(pd, compile=False).chunks[128](X, des, const)[0])
    assert energy(pd, Xd[:, -1], feet, contact) < E0 - 1e-3


def test_impact_map_kinematics_and_appendix_typo():
    """At touchdown X is continuous; the landing leg's r_dot^+, q_dot^+ follow the (corrected) Appendix
    map and s_dot^+ = L_dot^- - r_dot^+."""
    X = np.array([0.04, 0.86, 0.5, -0.3, 0.9, 0.1, 0.89, 0.4])
    a1, a2 = 0.0, 0.2
    r1, q1, rd1, qd1 = _polar_state(X, a1)
    r2, q2, rd2, qd2 = _polar_state(X, a2)  # the landing leg's rates implied by the mass velocity
    d = q1 - q2
    assert abs(rd2 - (rd1 * math.cos(d) - qd1 * r1 * math.sin(d))) < 1e-12
    assert abs(qd2 - (qd1 * r1 * math.cos(d) + rd1 * math.sin(d)) / r2) < 1e-12
    printed = (qd1 * rd1 * math.cos(d) + rd1 * math.sin(d)) / r2  # as printed in the Appendix
    assert abs(printed - qd2) > 1e-2
    *_, s_dot = leg_kinematics(X, a2, 1)
    assert abs(s_dot - (X[7] - rd2)) < 1e-12


def test_unilateral_force_and_compiled_equals_vm():
    X = np.array([0.0, 0.95, 0.0, 0.3, 0.9, 0.0, 0.9, 0.0])  # leg 0 stretched: would pull
    assert leg_forces(P, X, [0.0, 0.0], [1.0, 0.0])[0] == 0.0
    X2 = np.array([0.01, 0.85, 0.1, 0.0, 0.9, 0.0, 0.8, 0.0])
    des = np.tile(np.array([[0.9], [0.0], [0.0], [0.8], [0.0], [0.0]]), (1, 64))
    const = np.array([0.0, 0.0, 1.0, 0.0, 400.0, 40.0, 0.0, 0.0, 1e-3])
    a = np.asarray(build_dynamics(P, compile=False).chunks[64](X2, des, const)[0])
    b = np.asarray(build_dynamics(P, compile=True).chunks[64](X2, des, const)[0])
    assert np.max(np.abs(a - b)) < 1e-12


def test_params_validation():
    with pytest.raises(InvalidParameter):
        ASLIPParams(m=-1.0)
    with pytest.raises(InvalidParameter):
        ASLIPParams(leg_min=1.0, leg_max=0.9)
    with pytest.raises(InvalidParameter):
        ConstantLegSpring(K=0.0)


def test_cassie_aslip_params_use_the_identified_cassie_leg_spring():
    pytest.importorskip("mujoco")
    from hlip.aslip.model import CASSIE_TOTAL_MASS, LegSpringLike
    from hlip.aslip.model import ConstantLegSpring as Constant
    from hlip.aslip.walking import default_params
    from hlip.robots.cassie.leg_spring import cassie_aslip_params

    try:
        from hlip.robots.cassie.leg_spring import identify_leg_spring

        fit = identify_leg_spring()
    except Exception as exc:  # no Cassie model on this machine
        pytest.skip(f"Cassie model unavailable: {exc}")
    assert isinstance(default_params().spring, Constant)  # the aSLIP alone knows no robot
    p = cassie_aslip_params()
    assert isinstance(p.spring, LegSpringLike)
    assert p.m == pytest.approx(fit.mass) and abs(p.m - CASSIE_TOTAL_MASS) < 0.01
    assert p.spring.stiffness(0.9) == pytest.approx(fit.spring.stiffness(0.9))
    assert (p.leg_min, p.leg_max) == (max(0.5, fit.spring.L_range[0]), min(1.05, fit.spring.L_range[1]))
    # the identified leg stiffens as it straightens (docs/leg_spring.md)
    assert p.spring.stiffness(1.0) > 2 * p.spring.stiffness(0.7)
