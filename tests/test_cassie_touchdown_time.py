"""The step law's prediction horizon (``GaitParams.touchdown_time``) on an H-LIP whose SSP lasts
other than T_SSP (fast): docs/cassie.md, *Exact H-LIP realisation*, (c)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner


def _flow(lam: float, X: np.ndarray, T: float) -> np.ndarray:
    """LIP flow (seed Eq. 3) of the rows [position, velocity] of X over T [s]."""
    c, s = math.cosh(lam * T), math.sinh(lam * T)
    return np.stack([c * X[:, 0] + s / lam * X[:, 1], lam * s * X[:, 0] + c * X[:, 1]], axis=1)


def _walk(mode: str, t_ssp: dict[Stance, float], velocity=(0.2, -0.25), n: int = 60) -> np.ndarray:
    """The H-LIP in both planes (sP1, cP2) with the SSP of each stance lasting ``t_ssp[stance]`` [s]
    and the planner as the controller runs it: before the horizon the law acts on the prediction from
    the SSP start, past it on the current state. Returns sum of steps / sum of durations over the
    last 20 steps [m/s]."""
    gp = GaitParams(model_error="off", touchdown_time=mode)  # type: ignore[arg-type]
    planner = StepPlanner(gp, "p1", "p2", velocity)
    lam, t_dsp = gp.hlip().lam, gp.t_dsp_s
    X = np.array([[0.0, velocity[0]], [0.1, 0.0]])  # post-impact, rows sagittal / coronal
    stance = Stance.LEFT
    steps, durations = [], []
    for _ in range(n):
        T = t_ssp[stance]
        Xm = _flow(lam, X, T)
        if planner.expected_ssp_s(stance) <= T:
            u = planner.desired_steps(Xm[0, 0], Xm[0, 1], Xm[1, 0], Xm[1, 1], T, stance)
        else:
            u = planner.desired_steps(X[0, 0], X[0, 1], X[1, 0], X[1, 1], 0.0, stance)
        planner.record_touchdown(stance, tuple(Xm.ravel()), u, u, T)  # type: ignore[arg-type]
        X = Xm.copy()
        X[:, 0] += Xm[:, 1] * t_dsp - np.asarray(u)
        steps.append(u)
        durations.append(T + t_dsp)
        stance = stance.other
    return np.sum(steps[-20:], axis=0) / np.sum(durations[-20:])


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
