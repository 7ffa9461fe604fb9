"""State estimators: the seam between the backend's sensor sample and what the controller sees.

An :class:`Estimator` turns the backend's :class:`~hlip.robots.observation.Observation` into the
observation the controller runs on (same type, the estimated fields filled in). ``truth``
(:class:`TruthEstimator`, the default) passes the simulator's pelvis velocity through unchanged.
Chosen by name (config key ``estimator.name``); to add one: a module here, a line in
:data:`ESTIMATORS`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from hlip.errors import InvalidParameter
from hlip.robots.observation import Observation
from hlip.sim.estimators.truth import TruthEstimator

__all__ = ["ESTIMATORS", "Estimator", "TruthEstimator", "make_estimator"]


class Estimator(Protocol):
    """Per-tick state estimation: ``update(sample) -> observation for the controller``."""

    name: str

    def reset(self, first: Observation) -> Observation:
        """Start from the first sample of a run; returns the controller's first observation."""
        ...

    def update(self, sample: Observation) -> Observation:
        """One tick: the backend's sample in, the controller's observation out."""
        ...


ESTIMATORS: dict[str, Callable[[], Estimator]] = {"truth": TruthEstimator}


def make_estimator(name: str = "truth") -> Estimator:
    """A new estimator ``name`` (one of :data:`ESTIMATORS`)."""
    if name not in ESTIMATORS:
        raise InvalidParameter("estimator", name, " or ".join(repr(k) for k in ESTIMATORS))
    return ESTIMATORS[name]()
