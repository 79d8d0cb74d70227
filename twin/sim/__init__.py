"""The closed-loop twin: MuJoCo + soil wrench + controller (issue 5)."""
