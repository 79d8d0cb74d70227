"""The two failures a user sees: a bad scene or argument (exit 2) and a failed run (exit 1)."""

from twin.scene import SceneError, SceneWarning


class RunError(RuntimeError):
    """A run failed (unreachable arc, diverged simulation): exit status 1, one line on stderr."""


__all__ = ["RunError", "SceneError", "SceneWarning"]
