"""State estimators: the seam between the backend's sensor sample and what the controller sees.

An :class:`Estimator` turns the backend's :class:`~hlip.robots.observation.Observation` into the
observation the controller runs on (same type, the estimated fields filled in). ``inekf``
(:class:`~hlip.sim.estimators.cassie_inekf.InekfEstimator`, the default) estimates from the
backend's sensordata (docs/estimation.md); ``truth`` (:class:`TruthEstimator`, for comparison)
passes the simulator's state through unchanged. Chosen by name (config key ``estimator.name``) and made by
:func:`make_estimator` from the tree's ``estimator`` node and the run's backend (an estimator that
reads raw sensors takes them from the backend; ``update``'s sample is the backend's observation).
An estimator that never reads the sample may also offer ``sense()`` (the same tick from the
backend's data alone): :func:`hlip.sim.loop.run_loop` then steps the backend without making the
sample (``InekfEstimator`` does). To add one: a module here, a line in :data:`ESTIMATORS`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from hlip.errors import InvalidParameter
from hlip.robots.observation import Observation
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators.cassie_inekf import InekfEstimator
from hlip.sim.estimators.config import EstimatorConfig
from hlip.sim.estimators.truth import TruthEstimator

__all__ = ["ESTIMATORS", "Estimator", "EstimatorConfig", "InekfEstimator", "TruthEstimator", "make_estimator"]


class Estimator(Protocol):
    """Per-tick state estimation: ``update(sample) -> observation for the controller``."""

    name: str

    def reset(self, first: Observation) -> Observation:
        """Start from the first sample of a run; returns the controller's first observation."""
        ...

    def update(self, sample: Observation) -> Observation:
        """One tick: the backend's sample in, the controller's observation out."""
        ...


def _truth(config: EstimatorConfig, backend: MujocoBackend) -> Estimator:
    return TruthEstimator()


ESTIMATORS: dict[str, Callable[[EstimatorConfig, MujocoBackend], Estimator]] = {
    "truth": _truth,
    "inekf": InekfEstimator,
}


def make_estimator(config: EstimatorConfig, backend: MujocoBackend) -> Estimator:
    """A new estimator ``config.name`` (one of :data:`ESTIMATORS`) for a run on ``backend``."""
    if config.name not in ESTIMATORS:
        raise InvalidParameter("estimator", config.name, " or ".join(repr(k) for k in ESTIMATORS))
    return ESTIMATORS[config.name](config, backend)
