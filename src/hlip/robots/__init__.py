"""Robot specs: the one place that knows a robot (names, points, loops, springs, actuators, sensors,
output set, limits, model loading, compiled kinematics). Today: :mod:`hlip.robots.cassie`.

:mod:`hlip.robots.observation` holds the robot-agnostic sensor sample and torque command types.
"""
