"""Closed forms of seed Sec. II-A (Eqs. 1-5) against numerical integration of the hybrid dynamics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _hlip_ref import dsp_ivp, ssp_ivp, step_ivp
from hlip import (
    HLIPParams,
    InvalidParameter,
    dsp_flow,
    orbital_energy,
    ssp_flow,
    ssp_transition_matrix,
    step_to_step,
    step_to_step_matrices,
)

TOL = 1e-9  # closed form vs DOP853 at rtol 1e-12 on O(1) states

z0s = st.floats(0.3, 1.5)
t_ssps = st.floats(0.1, 0.6)
t_dsps = st.floats(0.0, 0.2)
states = st.floats(-0.5, 0.5)
vels = st.floats(-1.5, 1.5)


@settings(max_examples=25, deadline=None)
@given(z0=z0s, x0=states, v0=vels, t=st.floats(0.0, 0.6))
def test_ssp_flow_matches_integration(z0: float, x0: float, v0: float, t: float) -> None:
    p = HLIPParams(z0=z0)
    x, v = ssp_flow(p, x0, v0, t)
    xr, vr = ssp_ivp(p.lam, x0, v0, t)
    assert abs(float(x) - xr) < TOL
    assert abs(float(v) - vr) < TOL
    # Eq. 3 written with c1, c2 as printed in the seed.
    c1, c2 = 0.5 * (x0 + v0 / p.lam), 0.5 * (x0 - v0 / p.lam)
    assert math.isclose(float(x), c1 * math.exp(p.lam * t) + c2 * math.exp(-p.lam * t), abs_tol=1e-12)
    assert math.isclose(
        float(v), p.lam * (c1 * math.exp(p.lam * t) - c2 * math.exp(-p.lam * t)), abs_tol=1e-12
    )


@settings(max_examples=15, deadline=None)
@given(x0=states, v0=vels, t=st.floats(0.0, 0.3))
def test_dsp_flow_matches_integration(x0: float, v0: float, t: float) -> None:
    x, v = dsp_flow(x0, v0, t)
    xr, vr = dsp_ivp(x0, v0, t)
    assert abs(float(x) - xr) < TOL and abs(float(v) - vr) < TOL


@settings(max_examples=25, deadline=None)
@given(z0=z0s, t_ssp=t_ssps, t_dsp=t_dsps, x=states, v=vels, step=st.floats(-0.6, 0.6))
def test_step_to_step_matches_hybrid_integration(
    z0: float, t_ssp: float, t_dsp: float, x: float, v: float, step: float
) -> None:
    p = HLIPParams(z0=z0, t_ssp=t_ssp, t_dsp=t_dsp)
    xn, vn = step_to_step(p, x, v, step)
    xr, vr = step_ivp(p.lam, t_ssp, t_dsp, x, v, step)
    scale = 1.0 + abs(xr) + abs(vr)
    assert abs(float(xn) - xr) < TOL * scale
    assert abs(float(vn) - vr) < TOL * scale
    # the same through the matrices
    A, B = step_to_step_matrices(p)
    X = A @ np.array([x, v]) + B[:, 0] * step
    assert np.allclose(X, [xr, vr], rtol=0, atol=TOL * scale)


@pytest.mark.parametrize("t_dsp", [0.0, 0.05, 0.17])
def test_step_matrices_columns_from_integration(t_dsp: float) -> None:
    """A's columns are the images of the unit pre-impact states at l = 0, B the image of l = 1."""
    p = HLIPParams(z0=0.9, t_ssp=0.4, t_dsp=t_dsp)
    A, B = step_to_step_matrices(p)
    a1 = step_ivp(p.lam, p.t_ssp, p.t_dsp, 1.0, 0.0, 0.0)
    a2 = step_ivp(p.lam, p.t_ssp, p.t_dsp, 0.0, 1.0, 0.0)
    b = step_ivp(p.lam, p.t_ssp, p.t_dsp, 0.0, 0.0, 1.0)
    assert np.allclose(A, np.column_stack([a1, a2]), rtol=0, atol=1e-9)
    assert np.allclose(B[:, 0], b, rtol=0, atol=1e-9)
    assert np.isclose(np.linalg.det(A), 1.0, atol=1e-12)  # both flows preserve phase-space area
    Phi = ssp_transition_matrix(p, p.t_ssp)
    assert np.allclose(Phi @ np.array([[1.0, t_dsp], [0.0, 1.0]]), A, atol=1e-14)


def test_broadcasting_over_batches() -> None:
    p = HLIPParams()
    rng = np.random.default_rng(0)
    x, v, step = rng.normal(size=(3, 50))
    xn, vn = step_to_step(p, x, v, step)
    assert xn.shape == (50,)
    for i in (0, 17, 49):
        xi, vi = step_to_step(p, x[i], v[i], step[i])
        assert xn[i] == pytest.approx(float(xi), abs=1e-15) and vn[i] == pytest.approx(float(vi), abs=1e-15)


@settings(max_examples=20, deadline=None)
@given(z0=z0s, x0=states, v0=vels, t=st.floats(0.0, 0.8))
def test_orbital_energy_conserved_in_ssp(z0: float, x0: float, v0: float, t: float) -> None:
    """Seed Eq. 5: E = xdot^2 - lam^2 x^2 is constant along the SSP flow."""
    p = HLIPParams(z0=z0)
    x, v = ssp_flow(p, x0, v0, t)
    e0 = float(orbital_energy(p, x0, v0))
    assert float(orbital_energy(p, x, v)) == pytest.approx(e0, abs=1e-10 * (1 + abs(x) + abs(v)) ** 2)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"z0": 0.0}, "z0"), ({"z0": -1}, "z0"), ({"t_ssp": 0}, "t_ssp"), ({"t_dsp": -0.01}, "t_dsp"),
     ({"g": float("nan")}, "g"), ({"z0": "abc"}, "z0")],
)  # fmt: skip
def test_params_validation(kwargs: dict[str, object], name: str) -> None:
    with pytest.raises(InvalidParameter) as exc:
        HLIPParams(**kwargs)  # type: ignore[arg-type]
    assert exc.value.name == name
    assert name in str(exc.value)


def test_derived_quantities() -> None:
    p = HLIPParams(z0=1.0, t_ssp=0.3, t_dsp=0.1, g=9.0)
    h = 0.5 * 3.0 * 0.3
    assert p.lam == pytest.approx(3.0)
    assert p.sigma1 == pytest.approx(3.0 * math.cosh(h) / math.sinh(h))
    assert p.sigma2 == pytest.approx(3.0 * math.tanh(h))
    assert p.sigma1 * p.sigma2 == pytest.approx(p.lam**2)
    assert p.deadbeat_gain == pytest.approx(1.0 / (3.0 * math.sinh(0.9)))
    assert p.gain_range == pytest.approx((0.0, 2.0 / (3.0 * math.sinh(0.9))))
    assert p.period == pytest.approx(0.4)
