"""The robot: UR5 arm, F/T sensor and scoop, one MJCF for MuJoCo and Pinocchio (issue 3).

Composition API (docs/architecture.md, docs/model.md). Frames (MuJoCo sites and
Pinocchio frames alike): ``scoop_axis`` (centre of the bottom arc; frame A at θ = 0,
pose ``(axis_origin, R_A · R_y(−θ))`` during the dig), ``scoop_tip``, ``scoop_com``,
``ft_site`` (the sensor's measuring face).
"""

from twin.robot.compose import (
    FLANGE_BODY, FT_SITE, SCOOP_AXIS, SCOOP_BODY, SCOOP_COM, SCOOP_TIP, SENSOR_BODY,
    axis_placement, build_mj_model, build_pin_model, build_spec, headless_xml,
)
from twin.robot.limits import (
    ACCELERATION_LIMITS_RAD_S2, HOME_Q, JERK_LIMITS_RAD_S3, JOINT_NAMES, POSITION_LIMITS_RAD,
    TORQUE_LIMITS_NM, VELOCITY_LIMITS_RAD_S,
)
from twin.robot.scoop import BRACKET_OFFSET_M, ScoopGeometry
from twin.robot.sensor import SENSOR_MASS_KG, read_ft

__all__ = [
    "JOINT_NAMES", "TORQUE_LIMITS_NM", "VELOCITY_LIMITS_RAD_S", "ACCELERATION_LIMITS_RAD_S2",
    "JERK_LIMITS_RAD_S3", "POSITION_LIMITS_RAD", "HOME_Q",
    "SCOOP_AXIS", "SCOOP_TIP", "SCOOP_COM", "FT_SITE", "SCOOP_BODY", "SENSOR_BODY", "FLANGE_BODY",
    "build_spec", "build_mj_model", "build_pin_model", "headless_xml", "axis_placement",
    "ScoopGeometry", "BRACKET_OFFSET_M", "SENSOR_MASS_KG", "read_ft",
]
