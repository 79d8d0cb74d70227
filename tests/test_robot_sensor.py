"""The F/T sensor reads the scoop's weight and external loads, with a real sensor's sign."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import twin.robot as R
from twin.robot.scoop import ScoopGeometry
from twin.scene import Scene

TOL = 1e-9


@pytest.fixture(scope="module")
def model():
    scene = Scene()
    return scene, R.build_mj_model(scene)


def _hold_still(m, d, q):
    """Arm at rest at q, held by its own actuators: ctrl = holding torque + kp q (the affine law
    ctrl − kp q − kd q̇ then applies the gravity compensation minus Jᵀ W), so qacc = 0."""
    d.qpos[:], d.qvel[:] = q, 0.0
    d.qfrc_applied[:] = 0
    mujoco.mj_forward(m, d)
    hold = d.qfrc_bias - d.qfrc_passive
    # the external wrench is in the bias-free forward pass: add J^T W to the holding torque
    scoop = m.body(R.SCOOP_BODY).id
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacBodyCom(m, d, jp, jr, scoop)
    hold -= jp.T @ d.xfrc_applied[scoop, :3] + jr.T @ d.xfrc_applied[scoop, 3:]
    assert (np.abs(hold) < R.TORQUE_LIMITS_NM).all()
    d.ctrl[:] = hold - m.actuator_biasprm[:, 1] * q
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.actuator_force, hold, rtol=0, atol=1e-9)
    np.testing.assert_allclose(d.qacc, 0.0, atol=1e-9)


def _expected(m, d, f_world, tau_com_world):
    """Wrench (force, torque about the site) on the sensor at ft_site, in the site frame."""
    scoop = m.body(R.SCOOP_BODY).id
    p, rot = d.site(R.FT_SITE).xpos, d.site(R.FT_SITE).xmat.reshape(3, 3)
    c = d.xipos[scoop]
    return np.concatenate([rot.T @ f_world, rot.T @ (tau_com_world + np.cross(c - p, f_world))])


@pytest.mark.parametrize("q", [R.HOME_Q, np.array([0.4, -1.2, 1.9, -0.3, 1.1, 2.5]), np.array([-2.0, -0.5, -1.0, 2.0, -0.7, -1.3])])
def test_static_reading_is_the_scoop_weight(model, q):
    scene, m = model
    d = mujoco.MjData(m)
    _hold_still(m, d, q)
    mass = m.body(R.SCOOP_BODY).mass[0]
    assert mass == pytest.approx(ScoopGeometry.from_scene(scene).mass_props_body().mass, rel=1e-12)
    weight = np.array([0.0, 0.0, -mass * scene.world.gravity_m_s2])
    ft = R.read_ft(m, d)
    np.testing.assert_allclose(ft, _expected(m, d, weight, np.zeros(3)), rtol=0, atol=TOL)
    # the sensor's own mass is above the measuring face: it is not in the reading
    assert np.linalg.norm(ft[:3]) == pytest.approx(mass * scene.world.gravity_m_s2, rel=1e-12)


def test_reading_changes_by_the_external_wrench_moved_to_the_site(model):
    _, m = model
    d = mujoco.MjData(m)
    q = np.array([0.4, -1.2, 1.9, -0.3, 1.1, 2.5])
    _hold_still(m, d, q)
    before = R.read_ft(m, d)
    rng = np.random.default_rng(11)
    f, tau = rng.normal(0, 30, 3), rng.normal(0, 3, 3)
    d.xfrc_applied[m.body(R.SCOOP_BODY).id] = np.concatenate([f, tau])
    _hold_still(m, d, q)
    after = R.read_ft(m, d)
    np.testing.assert_allclose(after - before, _expected(m, d, f, tau), rtol=0, atol=TOL)


def test_mj_inverse_gives_the_same_reading(model):
    """Held still by mj_inverse (qacc = 0) the sensors read the same static load."""
    scene, m = model
    d = mujoco.MjData(m)
    d.qpos[:] = R.HOME_Q
    d.qvel[:], d.qacc[:] = 0.0, 0.0
    mujoco.mj_inverse(m, d)
    mass = m.body(R.SCOOP_BODY).mass[0]
    weight = np.array([0.0, 0.0, -mass * scene.world.gravity_m_s2])
    np.testing.assert_allclose(R.read_ft(m, d), _expected(m, d, weight, np.zeros(3)), rtol=0, atol=TOL)


def test_read_ft_uses_the_sensor_addresses_not_the_sensordata_layout():
    """Sensors added before and after the F/T pair move its values in sensordata; read_ft and
    ft_from_sensordata still return them (and the rollout-style rows give the same)."""
    scene = Scene()
    spec = R.build_spec(scene)
    for s in list(spec.sensors):  # re-add the F/T pair after a new first sensor
        spec.delete(s)
    spec.add_sensor(name="pos_first", type=mujoco.mjtSensor.mjSENS_JOINTPOS, objtype=mujoco.mjtObj.mjOBJ_JOINT,
                    objname=R.JOINT_NAMES[1])
    for name, kind in (("ft_force", mujoco.mjtSensor.mjSENS_FORCE), ("ft_torque", mujoco.mjtSensor.mjSENS_TORQUE)):
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=R.FT_SITE)
    spec.add_sensor(name="acc_last", type=mujoco.mjtSensor.mjSENS_ACCELEROMETER, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname=R.SCOOP_TIP)
    m_plain = R.build_mj_model(scene)
    m = spec.compile()
    n_pose = sum(m_plain.sensor(name).dim[0] for name, _, _ in R.POSE_SENSORS)  # deleted above, not re-added
    assert m.nsensordata == m_plain.nsensordata - n_pose + 4
    assert m.sensor("ft_force").adr[0] == 1 and m_plain.sensor("ft_force").adr[0] == 0
    assert (R.ft_columns(m) == R.ft_columns(m_plain) + 1).all()
    d, dp = mujoco.MjData(m), mujoco.MjData(m_plain)
    for dd, mm in ((d, m), (dp, m_plain)):
        _hold_still(mm, dd, np.array([0.4, -1.2, 1.9, -0.3, 1.1, 2.5]))
    np.testing.assert_array_equal(R.read_ft(m, d), R.read_ft(m_plain, dp))
    assert np.abs(R.read_ft(m, d)).max() > 0.1
    rows = np.vstack([d.sensordata, 2 * d.sensordata])
    np.testing.assert_array_equal(R.ft_from_sensordata(m, rows), np.vstack([R.read_ft(m, d), 2 * R.read_ft(m, d)]))
    with pytest.raises(ValueError, match="columns"):
        R.ft_from_sensordata(m, rows[:, :-1])


def test_read_ft_without_sensors_is_a_clear_error():
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body></worldbody></mujoco>")
    with pytest.raises(ValueError, match="no ft_force"):
        R.read_ft(m, mujoco.MjData(m))
