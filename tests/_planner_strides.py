"""The H-LIP in both planes stepped by the Cassie planner as the controller runs it, with the SSP of
each stance lasting a given time (tests of the step law's horizon: test_cassie_touchdown_time,
test_cassie_diagonal).

Before the planner's horizon (``StepPlanner.expected_ssp_s``) the law acts on the prediction from the
SSP start; past it, on the current state. The LIP flow is written out here (seed Eq. 3), not taken
from hlip.
"""

from __future__ import annotations

import math

import numpy as np

from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner

__all__ = ["lip_flow", "planner_strides"]


def lip_flow(lam: float, X: np.ndarray, T: float) -> np.ndarray:
    """LIP flow (seed Eq. 3) of the rows [position, velocity] of X over T [s]."""
    c, s = math.cosh(lam * T), math.sinh(lam * T)
    return np.stack([c * X[:, 0] + s / lam * X[:, 1], lam * s * X[:, 0] + c * X[:, 1]], axis=1)


def planner_strides(
    gp: GaitParams,
    t_ssp: dict[Stance, float],
    velocity: tuple[float, float],
    sagittal: str = "p1",
    n: int = 60,
) -> tuple[np.ndarray, StepPlanner]:
    """``n`` steps of the H-LIP (cP2) whose SSP of stance ``s`` lasts ``t_ssp[s]`` [s]. Returns (sum of
    the steps / sum of the step durations over the last 20 steps [m/s], the planner)."""
    planner = StepPlanner(gp, sagittal, "p2", velocity)  # type: ignore[arg-type]
    lam, t_dsp = gp.hlip().lam, gp.t_dsp_s
    X = np.array([[0.0, velocity[0]], [0.1, 0.0]])  # post-impact, rows sagittal / coronal
    stance = Stance.LEFT
    steps, durations = [], []
    for _ in range(n):
        T = t_ssp[stance]
        Xm = lip_flow(lam, X, T)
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
    return np.sum(steps[-20:], axis=0) / np.sum(durations[-20:]), planner
