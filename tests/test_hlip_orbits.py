"""P1 / P2 orbits of seed Sec. II-B against independent integration of the hybrid dynamics."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _hlip_ref import p1_reference, p2_reference, ssp_ivp, step_ivp
from hlip import (
    HLIPParams,
    InvalidParameter,
    Stance,
    compose,
    p1_orbit,
    p2_d2,
    p2_orbit,
    p2_orbit_from_step_width,
    simulate,
)
from hlip.orbits import p1_boundary_arrays, p2_boundary_arrays

params_st = st.builds(
    HLIPParams, z0=st.floats(0.4, 1.2), t_ssp=st.floats(0.15, 0.5), t_dsp=st.floats(0.0, 0.15)
)
vel_st = st.floats(-1.2, 1.2)
TOL = 1e-9


@settings(max_examples=20, deadline=None)
@given(p=params_st, vd=vel_st)
def test_p1_orbit_is_periodic_and_matches_reference(p: HLIPParams, vd: float) -> None:
    o = p1_orbit(p, vd).states
    xn, vn = step_ivp(p.lam, p.t_ssp, p.t_dsp, o.x_pre, o.v_pre, o.step_length)
    assert abs(xn - o.x_pre) < TOL and abs(vn - o.v_pre) < TOL
    ref = p1_reference(p.lam, p.t_ssp, p.t_dsp, vd)
    assert o.x_pre == pytest.approx(ref["x_pre"], abs=TOL)
    assert o.v_pre == pytest.approx(ref["v_pre"], abs=TOL)
    assert o.x_post == pytest.approx(ref["x_post"], abs=TOL)
    # Theorem 1.1: pre on v = sigma1 x, post on v = -sigma1 x, post = mirror of pre (E conserved)
    assert o.v_pre == pytest.approx(p.sigma1 * o.x_pre, abs=1e-12)
    assert o.v_post == pytest.approx(-p.sigma1 * o.x_post, abs=1e-12)
    # Eq. 7 (step length) and Eq. 9 (boundary velocity)
    assert o.step_length == pytest.approx(o.x_pre + p.t_dsp * o.v_pre + o.v_pre / p.sigma1, abs=1e-12)
    assert o.v_pre == pytest.approx(vd * p.period / (2 / p.sigma1 + p.t_dsp), abs=1e-12)
    # P1 orbits live in E >= 0 (seed Sec. II-B)
    assert o.v_pre**2 - p.lam**2 * o.x_pre**2 >= -1e-12


@settings(max_examples=15, deadline=None)
@given(p=params_st, x_post=st.floats(-0.3, 0.3))
def test_theorem_1_1_line_maps_to_line(p: HLIPParams, x_post: float) -> None:
    """Any state on v = -sigma1 x flows in T_SSP to v = sigma1 x with x^- = -x^+ (Eq. 8)."""
    x, v = ssp_ivp(p.lam, x_post, -p.sigma1 * x_post, p.t_ssp)
    assert v == pytest.approx(p.sigma1 * x, abs=TOL)
    assert x == pytest.approx(-x_post, abs=TOL)


@settings(max_examples=15, deadline=None)
@given(p=params_st, x_post=st.floats(-0.3, 0.3), d=st.floats(-1.0, 1.0))
def test_corollary_1_3(p: HLIPParams, x_post: float, d: float) -> None:
    """Any state on v = -sigma2 x + d flows in T_SSP to the line v = sigma2 x + d, for any d."""
    x, v = ssp_ivp(p.lam, x_post, -p.sigma2 * x_post + d, p.t_ssp)
    assert v - p.sigma2 * x - d == pytest.approx(0.0, abs=TOL)


@settings(max_examples=20, deadline=None)
@given(p=params_st, vd=vel_st, xl=st.floats(-0.2, 0.2))
def test_p2_orbit_periodic_lines_and_reference(p: HLIPParams, vd: float, xl: float) -> None:
    o = p2_orbit(p, vd, xl)
    L, R = o.left, o.right
    # period 2 under the hybrid dynamics
    x1, v1 = step_ivp(p.lam, p.t_ssp, p.t_dsp, L.x_pre, L.v_pre, L.step_length)
    assert x1 == pytest.approx(R.x_pre, abs=TOL) and v1 == pytest.approx(R.v_pre, abs=TOL)
    x2, v2 = step_ivp(p.lam, p.t_ssp, p.t_dsp, x1, v1, R.step_length)
    assert x2 == pytest.approx(L.x_pre, abs=TOL) and v2 == pytest.approx(L.v_pre, abs=TOL)
    # Theorem 1.2: pre on v = sigma2 x + d2, post on v = -sigma2 x + d2
    for b in (L, R):
        assert b.v_pre == pytest.approx(p.sigma2 * b.x_pre + o.d2, abs=1e-12)
        assert b.v_post == pytest.approx(-p.sigma2 * b.x_post + o.d2, abs=1e-12)
        # Eq. 11
        assert b.step_length == pytest.approx(
            b.x_pre + p.t_dsp * b.v_pre + (b.v_pre - o.d2) / p.sigma2, abs=1e-12
        )
    # independent solution of the periodicity + average-velocity conditions
    ref = p2_reference(p.lam, p.t_ssp, p.t_dsp, vd, xl)
    assert L.v_pre == pytest.approx(ref["vl"], abs=1e-8)
    assert R.x_pre == pytest.approx(ref["xr"], abs=1e-8)
    assert R.v_pre == pytest.approx(ref["vr"], abs=1e-8)
    assert L.step_length == pytest.approx(ref["ll"], abs=1e-8)
    assert R.step_length == pytest.approx(ref["lr"], abs=1e-8)
    # d2 of the independently solved orbit is the corrected Eq. 12 (with sech^2)
    assert ref["vl"] - p.sigma2 * xl == pytest.approx(p2_d2(p, vd), abs=1e-8)


def _d2_printed(p: HLIPParams, vd: float) -> float:
    """Eq. 12 exactly as printed in the seed (sech, not sech^2)."""
    lam = p.lam
    return lam**2 / math.cosh(0.5 * lam * p.t_ssp) * p.period * vd / (lam**2 * p.t_dsp + 2 * p.sigma2)


def test_seed_eq12_as_printed_gives_the_wrong_velocity() -> None:
    """The printed Eq. 12 (sech) does not reach v_d; sech^2 (hlip) does (see docs/theory.md)."""
    p, vd = HLIPParams(), 0.5
    ref = p2_reference(p.lam, p.t_ssp, p.t_dsp, vd, 0.0)
    d2_true = ref["vl"] - p.sigma2 * 0.0
    assert p2_d2(p, vd) == pytest.approx(d2_true, abs=1e-9)
    assert abs(_d2_printed(p, vd) - d2_true) > 0.05 * abs(d2_true)
    assert _d2_printed(p, vd) / p2_d2(p, vd) == pytest.approx(math.cosh(0.5 * p.lam * p.t_ssp), rel=1e-12)


def _average_velocity(p: HLIPParams, x0: float, v0: float, lengths: list[float], n_steps: int) -> float:
    traj = simulate(p, x0, v0, lambda _x, _v, _s, k: lengths[k % len(lengths)], n_steps, dt=0.01)
    pc = traj.p_com
    return float((pc[-1] - pc[0]) / (traj.t[-1] - traj.t[0]))


@settings(max_examples=10, deadline=None)
@given(p=params_st, vd=vel_st, xl=st.floats(-0.15, 0.15))
def test_orbit_average_velocity_from_simulated_trajectory(p: HLIPParams, vd: float, xl: float) -> None:
    """COM distance over time of the simulated hybrid trajectory equals the commanded v_d."""
    o1 = p1_orbit(p, vd).states
    assert _average_velocity(p, o1.x_post, o1.v_post, [o1.step_length], 4) == pytest.approx(vd, abs=1e-9)
    o2 = p2_orbit(p, vd, xl)
    v2 = _average_velocity(p, o2.left.x_post, o2.left.v_post, [o2.left.step_length, o2.right.step_length], 6)
    assert v2 == pytest.approx(vd, abs=1e-9)
    # and the simulated pre-impact states repeat with period 2
    traj = simulate(
        p,
        o2.left.x_post,
        o2.left.v_post,
        lambda _x, _v, _s, k: [o2.left.step_length, o2.right.step_length][k % 2],
        4,
    )
    assert np.allclose(traj.x_pre, [o2.left.x_pre, o2.right.x_pre] * 2, atol=1e-10)


def test_p2_family_is_infinite_and_p1_is_a_member() -> None:
    """Prop. 1.4: many P2 orbits per v_d; the symmetric one (x^-_L = x^-_R) is the P1 orbit."""
    p, vd = HLIPParams(), 0.4
    o1 = p1_orbit(p, vd).states
    o = p2_orbit(p, vd, o1.x_pre)
    assert o.right.x_pre == pytest.approx(o1.x_pre, abs=1e-12)
    assert o.left.v_pre == pytest.approx(o1.v_pre, abs=1e-12)
    widths = {round(p2_orbit(p, vd, xl).step_width, 9) for xl in np.linspace(-0.1, 0.1, 5)}
    assert len(widths) == 5


@settings(max_examples=15, deadline=None)
@given(p=params_st, vd=vel_st, w=st.floats(-0.3, 0.3))
def test_p2_from_step_width(p: HLIPParams, vd: float, w: float) -> None:
    o = p2_orbit_from_step_width(p, vd, w)
    assert o.left.step_length == pytest.approx(vd * p.period - w, abs=1e-12)
    assert o.right.step_length == pytest.approx(vd * p.period + w, abs=1e-12)
    assert o.step_width == pytest.approx(w, abs=1e-12)


def test_vectorised_orbits_equal_scalar() -> None:
    p = HLIPParams(z0=0.9, t_ssp=0.3, t_dsp=0.1)
    vds = np.linspace(-1, 1, 7)
    xls = np.linspace(-0.1, 0.2, 7)
    a1 = p1_boundary_arrays(p, vds)
    a2 = p2_boundary_arrays(p, vds, xls)
    for i, (vd, xl) in enumerate(zip(vds, xls, strict=True)):
        s = p1_orbit(p, vd).states
        assert [a1[k][i] for k in ("x_pre", "v_pre", "x_post", "v_post", "step_length")] == pytest.approx(
            [s.x_pre, s.v_pre, s.x_post, s.v_post, s.step_length], abs=1e-14
        )
        o = p2_orbit(p, vd, xl)
        assert a2["d2"][i] == pytest.approx(o.d2, abs=1e-14)
        for side in ("left", "right"):
            b = o.stance(Stance.LEFT if side == "left" else Stance.RIGHT)
            got = [a2[f"{side}_{k}"][i] for k in ("x_pre", "v_pre", "x_post", "v_post", "step_length")]
            assert got == pytest.approx([b.x_pre, b.v_pre, b.x_post, b.v_post, b.step_length], abs=1e-14)


def test_compose_names_and_errors() -> None:
    o = compose("p1", "p2", (0.5, 0.0), coronal_step_width=0.1)
    assert o.name == "sP1-cP2" and o.velocity == (0.5, 0.0)
    assert o.coronal.step_width == pytest.approx(0.1)  # type: ignore[union-attr]
    with pytest.raises(InvalidParameter):
        compose("p3", "p1", (0.0, 0.0))
    with pytest.raises(InvalidParameter):
        p1_orbit(HLIPParams(), float("inf"))
