"""The control stack: a user's controller in both engines, the safety layer over it, clear errors."""

from __future__ import annotations

import re

import numpy as np
import pytest

from trailersim.cli import main
from trailersim.runs.single import run_scenario
from trailersim.scenario import ScenarioError, load_scenario

from .test_scenarios import assert_within_limits

EXAMPLE = "examples/pure_pursuit_line.toml"


def test_the_documented_example_controller_runs_in_both_engines_and_converges():
    sc = load_scenario(EXAMPLE, {"duration_s": 60.0, "metrics.settle_after_s": 40.0})
    result = run_scenario(sc, ["kinematic", "physics"])
    for run in result.runs.values():
        s = run.summary
        assert s["status"] == "ok", s["reason"]
        assert s["tracking"]["max_m"] >= 0.19  # it did start 0.2 m off the line
        assert s["tracking"]["final_m"] < 0.05  # and came back to within 5 cm
        assert_within_limits(run.trace, sc.limits, sc.controller.period_s)


def _write(tmp_path, code: str, controller_keys: str = "") -> str:
    (tmp_path / "ctl.py").write_text(code)
    scenario = tmp_path / "s.toml"
    scenario.write_text(
        f'duration_s = 3.0\n[controller]\nkind = "ctl.py:make"\n{controller_keys}\n[path]\nkind = "line"\n'
    )
    return str(scenario)


def test_the_safety_layer_bounds_a_user_controller_like_the_built_ins(tmp_path):
    path = _write(
        tmp_path,
        "class Wild:\n    def step(self, obs):\n        return (5.0, -3.0)\n\ndef make(context):\n    return Wild()\n",
    )
    sc = load_scenario(path)
    run = run_scenario(sc, ["kinematic"]).runs["kinematic"]
    assert_within_limits(run.trace, sc.limits, sc.controller.period_s)
    v = run.trace.column("v0_cmd")
    assert v[-1] == pytest.approx(sc.limits.v_max_mps)  # rate-limited up to the speed limit, then held
    assert run.summary["inputs"]["speed_limited_fraction"] > 0.9


def test_params_reach_the_factory_and_the_reference_moves_at_the_planned_speed(tmp_path):
    path = _write(
        tmp_path,
        "seen = {}\nclass Still:\n    def step(self, obs):\n        return (0.0, 0.0)\n\n"
        "def make(context):\n    seen.update(context.params)\n    return Still()\n",
        "lookahead_m = 2.5\nname = 'x'",
    )
    sc = load_scenario(path)
    assert dict(sc.controller.params) == {"lookahead_m": 2.5, "name": "x"}
    trace = run_scenario(sc, ["kinematic"]).runs["kinematic"].trace
    ref_speed = trace.column("ref_speed")
    assert np.all(np.diff(ref_speed) >= -1e-12) and ref_speed[-1] > 0  # the plan's ramp, not slowed
    assert np.all(trace.column("v0_cmd") == 0.0)


