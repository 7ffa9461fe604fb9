"""Cassie-specific names and numbers of the MuJoCo Menagerie model (``agility_cassie``), in one place.

Every joint, actuator, site, body and sensor name used by hlip is defined here; other modules
never spell a Cassie name themselves.
"""

from __future__ import annotations

from typing import Final, Literal

__all__ = [
    "ACTUATORS",
    "FLOOR_GEOM",
    "FOOT_BODY",
    "FOOT_CAPSULE_HALF_LENGTH_M",
    "FOOT_CAPSULE_RADIUS_M",
    "FOOT_JOINT",
    "HIP_HALF_WIDTH_M",
    "HIP_PITCH_BODY",
    "HIP_PITCH_JOINT",
    "HIP_YAW_JOINT",
    "IMU_SITE",
    "KEYFRAME_HOME",
    "LEG_ACTUATED_JOINTS",
    "LEG_JOINTS",
    "LOOP_BODIES",
    "MENAGERIE_NAME",
    "PELVIS_BODY",
    "SENSOR_PELVIS_ACCEL",
    "SENSOR_PELVIS_GYRO",
    "SENSOR_PELVIS_QUAT",
    "SHIN_BODY",
    "SIDES",
    "SPRING_JOINTS",
    "TARSUS_BODY",
    "Side",
    "body",
    "foot_collision_geom",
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


# Passive compliant joints of one leg (the springs, with the model's stiffness in the comment).
SPRING_JOINTS: Final = ("shin", "heel-spring")  # 1500 N m/rad, 1250 N m/rad
# Bodies closed by the `connect` equalities, (body1, body2) per loop, per side.
LOOP_BODIES: Final = (("plantar-rod", "foot"), ("achilles-rod", "heel-spring"))
HIP_PITCH_JOINT: Final = "hip-pitch"  # leg length is measured from this joint's anchor
FOOT_JOINT: Final = "foot"
HIP_YAW_JOINT: Final = "hip-yaw"
FOOT_CAPSULE_HALF_LENGTH_M: Final = 0.08  # toe/heel sphere centres are +-0.08 m along the capsule axis
FOOT_CAPSULE_RADIUS_M: Final = 0.02
HIP_HALF_WIDTH_M: Final = 0.135  # lateral offset of each hip-roll joint from the pelvis origin
# Sensor names used by the backend (IMU).
SENSOR_PELVIS_QUAT: Final = "pelvis-orientation"
SENSOR_PELVIS_GYRO: Final = "pelvis-angular-velocity"
SENSOR_PELVIS_ACCEL: Final = "pelvis-linear-acceleration"


def foot_collision_geom(model: object, side: Side) -> int:
    """Id of the collision capsule of ``side``'s foot (the only colliding geom of the foot body)."""
    import mujoco

    m: mujoco.MjModel = model
    bid = m.body(body(side, FOOT_BODY)).id
    for g in range(m.ngeom):
        if m.geom_bodyid[g] == bid and m.geom_contype[g] != 0:
            return g
    raise LookupError(f"no collision geom on {body(side, FOOT_BODY)!r}")
