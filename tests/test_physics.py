"""The physics engine closes the same loop around MuJoCo: agreement, slip, determinism, divergence."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailersim.build import initial_configuration, make_loop
from trailersim.control.vltm import VLTMController
from trailersim.engines.loop import run_closed_loop
from trailersim.engines.physics import PhysicsPlant
from trailersim.runs.single import run_engine, run_scenario
from trailersim.scenario import load_scenario

from .conftest import assert_finite_trace
from .test_scenarios import assert_within_limits


def test_circle_in_physics_settles_like_the_closed_form_and_the_kinematic_run():
    sc = load_scenario("scenarios/circle_r2.toml")
    result = run_scenario(sc, ["kinematic", "physics"])
    phys = result.runs["physics"]
    assert phys.summary["status"] == "ok"
    expected = 2 * math.atan(0.52 / math.sqrt(2.0**2 - 0.52**2))
    t = phys.trace.column("t")
    settled = phys.trace.columns_like("phi_")[t >= sc.metrics.settle_after_s].mean(axis=0)
    assert settled == pytest.approx([expected] * 3, abs=0.01)  # contact creep: 10 × the kinematic tolerance
    assert phys.summary["tracking"]["settled_rms_m"] < 5e-3
    assert result.summary["comparison"]["hinge_rms_diff_m"] < 0.02
    slip = phys.summary["slip"]
    assert list(slip["axle_lateral_rms_mps"]) == ["body_0", "body_1", "body_2", "body_3"]
    assert list(slip["wheel_slip_rms_mps"]) == ["left", "right"]


# [m] RMS hinge difference physics vs kinematic: the line starts 0.2 m off and saturates the
# inputs while it converges, where a little slip shifts the transient; the rectangle starts on the path.
HINGE_DIFF_BOUND_M = {"line_offset": 0.05, "rectangle": 0.02}


@pytest.mark.parametrize("name", sorted(HINGE_DIFF_BOUND_M))
def test_line_and_rectangle_in_physics_are_ok_within_limits(name):
    sc = load_scenario(f"scenarios/{name}.toml")
    result = run_scenario(sc, ["kinematic", "physics"])
    phys = result.runs["physics"]
    assert phys.summary["status"] == "ok", phys.summary["reason"]
    assert_within_limits(phys.trace, sc.limits, sc.controller.period_s)
    # same controller, same commands' limits, a real body: close to the kinematic run, never equal
    assert 0.0 < result.summary["comparison"]["hinge_rms_diff_m"] < HINGE_DIFF_BOUND_M[name]
    assert result.runs["physics"].summary["tracking"]["settled_rms_m"] < 5e-3


def test_every_scenario_runs_in_both_engines(scenario_file):
    sc = load_scenario(scenario_file, {"duration_s": 20.0})
    result = run_scenario(sc, ["kinematic", "physics"])
    for engine, run in result.runs.items():
        assert run.summary["status"] in ("ok", "jackknife"), (engine, run.summary["reason"])
        assert_finite_trace(run.trace)
    assert "comparison" in result.summary


def test_slip_grows_as_floor_friction_falls():
    """At 0.05 m/s on a 2 m circle the friction demand is about 0.01: the levels straddle it."""
    figures = []
    for mu in (0.03, 0.01, 0.005):
        sc = load_scenario("scenarios/circle_r2.toml", {"duration_s": 40.0, "physics.floor_friction": mu})
        slip = run_engine(sc, "physics").summary["slip"]
        figures.append(
            (
                np.mean(list(slip["axle_lateral_rms_mps"].values())),
                np.mean(list(slip["wheel_slip_rms_mps"].values())),
            )
        )
    lateral, wheel = zip(*figures, strict=True)
    assert lateral[0] < lateral[1] < lateral[2], lateral
    assert wheel[0] < wheel[1] < wheel[2], wheel


def test_same_seed_same_physics_bytes(tmp_path):
    sc = load_scenario("scenarios/circle_pot_error.toml", {"duration_s": 10.0})
    for out in ("a", "b"):
        run_scenario(sc, ["physics"], out_dir=tmp_path / out)
    assert (tmp_path / "a" / "physics.csv").read_bytes() == (tmp_path / "b" / "physics.csv").read_bytes()


class _NaNAfter(VLTMController):
    """The real controller, until it starts answering NaN."""

    def __init__(self, *args, after: int, **kw):
        super().__init__(*args, **kw)
        self.calls, self.after = 0, after

    def step(self, obs):
        cmd = super().step(obs)
        self.calls += 1
        if self.calls > self.after:
            return cmd._replace(v0=math.nan)
        return cmd


def _closed_loop(sc, controller=None, plant=None):
    loop = make_loop(sc, "physics", plant=plant)
    loop.stack.controller = controller or loop.stack.controller
    return run_closed_loop(loop)


def test_nan_command_ends_as_diverged_not_as_a_silent_zero():
    sc = load_scenario("scenarios/circle_r2.toml", {"duration_s": 5.0})
    ctl = _NaNAfter(sc.vehicle, sc.limits, backward=True, link_m=0.52, gain=1.0, feedforward=True, after=100)
    trace = _closed_loop(sc, ctl)
    assert trace.status == "diverged" and "non-finite command" in trace.reason
    assert trace.control_steps == 100


class _Exploding(PhysicsPlant):
    """The real plant, until a wild velocity is injected into MuJoCo's state."""

    def __init__(self, *args, after: int, **kw):
        self.calls, self.after = -1, after  # the settling call in __init__ is number 0
        super().__init__(*args, **kw)

    def advance(self, v0, w0, dt, steps=None):
        self.calls += 1
        if self.calls == self.after:
            self.data.qvel[:] = 1e30
        return super().advance(v0, w0, dt, steps)