@pytest.mark.parametrize(
    "kind,message",
    [
        ("nope_module:make", "controller.kind: expected an importable module for 'nope_module:make'"),
        ("missing.py:make", "controller.kind: expected an importable module for 'missing.py:make'"),
        ("trailersim.control.vltm:nothing", "controller.kind: expected a callable 'nothing'"),
        ("not a kind", "controller.kind: expected a built-in controller (vltm, lq_path, pursuit_lq)"),
    ],
)
def test_a_kind_that_cannot_be_imported_is_bad_input_at_check(tmp_path, capsys, kind, message):
    scenario = tmp_path / "s.toml"
    scenario.write_text(f'[controller]\nkind = "{kind}"\n')
    assert main(["check", str(scenario)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(scenario) in err and message in err, err


def test_an_exception_in_user_code_is_one_clear_line_not_a_crash(tmp_path, capsys):
    path = _write(
        tmp_path,
        "class Broken:\n    def step(self, obs):\n        if obs.t > 1.0:\n            raise ValueError('boom')\n"
        "        return (0.0, 0.0)\n\ndef make(context):\n    return Broken()\n",
    )
    assert main(["run", path, "--engine", "kinematic", "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "controller 'ctl.py:make' failed at t = 1.01 s: ValueError: boom" in err
    assert "ctl.py:4" in err  # the file and line it came from


def test_old_keys_say_where_they_moved():
    with pytest.raises(
        ScenarioError, match=re.escape("controller.hitch_filter_s: unknown key (it moved: use estimator")
    ):
        load_scenario("scenarios/circle_r2.toml", {"controller.hitch_filter_s": 0.3})
    with pytest.raises(
        ScenarioError, match=re.escape("sensors.loc_mode: unknown key (it moved: use estimator.pose")
    ):
        load_scenario("scenarios/circle_r2.toml", {"sensors.loc_mode": "hold"})


def test_controllers_command_lists_the_built_ins_name_first(capsys):
    assert main(["controllers"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[0] == "vltm" and len(lines[0].split()) > 2


def test_editing_a_user_controller_changes_the_scenarios_fingerprint(tmp_path):
    code = "class C:\n    def step(self, obs):\n        return (0.0, 0.0)\n\ndef make(context):\n    return C()\n"
    path = _write(tmp_path, code)
    before = load_scenario(path).fingerprint
    assert load_scenario(path).fingerprint == before  # deterministic
    (tmp_path / "ctl.py").write_text(code.replace("(0.0, 0.0)", "(0.01, 0.0)"))
    assert load_scenario(path).fingerprint != before  # a resume would run it again


# -- user estimators ------------------------------------------------------------------------------------

RAW_HITCH = "class Raw:\n    def step(self, obs):\n        return obs.hitch_meas\n\ndef make(context):\n    return Raw()\n"
HELD_POSE = (
    "class Held:\n    def __init__(self):\n        self.last = None\n"
    "    def step(self, obs):\n        if obs.fix is not None:\n            self.last = obs.fix\n"
    "        return self.last\n\ndef make(context):\n    return Held()\n"
)
NOISY_CIRCLE = {
    "duration_s": 20.0,
    "sensors.pot_noise_deg": 0.5,
    "sensors.adc_bits": 10,
    "sensors.loc_noise_m": 0.005,
    "sensors.loc_rate_hz": 10.0,
}


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
def test_user_estimators_that_copy_the_raw_built_ins_give_their_runs_exactly(tmp_path, engine):
    """The Python path of user estimators against the compiled built-ins they copy: the same readings and
    fixes in, so the same estimates, commands and trajectory, bit for bit."""
    (tmp_path / "raw_hitch.py").write_text(RAW_HITCH)
    (tmp_path / "held_pose.py").write_text(HELD_POSE)
    scenario = tmp_path / "s.toml"
    scenario.write_text('[path]\nkind = "circle"\nradius_m = 2.0\n')
    runs = {}
    for label, hitch, pose in (
        ("built-in", "raw", "raw"),
        ("user", "raw_hitch.py:make", "held_pose.py:make"),
    ):
        sc = load_scenario(scenario, {**NOISY_CIRCLE, "estimator.hitch": hitch, "estimator.pose": pose})
        runs[label] = run_scenario(sc, [engine]).runs[engine].trace
    builtin, user = runs["built-in"], runs["user"]
    assert builtin.columns == user.columns and builtin.status == user.status
    np.testing.assert_array_equal(user.data, builtin.data)
    assert np.ptp(user.columns_like("phi_est_")) > 0  # the estimates moved: something was compared


def test_the_documented_example_estimator_runs_in_both_engines_and_its_estimate_is_the_median():
    sc = load_scenario("examples/median_hitch_circle.toml", {"duration_s": 20.0})
    assert sc.estimator.hitch == "median_hitch.py:make"
    result = run_scenario(sc, ["kinematic", "physics"])
    for run in result.runs.values():
        assert run.summary["status"] == "ok", run.summary["reason"]
        meas, est = run.trace.columns_like("phi_meas_"), run.trace.columns_like("phi_est_")
        for k in (0, 5, 100, len(meas) - 1):  # the median of the last nine readings, row by row
            np.testing.assert_allclose(est[k], np.median(meas[max(0, k - 8) : k + 1], axis=0), rtol=0, atol=0)
        assert run.summary["tracking"]["settled_rms_m"] < 0.05


@pytest.mark.parametrize(
    ("code", "message"),
    [
        (
            "def make(context):\n    raise RuntimeError('no')\n",
            "hitch estimator 'est.py:make': its factory failed",
        ),
        (
            "class E:\n    def step(self, obs):\n        return [1.0]\n\ndef make(context):\n    return E()\n",
            "hitch estimator 'est.py:make' failed at t = 0.00 s: ValueError: expected 2 finite numbers",
        ),
        (
            "class E:\n    def step(self, obs):\n        return [float('nan')] * 2\n\ndef make(c):\n    return E()\n",
            "expected 2 finite numbers",
        ),
    ],
)
def test_a_failing_user_estimator_is_reported_with_its_name_and_time(tmp_path, capsys, code, message):
    (tmp_path / "est.py").write_text(code)
    scenario = tmp_path / "s.toml"
    scenario.write_text('duration_s = 1.0\n[vehicle]\ntrailers = 2\n[estimator]\nhitch = "est.py:make"\n')
    assert (
        main(["run", str(scenario), "--engine", "kinematic", "--out", str(tmp_path / "out"), "--quiet"]) == 2
    )
    assert message in capsys.readouterr().err


def test_an_estimator_that_cannot_be_imported_is_bad_input_naming_its_key(tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text('[estimator]\npose = "missing.py:make"\n')
    with pytest.raises(
        ScenarioError, match=r"estimator\.pose: expected an importable module for 'missing.py:make'"
    ):
        load_scenario(scenario)
    scenario.write_text('[estimator]\nhitch = "nope"\n')
    with pytest.raises(
        ScenarioError, match=r"estimator\.hitch: expected a built-in hitch estimator \(raw, observer"
    ):
        load_scenario(scenario)
