"""The estimator's node of the config tree (``estimator.*``): which state estimator the loop runs."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["EstimatorConfig"]


@dataclass(frozen=True)
class EstimatorConfig:
    """``name``: "truth" (the simulator's pelvis velocity, :class:`~hlip.sim.estimators.TruthEstimator`)."""

    name: Literal["truth"] = "truth"
