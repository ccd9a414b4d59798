"""The literature's controllers (lq_path, pursuit_lq): their models against the chain, and closed loops.

The steady hitch angles on a circle do not depend on the controller: every
controller must settle on the closed form, and converge onto a line from an
offset, in both engines.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailersim.cli import main
from trailersim.control.catalogue import CONTROLLERS
from trailersim.control.linear import (
    equilibrium,
    frenet_rates,
    linearise,
    lq_gain,
    max_curvature,
    project,
)
from trailersim.control.pursuit_lq import PursuitLQController
from trailersim.kinematics import paths
from trailersim.kinematics.chain import Vehicle, axle_positions, controlled_point, state_derivative
from trailersim.runs.single import run_engine
from trailersim.scenario import ScenarioError, load_scenario

from .conftest import defaults
from .test_scenarios import assert_within_limits

LITERATURE = ("lq_path", "pursuit_lq")
UNEQUAL = Vehicle(hitch_rear_m=(0.3, 0.5, 0.4, 0.6), hitch_front_m=(0.7, 0.4, 0.5))


def _closed_form_hitch(vehicle: Vehicle, point_radius: float, link: float) -> list[float]:
    """|φ_i| on a circle, from the axle radii r_i² = r_{i−1}² + R_{i−1}² − F_i² (an independent recursion)."""
    n, R, F = vehicle.trailers, vehicle.hitch_rear_m, vehicle.hitch_front_m
    r = [0.0] * (n + 1)
    r[n] = math.sqrt(point_radius**2 - link**2)
    for i in range(n, 0, -1):
        r[i - 1] = math.sqrt(r[i] ** 2 + F[i - 1] ** 2 - R[i - 1] ** 2)
    return [math.atan(R[i - 1] / r[i - 1]) + math.atan(F[i - 1] / r[i]) for i in range(1, n + 1)]


@pytest.mark.parametrize(
    "vehicle", [Vehicle.uniform(3), UNEQUAL, Vehicle.uniform(1)], ids=["psr2", "unequal", "one"]
)
@pytest.mark.parametrize("curvature", [0.4, -0.4, 0.7])
def test_equilibrium_is_the_closed_form_circle_and_a_rest_point_of_the_error_model(vehicle, curvature):
    link = vehicle.hitch_rear_m[-1]
    eq = equilibrium(vehicle, curvature, link)
    expected = _closed_form_hitch(vehicle, 1 / abs(curvature), link)
    # a left turn in the direction of travel puts the centre right of the (reversed) bodies: φ < 0
    assert eq.hitch == pytest.approx([-math.copysign(p, curvature) for p in expected], abs=1e-12)
    assert frenet_rates(vehicle, link, eq, [0.0, 0.0, *eq.hitch], eq.w0) == pytest.approx(
        [0.0] * (vehicle.trailers + 2), abs=1e-12
    )
    # unit speed of the tracked point: the robot's speed is r_0 / ρ (its radius over the point's)
    assert abs(eq.v0) == pytest.approx(
        math.sqrt(
            (1 / curvature) ** 2
            - link**2
            + sum(
                f * f - r * r for f, r in zip(vehicle.hitch_front_m, vehicle.hitch_rear_m[:-1], strict=True)
            )
        )
        * abs(curvature),
        rel=1e-9,
    )


@pytest.mark.parametrize("vehicle", [Vehicle.uniform(3), UNEQUAL], ids=["psr2", "unequal"])
def test_the_frenet_model_moves_like_the_chain(vehicle):
    """Off the equilibrium, the error model's ż, φ̇ match the chain's state derivative at the same configuration."""
    link, kappa = vehicle.hitch_rear_m[-1], 0.5
    eq = equilibrium(vehicle, kappa, link)
    z, heading_error = 0.03, 0.02
    phi = [p + d for p, d in zip(eq.hitch, (0.02, -0.01, 0.015), strict=False)]
    w0 = eq.w0 + 0.05
    # the path: a circle of radius 1/κ about (0, 1/κ), h's foot point at the origin heading +x
    theta_n = eq.heading_offset + heading_error + math.pi
    thetas = [theta_n]
    for p in reversed(phi):
        thetas.insert(0, thetas[0] + p)
    # place the train so that h = (0, z)
    hx, hy = controlled_point(vehicle, 0.0, 0.0, thetas, link, True)
    q = [-hx, z - hy, *thetas]
    assert controlled_point(vehicle, q[0], q[1], thetas, link, True) == pytest.approx((0.0, z), abs=1e-12)
    dq = state_derivative(vehicle, q, eq.v0, w0)
    # h's velocity by finite differences of the configuration
    eps = 1e-7
    q2 = [a + eps * b for a, b in zip(q, dq, strict=True)]
    h2 = controlled_point(vehicle, q2[0], q2[1], q2[2:], link, True)
    rates = frenet_rates(vehicle, link, eq, [z, heading_error, *phi], w0)
    centre = (0.0, 1 / kappa)
    z_next = 1 / kappa - math.hypot(h2[0] - centre[0], h2[1] - centre[1])
    assert (z_next - z) / eps == pytest.approx(rates[0], rel=1e-5, abs=1e-7)
    phi_rates = [dq[2 + i] - dq[3 + i] for i in range(vehicle.trailers)]
    assert rates[2:] == pytest.approx(phi_rates, rel=1e-9)


@pytest.mark.parametrize("curvature", [0.0, 0.5])
def test_the_lq_gain_stabilises_the_linearised_train(curvature):
    vehicle = Vehicle.uniform(3)
    a, b = linearise(vehicle, 0.52, equilibrium(vehicle, curvature, 0.52))
    assert np.max(np.linalg.eigvals(a).real) > 0.1  # reversing, the open chain is unstable
    k = lq_gain(a, b, np.eye(5), 1.0)
    assert np.max(np.linalg.eigvals(a - b @ k[None, :]).real) < 0.0


def test_max_curvature_is_where_the_steady_hitch_angle_reaches_the_limit():
    vehicle = Vehicle.uniform(3)
    kappa = max_curvature(vehicle, 0.52, 1.0)
    assert max(abs(p) for p in equilibrium(vehicle, kappa, 0.52).hitch) == pytest.approx(1.0, abs=1e-6)


def test_projection_onto_a_circle_is_the_radial_foot_point():
    path = paths.circle((0.0, 0.0), 2.0, clockwise=False, start_angle_rad=0.0)  # starts at (2, 0) going up
    s, z, _, kappa = project(path, 0.0, (1.8 * math.cos(0.3), 1.8 * math.sin(0.3)))
    assert s == pytest.approx(0.6, abs=1e-9)
    assert z == pytest.approx(0.2, abs=1e-9)  # inside a left-turning circle: left of the path
    assert kappa == pytest.approx(0.5)


def test_pure_pursuit_on_the_steady_circle_asks_for_that_circle():
    """With the tracked point on a circle in its steady state, every goal on the circle gives its curvature."""
    vehicle, link, radius = Vehicle.uniform(3), 0.52, 2.0
    sc = defaults()
    path = paths.circle((0.0, 0.0), radius, clockwise=False, start_angle_rad=0.0)
    ctl = PursuitLQController(
        vehicle,
        sc.limits,
        path,
        link_m=link,
        lookahead_m=0.5,
        hitch_weight=1.0,
        input_weight=1.0,
        speed_gain=1.0,
    )
    eq = equilibrium(vehicle, 1 / radius, link)
    travel = math.pi / 2 + eq.heading_offset  # at (2, 0) the path heads +y
    axle = (radius * math.cos(0.0) - link * math.cos(travel), -link * math.sin(travel))
    assert math.hypot(*axle) == pytest.approx(math.sqrt(radius**2 - link**2))
    for angle in (0.2, 0.5, 1.0):
        goal = (radius * math.cos(angle), radius * math.sin(angle))
        assert ctl.pursuit_curvature(axle, travel, goal) == pytest.approx(1 / radius, rel=1e-9)


def _run(name, kind, engine, **overrides):
    sc = load_scenario(f"scenarios/{name}.toml", {"controller.kind": kind, **overrides})
    return sc, run_engine(sc, engine)


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
@pytest.mark.parametrize("kind", LITERATURE)
def test_every_controller_settles_on_the_closed_form_circle(kind, engine):
    # from a straight train; the pursuit's cascade takes longer than VLTM's 150 s to settle: the last 100 s
    sc, r = _run("circle_r2", kind, engine, **{"metrics.settle_after_s": 200.0})
    assert r.summary["status"] == "ok", r.summary["reason"]
    assert_within_limits(r.trace, sc.limits, sc.controller.period_s)
    expected = 2 * math.atan(0.52 / math.sqrt(2.0**2 - 0.52**2))
    t = r.trace.column("t")
    settled = r.trace.columns_like("phi_")[t >= sc.metrics.settle_after_s].mean(axis=0)
    tol, rms = (1e-3, 1e-3) if engine == "kinematic" else (0.01, 5e-3)  # contact creep in physics
    assert settled == pytest.approx([expected] * 3, abs=tol)
    assert r.summary["tracking"]["settled_rms_m"] < rms


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
@pytest.mark.parametrize("kind", LITERATURE)
def test_every_controller_converges_onto_the_line_from_an_offset(kind, engine):
    sc, r = _run("line_offset", kind, engine)
    s = r.summary
    assert s["status"] == "ok", s["reason"]
    assert_within_limits(r.trace, sc.limits, sc.controller.period_s)
    assert s["tracking"]["max_m"] >= 0.19  # it did start 0.2 m off the line
    assert s["tracking"]["settled_rms_m"] < (1e-3 if engine == "kinematic" else 5e-3)
    assert s["hitch"]["final_rad"] == pytest.approx([0.0] * 3, abs=1e-2 if engine == "physics" else 1e-3)


@pytest.mark.parametrize("kind", LITERATURE)
def test_general_links_settle_on_their_closed_form(kind):
    sc, r = _run("five_unequal", kind, "kinematic")
    assert r.summary["status"] == "ok", r.summary["reason"]
    expected = _closed_form_hitch(sc.vehicle, 3.0, sc.vehicle.hitch_rear_m[-1])
    t = r.trace.column("t")
    settled = np.abs(r.trace.columns_like("phi_")[t >= sc.metrics.settle_after_s].mean(axis=0))
    assert settled == pytest.approx(expected, abs=1e-3)


@pytest.mark.parametrize("kind", LITERATURE)
def test_a_reversing_controller_driving_forward_is_bad_input_naming_the_direction(kind, tmp_path, capsys):
    f = tmp_path / "fwd.toml"
    f.write_text(f'[controller]\nkind = "{kind}"\ndirection = "forward"\n')
    with pytest.raises(ScenarioError, match=r"controller\.direction.*backward"):
        load_scenario(f)
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err
    assert "controller.direction" in err and "Traceback" not in err


def test_a_key_of_another_controller_is_unknown():
    with pytest.raises(ScenarioError, match=r"controller\.lookahead_m"):
        defaults(**{"controller.kind": "lq_path", "controller.lookahead_m": 1.0})
    with pytest.raises(ScenarioError, match=r"controller\.lateral_weight.*> 0"):
        defaults(**{"controller.kind": "lq_path", "controller.lateral_weight": 0.0})


def test_controllers_lists_the_literature(capsys):
    assert main(["controllers"]) == 0
    out = capsys.readouterr().out.splitlines()
    names = [line.split()[0] for line in out if line and not line.startswith(" ")]
    assert len(CONTROLLERS) >= 3
    for kind in CONTROLLERS:
        assert kind in names


def test_axle_of_the_pursuit_frame_is_the_chain_axle():
    """The pursuit's travel frame: the tracked point lies L ahead of the last axle along the travel."""
    vehicle = Vehicle.uniform(2)
    thetas = [0.3, 0.1, -0.2]
    axle = axle_positions(vehicle, 1.0, 2.0, thetas)[-1]
    h = controlled_point(vehicle, 1.0, 2.0, thetas, 0.52, True)
    travel = thetas[-1] + math.pi
    assert h == pytest.approx((axle[0] + 0.52 * math.cos(travel), axle[1] + 0.52 * math.sin(travel)))


@pytest.mark.parametrize("kind", LITERATURE)
def test_a_circle_without_a_steady_state_is_a_result_not_an_error(kind):
    """R = 0.5 m is tighter than the links allow: `check` calls the path infeasible, the run is a result."""
    _, r = _run("circle_r2", kind, "kinematic", duration_s=60.0, **{"path.radius_m": 0.5})
    assert not r.summary["reference"]["feasible"]
    assert r.summary["status"] in ("ok", "jackknife", "lost_track"), r.summary["reason"]
    assert np.all(np.isfinite(r.trace.data))
