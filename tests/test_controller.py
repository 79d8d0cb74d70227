"""The joint controller: its law lives in the compiled model, and its feedforward holds the planned soil.

τ_ff = rnea(plan) − Jᵀ w_soil(planned pose): checked against Pinocchio's rnea with the planned
wrench as an external force (built here independently, with MuJoCo's kinematics and the frame-A
algebra written out); then a heavy soil (every Table 1 maximum at 4 cm depth, Earth) is followed
within 2 mm without saturating, where the feedforward without the soil sags ~20 mm.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from twin import robot
from twin.scene import load_scene
from twin.sim import simulate
from twin.sim.controller import feedforward, joint_law, soil_stride
from twin.sim.loop import Prepared, prepare
from twin.soil import SoilParams, evaluate

FAST = ["sim.timestep_s=0.004", "dig.omega_deg_s=10"]
HEAVY = ["soil.cohesion_pa=3500", "soil.friction_angle_deg=50", "soil.density_kg_m3=3000",
         "soil.tool_friction_angle_deg=50", "soil.adhesion_pa=5000", "soil.surcharge_kg_m2=100",
         "dig.axis_height_m=0.06"]  # every Table 1 maximum, 4 cm deep


def _fext(pm, pd, q, xfrc_row, p_com):
    """f_ext on the scoop's joint (wrist_3), local frame, from a world wrench about the scoop COM."""
    jid = pm.njoints - 1
    pin.forwardKinematics(pm, pd, q)
    oMj = pd.oMi[jid]
    F, tau_com = xfrc_row[:3], xfrc_row[3:]
    fext = [pin.Force.Zero() for _ in range(pm.njoints)]
    fext[jid] = pin.Force(oMj.rotation.T @ F, oMj.rotation.T @ (tau_com + np.cross(p_com - oMj.translation, F)))
    return fext


def _planned_xfrc(scene, plan, m, k):
    """The soil model at the planned θ_k and h0, at the axis, moved to the scoop COM (MuJoCo kinematics). In
    table mode the controller reads the loop's table, whose column at h0 is the full model on a 0.25° θ grid
    from −1° to max(θ_end, 180°) + 1°, linear between nodes: rebuilt here from two full-model evaluations."""
    params, th, h0 = SoilParams.from_scene(scene), float(plan.theta[k]), float(plan.arc.h0)
    if scene.sim.soil_mode == "table":
        lo, hi = -math.radians(1.0), max(float(plan.arc.theta3), math.pi) + math.radians(1.0)
        grid = np.linspace(lo, hi, math.ceil((hi - lo) / math.radians(0.25)) + 1)
        i = min(int((th - lo) / (grid[1] - grid[0])), grid.size - 2)
        u = (th - grid[i]) / (grid[i + 1] - grid[i])
        sf = evaluate(params, grid[i:i + 2], np.full(2, h0))
        (fx, fz), moment = (1 - u) * sf.F[0] + u * sf.F[1], (1 - u) * sf.M[0] + u * sf.M[1]
    else:
        sf = evaluate(params, np.array([th]), np.array([h0]))
        (fx, fz), moment = sf.F[0], sf.M[0]
    d = mujoco.MjData(m)
    d.qpos[:] = plan.q[k]
    mujoco.mj_kinematics(m, d)
    p_axis, p_com = d.site(robot.SCOOP_AXIS).xpos.copy(), d.body(robot.SCOOP_BODY).xipos.copy()
    R_A = np.asarray(plan.arc.R_A)
    F = fx * R_A[:, 0] + fz * R_A[:, 2]
    return np.concatenate([F, moment * R_A[:, 1] + np.cross(p_axis - p_com, F)]), p_com


