"""SIGINT and SIGTERM sent to a real `twin run` in its simulation loop: one line, exit 130 / 143, the earlier
set in DIR untouched, nothing temporary left beside it (twin.outputs.signals, twin.outputs.runset)."""

import os
import shutil
import signal

import pytest
from twin_cli import (
    EARTH,
    FAST,
    cpu_seconds,
    error_line,
    snapshot,
    start,
    twin,
    wait_for,
)

#: The full soil model every step in the Python loop: about 20 s of loop on this machine, so a signal sent
#: once the process has used 5 s of CPU (imports and planning take about 3.5 s) lands in the loop.
SLOW = [*FAST, "--set", "sim.soil_mode=closed_loop", "--set", "sim.soil_every_steps=1",
        "--set", "sim.coupling=stepwise"]  # every step in Python: a run long enough to signal
IN_THE_LOOP_CPU_S = 5.0


@pytest.fixture(scope="module")
def earlier(tmp_path_factory):
    d = tmp_path_factory.mktemp("earlier") / "out"
    p = twin("run", EARTH, "--out", str(d), *FAST, "--no-progress")
    assert p.returncode == 0, p.stderr
    return d


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_in_the_loop_leaves_the_earlier_set(tmp_path, earlier, sig, status):
    out = tmp_path / "out"
    shutil.copytree(earlier, out)
    before = snapshot(tmp_path)
    assert {f"out/{n}" for n in ("ft.csv", "joints.csv", "soil.csv", "summary.json", "run.rrd", ".twin-set.json")} <= set(before)
    p = start("run", EARTH, "--out", str(out), *SLOW, "--no-progress", "--no-rerun")
    try:
        wait_for(lambda: cpu_seconds(p.pid) > IN_THE_LOOP_CPU_S or p.poll() is not None, what="the loop")
        assert p.poll() is None, p.communicate()
        staged = [q.name for q in tmp_path.iterdir() if q.name.endswith(".part")]
        assert len(staged) == 1 and (tmp_path / ".out.lock").exists()  # being staged beside DIR, locked
        p.send_signal(sig)
        _, err = p.communicate(timeout=120)
    finally:
        p.kill()
    assert error_line((p.returncode, err), status) == f"twin: interrupted by {sig.name}; outputs left as they were"
    assert snapshot(tmp_path) == before  # the earlier set byte for byte; no .part, no .lock


def test_a_new_set_leaves_nothing_of_the_earlier_one(tmp_path, earlier):
    """The issue's case: a run with --no-rerun over a run with a recording used to keep the old run.rrd."""
    out = tmp_path / "out"
    shutil.copytree(earlier, out)
    p = twin("run", EARTH, "--out", str(out), *FAST, "--set", "dig.lift_m=0.05", "--no-progress", "--no-rerun")
    assert p.returncode == 0, p.stderr
    assert sorted(os.listdir(tmp_path)) == ["out"]
    assert sorted(os.listdir(out)) == [".twin-set.json", "ft.csv", "ft.png", "joints.csv", "soil.csv",
                                       "summary.json", "torques.png"]
    old, new = snapshot(earlier), snapshot(out)
    assert all(new[n] != old[n] for n in ("ft.csv", "joints.csv", "soil.csv", "summary.json"))  # all of the new run


def test_after_a_kill_the_earlier_set_is_whole_and_the_next_command_clears_the_leftovers(tmp_path, earlier):
    """SIGKILL cannot be caught: the staged set and the lock file stay beside DIR, DIR itself is untouched, and
    the next command on DIR (the kernel dropped the lock with the process) removes them."""
    out = tmp_path / "out"
    shutil.copytree(earlier, out)
    before = snapshot(out)
    p = start("run", EARTH, "--out", str(out), *SLOW, "--no-progress", "--no-rerun")
    try:
        wait_for(lambda: any(q.name.endswith(".part") for q in tmp_path.iterdir()) or p.poll() is not None,
                 what="the staging directory")
        p.send_signal(signal.SIGKILL)
        p.communicate(timeout=60)
    finally:
        p.kill()
    assert snapshot(out) == before
    assert len(os.listdir(tmp_path)) == 3  # out, .out.XXXXXXXX.part, .out.lock
    q = twin("plan", EARTH, "--out", str(out), *FAST)
    assert q.returncode == 0, q.stderr
    assert os.listdir(tmp_path) == ["out"] and sorted(os.listdir(out)) == [".twin-set.json", "plan.csv", "plan.json",
                                                                          "plan.png"]
