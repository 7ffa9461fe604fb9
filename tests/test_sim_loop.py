"""The one simulation loop and the estimator seam, on stand-ins (no MuJoCo): order of the calls,
stopping, continuing from an observation, and the estimator's output being what the controller sees."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hlip.errors import InvalidParameter
from hlip.robots.observation import Command, Observation
from hlip.sim.estimators import ESTIMATORS, EstimatorConfig, TruthEstimator, make_estimator
from hlip.sim.loop import LoopHooks, run_loop


def _obs(t: float) -> Observation:
    z = np.zeros(3)
    return Observation(t, np.zeros(2), np.zeros(2), np.array([1.0, 0, 0, 0]), z, z)


class _Backend:
    def __init__(self) -> None:
        self.t, self.applied = 0.0, []

    def reset(self) -> Observation:
        self.t = 0.0
        return _obs(0.0)

    def step(self, torques_nm) -> Observation:
        self.applied.append(float(torques_nm[0]))
        self.t += 0.5
        return _obs(self.t)

    def observe(self) -> Observation:
        return _obs(self.t)


class _Controller:
    """Torque = the time it saw (so the test can tell which observation reached it)."""

    def __init__(self) -> None:
        self.seen: list[float] = []

    def step(self, obs: Observation) -> tuple[Command, str]:
        self.seen.append(obs.t_s)
        return Command(np.array([obs.t_s])), f"info{len(self.seen)}"


class _Shift:
    """An estimator that shifts the pelvis velocity (and marks the time) so the test sees it."""

    name = "shift"

    def reset(self, first: Observation) -> Observation:
        return replace(first, t_s=first.t_s + 100.0)

    def update(self, sample: Observation) -> Observation:
        return replace(sample, t_s=sample.t_s + 100.0)


def test_loop_order_and_stop() -> None:
    b, c = _Backend(), _Controller()
    calls: list[tuple[str, int]] = []
    hooks = LoopHooks(
        on_tick=lambda i, obs, cmd, info: calls.append(("tick", i)),
        after_step=lambda i, obs: calls.append(("step", i)) or obs.t_s >= 1.5,
    )
    n, last = run_loop(b, TruthEstimator(), c, 10, hooks)
    assert n == 3 and last.t_s == 1.5  # stopped by after_step at the third tick
    assert calls == [("tick", 0), ("step", 0), ("tick", 1), ("step", 1), ("tick", 2), ("step", 2)]
    assert c.seen == [0.0, 0.5, 1.0] and b.applied == [0.0, 0.5, 1.0]
    n2, last2 = run_loop(b, TruthEstimator(), c, 2, first=last)  # continue, no reset
    assert n2 == 2 and last2.t_s == 2.5 and c.seen[-2:] == [1.5, 2.0]


def test_the_controller_sees_the_estimate() -> None:
    b, c = _Backend(), _Controller()
    run_loop(b, _Shift(), c, 3)
    assert c.seen == [100.0, 100.5, 101.0]  # every observation went through the estimator


def test_estimators_by_name() -> None:
    from hlip.robots.cassie.model import load_model
    from hlip.sim.backend import MujocoBackend

    backend = MujocoBackend(load_model())
    assert set(ESTIMATORS) == {"truth", "inekf"}
    for name in ESTIMATORS:
        assert make_estimator(EstimatorConfig(name=name), backend).name == name  # type: ignore[arg-type]
    with pytest.raises(InvalidParameter, match="'truth'"):
        make_estimator(EstimatorConfig(name="ekf"), backend)  # type: ignore[arg-type]
