"""What made a result: the machine and the package versions (recorded in plans and benchmarks)."""

from __future__ import annotations

import os
import platform
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

PACKAGES = ("mujoco", "pin", "ruckig", "numpy", "scipy")


def versions(packages: tuple[str, ...] = PACKAGES) -> dict[str, str]:
    """Installed versions of the packages a result depends on ("unknown" when missing)."""
    out = {}
    for dist in packages:
        try:
            out[dist] = version(dist)
        except PackageNotFoundError:
            out[dist] = "unknown"
    return out


def machine() -> str:
    """One line: CPU model, core count, Python and the main packages."""
    cpu = platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    v = versions()
    return (f"{cpu} ({os.cpu_count()} cores), Python {platform.python_version()}, "
            f"numpy {v['numpy']}, mujoco {v['mujoco']}, pin {v['pin']}")
