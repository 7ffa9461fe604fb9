"""The step law's prediction horizon (``GaitParams.touchdown_time``) on an H-LIP whose SSP lasts
other than T_SSP (fast): docs/cassie.md, *Exact H-LIP realisation*, (c)."""

from __future__ import annotations

import numpy as np
import pytest

from _planner_strides import planner_strides
from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner


def _walk(mode: str, t_ssp: dict[Stance, float], velocity=(0.2, -0.25), n: int = 60) -> np.ndarray:
    """sP1-cP2, compensation off, horizon ``mode`` (tests/_planner_strides.py): mean velocity [m/s]."""
    gp = GaitParams(model_error="off", touchdown_time=mode)  # type: ignore[arg-type]
    return planner_strides(gp, t_ssp, velocity, "p1", n)[0]


def test_expected_ssp_is_the_capped_median_of_a_full_window() -> None:
    gp = GaitParams(touchdown_time="realised", touchdown_window=3)
    p = StepPlanner(gp, "p1", "p2", (0.0, 0.0))
    X = (0.0, 0.0, 0.0, 0.0)
    assert p.expected_ssp_s(Stance.LEFT) == gp.t_ssp_s
    for T in (0.40, 0.33):
        p.record_touchdown(Stance.LEFT, X, (0.0, -0.2), (0.0, -0.2), T)
    assert p.expected_ssp_s(Stance.LEFT) == gp.t_ssp_s  # window not full yet
    p.record_touchdown(Stance.LEFT, X, (0.0, -0.2), (0.0, -0.2), 0.32)
    assert p.expected_ssp_s(Stance.LEFT) == pytest.approx(0.33)  # median of 0.40, 0.33, 0.32
    assert p.expected_ssp_s(Stance.RIGHT) == gp.t_ssp_s  # per stance
    for _ in range(3):
        p.record_touchdown(Stance.LEFT, X, (0.0, -0.2), (0.0, -0.2), 0.38)
    assert p.expected_ssp_s(Stance.LEFT) == gp.t_ssp_s  # late: capped at T_SSP (law on the current state)
    for gp_n in (
        GaitParams(touchdown_time="nominal"),
        GaitParams(touchdown_time="auto", model_error="w+step"),
    ):
        nominal = StepPlanner(gp_n, "p1", "p2", (0.0, 0.0))
        for _ in range(3):
            nominal.record_touchdown(Stance.LEFT, X, (0.0, -0.2), (0.0, -0.2), 0.32)
        assert nominal.expected_ssp_s(Stance.LEFT) == gp.t_ssp_s
    auto_off = StepPlanner(GaitParams(touchdown_time="auto", model_error="off"), "p1", "p2", (0.0, 0.0))
    for _ in range(3):
        auto_off.record_touchdown(Stance.LEFT, X, (0.0, -0.2), (0.0, -0.2), 0.32)
    assert auto_off.expected_ssp_s(Stance.LEFT) == pytest.approx(0.32)


def test_horizon_window_per_compensation_mode() -> None:
    """The realised horizon per stance on the median of that stance's last ``touchdown_window`` SSPs
    with the compensation and ``touchdown_window_off`` without (docs/cassie.md, *Envelope*, *The
    horizon's window*); the other stance keeps its own window."""
    X = (0.0, 0.0, 0.0, 0.0)
    durations = (0.34, 0.33, 0.30, 0.31, 0.32)
    for mode, n, expected in (("w+step", 5, 0.32), ("off", 3, 0.31)):
        gp = GaitParams(model_error=mode, touchdown_time="realised", touchdown_window=5)  # type: ignore[arg-type]
        p = StepPlanner(gp, "p1", "p2", (0.0, 0.0))
        assert p.touchdown_window == n
        for i, T in enumerate(durations):
            if i < n:
                assert p.expected_ssp_s(Stance.LEFT) == gp.t_ssp_s  # window not full yet
            p.record_touchdown(Stance.LEFT, X, (0.0, -0.2), (0.0, -0.2), T)
            p.record_touchdown(Stance.RIGHT, X, (0.0, 0.2), (0.0, 0.2), 0.36)  # late: capped
        assert p.expected_ssp_s(Stance.LEFT) == pytest.approx(expected)  # median of its last n
        assert p.expected_ssp_s(Stance.RIGHT) == gp.t_ssp_s
    with pytest.raises(ValueError, match="touchdown_window_off"):
        StepPlanner(GaitParams(touchdown_window_off=0), "p1", "p2", (0.0, 0.0))


def test_nominal_durations_change_nothing() -> None:
    T = {s: GaitParams().t_ssp_s for s in Stance}
    np.testing.assert_allclose(_walk("realised", T), _walk("nominal", T), atol=1e-12)
    np.testing.assert_allclose(_walk("realised", T), (0.2, -0.25), atol=1e-6)


@pytest.mark.parametrize(
    "t_ssp", [{Stance.LEFT: 0.335, Stance.RIGHT: 0.335}, {Stance.LEFT: 0.34, Stance.RIGHT: 0.37}]
)
def test_early_touchdowns_lose_velocity_unless_the_law_predicts_to_them(t_ssp) -> None:
    """An SSP that ends 10-15 ms before T_SSP: the law on the state predicted at T_SSP places the foot
    for a state the robot does not reach (measured: (0.173, -0.216) and (0.191, -0.202) for the
    command (0.2, -0.25)); predicted to the realised touchdown it does ((0.196, -0.245), (0.202,
    -0.235): what is left is the late stance's longer period, the steps being the orbit's for T_SSP)."""
    v_nom = _walk("nominal", t_ssp)
    v_real = _walk("realised", t_ssp)
    err_nom = np.abs(v_nom - (0.2, -0.25))
    err_real = np.abs(v_real - (0.2, -0.25))
    assert err_nom.max() > 0.015, v_nom
    assert err_real.max() < 0.5 * err_nom.max(), (v_nom, v_real)
    assert err_real.max() < 0.02, v_real
