"""Joint names, limits and the home posture of the UR5 (issue 3).

Position and velocity limits and the torque limits are the URDF's
(example-robot-data ``ur5_robot.urdf``; tests/test_robot_arm.py checks them against
the installed file and the generated MJCF). Acceleration and jerk limits are not in
the URDF: they are design choices for the slow dig (ω ≤ 10°/s) and its approach —
well below what a UR5 can do (its controller allows ~40 rad/s²) so that ruckig
profiles stay smooth and the wrist torques stay far from 28 N·m:

- acceleration 2.0 rad/s² for the three large joints, 4.0 rad/s² for the wrists;
- jerk 20 rad/s³ (large joints), 40 rad/s³ (wrists), i.e. 0.1 s to full acceleration.
"""

from __future__ import annotations

import math

import numpy as np

JOINT_NAMES: tuple[str, ...] = (
    "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
    "wrist_1_joint", "wrist_2_joint", "wrist_3_joint",
)
TORQUE_LIMITS_NM = np.array([150.0, 150.0, 150.0, 28.0, 28.0, 28.0])
VELOCITY_LIMITS_RAD_S = np.array([3.15, 3.15, 3.15, 3.2, 3.2, 3.2])
ACCELERATION_LIMITS_RAD_S2 = np.array([2.0, 2.0, 2.0, 4.0, 4.0, 4.0])
JERK_LIMITS_RAD_S3 = np.array([20.0, 20.0, 20.0, 40.0, 40.0, 40.0])
POSITION_LIMITS_RAD = np.array([
    [-6.28318530718, 6.28318530718],
    [-6.28318530718, 6.28318530718],
    [-3.14159265359, 3.14159265359],
    [-6.28318530718, 6.28318530718],
    [-6.28318530718, 6.28318530718],
    [-6.28318530718, 6.28318530718],
])
#: The ``home`` keyframe of models/ur5_arm.xml (scripts/make_arm.py HOME_Q).
HOME_Q = np.array([0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0])

for _a in (TORQUE_LIMITS_NM, VELOCITY_LIMITS_RAD_S, ACCELERATION_LIMITS_RAD_S2, JERK_LIMITS_RAD_S3, POSITION_LIMITS_RAD, HOME_Q):
    _a.setflags(write=False)
