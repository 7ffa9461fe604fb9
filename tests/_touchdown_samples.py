"""Random touchdowns as the planner tests feed ``StepPlanner.record_touchdown`` (test_compensation_kernel,
test_compensation_fast, test_step_law_kernel): a pre-impact H-LIP state, the step the law asked for and
the step realised, each drawn around a walking gait's values for the stance ``st``."""

from __future__ import annotations

import numpy as np

from hlip.orbits import Stance

__all__ = ["random_touchdown"]


def random_touchdown(
    rng: np.random.Generator, st: Stance
) -> tuple[tuple[float, float, float, float], tuple[float, float], tuple[float, float]]:
    """(x, vx, y, vy) pre-impact [m, m/s], the desired step (length, width) [m] and the realised
    step, 1 cm longer and 1 cm narrower; the lateral signs follow the stance. The draws in that
    order (four for the state, two for the step)."""
    sgn = 1.0 if st is Stance.LEFT else -1.0
    state = (
        rng.normal(0.05, 0.02),
        rng.normal(0.2, 0.05),
        sgn * rng.normal(-0.05, 0.02),
        rng.normal(0, 0.1),
    )
    step = (rng.normal(0.1, 0.03), -sgn * rng.normal(0.22, 0.03))
    return state, step, (step[0] + 0.01, step[1] - 0.01)
