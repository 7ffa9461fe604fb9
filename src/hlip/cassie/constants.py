"""Cassie-specific names and numbers of the MuJoCo Menagerie model (``agility_cassie``), in one place.

Every joint, actuator, site, body and sensor name used by hlip is defined here; other modules
never spell a Cassie name themselves.
"""

from __future__ import annotations

from typing import Final, Literal

__all__ = [
    "ACTUATORS",
    "FLOOR_GEOM",
    "IMU_SITE",
    "KEYFRAME_HOME",
    "LEG_ACTUATED_JOINTS",
    "LEG_JOINTS",
    "MENAGERIE_NAME",
    "PELVIS_BODY",
    "SIDES",
    "Side",
    "body",
    "joint",
]

MENAGERIE_NAME: Final = "agility_cassie"
KEYFRAME_HOME: Final = "home"
PELVIS_BODY: Final = "cassie-pelvis"
IMU_SITE: Final = "imu"
FLOOR_GEOM: Final = "floor"

Side = Literal["left", "right"]
SIDES: Final[tuple[Side, Side]] = ("left", "right")

# Joints of one leg, hip to toe (prefix with the side: "left-hip-roll").
LEG_JOINTS: Final = (
    "hip-roll",
    "hip-yaw",
    "hip-pitch",
    "achilles-rod",  # ball joint (closed loop to the heel spring)
    "knee",
    "shin",  # knee spring, 1500 N m/rad
    "tarsus",  # passive
    "heel-spring",  # 1250 N m/rad
    "foot-crank",  # passive (closed loop to the foot via the plantar rod)
    "plantar-rod",
    "foot",
)
# Actuated joints of one leg, in actuator order (motor gears 25, 25, 16, 16, 50).
LEG_ACTUATED_JOINTS: Final = ("hip-roll", "hip-yaw", "hip-pitch", "knee", "foot")
ACTUATORS: Final = tuple(f"{side}-{j}" for side in SIDES for j in LEG_ACTUATED_JOINTS)

# Bodies of one leg (prefix with the side).
HIP_PITCH_BODY: Final = "hip-pitch"
FOOT_BODY: Final = "foot"
SHIN_BODY: Final = "shin"
TARSUS_BODY: Final = "tarsus"


def joint(side: Side, name: str) -> str:
    """Full joint name, e.g. ``joint("left", "knee") == "left-knee"``."""
    return f"{side}-{name}"


def body(side: Side, name: str) -> str:
    """Full body name, e.g. ``body("right", "foot") == "right-foot"``."""
    return f"{side}-{name}"
