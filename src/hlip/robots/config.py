"""The robot's node of the config tree (``robot.*``): which robot spec and which model file.

Keys: ``robot.name`` ("cassie", the one spec today: :mod:`hlip.robots.cassie`) and ``robot.model``
(an MJCF path replacing the robot's shipped model; none: the Menagerie model).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["RobotConfig"]


@dataclass(frozen=True)
class RobotConfig:
    """Robot selection: ``name`` (the spec) and ``model`` (MJCF path; None: the shipped model)."""

    name: Literal["cassie"] = "cassie"
    model: str | None = None
