"""``AslipLegProfile.stance_evaluator`` (the controller's per-tick aSLIP stance leg, issue 12 tenth
round) against ``AslipLegProfile.stance``, the Python reference: the same floats (tolerance 0, bit
for bit) over the SSP and past it, for every mapping choice that changes the arithmetic (leg,
re-timing, touchdown blend, scale) and both gait timings."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

from hlip.planner import AslipLegProfile, AslipMapping, GaitParams

GP = GaitParams()


@functools.cache
def _gait():
    from hlip.aslip import get_gait
    from hlip.robots.cassie.leg_spring import cassie_aslip_params

    return get_gait(cassie_aslip_params())[0]


MAPPINGS = [
    {},
    {"retime": "measured"},
    {"touchdown_blend": 0.3},
    {"retime": "measured", "touchdown_blend": 0.5, "scale": 0.7},
    {"leg": "actuated"},
    {"leg": "actuated", "retime": "measured", "touchdown_blend": 0.2},
    {"anchor": "touchdown", "scale": 1.4},
]


def _id(kw: dict) -> str:
    return ",".join(f"{k}={v}" for k, v in kw.items()) or "default"


@pytest.mark.parametrize("kw", MAPPINGS, ids=_id)
@pytest.mark.parametrize("t_ssp", [GP.t_ssp_s, 0.3])
def test_evaluator_is_the_reference_bit_for_bit(kw: dict, t_ssp: float) -> None:
    profile = AslipLegProfile.from_gait(_gait(), mapping=AslipMapping(**kw))
    gp = dataclasses.replace(GP, t_ssp_s=t_ssp)
    f = profile.stance_evaluator(gp)
    rng = np.random.default_rng(11)
    # the controller's times (0.5 ms ticks as MuJoCo's accumulated time gives them), random ones,
    # the knots' neighbourhood, the end and past it, and a negative time (clamped to the start)
    ticks = (np.cumsum(np.full(900, 0.0005)) + 3.1) - 3.1
    times = [*ticks.tolist(), *rng.uniform(-0.01, 1.2 * t_ssp, 2000).tolist(), 0.0, -0.0, t_ssp, 1e9]
    starts = [None, 0.83, 0.86]
    measured = [None, 0.1, 0.5 * t_ssp, 0.32, 0.37]
    n_checked = 0
    for t in times:
        for start in starts:
            for t_meas in measured:
                got = f(t, start, t_meas)
                ref = profile.stance(gp, t, start, t_meas)
                assert got == ref, (t, start, t_meas, got, ref)  # tolerance 0: the same floats
                assert all(type(v) is float for v in got)
                n_checked += 1
    assert n_checked == len(times) * 15
    # not a constant: the profile moves over the SSP, and the blend / re-timing change it
    L = [f(t, None, None)[0] for t in ticks[:700]]
    assert max(L) - min(L) > 1e-3


DSP_MAPPINGS = [{}, {"dsp": "constant"}, {"leg": "actuated"}, {"scale": 0.6, "anchor": "touchdown"}]


@pytest.mark.parametrize("kw", DSP_MAPPINGS, ids=_id)
@pytest.mark.parametrize("t_dsp", [GP.t_dsp_s, 0.08])
def test_dsp_evaluator_is_the_reference_bit_for_bit(kw: dict, t_dsp: float) -> None:
    profile = AslipLegProfile.from_gait(_gait(), mapping=AslipMapping(**kw))
    gp = dataclasses.replace(GP, t_dsp_s=t_dsp)
    f = profile.dsp_evaluator(gp)
    rng = np.random.default_rng(12)
    ticks = (np.cumsum(np.full(200, 0.0005)) + 5.3) - 5.3
    times = [*ticks.tolist(), *rng.uniform(-0.01, 2.0 * t_dsp, 1000).tolist(), 0.0, t_dsp, 1e9]
    for t in times:
        got, ref = f(t), profile.dsp(gp, t)
        assert got == ref, (t, got, ref)  # tolerance 0: the same floats
        assert all(type(v) is float for leg in got for v in leg)
    trail = [f(t)[0][0] for t in ticks[: int(t_dsp / 0.0005)]]
    if kw.get("dsp") != "constant":  # the legs move over the DSP
        assert max(trail) - min(trail) > 1e-5
