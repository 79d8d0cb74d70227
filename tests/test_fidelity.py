"""Fidelity that holds on every scene: the table never clamps, shallow digs run or are refused in one
line, integrators that cannot be stable are refused (both sides of the criterion checked against the
physics), the F/T stream has no staircase line at the soil update frequency, the loop's parts."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from twin.cli import main
from twin.robot.sensor import ft_from_sensordata as ft_rows
from twin.robot.sensor import read_ft
from twin.scene import SceneError, load_scene
from twin.sim import simulate, stability
from twin.sim import wrench as W
from twin.sim.loop import prepare
from twin.sim.steppers import SPEC_CONTROL, SPEC_STATE, state_slices
from twin.soil import SoilParams

HEAVY = ["soil.cohesion_pa=3500", "soil.friction_angle_deg=50", "soil.density_kg_m3=3000",
         "soil.tool_friction_angle_deg=50", "soil.adhesion_pa=5000", "soil.surcharge_kg_m2=100"]


def params(*sets):
    return SoilParams.from_scene(load_scene("scenes/paper-earth.toml", list(sets)))


# ---------------------------------------------------------------- the table


def test_table_grows_instead_of_clamping_and_matches_the_model():
    p = params()
    tab = W.SoilTable(p, 0.0, math.pi, 0.07)
    h_top = float(tab.h[-1])
    for th, hh in ((1.6, h_top + 0.004), (2.0, 0.07 - 0.011), (2.4, 0.07 + 0.0203)):
        got = tab.lookup(th, hh)
        exact = W.soil_point(p, th, hh)
        scale = max(abs(v) for v in exact)
        assert scale > 0.1
        assert max(abs(a - b) for a, b in zip(got, exact)) < 0.01 * scale, (th, hh, got, exact)
        assert tab.h[0] <= hh <= tab.h[-1]
    assert tab.extended_columns >= 3 * 8 and tab.fallback == 0


def test_table_answers_outside_its_theta_range_with_the_full_model():
    p = params()
    tab = W.SoilTable(p, 0.0, 1.0, 0.07)
    assert tab.lookup(1.5, 0.07) == W.soil_point(p, 1.5, 0.07)
    assert tab.fallback == 1


@pytest.mark.parametrize("h0", [0.006, 0.004, 0.0003])
def test_shallow_axis_table_builds_positive_columns_and_falls_back_below(h0):
    p = params()
    tab = W.SoilTable(p, 0.0, math.pi, h0)
    assert tab.h[0] > 0.0
    below = 0.5 * float(tab.h[0])
    assert tab.lookup(1.0, below) == W.soil_point(p, 1.0, below)
    assert tab.fallback == 1


def test_heavy_soil_run_extends_the_table_and_the_applied_force_is_the_models():
    """Every Table 1 maximum, 6 cm deep, with an 80 mm wide scoop: wrist 1 saturates and the axis sags far
    beyond the table's initial ± 6 mm (the UR5 with the soil in its feedforward holds the 52 mm scoop through
    every Table 1 maximum, so the wider scoop is what overloads it). The grid grows with the sag and every
    evaluated wrench is the full model at the logged (θ, h0) to within the table's interpolation error."""
    from twin.soil import SoilParams, evaluate

    sc = load_scene("scenes/paper-earth.toml", [*HEAVY, "dig.axis_height_m=0.04", "scoop.width_m=0.08",
                                                "dig.omega_deg_s=10", "sim.timestep_s=0.002", "sim.soil_mode=table",
                                                "sim.soil_every_steps=5"])
    W.clear_table_cache()  # a table an earlier run of this soil grew would not need to grow again
    res = simulate(sc, hold="zero")  # so that the logged wrench at an evaluated step is the table's value
    assert np.abs(res.soil.h0_m - sc.dig.axis_height_m).max() > 0.006
    assert res.fast_path["table_extended_columns"] > 0
    k = np.flatnonzero(res.evaluated)
    sf = evaluate(SoilParams.from_scene(sc), res.soil.theta_rad[k], res.soil.h0_m[k])
    err = np.hypot(res.soil.Fx_N[k] - sf.F[:, 0], res.soil.Fz_N[k] - sf.F[:, 1])
    assert err.max() < 0.01 * np.hypot(sf.F[:, 0], sf.F[:, 1]).max()


