"""The aSLIP leg spring identified from the Cassie model (hlip.robots.cassie.leg_spring)."""

from __future__ import annotations

import dataclasses

import casadi as ca
import mujoco
import numpy as np
import pytest

from hlip.robots.cassie import load_model
from hlip.robots.cassie.leg_spring import (
    DEFAULT_L_RANGE,
    LegSpring,
    identify_leg_spring,
    leg_compliance_static,
    leg_damping_static,
    sample_leg,
    static_leg_length,
)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return load_model()


@pytest.fixture(scope="module")
def fit(model: mujoco.MjModel):
    return identify_leg_spring(model)


def test_analytic_compliance_matches_mujoco_static_equilibrium(model: mujoco.MjModel) -> None:
    """Way 1: c = sum_j (dr/dq_j)^2 / k_j along the loops.  Way 2: MuJoCo's springs, constraint rows and an
    applied force, static equilibrium solved at +-5 N.  They agree to 1e-4 at both ends and mid-range."""
    samples = sample_leg(model, n_samples=5)
    for s in (samples[0], samples[2], samples[-1]):
        k_static = leg_compliance_static(model, s, force=5.0)
        assert k_static == pytest.approx(s.K, rel=1e-4), (s.L, s.K, k_static)
    # A large force is visibly nonlinear (the springs stiffen/soften with deflection): the check can fail.
    k_big = leg_compliance_static(model, samples[-1], force=400.0)
    assert abs(k_big / samples[-1].K - 1.0) > 1e-3


def test_model_damping_matches_mujoco_dissipation(model: mujoco.MjModel) -> None:
    """D_model = K^2 a K^-1 B K^-1 a^T (analytic) vs the power MuJoCo's qfrc_damper dissipates along the
    quasi-static motion between static equilibria, divided by the leg velocity squared."""
    samples = sample_leg(model, n_samples=4)
    for s in (samples[0], samples[-1]):
        assert leg_damping_static(model, s, force=1.0) == pytest.approx(s.D_model, rel=1e-5)


def test_secant_stiffness_under_load(model: mujoco.MjModel, fit) -> None:
    weight = fit.mass * 9.81
    loaded = identify_leg_spring(model, n_samples=9, load=weight)
    assert loaded.load == pytest.approx(weight)
    ratio = loaded.K / loaded.K_linear
    assert np.all(ratio < 1.0) and np.all(ratio > 0.5)  # the leg softens as the springs deflect
    s = sample_leg(model, n_samples=9)[4]
    assert loaded.K[4] == pytest.approx(weight / (s.L - static_leg_length(model, s, weight)), rel=1e-9)
    assert np.array_equal(fit.K, fit.K_linear) and fit.load is None


def test_loops_closed_and_lengths_span_range(model: mujoco.MjModel) -> None:
    samples = sample_leg(model, n_samples=6)
    lengths = [s.L for s in samples]
    assert lengths[0] == pytest.approx(DEFAULT_L_RANGE[0], abs=1e-9)
    assert lengths[-1] == pytest.approx(DEFAULT_L_RANGE[1], abs=1e-9)
    assert np.all(np.diff(lengths) > 0)
    d = mujoco.MjData(model)
    left_eqs = [e for e in range(model.neq) if model.body(model.eq_obj1id[e]).name.startswith("left-")]
    assert len(left_eqs) == 2
    for s in samples:
        d.qpos[:] = s.qpos
        mujoco.mj_forward(model, d)
        eq_rows = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        left = np.isin(d.efc_id, left_eqs)
        assert np.max(np.abs(d.efc_pos[eq_rows & left])) < 1e-9


