"""The aSLIP gait's leg lengths mapped onto Cassie (hlip.planner.step_planner.AslipLegProfile / AslipMapping):
mean, endpoints, continuity across the domains, the touchdown blend and the re-timing, with explicit
tolerances. Fast (no simulation); the gait is the cached stepping-in-place optimization."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

from hlip.errors import InvalidParameter
from hlip.planner import AslipLegProfile, AslipMapping, GaitParams

GP = GaitParams()


@functools.cache
def _gait():
    from hlip.aslip import get_gait
    from hlip.robots.cassie.leg_spring import cassie_aslip_params

    return get_gait(cassie_aslip_params())[0]


def _profile(**kw) -> AslipLegProfile:
    return AslipLegProfile.from_gait(_gait(), mapping=AslipMapping(**kw))


def _stance(prof: AslipLegProfile, ts: np.ndarray, **kw) -> np.ndarray:
    return np.array([prof.stance(GP, float(t), **kw) for t in ts])


TS = np.linspace(0.0, GP.t_ssp_s, 701)


@pytest.mark.parametrize("leg", ["actuated", "physical"])
def test_mapped_stance_leg_keeps_its_mean_at_L0_and_varies_as_the_gait(leg: str) -> None:
    prof = _profile(leg=leg)
    L = _stance(prof, TS)[:, 0]
    L0 = GP.leg_length_m
    assert abs(np.trapezoid(L, TS) / GP.t_ssp_s - L0) < 5e-4  # offset map: time mean at L0
    assert np.all(np.abs(L - L0) < 0.01)  # a few mm around L0, not the aSLIP's 0.97-0.99 m
    assert np.ptp(L) > 2e-3  # follows the gait, not a constant
    # the gait's own numbers: actuated L starts 6 mm short and extends; physical r bulges 3-4 mm
    if leg == "actuated":
        assert L[0] == pytest.approx(L0 - 0.0061, abs=1e-3)
    else:
        assert np.ptp(L) == pytest.approx(0.0034, abs=1e-3)
        assert L[0] == pytest.approx(L[-1], abs=1e-3)  # the mass height is periodic over SSP


@pytest.mark.parametrize("scale", [0.0, 0.4, 1.0])
def test_scale_multiplies_the_deviation(scale: float) -> None:
    full = _stance(_profile(), TS)
    sc = _stance(_profile(scale=scale), TS)
    L0 = GP.leg_length_m
    np.testing.assert_allclose(sc[:, 0] - L0, scale * (full[:, 0] - L0), atol=1e-12)
    np.testing.assert_allclose(sc[:, 1:], scale * full[:, 1:], atol=1e-9)
    assert AslipLegProfile.from_gait(_gait(), scale=scale).scale == scale  # the override argument


@pytest.mark.parametrize("leg", ["actuated", "physical"])
@pytest.mark.parametrize("dsp", ["gait", "constant"])
def test_stance_and_dsp_legs_join_continuously(leg: str, dsp: str) -> None:
    """SSP stance end = DSP trailing start; DSP leading end = next SSP stance start (the gait is
    periodic; with dsp="constant" both DSP legs are held at those values)."""
    prof = _profile(leg=leg, dsp=dsp)
    end = prof.stance(GP, GP.t_ssp_s)[0]
    start = prof.stance(GP, 0.0)[0]
    trail0, _ = prof.dsp(GP, 0.0)
    trail1, lead1 = prof.dsp(GP, GP.t_dsp_s)
    assert trail0[0] == pytest.approx(end, abs=1e-6)
    assert lead1[0] == pytest.approx(start, abs=2e-4)
    if dsp == "constant":
        assert trail1 == trail0 and trail1[1] == 0.0 and lead1[1] == 0.0


def test_touchdown_blend_starts_at_the_measured_length_and_is_smooth() -> None:
    frac = 0.3
    prof = _profile(touchdown_blend=frac)
    base = _profile()
    start = GP.leg_length_m + 0.02  # e.g. the landed swing leg, 2 cm longer
    Y = _stance(prof, TS, start_m=start)
    assert Y[0, 0] == pytest.approx(start, abs=1e-12) and Y[0, 1] == pytest.approx(0.0, abs=1e-12)
    after = np.greater_equal(TS, frac * GP.t_ssp_s)
    np.testing.assert_allclose(Y[after], _stance(base, TS[after]), atol=1e-12)
    # the rate is the derivative of the position (central differences, 0.5 mm/s)
    dt = TS[1] - TS[0]
    np.testing.assert_allclose(np.gradient(Y[:, 0], dt)[1:-1], Y[1:-1, 1], atol=0.02)
    # without a measured start the blend is off
    np.testing.assert_allclose(_stance(prof, TS), _stance(base, TS), atol=1e-12)


def test_measured_retiming_stretches_the_profile_to_the_last_ssp() -> None:
    prof = _profile(retime="measured")
    base = _profile()
    T_meas = 0.39
    end = base.stance(GP, GP.t_ssp_s)[0]
    assert prof.stance(GP, T_meas, t_ssp_measured_s=T_meas)[0] == pytest.approx(end, abs=1e-9)
    mid = prof.stance(GP, 0.5 * T_meas, t_ssp_measured_s=T_meas)[0]
    assert mid == pytest.approx(base.stance(GP, 0.5 * GP.t_ssp_s)[0], abs=1e-9)
    # an implausible measurement (under half the nominal T_SSP) is ignored
    assert prof.stance(GP, 0.1, t_ssp_measured_s=0.05) == base.stance(GP, 0.1)


@pytest.mark.parametrize("leg", ["actuated", "physical"])
def test_touchdown_anchor_puts_the_ssp_start_at_L0(leg: str) -> None:
    """anchor="touchdown": the aSLIP SSP stance leg's start (= the DSP end) maps onto L0; the shape is
    the same as with the SSP-mean anchor, shifted by the difference of the two anchors."""
    td, mean = _profile(leg=leg, anchor="touchdown"), _profile(leg=leg)
    assert td.stance(GP, 0.0)[0] == pytest.approx(GP.leg_length_m, abs=1e-12)
    shift = mean.mean_m - td.mean_m
    np.testing.assert_allclose(_stance(td, TS)[:, 0], _stance(mean, TS)[:, 0] + shift, atol=1e-12)
    assert abs(shift) < 0.01


def test_mapping_validates() -> None:
    bad = (
        {"leg": "x"},
        {"dsp": "x"},
        {"dsp_lead": "x"},
        {"retime": "x"},
        {"anchor": "x"},
        {"scale": -1.0},
        {"touchdown_blend": 2.0},
    )
    for kw in bad:
        with pytest.raises(InvalidParameter):
            AslipMapping(**kw)
    assert dataclasses.asdict(AslipMapping())["leg"] == "physical"  # the default: Cassie's output is physical


def test_spline_scalar_evaluation_equals_the_scipy_spline() -> None:
    """The per-tick float evaluation of the physical-leg spline (value, first and second derivative,
    held past the end, clipped before the start) equals scipy's CubicSpline to 1e-12."""
    from hlip.planner.leg_profile import _physical_leg, _SplineTraj

    for dom in (_gait().ssp, _gait().dsp):
        tr = _SplineTraj(*_physical_leg(dom))
        taus = np.concatenate([[-0.01], np.linspace(0.0, tr.T, 997), [tr.T + 0.01]])
        vector = np.array(tr(taus)).T
        scalar = np.array([tr.scalar(float(t)) for t in taus])
        assert np.abs(vector - scalar).max() < 1e-12
        assert scalar[-1, 1] == 0.0 and scalar[-1, 2] == 0.0  # held after the end
        assert np.ptp(scalar[:, 0]) > 1e-4  # the leg does vary (a wrong index would flatten it)
