"""Every scenario file, and the paper's closed-form facts on the kinematic engine."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailersim.runs.single import run_engine, run_scenario
from trailersim.scenario import load_scenario

from .conftest import assert_finite_trace

TOL = 1e-9  # [SI] float slack on limits enforced by clamping


def assert_within_limits(trace, limits, period_s):
    v, w = trace.column("v0_cmd"), trace.column("w0_cmd")
    assert np.max(np.abs(v)) <= limits.v_max_mps + TOL
    assert np.max(np.abs(w)) <= limits.w_max_radps + TOL
    assert np.max(np.abs(np.diff(v, prepend=0.0))) / period_s <= limits.dv_max_mps2 + 1e-6
    assert np.max(np.abs(np.diff(w, prepend=0.0))) / period_s <= limits.dw_max_radps2 + 1e-6


def test_every_scenario_runs_within_limits(scenario_file):
    sc = load_scenario(scenario_file, {"duration_s": 40.0})
    r = run_engine(sc, "kinematic")
    assert r.summary["status"] == "ok", r.summary["reason"]
    assert_within_limits(r.trace, sc.limits, sc.controller.period_s)
    assert_finite_trace(r.trace)


def test_same_seed_gives_the_same_bytes(tmp_path):
    sc = load_scenario("scenarios/circle_pot_error.toml", {"duration_s": 20.0})
    run_scenario(sc, ["kinematic"], out_dir=tmp_path / "a")
    run_scenario(sc, ["kinematic"], out_dir=tmp_path / "b")
    assert (tmp_path / "a" / "kinematic.csv").read_bytes() == (tmp_path / "b" / "kinematic.csv").read_bytes()
    other = load_scenario("scenarios/circle_pot_error.toml", {"duration_s": 20.0, "seed": 2})
    run_scenario(other, ["kinematic"], out_dir=tmp_path / "c")
    assert (tmp_path / "a" / "kinematic.csv").read_bytes() != (tmp_path / "c" / "kinematic.csv").read_bytes()


def _settled_phi(trace, t_from):
    t = trace.column("t")
    return trace.columns_like("phi_")[t >= t_from].mean(axis=0)


def test_circle_settles_at_two_atan_r_over_r():
    """R = F (docs/design.md, facts): hinge on radius ρ, axles on r = sqrt(ρ² − R²), φ_i = 2 atan(R / r)."""
    sc = load_scenario("scenarios/circle_r2.toml")
    r = run_engine(sc, "kinematic")
    s = r.summary
    assert s["status"] == "ok"
    R, rho = 0.52, 2.0
    expected = 2 * math.atan(R / math.sqrt(rho**2 - R**2))
    # clockwise while reversing: the centre is on the left of the bodies' heading, φ > 0
    assert _settled_phi(r.trace, sc.metrics.settle_after_s) == pytest.approx([expected] * 3, abs=1e-3)
    assert s["tracking"]["settled_rms_m"] < 1e-3


def test_unequal_links_settle_at_the_general_formula():
    """r_i² = r_{i−1}² + R_{i−1}² − F_i² and |φ_i| = atan(R_{i−1}/r_{i−1}) + atan(F_i/r_i)."""
    sc = load_scenario("scenarios/five_unequal.toml")
    r = run_engine(sc, "kinematic")
    R, F = sc.vehicle.hitch_rear_m, sc.vehicle.hitch_front_m
    radii = [0.0] * 6
    radii[5] = math.sqrt(3.0**2 - R[5] ** 2)  # the hinge runs on 3 m, R_5 behind the last axle
    for i in range(5, 0, -1):
        radii[i - 1] = math.sqrt(radii[i] ** 2 + F[i - 1] ** 2 - R[i - 1] ** 2)
    expected = [math.atan(R[i - 1] / radii[i - 1]) + math.atan(F[i - 1] / radii[i]) for i in range(1, 6)]
    assert r.summary["status"] == "ok"
    assert _settled_phi(r.trace, sc.metrics.settle_after_s) == pytest.approx(expected, abs=1e-3)
    assert r.summary["tracking"]["settled_rms_m"] < 1e-3


def test_line_with_offset_converges_to_the_line():
    sc = load_scenario("scenarios/line_offset.toml")
    r = run_engine(sc, "kinematic")
    s = r.summary
    assert s["status"] == "ok"
    assert s["tracking"]["max_m"] >= 0.19  # it did start 0.2 m off the line
    assert s["tracking"]["settled_rms_m"] < 1e-3
    assert s["hitch"]["final_rad"] == pytest.approx([0.0] * 3, abs=1e-3)


def test_rectangle_completes_every_turn_within_limits():
    sc = load_scenario("scenarios/rectangle.toml")
    r = run_engine(sc, "kinematic")
    assert r.summary["status"] == "ok", r.summary["reason"]
    assert r.summary["reference"]["distance_m"] >= sc.path.length  # at least one full lap
    assert_within_limits(r.trace, sc.limits, sc.controller.period_s)
    assert r.summary["tracking"]["max_m"] < 0.01


def test_too_tight_a_circle_ends_in_a_jackknife_not_a_crash():
    sc = load_scenario("scenarios/circle_r2.toml", {"path.radius_m": 0.9, "duration_s": 120.0})
    r = run_engine(sc, "kinematic")
    assert not r.summary["reference"]["feasible"]
    assert r.summary["status"] == "jackknife"
    assert "hitch_max_rad" in r.summary["reason"]


@pytest.mark.parametrize("n", [0, 1, 2, 4])
def test_circle_steady_state_for_every_train_length(n):
    """R = F on any n: settled φ_i = 2 atan(R / r) for all i, hinge error below 1 mm."""
    sc = load_scenario(
        "scenarios/circle_r2.toml",
        {
            "vehicle.trailers": n,
            "initial.hitch_rad": [0.0] * n,
            "duration_s": 240.0,
            "metrics.settle_after_s": 160.0,
        },
    )
    r = run_engine(sc, "kinematic")
    assert r.summary["status"] == "ok"
    assert r.summary["tracking"]["settled_rms_m"] < 1e-3
    expected = 2 * math.atan(0.52 / math.sqrt(2.0**2 - 0.52**2))
    assert _settled_phi(r.trace, 160.0) == pytest.approx([expected] * n, abs=1e-3)


def test_biased_potentiometers_lose_the_track_as_a_result_not_a_crash():
    """8° pot biases through the observer (it passes biases through): the true error passes the bound."""
    sc = load_scenario(
        "scenarios/circle_r2.toml",
        {
            "duration_s": 60.0,
            "sensors.pot_bias_deg": [8.0, -8.0, 8.0],
            "metrics.lost_track_m": 0.1,
            "estimator.hitch": "observer",
        },
    )
    r = run_engine(sc, "kinematic")
    assert r.summary["status"] == "lost_track" and "lost_track_m" in r.summary["reason"]
    err = r.trace.column("err_m")
    assert err[-1] > 0.1 and np.all(err[:-1] <= 0.1)  # stopped at the first row past the bound
    assert r.trace.control_steps == len(err) - 1
