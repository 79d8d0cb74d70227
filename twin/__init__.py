"""twin: a digital twin of a robot arm digging Martian soil with a sampling scoop.

Packages, one concept each:
  twin.scene       scene TOML → frozen dataclasses (interfaces.md)
  twin.soil        the seed's analytical soil–scoop force model (soil_model.md)
  twin.robot       the arm + F/T sensor + scoop as one MJCF, for MuJoCo and Pinocchio
  twin.trajectory  the S–A–B–C–D–E arc: Pinocchio IK and ruckig timing
  twin.sim         the closed-loop twin: MuJoCo + soil wrench + controller
  twin.outputs     CSV, JSON, rerun and plots, written whole or not at all
"""

__version__ = "0.1.0"
