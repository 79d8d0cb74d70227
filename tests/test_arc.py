"""Arc geometry and stage angles (issue 4; spec soil_model.md §1–2)."""

import math

import numpy as np
import pytest

from twin.scene import Arm, Dig, Scene, SceneError, load_scene
from twin.trajectory.arc import DEFAULT_AXIS_ORIGIN_M, arc_from_scene, rot_y


def test_stage_angles_default():
    arc = arc_from_scene(load_scene(None))
    bs = math.acos(0.07 / 0.1)
    assert arc.theta0 == pytest.approx(math.pi / 2 - bs)
    assert arc.theta1 == pytest.approx(math.pi / 2)
    assert arc.theta2 == pytest.approx(math.pi / 2 + bs)
    assert arc.theta3 == pytest.approx(math.pi)
    assert arc.lift == pytest.approx(0.1)
    # tip on the soil surface z_A = -h0 at A and C, at depth r - h0 below it at B
    for th, z in ((arc.theta0, -0.07), (arc.theta2, -0.07), (arc.theta1, -0.1)):
        assert arc.tip_in_A(th)[1] == pytest.approx(z)
    assert arc.tip_in_A(0.0) == pytest.approx([-0.1, 0.0])


def test_stage_of():
    arc = arc_from_scene(load_scene(None))
    th = np.array([0.0, arc.theta0 + 1e-6, arc.theta1 + 1e-6, arc.theta2 + 1e-6, arc.theta3, arc.theta3])
    st = arc.stage_of(th, lift=[0, 0, 0, 0, 0, 0.01])
    assert list(st) == ["S-A", "A-B", "B-C", "C-D", "C-D", "D-E"]


def test_pose_convention_and_tip():
    arc = arc_from_scene(load_scene(None, ["arm.axis_yaw_deg=30"]))
    x, y, z = arc.R_A.T
    assert z == pytest.approx([0, 0, 1]) and x[2] == pytest.approx(0)
    assert np.cross(z, x) == pytest.approx(y)
    assert arc.axis_origin == pytest.approx(
        np.array([[math.cos(math.radians(30)), -math.sin(math.radians(30)), 0],
                  [math.sin(math.radians(30)), math.cos(math.radians(30)), 0], [0, 0, 1]]) @ DEFAULT_AXIS_ORIGIN_M)
    th = 0.7
    p, R = arc.scoop_axis_pose(th)
    assert R == pytest.approx(arc.R_A @ rot_y(-th))
    # the tip (−r, 0, 0) at θ = 0 in the scoop frame is carried by R onto r(−sin β, −cos β) in A
    tip = p + R @ np.array([-arc.r, 0, 0])
    assert tip == pytest.approx(arc.tip_world(th))
    pl, Rl = arc.lift_pose(0.05)
    assert pl - arc.scoop_axis_pose(arc.theta3)[0] == pytest.approx([0, 0, 0.05])


def test_axis_origin_override():
    arc = arc_from_scene(load_scene(None, ["arm.axis_origin_m=[0.4, 0.1, -0.2]"]))
    assert arc.axis_origin == pytest.approx([0.4, 0.1, -0.2])


def test_no_dig_when_h0_at_least_r():
    with pytest.raises(SceneError, match=r"dig.axis_height_m = 0.12: allowed is \(0, dig.radius_m = 0.1\).*no dig"):
        arc_from_scene(load_scene(None, ["dig.axis_height_m=0.12"]))
    with pytest.raises(SceneError, match="no dig"):
        arc_from_scene(load_scene(None, ["dig.axis_height_m=0.1"]))


def test_theta_end_beyond_pi():
    scene = Scene(dig=Dig(theta_end_deg=200.0))  # bypasses the loader's range check
    with pytest.raises(SceneError, match=r"dig.theta_end_deg = 200: allowed is .*180\]"):
        arc_from_scene(scene)


def test_theta_end_before_entry():
    with pytest.raises(SceneError, match=r"dig.theta_end_deg = 30: allowed is .*must pass the soil entry"):
        arc_from_scene(load_scene(None, ["dig.theta_end_deg=30"]))


def test_bad_axis_origin():
    with pytest.raises(SceneError, match="arm.axis_origin_m"):
        arc_from_scene(Scene(arm=Arm(axis_origin_m=(0.1, 0.2))))