@pytest.mark.parametrize("mode", ["table", "open_loop"])
def test_feedforward_is_rnea_with_the_planned_soil_wrench(mode):
    scene = load_scene("scenes/paper-earth.toml", [*FAST, *HEAVY, f"sim.soil_mode={mode}", "sim.soil_every_steps=7",
                                                         "sim.coupling=stepwise"])  # the held loop's stride
    pr = prepare(scene)
    c, plan, pm = pr.controller, pr.plan, pr.pin_model
    pd = pm.createData()
    rigid = feedforward(pm, plan.q, plan.qd, plan.qdd)
    n = plan.q.shape[0]
    # evaluated every 7 samples (the loop's hold, 28 ms ≥ 10 ms) or, for the open loop, which applies its
    # wrench at every step, every 3 (the first multiple of 1 step reaching 10 ms); and the last sample
    stride = 7 if mode == "table" else 3
    assert soil_stride(7 if mode == "table" else 1, plan.dt) == stride
    assert c.soil.index[0] == 0 and (np.diff(c.soil.index[:-1]) == stride).all() and c.soil.index[-1] == n - 1
    worst, scale = 0.0, 0.0
    for i in range(0, len(c.soil.index), 25):
        k = int(c.soil.index[i])
        xfrc, p_com = _planned_xfrc(scene, plan, pr.model, k)
        np.testing.assert_allclose(c.soil.xfrc[i], xfrc, rtol=0, atol=1e-9)
        tau = pin.rnea(pm, pd, plan.q[k], plan.qd[k], plan.qdd[k], _fext(pm, pd, plan.q[k], xfrc, p_com))
        worst = max(worst, np.abs(c.tau_ff[k] - tau).max())
        scale = max(scale, np.abs(c.tau_soil[k]).max())
    assert scale > 5.0  # the soil's part is newton-metres
    assert worst < 1e-9, worst
    # between evaluations: linear, in every mode (the loop's applied wrench is smooth between its own
    # evaluations, twin.sim.forcing, so the feedforward holds no staircase either)
    i = len(c.soil.index) // 2
    k0, k1 = int(c.soil.index[i]), int(c.soil.index[i + 1])
    assert k1 - k0 == stride
    between = c.tau_ff[k0:k1] - rigid[k0:k1]
    w = (np.arange(k0, k1) - k0)[:, None] / (k1 - k0)
    expect = (1 - w) * c.soil.tau[i] + w * c.soil.tau[i + 1]
    np.testing.assert_allclose(between, expect, rtol=0, atol=1e-12)
    np.testing.assert_allclose(c.base, c.tau_ff + c.kp * plan.q + c.kd * plan.qd, rtol=0, atol=1e-9)


def test_soil_stride_is_a_multiple_of_the_hold_reaching_10_ms():
    assert soil_stride(50, 0.001) == 50 and soil_stride(20, 0.0005) == 20  # the paper scenes: every hold exact
    assert soil_stride(1, 0.001) == 10 and soil_stride(1, 0.00025) == 40 and soil_stride(3, 0.001) == 12


def _axis_error_m(res) -> float:
    m, d = res.model, mujoco.MjData(res.model)
    sid = m.site(robot.SCOOP_AXIS).id
    worst = 0.0
    for k in range(0, len(res.t), 5):
        pos = []
        for q in (res.q[k], res.plan.q[k]):
            d.qpos[:] = q
            mujoco.mj_kinematics(m, d)
            pos.append(d.site_xpos[sid].copy())
        worst = max(worst, float(np.linalg.norm(pos[0] - pos[1])))
    return worst