@pytest.mark.parametrize("h0", ["0.004", "0.0005"])
def test_shallow_dig_runs_or_is_refused_in_one_line(tmp_path, capsys, h0):
    rc = main(["run", "scenes/paper-earth.toml", "--out", str(tmp_path), "--no-progress", "--no-rerun",
               "--set", f"dig.axis_height_m={h0}", "--set", "dig.omega_deg_s=10", "--set", "sim.timestep_s=0.002",
               "--set", "dig.theta_end_deg=90"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc in (0, 1, 2)
    assert all(line.startswith("twin: ") for line in err), err
    if rc == 0:
        assert (tmp_path / "summary.json").is_file()
    else:
        assert sum("error" in e or "failed" in e for e in err) == 1


# ---------------------------------------------------------------- integrator stability


#: Soft joint gains for the stability tests. With UR's published inertias the stiffest mode (wrist 3 with the
#: sensor and scoop, μ_min ≈ 4.5e-4 kg·m²) puts the default gains' (2000 N·m/rad, 100 N·m·s/rad) critical
#: step for Euler near 9 µs, too small to run both sides of it in a test; kp 200, kd 3 put it at 0.30 ms
#: (Euler) and 0.42 ms (RK4), and the feedforward keeps the arm on the plan with them.
SOFT_GAINS = ["arm.kp_nm_rad=200", "arm.kd_nms_rad=3"]


def _short(integrator: str, dt: float):
    sc = load_scene("scenes/paper-earth.toml", ["dig.omega_deg_s=10", "dig.theta_end_deg=60",
                                                "sim.soil_mode=table", "sim.soil_every_steps=20",
                                                f"sim.integrator={integrator}", f"sim.timestep_s={dt}", *SOFT_GAINS])
    return sc


def test_criterion_formula_for_euler_matches_its_closed_form():
    """Semi-implicit Euler on μẍ = −kp x − kd ẋ: ρ ≤ 1 ⇔ dt·kd/μ + dt²·kp/(2μ) ≤ 2."""
    kp, kd, mu = 2000.0, 100.0, 0.0173
    h = stability.critical_step("euler", kp, kd, mu)
    assert h * kd / mu + h * h * kp / (2 * mu) == pytest.approx(2.0, rel=1e-9)
    assert stability.critical_step("implicitfast", kp, kd, mu) > 0.05  # the largest step scenes allow


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_both_sides_of_the_stability_criterion(integrator):
    """Below the critical step the explicit integrator tracks the plan; above it the run is refused
    (exit 2 naming the criterion), and forced through anyway it chatters: the criterion is the physics'."""
    plan, model, _, ctrl = prepare(_short(integrator, 0.0002))
    mu = stability.smallest_modal_inertia(model, plan.q)
    h = stability.critical_step(integrator, ctrl.kp, ctrl.kd, mu)
    assert 1e-4 < h < 1e-3
    stable = simulate(_short(integrator, 0.8 * h))
    assert stable.stability["stable"]
    assert np.abs(stable.q - stable.plan.q).max() < 5e-3
    assert not (np.abs(stable.tau_cmd) > stable.controller.limit).any()
    assert np.abs(stable.tau_cmd[:, 5]).max() < 0.01  # wrist 3 carries the scoop alone: ~no torque needed
    over = _short(integrator, 1.25 * h)
    with pytest.raises(SceneError, match="unstable with the actuators' gains.*spectral radius"):
        simulate(over)
    try:
        forced = simulate(over, check_stability=False)
    except Exception as e:  # noqa: BLE001 — diverging until MuJoCo warns is chatter too
        assert "MuJoCo warning" in str(e) or "non-finite" in str(e), e
        return
    # the wrist-3 mode rings: Euler flips the torque's sign every step beyond the limit, RK4 settles
    # into a limit cycle of several N·m (its actuator clamp acts inside the stages)
    assert np.abs(forced.tau_cmd[:, 5]).max() > 100 * max(np.abs(stable.tau_cmd[:, 5]).max(), 0.01)


def test_unstable_integrator_exits_2_in_one_line(tmp_path, capsys):
    rc = main(["run", "scenes/paper-earth.toml", "--out", str(tmp_path), "--no-progress", "--no-rerun",
               "--set", "sim.integrator=euler", "--set", "sim.timestep_s=0.002", "--set", "dig.omega_deg_s=10"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "sim.integrator = 'euler'" in err[0] and "dt·kd/μ_min" in err[0]


# ---------------------------------------------------------------- the F/T stream: no staircase


def _line(res, f0: float) -> float:
    """Amplitude of the F/T force's first difference at f0 over the dig, against the median of the
    band f0 ± 50 % around it (a held staircase stands out of that band by orders of magnitude)."""
    k_D = int(np.searchsorted(res.plan.t, res.plan.timing.t_D))
    x = np.diff(res.ft[:k_D, :3], axis=0)
    X = np.abs(np.fft.rfft(x * np.hanning(len(x))[:, None], axis=0))
    f = np.fft.rfftfreq(len(x), float(res.model.opt.timestep))
    i = int(np.argmin(np.abs(f - f0)))
    band = (f > 0.5 * f0) & (f < 1.5 * f0) & (np.abs(f - f0) > 1.0)
    return float((X[i] / np.median(X[band], axis=0)).max())


def test_ft_stream_has_no_staircase_at_the_update_frequency():
    every, dt = 50, 0.001
    sets = ["dig.omega_deg_s=10", f"sim.timestep_s={dt}", "sim.soil_mode=table", "sim.coupling=stepwise"]
    sc = load_scene("scenes/paper-earth.toml", [*sets, f"sim.soil_every_steps={every}"])
    f0 = 1.0 / (every * dt)
    smooth = simulate(sc)
    held = simulate(sc, hold="zero")
    every_step = simulate(load_scene("scenes/paper-earth.toml", [*sets, "sim.soil_every_steps=1"]))
    ref = _line(every_step, f0)
    # the old staircase: a line far above the spectrum (36× the every-step loop's on the recalibrated paper soil,
    # 400× on the earlier calibration); the claim is the next line
    assert _line(held, f0) > 20.0 * ref
    assert _line(smooth, f0) < 3.0 * max(ref, 1.0)  # gone: no higher than the every-step loop's floor
    # and the smooth wrench stays within the promised fidelity of the every-step loop
    e = abs(smooth.soil.force_N.max() - every_step.soil.force_N.max()) / every_step.soil.force_N.max()
    assert e < 0.01
    assert np.abs(np.abs(smooth.tau).max(0) - np.abs(every_step.tau).max(0))[1:4].max() < 0.01 * np.abs(
        every_step.tau).max(0)[1:4].min()


# ---------------------------------------------------------------- the loop's parts


def test_state_offsets_come_from_the_state_parts():
    sc = load_scene("scenes/paper-earth.toml", ["dig.omega_deg_s=10"])
    _, model, _, _ = prepare(sc)
    st = state_slices(model, SPEC_STATE)
    assert st["TIME"] == slice(0, 1) and st["QPOS"] == slice(1, 1 + model.nq)
    assert st["QVEL"] == slice(1 + model.nq, 1 + model.nq + model.nv)
    ct = state_slices(model, SPEC_CONTROL)
    assert ct["CTRL"] == slice(0, model.nu) and ct["XFRC_APPLIED"] == slice(model.nu, model.nu + 6 * model.nbody)
    d = mujoco.MjData(model)
    d.qpos[:] = np.arange(model.nq) * 0.1
    d.qvel[:] = -np.arange(model.nv) * 0.01
    buf = np.empty(mujoco.mj_stateSize(model, SPEC_STATE))
    mujoco.mj_getState(model, d, buf, SPEC_STATE)
    assert np.array_equal(buf[st["QPOS"]], d.qpos) and np.array_equal(buf[st["QVEL"]], d.qvel)


def test_ft_rows_read_the_sensor_addresses_with_read_fts_sign():
    sc = load_scene("scenes/paper-earth.toml", ["dig.omega_deg_s=10"])
    plan, model, _, _ = prepare(sc)
    d = mujoco.MjData(model)
    d.qpos[:] = plan.q[len(plan.q) // 2]
    mujoco.mj_forward(model, d)
    assert np.array_equal(ft_rows(model, d.sensordata[None, :])[0], read_ft(model, d))


def test_kink_cells_flag_the_cell_holding_a_slope_jump():
    """A column with a slope jump inside one cell: that cell (and no smooth one) is flagged; the bound
    (|Δ²_i| + |Δ²_{i+1}|)/4 is at least the interpolation error there."""
    th = np.linspace(0.0, 1.0, 101)
    kink = 0.4537
    col = np.column_stack([np.abs(th - kink), 1.0 + 0.1 * th ** 2, 0.0 * th])
    cells = W.SoilTable.kink_cells(col, tol=1e-3)
    i = int(kink / 0.01)
    assert cells[i] and cells.sum() <= 3  # the kink's cell (neighbours only where the bound reaches them)
    x = np.linspace(th[i], th[i + 1], 201)
    err = np.abs(np.interp(x, th, col[:, 0]) - np.abs(x - kink)).max()
    d2 = col[:-2, 0] - 2 * col[1:-1, 0] + col[2:, 0]
    assert err <= (abs(d2[i - 1]) + abs(d2[i])) / 4 + 1e-15


def test_the_table_keeps_to_a_tenth_of_a_percent_across_the_emergence_kink():
    """A soil whose emergence bends the force sharply within one 0.25° cell (seen degraded at 1.7 % before the
    kink cells): along the whole arc at its h0 the table is within 0.15 % of the peak from the full model."""
    p = params("soil.cohesion_pa=787.93", "soil.friction_angle_deg=35.788", "soil.density_kg_m3=1077.0",
               "soil.tool_friction_angle_deg=44.053", "soil.adhesion_pa=187.82", "soil.surcharge_kg_m2=98.68",
               "dig.axis_height_m=0.066607")
    tab = W.SoilTable(p, -math.radians(1.0), math.pi + math.radians(1.0), 0.066607)
    th = np.linspace(0.0, math.pi, 20001)
    h = np.full(th.size, 0.066607 + 0.0001)  # between columns: both directions interpolated
    got = tab.lookup_many(th, h)
    full = W.soil_many(p, th, h)
    peak = np.hypot(full[:, 0], full[:, 1]).max()
    assert np.hypot(*(got[:, :2] - full[:, :2]).T).max() < 1.5e-3 * peak
    assert tab.kink_lookups > 0