def test_fit_reproduces_samples(fit) -> None:
    assert fit.stiffness_residual < 1e-3
    assert np.max(np.abs(fit.spring.stiffness(fit.L) / fit.K - 1.0)) < 1e-3
    assert np.max(np.abs(fit.spring.damping(fit.L) / fit.D - 1.0)) < 1e-3
    assert np.max(np.abs(fit.model_spring.damping(fit.L) / fit.D_model - 1.0)) < 1e-3
    # Samples not used in the fit (a finer grid) are reproduced too.
    fine = identify_leg_spring(n_samples=23)
    assert np.max(np.abs(fit.spring.stiffness(fine.L) / fine.K - 1.0)) < 2e-3


def test_stiffness_positive_and_increasing(fit) -> None:
    L = np.linspace(*fit.spring.L_range, 400)
    K = fit.spring.stiffness(L)
    assert np.all(K > 0)
    assert np.all(np.diff(K) > 0)  # the leg stiffens as it straightens
    assert 2000 < K[0] < 4000 and 10000 < K[-1] < 20000


def test_damping_choice(fit, model: mujoco.MjModel) -> None:
    assert np.allclose(fit.D, 2 * fit.damping_ratio * np.sqrt(fit.K * fit.mass))
    assert np.all(fit.D_model > 0) and np.max(fit.D_model) < 0.1 * np.min(fit.D)  # model damping negligible
    zero = identify_leg_spring(model, damping_ratio=0.0)
    assert np.allclose(zero.spring.damping(zero.L), 0.0, atol=1e-9)


def test_mass_is_sum_of_body_masses(fit, model: mujoco.MjModel) -> None:
    assert fit.mass == pytest.approx(float(np.sum(model.body_mass)))
    assert 30 < fit.mass < 36


def test_numpy_and_casadi(fit) -> None:
    spring = fit.spring
    L = np.array([0.6, 0.75, 0.9])
    assert spring.stiffness(L).shape == (3,)
    for sym in (ca.SX.sym("L"), ca.MX.sym("L")):
        f = ca.Function("f", [sym], [spring.stiffness(sym), spring.damping(sym)])
        k, d = f(0.75)
        assert float(k) == pytest.approx(spring.stiffness(0.75), rel=1e-12)
        assert float(d) == pytest.approx(spring.damping(0.75), rel=1e-12)
        dk = ca.Function("dk", [sym], [ca.jacobian(spring.stiffness(sym), sym)])
        fd = (spring.stiffness(0.75 + 1e-6) - spring.stiffness(0.75 - 1e-6)) / 2e-6
        assert float(dk(0.75)) == pytest.approx(fd, rel=1e-5)


def test_constant_spring() -> None:
    s = LegSpring.constant(8000.0, 100.0)
    assert s.stiffness(0.3) == 8000.0 and s.damping(1.2) == 100.0
    assert float(ca.Function("f", [x := ca.SX.sym("x")], [s.stiffness(x)])(0.7)) == 8000.0
    assert s.force(0.8, 0.01, 0.1) == pytest.approx(90.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.stiffness_coeffs = (1.0,)  # type: ignore[misc]
    with pytest.raises(ValueError):
        LegSpring((), (1.0,))


def test_cached(model: mujoco.MjModel, fit) -> None:
    assert identify_leg_spring(model) is fit
    assert identify_leg_spring() is fit  # the default model has the same fingerprint
    with pytest.raises(ValueError):
        fit.K[0] = 0.0  # shared arrays are read-only


def test_out_of_reach_raises(model: mujoco.MjModel) -> None:
    with pytest.raises(ValueError, match="out of reach"):
        sample_leg(model, L_range=(0.5, 1.2))


def test_plot_leg_spring(fit) -> None:
    from matplotlib.figure import Figure

    from hlip.plotting.leg_spring_plots import plot_leg_spring

    fig = Figure()
    ax_k, ax_d = fig.subplots(1, 2)
    arts = plot_leg_spring(fit, ax_k, ax_d)
    assert len(arts) >= 6
    line = ax_k.get_lines()[0]
    assert np.allclose(line.get_ydata(), fit.K)
    assert ax_d.get_yscale() == "log"
