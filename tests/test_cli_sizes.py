"""Size guards through the real CLI: a command that would write or hold more than --max-output-gb stops with
exit 2 before it starts, naming the estimate and how to go on (twin.outputs.guard)."""

import os
import re

import pytest
from twin_cli import EARTH, FAST, error_line, twin


def _estimate_gb(line: str) -> tuple[float, float]:
    m = re.search(r"write about ([\d.]+) (GB|MB) and hold about ([\d.]+) (GB|MB)", line)
    assert m, line
    scale = {"GB": 1.0, "MB": 1e-3}
    return float(m[1]) * scale[m[2]], float(m[3]) * scale[m[4]]


@pytest.mark.parametrize("args, words", [
    (["forces", EARTH, "--out", "f.csv", "--step-deg", "1e-6"], ["180,000,002 rows", "--step-deg"]),
    (["run", EARTH, "--out", "out", "--set", "sim.timestep_s=1e-5", "--no-progress"], ["steps of 1e-05 s", "sim.timestep_s"]),
    (["plan", EARTH, "--out", "out", "--step-s", "1e-5", "--set", "dig.omega_deg_s=1"], ["samples of 1e-05 s", "--step-s"]),
])
def test_a_runaway_size_stops_before_it_starts(tmp_path, args, words):
    line = error_line(twin(*args, cwd=tmp_path))
    for w in words + ["above the limit of 2 GB", "--max-output-gb"]:
        assert w in line, (w, line)
    written, held = _estimate_gb(line)
    assert max(written, held) > 2
    go_on = float(re.search(r"pass --max-output-gb ([\d.]+)", line)[1])
    assert go_on >= max(written, held)  # the flag it suggests would let it start
    assert os.listdir(tmp_path) == []


def test_the_issue_cases_estimate_what_was_seen():
    """`sim.timestep_s=1e-5` on the default scene: 3.84 M steps. Measured per step on the relaxation coupling
    (`twin run … --set dig.omega_deg_s=10 --set sim.timestep_s=1e-4 --max-output-gb inf`, 204 707 steps):
    1.02 kB written (209 MB) and a peak RSS of 1.36 GB, 5.4–6.7 kB a step held, so 3.9 GB written and 21–26 GB
    held here; the estimate may be high (it is a limit), not low. (The stepped loop of the issue took 9 GB and
    wrote 1.3 GB: soil.csv then had a row every 20 steps, now every step is an evaluated row.)"""
    line = error_line(twin("run", EARTH, "--out", "/tmp/never-made", "--set", "sim.timestep_s=1e-5"))
    written, held = _estimate_gb(line)
    assert 3.0 < written < 5.5 and 20.0 < held < 35.0, line


def test_the_limit_is_the_flag(tmp_path):
    """--step-deg 0.01 (18 002 rows, about 76 MB held) passes the default and is refused under 0.05 GB."""
    line = error_line(twin("forces", EARTH, "--out", "f.csv", "--step-deg", "0.01", "--max-output-gb", "0.05",
                           cwd=tmp_path))
    assert "above the limit of 0.05 GB" in line and os.listdir(tmp_path) == []
    p = twin("forces", EARTH, "--out", "f.csv", "--step-deg", "0.01", cwd=tmp_path)
    assert p.returncode == 0 and os.listdir(tmp_path) == ["f.csv"]
    line = error_line(twin("run", EARTH, "--out", "r", *FAST, "--max-output-gb", "0.001", cwd=tmp_path))
    assert "twin run would write about" in line and os.listdir(tmp_path) == ["f.csv"]


@pytest.mark.parametrize("value", ["0", "-1", "nan", "-inf"])
def test_bad_limit(tmp_path, value):
    line = error_line(twin("forces", EARTH, "--out", "f.csv", f"--max-output-gb={value}", cwd=tmp_path))
    assert "--max-output-gb" in line and "allowed is a number > 0" in line and os.listdir(tmp_path) == []
