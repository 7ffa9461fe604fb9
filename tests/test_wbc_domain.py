"""The domain state machine (hlip.wbc.domain) on its own: stand, SSP, touchdown window, timeout, DSP."""

from __future__ import annotations

import pytest

from hlip.domain import Domain
from hlip.orbits import Stance
from hlip.wbc.config import DomainConfig
from hlip.wbc.domain import DomainMachine, SwitchKind

T_SSP, T_DSP = 0.4, 0.05


def _machine() -> DomainMachine:
    return DomainMachine(DomainConfig(min_ssp_fraction=0.75, max_ssp_fraction=1.5), T_SSP, T_DSP, 1.0)


def test_stand_then_first_step_on_the_left() -> None:
    m = _machine()
    assert m.update(0.999, lambda: True) is None and m.domain == Domain.STAND
    sw = m.update(1.0, lambda: True)
    assert sw is not None and sw.kind is SwitchKind.FIRST_STEP
    assert (m.domain, m.stance, m.t_domain) == (Domain.SSP, Stance.LEFT, 1.0)


def test_touchdown_only_after_the_minimum_fraction_and_liftoff_after_t_dsp() -> None:
    m = _machine()
    m.update(1.0, lambda: False)
    asked: list[float] = []

    def touched() -> bool:
        asked.append(t)
        return True

    for t in (1.1, 1.2, 1.29):  # before 0.75 T_SSP: the detector is not even asked
        assert m.update(t, touched) is None
    assert asked == []
    t = 1.0 + 0.75 * T_SSP + 1e-9
    sw = m.update(t, touched)
    assert sw is not None and sw.kind is SwitchKind.TOUCHDOWN and sw.previous_stance is Stance.LEFT
    assert m.domain == Domain.DSP and m.last_ssp_s == pytest.approx(0.75 * T_SSP)
    assert m.update(t + T_DSP - 1e-6, touched) is None
    sw = m.update(t + T_DSP, touched)
    assert sw is not None and sw.kind is SwitchKind.LIFTOFF and sw.ended_s == pytest.approx(T_DSP)
    assert (m.domain, m.stance) == (Domain.SSP, Stance.RIGHT)


def test_timeout_ends_the_ssp_without_a_touchdown() -> None:
    m = _machine()
    m.update(1.0, lambda: False)
    assert m.update(1.0 + 1.5 * T_SSP - 1e-6, lambda: False) is None
    sw = m.update(1.0 + 1.5 * T_SSP, lambda: False)
    assert sw is not None and sw.kind is SwitchKind.TOUCHDOWN and m.domain == Domain.DSP


def test_domain_labels() -> None:
    assert [d.label for d in Domain] == ["ssp", "dsp", "stand"]
    assert (int(Domain.SSP), int(Domain.DSP), int(Domain.STAND)) == (0, 1, 2)


def test_reach_extends_the_timeout_past_max_ssp_fraction() -> None:
    """With ``reach_s`` and ``reaching`` (a contact estimate) the SSP lasts up to T_SSP + reach_s when
    that is later than max_ssp_fraction T_SSP (the swing keeps reaching down for a lower ground);
    without ``reaching`` the timeout stays max_ssp_fraction T_SSP."""
    cfg = DomainConfig(min_ssp_fraction=0.75, max_ssp_fraction=1.5)
    m = DomainMachine(cfg, T_SSP, T_DSP, 1.0, reach_s=0.3)
    assert m.reach_timeout_s == pytest.approx(T_SSP + 0.3) and m.timeout_s == pytest.approx(1.5 * T_SSP)
    m.update(1.0, lambda: False)
    assert m.update(1.0 + 1.5 * T_SSP + 0.01, lambda: False, True) is None  # past the old timeout
    assert m.update(1.0 + T_SSP + 0.3 - 1e-6, lambda: False, True) is None
    sw = m.update(1.0 + T_SSP + 0.3, lambda: False, True)
    assert sw is not None and sw.kind is SwitchKind.TOUCHDOWN
    n = DomainMachine(cfg, T_SSP, T_DSP, 1.0, reach_s=0.3)
    n.update(1.0, lambda: False)
    assert n.update(1.0 + 1.5 * T_SSP, lambda: False) is not None  # not reaching: the old timeout
    # a short reach leaves max_ssp_fraction in charge
    assert DomainMachine(cfg, T_SSP, T_DSP, 1.0, reach_s=0.05).reach_timeout_s == pytest.approx(1.5 * T_SSP)


def test_reach_depth_is_validated() -> None:
    from hlip.errors import InvalidParameter

    with pytest.raises(InvalidParameter, match="reach_depth_m"):
        DomainConfig(reach_depth_m=-0.01)
