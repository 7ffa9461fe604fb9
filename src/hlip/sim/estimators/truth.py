"""The simulator-truth estimator: the controller sees the backend's sample as it is.

The MuJoCo backend reports the joint encoders, the IMU (pelvis quaternion, gyro) and the pelvis
linear velocity from the simulator state (``qvel[0:3]``, what a real robot would estimate); this
estimator passes all of it through. A real estimator (e.g. an invariant EKF on the IMU and leg
kinematics) replaces ``v_pelvis_in_world_m_s`` with its estimate.
"""

from __future__ import annotations

from hlip.robots.observation import Observation

__all__ = ["TruthEstimator"]


class TruthEstimator:
    """Pass-through: the simulator's pelvis velocity is the estimate."""

    name = "truth"

    def reset(self, first: Observation) -> Observation:
        """The first sample, unchanged."""
        return first

    def update(self, sample: Observation) -> Observation:
        """The sample, unchanged."""
        return sample
