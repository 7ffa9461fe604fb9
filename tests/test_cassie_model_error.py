"""The step planner's model-error compensation on an H-LIP with a known step-to-step error (fast)."""

from __future__ import annotations

import numpy as np
import pytest

from hlip.dynamics import step_to_step_matrices
from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner


class _PythonPath(StepPlanner):
    compiled_touchdown = False  # the touchdown path in Python


def _walk(
    mode: str,
    w: dict[Stance, np.ndarray],
    d: float,
    velocity=(0.2, -0.25),
    n: int = 40,
    average: str = "mean",
    kick: tuple[int, float] | None = None,
):
    """H-LIP in both planes plus an error ``w`` (per stance of the SSP, rows x / y, [pos, vel]) and a
    swing-foot placement error ``d`` [m]; returns the mean velocity over the last 10 steps."""
    gp = GaitParams(model_error=mode, model_error_average=average)
    planner = StepPlanner(gp, "p1", "p2", velocity)
    A, B = step_to_step_matrices(gp.hlip())
    B = B[:, 0]
    X = np.zeros((2, 2))  # rows: sagittal, coronal; columns: position, velocity (pre-impact)
    stance = Stance.LEFT
    steps = []
    for k in range(n):
        lx, ly = planner.desired_steps(X[0, 0], X[0, 1], X[1, 0], X[1, 1], gp.t_ssp_s, stance)
        u = np.array([lx, ly]) + d
        planner.record_touchdown(stance, (X[0, 0], X[0, 1], X[1, 0], X[1, 1]), (u[0], u[1]), (lx, ly))
        stance = stance.other
        X = X @ A.T + np.outer(u, B) + w[stance]
        if kick is not None and k == kick[0]:
            X[1, 1] += kick[1]  # a lateral push: one large residual
        steps.append(u)
    return np.mean(steps[-10:], axis=0) / gp.hlip().period


W = {
    Stance.LEFT: np.array([[0.0, 0.03], [0.004, 0.04]]),
    Stance.RIGHT: np.array([[0.0, 0.03], [-0.002, -0.02]]),
}


def test_without_error_compensation_changes_nothing() -> None:
    zero = {s: np.zeros((2, 2)) for s in Stance}
    np.testing.assert_allclose(_walk("off", zero, 0.0), (0.2, -0.25), atol=1e-9)
    np.testing.assert_allclose(_walk("w+step", zero, 0.0), (0.2, -0.25), atol=1e-9)


def test_uncompensated_error_biases_the_velocity() -> None:
    v = _walk("off", W, 0.0)
    assert abs(v[0] - 0.2) > 0.01 or abs(v[1] + 0.25) > 0.005


@pytest.mark.parametrize(("mode", "d"), [("w", 0.0), ("w+step", 0.0), ("w+step", 0.02)])
def test_compensation_recovers_the_commanded_velocity(mode: str, d: float) -> None:
    np.testing.assert_allclose(_walk(mode, W, d), (0.2, -0.25), atol=2e-3)


def test_step_placement_error_needs_the_step_term() -> None:
    v = _walk("w", W, 0.02)
    assert abs(v[0] - 0.2) > 0.01 or abs(v[1] + 0.25) > 0.005
    planner = StepPlanner(GaitParams(), "p1", "p2", (0.0, 0.0))
    assert planner.model_error()["w_left"] == [0.0] * 4


@pytest.mark.parametrize("average", ["mean", "median"])
def test_compensation_recovers_after_a_push(average: str) -> None:
    v = _walk("w+step", W, 0.01, n=60, average=average, kick=(30, 0.3))
    np.testing.assert_allclose(v, (0.2, -0.25), atol=2e-3)


def test_median_ignores_a_single_outlier() -> None:
    gp = GaitParams(model_error_average="median")
    planner = StepPlanner(gp, "p1", "p2", (0.0, 0.0))
    X = np.zeros(4)
    stance = Stance.LEFT
    for k in range(8):  # zero-error H-LIP steps, one of them with a large lateral velocity residual
        planner.record_touchdown(stance, (X[0], X[1], X[2], X[3]), (0.0, 0.0), (0.0, 0.0))
        X = np.zeros(4)
        if k == 4:
            X[3] = 0.5
        stance = stance.other
    median = np.concatenate([planner.correction(Stance.LEFT), planner.correction(Stance.RIGHT)])
    # (the windows given to a planner on the Python path, whose _correction reads its deques)
    mean_planner = _PythonPath(GaitParams(model_error_average="mean"), "p1", "p2", (0.0, 0.0))
    mean_planner._w = planner._w
    mean_planner._d = planner._d
    assert np.allclose(median, 0.0)
    assert np.abs(mean_planner._correction(Stance.RIGHT)).max() > 0.01
