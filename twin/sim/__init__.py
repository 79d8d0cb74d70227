"""The closed-loop twin (issue 5): soil wrench every step, F/T stream, joint torques, rerun.

`simulate(scene)` runs the loop (twin.sim.loop); `run_command` is `twin run` (twin.sim.command).
"""

from twin.sim.loop import LoopResult, simulate

__all__ = ["LoopResult", "simulate"]
