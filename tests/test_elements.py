"""World elements: the cylinder's distance against a slow reference, and cylinders in both engines against
closed forms (the time the train reaches one on its path, the clearance to one beside it); one order of
element types everywhere."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailersim.runs.single import run_engine, run_scenario
from trailersim.scenario import ScenarioError, load_scenario
from trailersim.world.elements import ELEMENT_TYPES, OBSTACLE_TYPES, Cylinder
from trailersim.world.geometry import disc_distance, shape_distance
from trailersim.world.records import obstacle_array


def _slow_disc_distance(rect, cx, cy, radius, samples=4000) -> float:
    """The obvious reference: the least distance from the disc's centre to the rectangle (0 inside it),
    by sampling its boundary densely, less the radius."""
    rx, ry, hl, hw, yaw = rect
    c, s = math.cos(yaw), math.sin(yaw)
    u, v = c * (cx - rx) + s * (cy - ry), -s * (cx - rx) + c * (cy - ry)
    if abs(u) <= hl and abs(v) <= hw:
        return 0.0
    t = np.linspace(0.0, 1.0, samples)
    edges = np.concatenate(
        [
            np.column_stack([-hl + 2 * hl * t, np.full_like(t, hw)]),
            np.column_stack([-hl + 2 * hl * t, np.full_like(t, -hw)]),
            np.column_stack([np.full_like(t, hl), -hw + 2 * hw * t]),
            np.column_stack([np.full_like(t, -hl), -hw + 2 * hw * t]),
        ]
    )
    return max(float(np.min(np.hypot(edges[:, 0] - u, edges[:, 1] - v))) - radius, 0.0)


def test_the_disc_distance_matches_a_sampled_reference():
    rng = np.random.default_rng(7)
    for _ in range(300):
        rect = np.array([*rng.uniform(-1, 1, 2), *rng.uniform(0.05, 1.0, 2), rng.uniform(-math.pi, math.pi)])
        cx, cy = rng.uniform(-3, 3, 2)
        radius = rng.uniform(0.01, 0.8)
        ref = _slow_disc_distance(rect, cx, cy, radius)
        # [m] the sampled boundary's spacing (at most 2 m / 4000) bounds the reference's own error
        assert disc_distance(rect, cx, cy, radius) == pytest.approx(ref, abs=1e-3)
        shape = np.array(Cylinder(center=(cx, cy), radius_m=radius, height_m=1.0).shape)
        assert shape_distance(rect, shape) == disc_distance(rect, cx, cy, radius)


def test_the_element_types_are_one_ordered_list_with_distinct_lists_and_labels():
    assert len({t.KEY for t in ELEMENT_TYPES}) == len(ELEMENT_TYPES)
    assert len({t.LABEL for t in ELEMENT_TYPES}) == len(ELEMENT_TYPES)
    assert [t.KEY for t in OBSTACLE_TYPES] == ["walls", "boxes", "cylinders"]  # the obstacles' row order


def _cylinder_on_the_path(x_m: float, radius_m: float) -> dict:
    return {
        "duration_s": 60.0,
        "vehicle.trailers": 2,
        "initial.lateral_offset_m": 0.0,
        "path.length_m": 10.0,
        "path.speed_mps": 0.1,
        "world.cylinders": [{"center": [x_m, 0.0], "radius_m": radius_m}],
        "world.walls": [{"from": [0.0, 3.0], "to": [1.0, 3.0]}],  # out of the way: the cylinder is obstacle 2
    }


def test_a_cylinder_on_the_path_stops_both_engines_when_the_last_trailer_reaches_it():
    sc = load_scenario("scenarios/line_offset.toml", _cylinder_on_the_path(1.6, 0.1))
    result = run_scenario(sc, ["kinematic", "physics"])
    for engine, run in result.runs.items():
        s = run.summary
        assert s["status"] == "collision", (engine, s["reason"])
        assert "trailer 2 touched cylinder 1" in s["reason"]
    # closed form: reversing straight along +x, the last trailer's rear edge (centred on the path, flat
    # across it) first meets the cylinder at its nearest point, x = 1.6 − 0.1
    kin = result.runs["kinematic"].trace
    rear_edge = kin.column("hinge_x") - (sc.vehicle.hitch_rear_m[-1] - sc.footprints[-1].rear_m)
    face, period = 1.6 - 0.1, sc.controller.period_s
    assert not np.any(rear_edge >= face)  # no logged row has touched
    assert rear_edge[-1] < face <= rear_edge[-1] + 0.1 * period + 1e-9  # the period after the last row did
    t_kin = kin.column("t")[-1] + period
    t_phys = result.runs["physics"].trace.column("t")[-1] + period
    assert abs(t_phys - t_kin) <= 0.1  # [s] the contact's softness and the sensors' latency


def test_the_clearance_to_a_cylinder_beside_the_path_is_the_closed_form():
    side, radius = 0.8, 0.15
    overrides = {
        **_cylinder_on_the_path(1.0, radius),
        "duration_s": 80.0,  # the robot, 2.6 m behind the hinge, passes the cylinder too
        "world.cylinders": [{"center": [1.0, side], "radius_m": radius}],
        "world.walls": [],
    }
    sc = load_scenario("scenarios/line_offset.toml", overrides)
    s = run_engine(sc, "kinematic").summary
    assert s["status"] == "ok", s["reason"]
    # every body passes the cylinder on the path's centre line (zero hitch angles on a line, no offset):
    # the clearance is the gap from the widest body's side to the cylinder
    widest = max(f.width_m for f in sc.footprints)
    assert s["clearance"]["min_m"] == pytest.approx(side - radius - widest / 2, abs=1e-6)
    assert s["clearance"]["obstacle"] == "cylinder 1"


def test_a_cylinder_on_the_trains_start_is_refused_by_its_key():
    with pytest.raises(
        ScenarioError, match=r"world\.cylinders\[0\]: expected an obstacle clear of the train"
    ):
        load_scenario("scenarios/line_offset.toml", _cylinder_on_the_path(-1.56, 0.1))  # on trailer 1


def test_the_obstacle_rows_put_walls_then_boxes_then_cylinders():
    sc = load_scenario(
        "scenarios/line_offset.toml",
        {
            "world.cylinders": [{"center": [5.0, 3.0], "radius_m": 0.2}],
            "world.boxes": [{"center": [5.0, -3.0], "size": [0.2, 0.2, 0.2]}],
            "world.walls": [{"from": [0.0, 3.0], "to": [1.0, 3.0]}],
        },
    )
    names = [name for name, _ in sc.world.obstacles]
    assert names == ["wall 1", "box 1", "cylinder 1"]
    rows = obstacle_array(sc.world)
    assert rows[:, 0].tolist() == [0.0, 0.0, 1.0]  # RECT, RECT, DISC
    assert rows[2, 1:4].tolist() == [5.0, 3.0, 0.2]
