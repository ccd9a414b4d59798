"""The world: closed-form swept band and off-tracking, walls that stop the train, ramps, height fields, bad input."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from trailersim.build import initial_configuration, make_loop
from trailersim.cli import main
from trailersim.engines.loop import run_closed_loop
from trailersim.runs.single import run_engine, run_scenario
from trailersim.scenario import ScenarioError, load_scenario, scenario_from_dict
from trailersim.world.geometry import rect_distance
from trailersim.world.terrain import ISO_8608_GD, N0, iso8608_heights, profile_std_m

# an unequal 2-trailer train on a 2.5 m circle of its hinge (R_n = L = 0.5 m), to its steady state
CIRCLE = {
    "duration_s": 260.0,
    "metrics.settle_after_s": 200.0,
    "vehicle.trailers": 2,
    "vehicle.hitch_rear_m": [0.4, 0.6, 0.5],
    "vehicle.hitch_front_m": [0.7, 0.45],
    "vehicle.robot.width_m": 0.5,
    "vehicle.robot.front_m": 0.35,
    "vehicle.robot.rear_m": 0.25,
    "vehicle.trailer.width_m": [0.36, 0.3],
    "vehicle.trailer.front_m": [0.2, 0.3],
    "vehicle.trailer.rear_m": [0.3, 0.2],
    "path.radius_m": 2.5,
}


def _steady_circle(sc) -> tuple[list[float], float, float]:
    """Axle radii ρ_0..ρ_n (from the hinge's radius by ρ_{i−1}² = ρ_i² + F_i² − R_{i−1}²) and the swept band's
    inner and outer radii: each footprint's inner edge at ρ − w/2 (its foot is the axle's), its outer
    corners at sqrt((ρ + w/2)² + max(front, rear)²)."""
    rear, front, n = sc.vehicle.hitch_rear_m, sc.vehicle.hitch_front_m, sc.vehicle.trailers
    link = sc.controller.virtual_link_m
    rho = [0.0] * (n + 1)
    rho[n] = math.sqrt(2.5**2 - link**2)
    for i in range(n, 0, -1):
        rho[i - 1] = math.sqrt(rho[i] ** 2 + front[i - 1] ** 2 - rear[i - 1] ** 2)
    inner = min(r - f.width_m / 2 for r, f in zip(rho, sc.footprints, strict=True))
    outer = max(
        math.hypot(r + f.width_m / 2, max(f.front_m, f.rear_m))
        for r, f in zip(rho, sc.footprints, strict=True)
    )
    return rho, inner, outer


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
def test_swept_band_and_offtracking_on_a_steady_circle_match_the_closed_forms(engine):
    sc = load_scenario("scenarios/circle_r2.toml", CIRCLE)
    s = run_engine(sc, engine).summary
    assert s["status"] == "ok", s["reason"]
    rho, inner, outer = _steady_circle(sc)
    tol = 2e-3 if engine == "kinematic" else 5e-3  # [m] edge sampling (0.5 mm) and settling; physics: slip
    # clockwise: the centre lies to the right, so the inner side is the negative lateral offset
    lo, hi = s["swept"]["band_m"]
    assert lo == pytest.approx(inner - 2.5, abs=tol)
    assert hi == pytest.approx(outer - 2.5, abs=tol)
    assert s["swept"]["width_m"] == pytest.approx(outer - inner, abs=2 * tol)
    assert s["offtracking_m"] == pytest.approx([2.5 - r for r in rho], abs=tol)
    assert s["clearance"]["min_m"] is None  # no walls, no boxes


def _wall_across(distance_m: float) -> dict:
    return {
        "duration_s": 60.0,
        "vehicle.trailers": 2,
        "initial.lateral_offset_m": 0.0,
        "path.length_m": 10.0,
        "path.speed_mps": 0.1,
        "world.walls": [{"from": [distance_m, -1.0], "to": [distance_m, 1.0], "thickness_m": 0.1}],
    }


def test_a_wall_across_the_path_ends_both_engines_in_a_collision_when_the_footprints_say():
    sc = load_scenario("scenarios/line_offset.toml", _wall_across(1.5))
    result = run_scenario(sc, ["kinematic", "physics"])
    # the footprints' geometry, row by row (the obvious check: the last trailer's rear edge against the
    # wall's face, at 0.1 m/s)
    kin = result.runs["kinematic"].trace
    rear_edge = kin.column("hinge_x") - (sc.vehicle.hitch_rear_m[-1] - sc.footprints[-1].rear_m)
    face = 1.5 - 0.05
    for engine, run in result.runs.items():
        s = run.summary
        assert s["status"] == "collision", (engine, s["reason"])
        assert "trailer 2 touched wall 1" in s["reason"]
    period = sc.controller.period_s
    assert not np.any(
        rear_edge >= face
    )  # no logged row has crossed: the run stopped on the period it touched
    assert rear_edge[-1] < face <= rear_edge[-1] + 0.1 * period + 1e-9  # ... the period after the last row
    t_kin = kin.column("t")[-1] + period  # the state after the last row is the one that touched
    t_phys = result.runs["physics"].trace.column("t")[-1] + period
    assert abs(t_phys - t_kin) <= 0.1  # [s] the contact's softness: a millimetre at 0.1 m/s, and the latency


def test_a_fold_is_a_jackknife_by_touch_in_both_engines_not_bodies_passing_through():
    """A reversing turn far tighter than the train can follow, with the hitch limit out of the way: the
    trailers fold until two that are not neighbours touch (the hitches' stops out of the way too)."""
    overrides = {
        "duration_s": 120.0,
        "limits.hitch_max_rad": 3.1,
        "vehicle.trailer.hitch_stop_rad": [3.1, 3.1, 3.1],
        "limits.v_max_mps": 0.3,
        "limits.w_max_radps": 1.0,
        "limits.dv_max_mps2": 1.0,
        "limits.dw_max_radps2": 2.0,
        "path.radius_m": 0.4,
        "path.speed_mps": 0.2,
    }
    sc = load_scenario("scenarios/circle_r2.toml", overrides)
    for engine in ("kinematic", "physics"):
        run = run_engine(sc, engine)
        s = run.summary
        assert s["status"] == "jackknife", (engine, s["reason"])
        assert "touched (a fold)" in s["reason"]
        # before the last row no two non-neighbouring footprints overlapped (the geometry, row by row)
        tr = run.trace
        names = ["x0", "y0", "theta0", *(f"phi_{i}" for i in range(1, 4))]
        for row in tr.data[:: max(1, len(tr.data) // 200)][:-1]:
            state = dict(zip(names, (row[tr.columns.index(c)] for c in names), strict=True))
            assert _least_fold_gap(sc, state) > 0.0


def _least_fold_gap(sc, state) -> float:
    from trailersim.kinematics.chain import headings_from_hitch
    from trailersim.world.geometry import rects_into
    from trailersim.world.records import footprint_array

    thetas = np.array(headings_from_hitch(state["theta0"], [state[f"phi_{i}"] for i in range(1, 4)]))
    rects = np.empty((4, 5))
    rects_into(
        sc.vehicle.rear,
        sc.vehicle.front,
        footprint_array(sc.footprints),
        state["x0"],
        state["y0"],
        thetas,
        rects,
    )
    return min(rect_distance(rects[i], rects[j]) for i in range(4) for j in range(i + 2, 4))


def test_on_a_long_ramp_the_bodies_pitch_at_its_angle_and_the_robot_rises_along_it():
    rise, length = 8.0 / 12, 8.0  # 1:12, from x = 1 to 9
    overrides = {
        "duration_s": 200.0,
        "vehicle.trailers": 1,
        "physics.caster": "swivel",
        "initial.lateral_offset_m": 0.0,
        "metrics.settle_after_s": 100.0,
        "path.length_m": 8.0,  # the hinge stops on the slope, the whole train on it
        "world.ramps": [{"center": [5.0, 0.0], "size": [length, 2.0], "rise_m": rise}],
    }
    sc = load_scenario("scenarios/line_offset.toml", overrides)
    loop = make_loop(sc, "physics")
    trace = run_closed_loop(loop)
    plant = loop.plant
    x0 = trace.column("x0")[-1]
    assert trace.status.value == "ok", trace.reason
    assert 1.0 + 0.5 < x0 < 9.0 - 0.5, "the robot should be on the slope at the end"
    z0 = float(plant.data.qpos[plant.adr.root + 2]) - sc.physics.hitch_height_m
    assert z0 == pytest.approx((x0 - 1.0) * rise / length, abs=3e-3)  # [m] the wheels' contact depth
    # [rad] the largest pitch of any body: the robot's sprung casters give a little under the train's push
    assert trace.column("pitch_max")[-1] == pytest.approx(math.atan2(rise, length), abs=0.01)
    initial = np.array(initial_configuration(sc))
    assert initial[0] < 1.0  # it started on the flat floor


def test_iso8608_fields_have_their_class_spectrum_and_level():
    rng = np.random.default_rng(5)
    res, size = 0.05, (40.0, 40.0)
    h = iso8608_heights(size, res, "C", rng)
    assert h.min() == 0.0
    assert h.std() > 0.6 * profile_std_m("C", 1 / 40.0, 0.5 / res)  # the band's variance, and more below it
    # every row is a profile: its one-sided displacement PSD follows G_d(n0) (n / n0)^-2
    x = h - h.mean(axis=1, keepdims=True)
    psd = (np.abs(np.fft.rfft(x, axis=1)) ** 2).mean(axis=0) * 2 * res / h.shape[1]
    n = np.fft.rfftfreq(h.shape[1], d=res)
    band = (n >= 0.5) & (n <= 5.0)
    slope = np.polyfit(np.log(n[band]), np.log(psd[band]), 1)[0]
    assert slope == pytest.approx(-2.0, abs=0.15)
    level = np.exp(np.mean(np.log(psd[band] * (n[band] / N0) ** 2)))  # G_d(n0) implied by the band
    assert level == pytest.approx(ISO_8608_GD["C"], rel=0.25)


def test_wheels_stay_on_a_height_field_without_sinking_into_it():
    """The wheels' and casters' spheres on MuJoCo's height-field prisms, after driving on a very rough (class
    D) floor: no contact sinks deeper than the ground contact's softness, and every body touches the ground
    (the hitches, which pitch and roll here, carry the rest)."""
    sc = load_scenario("scenarios/rough_floor.toml", {"duration_s": 20.0, "world.heightfield.roughness": "D"})
    loop = make_loop(sc, "physics")
    trace = run_closed_loop(loop)
    assert trace.status.value == "ok", trace.reason
    m, d = loop.plant.model, loop.plant.data
    touching: dict[int, set[int]] = {}
    body_of = loop.plant._body_of_geom()
    for c in d.contact[: d.ncon]:
        g1, g2 = int(c.geom1), int(c.geom2)
        if "terrain" in (m.geom(g1).name, m.geom(g2).name):
            other = g2 if m.geom(g1).name == "terrain" else g1
            assert c.dist > -3e-3, m.geom(other).name  # [m] sinking: deeper than the contact's softness
            touching.setdefault(body_of[other], set()).add(other)
    assert all(touching.get(b) for b in range(sc.vehicle.trailers + 1)), touching


BAD = [
    (
        {"world.walls": [{"from": [1.0, 1.0], "to": [1.0, 1.0]}]},
        "world.walls: expected walls of non-zero length",
    ),
    (
        {"world.ramps": [{"center": [3.0, 0.0], "size": [1.0, 1.0], "rise_m": 0.5}]},
        "world.ramps: expected ramps of grade rise_m / size[0] <= 0.25",
    ),
    (
        {"world.boxes": [{"center": [-1.56, 0.0], "size": [0.4, 0.4, 0.5]}]},
        "world.boxes[0]: expected an obstacle clear of the train's start",
    ),
    ({"world.heightfield.file": "missing.npy"}, "world.heightfield.file: expected a .npy file of heights"),
    (
        {"world.heightfield.roughness": "B", "world.heightfield.size": [3.0, 3.0]},
        "world.heightfield.size: expected a height field under the whole path",
    ),
]


@pytest.mark.parametrize(("overrides", "message"), BAD)
def test_bad_world_input_is_refused_naming_the_key(overrides, message):
    base = {"path": {"kind": "line", "start": [0.0, 0.0], "heading_rad": 0.0, "length_m": 5.0}}
    with pytest.raises(ScenarioError, match=re.escape(message)):
        scenario_from_dict(base, overrides=overrides)


@pytest.mark.parametrize(
    ("heights", "message"),
    [
        (np.zeros(5), "expected a 2-D array of heights"),
        (np.full((4, 4), np.nan), "expected finite heights"),
    ],
)
def test_a_bad_height_field_file_is_exit_2_at_check(tmp_path, capsys, heights, message):
    np.save(tmp_path / "floor.npy", heights)
    scenario = tmp_path / "s.toml"
    scenario.write_text('[world.heightfield]\nfile = "floor.npy"\nresolution_m = 1.0\n')
    assert main(["check", str(scenario)]) == 2
    err = capsys.readouterr().err
    assert "world.heightfield.file" in err and message in err and "Traceback" not in err


def test_a_key_of_a_table_in_a_list_can_be_set_by_its_index_and_a_bad_index_is_named():
    base = {"world": {"bumps": [{"center": [2.0, 0.0], "length_m": 1.0, "width_m": 0.05, "height_m": 0.02}]}}
    sc = scenario_from_dict(base, overrides={"world.bumps.0.height_m": 0.03})
    assert sc.world.ground[0].height_m == 0.03 and base["world"]["bumps"][0]["height_m"] == 0.02
    with pytest.raises(
        ScenarioError, match=r"world\.bumps\.1\.height_m: expected the index of one of the list's 1"
    ):
        scenario_from_dict(base, overrides={"world.bumps.1.height_m": 0.03})
