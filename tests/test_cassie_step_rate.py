"""StepPlanner.desired_step_rates: the step law's time derivative along the H-LIP flow (fast)."""

from __future__ import annotations

import math

import pytest

from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner


def _flow(lam: float, p: float, v: float, dt: float) -> tuple[float, float]:
    """LIP flow (seed Eq. 3) about the pivot: p'' = lambda^2 p."""
    c, s = math.cosh(lam * dt), math.sinh(lam * dt)
    return p * c + v * s / lam, p * lam * s + v * c


@pytest.mark.parametrize(("sagittal", "coronal"), [("p1", "p2"), ("p2", "p1"), ("p2", "p2"), ("p1", "p1")])
@pytest.mark.parametrize("stance", [Stance.LEFT, Stance.RIGHT])
@pytest.mark.parametrize("pivot", ["foot", "virtual"])
def test_rate_is_the_derivative_along_the_lip_flow(
    sagittal: str, coronal: str, stance: Stance, pivot: str
) -> None:
    gp = GaitParams(cp1_pivot=pivot)
    planner = StepPlanner(gp, sagittal, coronal, (0.2, -0.15))
    lam = gp.hlip().lam
    # past the nominal end of SSP (a late touchdown); the law's H-LIP pivots about the ankle (x) and
    # in y about the foot (cP2; cP1 with cp1_pivot="foot") or the virtual stance point
    t = gp.t_ssp_s + 0.02
    x, vx = 0.05, 0.3
    y, vy = (-0.12, -0.3) if stance is Stance.LEFT else (0.12, 0.25)
    steps = planner.desired_steps(x, vx, y, vy, t, stance)
    rate = planner.desired_step_rates(x, vx, y, vy, t, stance, steps)
    dt = 1e-6
    x1, vx1 = _flow(lam, x, vx, dt)
    off = 0.0 if pivot == "foot" else planner.coronal_offset_m(stance)
    yv1, vy1 = _flow(lam, y - off, vy, dt)
    steps1 = planner.desired_steps(x1, vx1, yv1 + off, vy1, t + dt, stance)
    for i in range(2):
        fd = (steps1[i] - steps[i]) / dt
        assert rate[i] == pytest.approx(fd, rel=1e-4, abs=1e-6)
    assert abs(rate[0]) > 0.1 and abs(rate[1]) > 0.1  # the test is not trivially zero


def test_rate_is_zero_before_the_nominal_end_of_ssp() -> None:
    """Before T_SSP the law acts on the closed-form pre-impact prediction, which the LIP flow keeps."""
    gp = GaitParams()
    planner = StepPlanner(gp, "p2", "p2", (-0.25, -0.25))
    lam = gp.hlip().lam
    t, dt = 0.2, 1e-6
    x, vx, y, vy = 0.02, -0.25, 0.05, -0.2
    assert planner.desired_step_rates(x, vx, y, vy, t, Stance.LEFT) == (0.0, 0.0)
    s0 = planner.desired_steps(x, vx, y, vy, t, Stance.LEFT)
    x1, vx1 = _flow(lam, x, vx, dt)
    y1, vy1 = _flow(lam, y, vy, dt)
    s1 = planner.desired_steps(x1, vx1, y1, vy1, t + dt, Stance.LEFT)
    assert abs(s1[0] - s0[0]) / dt < 1e-4 and abs(s1[1] - s0[1]) / dt < 1e-4


def test_rate_is_zero_on_the_leg_crossing_limit() -> None:
    gp = GaitParams()
    planner = StepPlanner(gp, "p2", "p2", (0.0, 0.0))
    t = gp.t_ssp_s + 0.01
    # left stance, COM to the left and moving left: the law asks for a step across the stance leg
    steps = planner.desired_steps(0.0, 0.0, 0.2, 0.8, t, Stance.LEFT)
    assert steps[1] == pytest.approx(-gp.min_step_width_m)
    rate = planner.desired_step_rates(0.0, 0.0, 0.2, 0.8, t, Stance.LEFT, steps)
    assert rate[1] == 0.0
