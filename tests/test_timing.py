"""ruckig timing of the path parameter (issue 4)."""

import math
from pathlib import Path

import numpy as np
import pytest

from twin.scene import load_scene
from twin.trajectory.plan import plan_scene


@pytest.fixture(scope="module")
def plan():
    return plan_scene(load_scene(None))


def test_cruise_at_omega_from_A_to_D_minus_delta(plan):
    tm, arc = plan.timing, plan.arc
    omega = math.radians(5.0)
    m = (plan.t >= tm.t_A) & (plan.t < tm.t_stop)
    assert np.all(plan.theta_dot[m] == omega)
    # θ(t_A) = θ0 with θ̇ = ω exactly (state-to-state ruckig target)
    p, v, a = tm.approach.at_time(tm.t_A)
    assert p[0] == pytest.approx(arc.theta0, abs=1e-9) and v[0] == pytest.approx(omega, abs=1e-9)
    assert a[0] == pytest.approx(0.0, abs=1e-9)
    # cruise covers the whole soil contact A → C and ends at θ3 − Δ
    assert tm.stop_distance_rad > 0
    assert arc.theta2 < arc.theta3 - tm.stop_distance_rad
    assert plan.theta_at(tm.t_stop) == pytest.approx(arc.theta3 - tm.stop_distance_rad, abs=1e-9)


def test_rest_at_S_D_E(plan):
    tm = plan.timing
    assert plan.theta[0] == 0.0 and plan.theta_dot[0] == 0.0
    p, v, a = tm.stop.at_time(tm.stop.duration)
    assert tm.theta3 - tm.stop_distance_rad + p[0] == pytest.approx(tm.theta3, abs=1e-12)
    assert v[0] == pytest.approx(0, abs=1e-12) and a[0] == pytest.approx(0, abs=1e-12)
    assert plan.theta[-1] == pytest.approx(plan.arc.theta3)
    assert plan.lift[-1] == pytest.approx(plan.arc.lift, abs=1e-12)
    assert np.abs(plan.qd[-1]).max() < 1e-9
    assert np.all(plan.lift[plan.t < tm.t_D] == 0)


def test_path_parameter_within_its_limits(plan):
    tm = plan.timing
    thdd = np.gradient(plan.theta_dot, plan.t)
    arcpart = plan.t < tm.t_D
    assert np.abs(plan.theta_dot).max() <= tm.arc_limits.velocity * (1 + 1e-12)
    assert np.abs(thdd[arcpart]).max() <= tm.arc_limits.acceleration * 1.01


def test_omega_slower_and_faster():
    for w in (2.0, 10.0):
        p = plan_scene(load_scene(None, [f"dig.omega_deg_s={w}"]))
        m = (p.t >= p.timing.t_A) & (p.t < p.timing.t_stop)
        assert np.allclose(p.theta_dot[m], math.radians(w), rtol=0, atol=0)


def test_no_waypoint_problems():
    """Community ruckig sends waypoint problems to a remote service: no source file of twin sets them."""
    attr = "intermediate" + "_positions"  # spelled in parts so that no file of ours contains the name
    for path in (Path(__file__).parents[1] / "twin").rglob("*.py"):
        assert attr not in path.read_text(), path