def test_heavy_soil_is_followed_within_2_mm_without_saturation():
    """Every Table 1 maximum at 4 cm depth on Earth: the arm carries it (no joint saturates) and the
    dig axis stays within 2 mm of the plan; without the soil in the feedforward it sags by > 10 mm.
    The logged torques are still Pinocchio's inverse dynamics with the applied wrench."""
    # held 5 steps: the Python loop (data.qacc logged, for the identity) and a held wrench
    scene = load_scene("scenes/paper-earth.toml", [*FAST, *HEAVY, "sim.soil_mode=table", "sim.soil_every_steps=5"])
    pr = prepare(scene)
    res = simulate(scene, prepared=pr)
    assert not res.controller.saturation_counts(res.tau_cmd).any()
    assert np.abs(res.soil[:, 2:4]).max() > 30.0  # a heavy soil: tens of newtons
    assert _axis_error_m(res) < 2e-3
    pm, pd = pr.pin_model, pr.pin_model.createData()
    worst = 0.0
    for k in range(0, len(res.t), 211):
        d = mujoco.MjData(res.model)
        d.qpos[:] = res.q[k]
        mujoco.mj_kinematics(res.model, d)
        fext = _fext(pm, pd, res.q[k], res.xfrc[k], d.body(robot.SCOOP_BODY).xipos.copy())
        worst = max(worst, np.abs(pin.rnea(pm, pd, res.q[k], res.qd[k], res.qacc[k], fext) - res.tau[k]).max())
    assert worst < 1e-8, worst

    c = pr.controller
    rigid_only = dataclasses.replace(c, tau_ff=c.tau_ff - c.tau_soil, base=np.ascontiguousarray(c.base - c.tau_soil))
    sagged = simulate(scene, prepared=Prepared(pr.plan, pr.model, pr.pin_model, rigid_only))
    assert _axis_error_m(sagged) > 10e-3


def test_the_simulated_model_is_build_mj_model_and_carries_the_law():
    scene = load_scene("scenes/paper-mars.toml", [*FAST, "arm.kp_nm_rad=1500", "arm.kd_nms_rad=80"])
    pr = prepare(scene)

    def mjb(m):
        buf = np.zeros(mujoco.mj_sizeModel(m), dtype=np.uint8)
        mujoco.mj_saveModel(m, None, buf)
        return buf.tobytes()

    assert mjb(pr.model) == mjb(robot.build_mj_model(scene))  # nothing patched after compiling
    kp, kd, limit = joint_law(pr.model)
    assert (kp, kd) == (1500.0, 80.0) == (pr.controller.kp, pr.controller.kd)
    np.testing.assert_array_equal(limit, robot.TORQUE_LIMITS_NM)
    np.testing.assert_array_equal(pr.model.actuator_biasprm[:, :3], np.tile([0.0, -1500.0, -80.0], (6, 1)))
    assert pr.model.opt.timestep == 0.004 and pr.model.opt.integrator == robot.INTEGRATORS[scene.sim.integrator]
    assert pr.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET
    # the law in the model is the one the loop relies on: force = ctrl − kp q − kd q̇
    d = mujoco.MjData(pr.model)
    d.qpos[:], d.qvel[:], d.ctrl[:] = pr.plan.q[0] + 0.01, 0.02, pr.controller.base[0]
    mujoco.mj_forward(pr.model, d)
    np.testing.assert_allclose(d.actuator_force, pr.controller.clip(pr.controller.base[0] - kp * d.qpos - kd * d.qvel),
                               rtol=0, atol=1e-9)
    # a model whose actuators are not that law is refused
    spec = robot.build_spec(scene)
    spec.actuators[0].biasprm = [0.0] * 10
    with pytest.raises(ValueError, match="affine"):
        joint_law(spec.compile())


def test_a_run_compiles_once_and_parses_pinocchio_once(monkeypatch):
    calls = {"compile": 0, "pin": 0}
    compile_, parse = mujoco.MjSpec.compile, pin.buildModelFromMJCF

    def counted_compile(self, *a, **k):
        calls["compile"] += 1
        return compile_(self, *a, **k)

    def counted_parse(*a, **k):
        calls["pin"] += 1
        return parse(*a, **k)

    monkeypatch.setattr(mujoco.MjSpec, "compile", counted_compile)
    monkeypatch.setattr(pin, "buildModelFromMJCF", counted_parse)
    scene = load_scene("scenes/paper-earth.toml", [*FAST, "world.gravity_m_s2=9.7"])  # a scene not built before
    pr = prepare(scene)
    assert calls == {"compile": 1, "pin": 1}
    assert pr.pin_model is robot.build_pin_model(scene) and pr.model is robot.build_robot(scene).model
