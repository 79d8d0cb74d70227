"""Two real `twin` processes aimed at one output: the second stops at once (exit 2) naming the first's pid,
and the lock goes with the first (twin.outputs.lock)."""

import os
import signal

from twin_cli import EARTH, FAST, error_line, snapshot, start, twin, wait_for

SLOW = [*FAST, "--set", "sim.soil_mode=closed_loop", "--set", "sim.soil_every_steps=1",
        "--set", "sim.coupling=stepwise"]  # every step in Python: a run long enough to overlap


def test_a_second_command_on_the_same_directory_stops_naming_the_first(tmp_path):
    out = tmp_path / "out"
    first = start("run", EARTH, "--out", str(out), *SLOW, "--no-progress", "--no-rerun")
    try:
        wait_for(lambda: (tmp_path / ".out.lock").exists() or first.poll() is not None, what="the first run's lock")
        for command in ("run", "plan"):
            line = error_line(twin(command, EARTH, "--out", str(out), *FAST))
            assert f"pid {first.pid}, twin run" in line and "another twin command is writing it" in line, line
        assert first.poll() is None  # the first was not disturbed
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=120)
    finally:
        first.kill()
    assert first.returncode == 143
    assert os.listdir(tmp_path) == []  # no set, no stage, no lock
    # the lock went with the first: the next command takes the directory
    p = twin("plan", EARTH, "--out", str(out), *FAST)
    assert p.returncode == 0, p.stderr
    assert sorted(snapshot(tmp_path)) == ["out", "out/.twin-set.json", "out/plan.csv", "out/plan.json", "out/plan.png"]
