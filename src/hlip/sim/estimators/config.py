"""The estimator's node of the config tree (``estimator.*``): which state estimator the loop runs,
and the sensor, contact and filter settings of the ``inekf`` one.

Keys: ``estimator.name`` (``truth`` | ``inekf``; CLI ``--estimator``), ``estimator.sensors.*``
(:class:`~hlip.robots.cassie.sensors.SensorConfig`: ``mode`` ``ideal`` | ``noisy``, CLI
``--sensors``; ``seed``; ``velocity_filter_accel_density``), ``estimator.contact.*``
(:class:`~hlip.robots.cassie.contact.ContactConfig`: ``method`` ``momentum`` (default, the
generalized-momentum observer) | ``spring``, thresholds, observer gain and order) and ``estimator.inekf.*``
(:class:`~hlip.sim.estimators.inekf.InEKFConfig`) and ``estimator.loops`` (how the closed chain
reconstructs the passive joints). ``truth`` reads none of the sub-nodes.
Defaults: the robot's view, ``inekf`` with ``noisy`` sensors (seed 0); ``truth`` / ``ideal`` for comparison
(docs/estimation.md *The defaults*: how they were chosen).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from hlip.errors import InvalidParameter
from hlip.robots.cassie.contact import ContactConfig
from hlip.robots.cassie.sensors import SensorConfig
from hlip.sim.estimators.inekf import InEKFConfig

__all__ = ["EstimatorConfig"]


@dataclass(frozen=True)
class EstimatorConfig:
    """``name``: "inekf" (default: sensors -> closed chain -> contact -> InEKF,
    :class:`~hlip.sim.estimators.cassie_inekf.InekfEstimator`) or "truth" (the simulator's state,
    :class:`~hlip.sim.estimators.TruthEstimator`); ``sensors``, ``contact``, ``inekf``: the settings of
    the former (``sensors.mode`` "noisy" by default); ``loops``: "compliant" (the achilles loops
    stretch under the heel spring's load as the model's soft equalities do, docs/estimation.md
    *Closed chain*) or "rigid" (the robot's rods, for hardware)."""

    name: Literal["truth", "inekf"] = "inekf"
    sensors: SensorConfig = field(default_factory=SensorConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    inekf: InEKFConfig = field(default_factory=InEKFConfig)
    loops: Literal["compliant", "rigid"] = "compliant"

    def __post_init__(self) -> None:
        if self.loops not in ("compliant", "rigid"):
            raise InvalidParameter("estimator.loops", self.loops, "'compliant' or 'rigid'")
