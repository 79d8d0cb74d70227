"""Regenerate the committed plans trajectories/paper-earth/ and trajectories/paper-mars/ (issue 4).

    /work/venv/bin/python scripts/make_plans.py

Each directory gets plan.csv, plan.json and plan.png from ``twin plan`` of
scenes/paper-earth.toml and scenes/paper-mars.toml. tests/test_trajectory.py checks
that they are current (same scene hash, CSV within its printed precision).
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PLANS = {"paper-earth": ROOT / "scenes" / "paper-earth.toml", "paper-mars": ROOT / "scenes" / "paper-mars.toml"}


def main() -> int:
    from twin.scene import load_scene
    from twin.trajectory.command import plan_command

    for name, path in PLANS.items():
        scene = load_scene(path)
        out = ROOT / "trajectories" / name
        plan_command(scene, out)
        print(f"{name}: {out.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