def test_a_mujoco_divergence_ends_as_diverged_with_the_warning(tmp_path, monkeypatch, caplog):
    sc = load_scenario("scenarios/circle_r2.toml", {"duration_s": 5.0})
    monkeypatch.chdir(tmp_path)  # where MuJoCo's default handler would write MUJOCO_LOG.TXT
    plant = _Exploding(sc.physics, initial_configuration(sc), sc.controller.period_s, after=50)
    trace = _closed_loop(sc, plant=plant)
    assert trace.status == "diverged"
    assert "MuJoCo warning" in trace.reason and "BADQVEL" in trace.reason
    assert trace.control_steps == 50 and len(trace.data) == 50  # the diverged state is not logged
    assert np.all(np.isfinite(trace.data))
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()  # the warning went to the log instead
    logged = [
        r.getMessage() for r in caplog.records if "MuJoCo: Nan, Inf or huge value in QVEL" in r.getMessage()
    ]
    # in scenario time: the wild velocity enters at the start of the 50th period (t = 0.49 s), settling excluded
    assert logged and "t = 0.490 s" in logged[0]


def test_a_model_mujoco_rejects_is_a_diverged_result_and_the_kinematic_run_is_still_written(
    tmp_path, monkeypatch
):
    import json

    import trailersim.engines.physics as physics
    from trailersim.cli import main

    def rejected(params):
        raise ValueError("fromto points too close")  # what MuJoCo says of a degenerate tongue

    monkeypatch.setattr(physics, "build_model", rejected)
    scenario = tmp_path / "s.toml"
    scenario.write_text("duration_s = 2.0\n")
    assert main(["run", str(scenario), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    phys, kin = summary["engines"]["physics"], summary["engines"]["kinematic"]
    assert phys["status"] == "diverged" and "fromto points too close" in phys["reason"]
    assert phys["control_steps"] == 0 and phys["tracking"]["rms_m"] is None
    assert kin["status"] == "ok" and (tmp_path / "out" / "kinematic.csv").read_text().count("\n") == 202


@pytest.mark.parametrize("quiet", [True, False])
def test_mujoco_warnings_are_silent_under_quiet(tmp_path, caplog, monkeypatch, quiet):
    import trailersim.engines.physics as physics
    from trailersim.cli import main

    original = physics.PhysicsPlant.advance
    calls = {"n": 0}

    def exploding(self, v0, w0, dt, steps=None):
        calls["n"] += 1
        if calls["n"] == 20:
            self.data.qvel[:] = 1e30
        return original(self, v0, w0, dt, steps)

    monkeypatch.setattr(physics.PhysicsPlant, "advance", exploding)
    scenario = tmp_path / "s.toml"
    scenario.write_text("duration_s = 1.0\n")
    args = ["run", str(scenario), "--engine", "physics", "--out", str(tmp_path / "out")]
    assert main(args + (["--quiet"] if quiet else [])) == 0  # a divergence is a result
    logged = [r for r in caplog.records if r.name == "trailersim.mujoco"]
    assert bool(logged) is not quiet


def test_the_dynamics_figures_see_a_drive_that_cannot_follow():
    """At the paper's speed the body follows its commands (sub-mm/s, no torque at its bound, the engines
    never 1 cm apart); with the servo's torque bound cut to 0.15 N·m the same run saturates, lags, and the
    figures at the parting say so (the torque at its bound, not slip)."""
    import dataclasses

    sc = load_scenario("scenarios/circle_r2.toml", {"duration_s": 12.0})
    slow = run_scenario(sc)
    d = slow.runs["physics"].summary["dynamics"]
    assert d["v0_tracking_rms_mps"] < 2e-3 and d["torque_saturated_fraction"] == 0.0
    assert slow.summary["comparison"]["parted_at_s"] is None
    weak = dataclasses.replace(sc, physics=dataclasses.replace(sc.physics, wheel_torque_max_nm=0.15))
    result = run_scenario(weak)
    d = result.runs["physics"].summary["dynamics"]
    assert d["torque_saturated_fraction"] > 0.2 and d["v0_tracking_rms_mps"] > 5e-3
    parting = result.summary["comparison"]["at_parting"]
    assert result.summary["comparison"]["parted_at_s"] < 2.0  # in the start's acceleration
    assert parting["torque_saturated_fraction"] > 0.9 and parting["wheel_slip_max_mps"] < 1e-3


def test_a_hitch_at_its_stop_is_a_jackknife_in_both_engines_and_the_physics_hinge_holds_there():
    """Too tight a circle with the jackknife check moved out of the way (3 rad): the stop (0.8 rad) ends the
    run in both engines, and MuJoCo's joint limit holds the physics hinge at it."""
    import mujoco

    sc = load_scenario(
        "scenarios/circle_r2.toml",
        {
            "path.radius_m": 0.9,
            "duration_s": 120.0,
            "limits.hitch_max_rad": 3.0,
            "vehicle.trailer.hitch_stop_rad": [0.8, 0.8, 0.8],
        },
    )
    result = run_scenario(sc)
    for engine, run in result.runs.items():
        assert run.summary["status"] == "jackknife", engine
        assert "reached its stop (hitch_stop_rad 0.8)" in run.summary["reason"], run.summary["reason"]
    phi = np.abs(result.runs["physics"].trace.columns_like("phi_"))
    assert phi.max() <= 0.8 + 0.01  # held at the stop (MuJoCo's limits are soft: a little past)
    plant = PhysicsPlant(sc.physics, initial_configuration(sc), sc.controller.period_s)
    hitches = [j for j in range(plant.model.njnt) if plant.model.joint(j).name.endswith("hitch")]
    assert len(hitches) == 3
    for j in hitches:
        assert plant.model.jnt_limited[j] and np.allclose(plant.model.jnt_range[j], [-0.8, 0.8])
    assert mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_JOINT, "trailer_1/hitch") in hitches


def test_a_declared_dc_motor_follows_its_speed_torque_line():
    """physics.drive = "dc_motor": the wheel torque is (kt / R)(V_a − kt ω) with V_a = kt ω_cmd up to the
    supply V, at any command and wheel speed (MuJoCo's actuator force, against the formula); a motor whose
    no-load speed is below the paper's circle's wheel speed runs on its line, and the figures count it."""
    import mujoco

    kt, r, v = 0.8, 2.0, 6.0  # [N·m/A], [Ω], [V]: no-load speed 7.5 rad/s, stall torque 2.4 N·m
    motor = {
        "physics.drive": "dc_motor",
        "physics.motor_torque_constant": kt,
        "physics.motor_resistance_ohm": r,
        "physics.motor_voltage_v": v,
        "duration_s": 20.0,
    }
    sc = load_scenario("scenarios/circle_r2.toml", motor)
    plant = PhysicsPlant(sc.physics, initial_configuration(sc), sc.controller.period_s)
    m, d = plant.model, plant.data
    left = plant.actuators[0]
    dof = m.jnt_dofadr[m.actuator_trnid[left, 0]]
    for command, speed in [(2.0, 0.0), (2.0, 1.5), (20.0, 0.0), (20.0, 5.0), (-20.0, 3.0), (-1.0, -4.0)]:
        d.ctrl[:] = 0.0
        d.ctrl[left] = command
        d.qvel[dof] = speed
        mujoco.mj_forward(m, d)
        volts = min(max(kt * command, -v), v)
        assert d.actuator_force[left] == pytest.approx(kt / r * (volts - kt * speed), rel=1e-9, abs=1e-12)
    weak = load_scenario("scenarios/circle_r2.toml", {**motor, "physics.motor_voltage_v": 0.3})
    figures = run_engine(weak, "physics").summary["dynamics"]
    assert figures["torque_saturated_fraction"] > 0.1
    strong = run_engine(sc, "physics").summary["dynamics"]
    assert strong["torque_saturated_fraction"] < figures["torque_saturated_fraction"]


def test_the_wheel_servo_answers_a_step_as_a_first_order_lag_of_time_constant_j_over_kv():
    """The robot lifted off the floor: a driven wheel's speed after a small step command (0.2 rad/s: the
    servo's torque, kv · 0.2 = 12 N·m, stays inside its 25 N·m bound) is 0.2 (1 − exp(−t / τ)), τ = J / kv,
    with J the wheel's inertia as the free-floating robot feels it (1 / (M⁻¹)_jj from MuJoCo's own
    response to the servo's torque). A 10 µs step resolves the 0.1 ms lag."""
    import dataclasses

    import mujoco

    sc = load_scenario("scenarios/circle_r2.toml", {"vehicle.trailers": 0})
    plant = PhysicsPlant(dataclasses.replace(sc.physics, timestep_s=1e-5), initial_configuration(sc), 0.01)
    m, d = plant.model, plant.data
    d.qpos[plant._poser.root_qpos + 2] += 1.0  # lifted a metre: no contact
    m.opt.gravity[:] = 0.0
    d.qvel[:] = 0.0
    left = plant.actuators[0]
    dof = m.jnt_dofadr[m.actuator_trnid[left, 0]]
    d.ctrl[:] = 0.0
    d.ctrl[left] = 0.2
    mujoco.mj_forward(m, d)
    inertia = d.actuator_force[left] / d.qacc[dof]  # the torque over the acceleration it gives, at rest
    kv = m.actuator_gainprm[left, 0]
    tau = inertia / kv
    assert d.actuator_force[left] == pytest.approx(kv * 0.2)  # inside the bound: a linear servo
    times, speeds = [], []
    for k in range(round(5 * tau / m.opt.timestep)):
        mujoco.mj_step(m, d)
        times.append((k + 1) * m.opt.timestep)
        speeds.append(d.qvel[dof])
    expected = 0.2 * (1.0 - np.exp(-np.array(times) / tau))
    assert np.max(np.abs(np.array(speeds) - expected)) < 0.02 * 0.2  # within 2 % of the step


def test_mujoco_warnings_outside_trailersims_calls_stay_their_owners(caplog):
    """trailersim logs MuJoCo's warnings only while its own calls run: another library's handler is back
    after each, and a warning of another model's step goes to it, not to ``trailersim.mujoco``."""
    import mujoco

    from trailersim.build import initial_configuration
    from trailersim.engines.physics import PhysicsPlant

    theirs: list[str] = []
    before = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(theirs.append)
    try:
        sc = load_scenario("scenarios/circle_r2.toml", {"duration_s": 1.0})
        plant = PhysicsPlant(sc.physics, initial_configuration(sc), sc.controller.period_s)
        plant.data.qvel[:] = 1e30  # diverges in trailersim's own step: its log
        assert plant.advance(0.0, 0.0, sc.controller.period_s) is not None
        assert mujoco.get_mju_user_warning() == theirs.append
        assert [r for r in caplog.records if r.name == "trailersim.mujoco"] and not theirs
        caplog.clear()
        other = mujoco.MjModel.from_xml_string(
            "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>"
        )
        data = mujoco.MjData(other)
        data.qvel[:] = 1e30
        mujoco.mj_step(other, data)  # another library's step: its handler
        assert theirs and not [r for r in caplog.records if r.name == "trailersim.mujoco"]
    finally:
        mujoco.set_mju_user_warning(before)
