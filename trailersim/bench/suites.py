"""Benchmark suites: versioned files that generate their tasks from fixed seeds.

A suite file (``suites/*.toml``) names its generator (``tracks``, ``dock``,
``recover``, ``sensing``), the generator's version, a seed, how many tasks per
vehicle, the vehicles (``psr2``: the paper's robot with three trailers;
``car``: the lab-scale car-like tractor with two) and the generator's knobs.
:func:`generate` draws the tasks; each is a complete scenario (written out by
``trailersim bench`` as a file of its own, to be run and inspected alone) with
its goal. The suite's identity (:meth:`Suite.id_of`) is a hash of the file's
content, the generator's version and the tasks drawn, so two scorecards are
comparable only when they name the same id.

Every task is solvable by construction, with a stated margin:

- ``tracks``: random lines and arcs; every arc's steady hitch angles stay under
  ``limits.hitch_max_rad / margin`` and, for the car, its rear axle's steady
  radius over ``margin × L / tan δ_max``. Goal: the path's end reached with the
  tracked point within ``goal_error_m``.
- ``dock``: an approach line, one arc and a line into a bay between walls. A
  witness (VLTM in the kinematic engine) drives every task to its goal before
  the walls are placed, ``clearance_m`` off the band its bodies swept in the bay,
  and again with the walls; a task it cannot dock is drawn again. Goal: the last
  trailer's axle within ``goal_position_m`` and ``goal_heading_rad`` of the
  bay's pose, nothing touched.
- ``recover``: a straight line from a start off it (lateral offset, heading,
  folded hitches, drawn as the survival map draws them). Goal as ``tracks``.
- ``sensing``: ``tracks`` under the paper's sensor error (potentiometer noise,
  bias and backlash, noisy localisation at 10 Hz), a bias drawn per task and hitch, and fielded hitch
  sensing: readings missing in bursts (a share up to ``dropout_prob``) and late (up to ``latency_s``).

A task's ``duration_s`` is 1.25 times its drive plus 15 s (a recovery 60 s): the drive is its path's length
at its speed, or, for a track, the reference's planned time where that is longer (the plan slows it
through tight arcs, under the hitch-angle and rate limits). A controller that needs longer ends in
``timeout``. A task whose goal is the path's end stops as soon as it is reached
(``metrics.stop_at_goal_m``): the rest of its time would only hold the train still.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from trailersim.bench.tasks import Goal, Task
from trailersim.bench.witness import bay_walls, witness_docks
from trailersim.build import plan
from trailersim.kinematics.chain import InfeasibleCircleError, steady_circle
from trailersim.scenario import Scenario, ScenarioError, scenario_from_dict
from trailersim.scenario.reader import read_toml_file

GENERATORS = {"tracks": 3, "dock": 1, "recover": 2, "sensing": 4}  # each generator's version: bump it when
# the generator draws differently (its suites' ids change with it)
KINDS = tuple(GENERATORS)
SUITES_DIR = Path(__file__).resolve().parents[2] / "suites"  # the repository's suite files

# The vehicles a suite can name: scenario tables over the defaults (the PSR2's).
VEHICLES: dict[str, dict[str, Any]] = {
    "psr2": {"vehicle": {"trailers": 3}},
    "car": {
        "vehicle": {
            "trailers": 2,
            "hitch_rear_m": [0.3, 0.52, 0.52],
            "robot": {
                "kind": "car",
                "wheelbase_m": 0.45,
                "steer_max_rad": 0.5,
                "steer_rate_max_radps": 1.0,
                "steer_time_constant_s": 0.05,
                "front_m": 0.6,
                "rear_m": 0.2,
            },
        }
    },
}
PAPER_SENSORS = {  # the paper's error (scenarios/circle_pot_error.toml), the bias drawn per task
    "pot_noise_deg": 1.0,
    "pot_backlash_deg": 2.0,
    "adc_bits": 16,
    "loc_noise_m": 0.005,
    "loc_heading_noise_deg": 0.3,
    "loc_rate_hz": 10.0,
}
TRIES = 200  # draws per task before the generator gives up (a suite whose knobs admit no task)


@dataclass(frozen=True)
class Suite:
    """A suite file, read and checked.

    Attributes:
        source: the file.
        name: the suite's name (its file's stem unless ``name`` is given).
        kind: the generator.
        version: the suite file's own version.
        seed: the first seed of the task streams.
        tasks: tasks per vehicle.
        vehicles: the vehicles, from :data:`VEHICLES`.
        knobs: the generator's settings (its defaults filled in).
        text: the file's content (part of the id).
    """

    source: str
    name: str
    kind: str
    version: int
    seed: int
    tasks: int
    vehicles: tuple[str, ...]
    knobs: Mapping[str, Any]
    text: str = field(repr=False)

    def id_of(self, tasks: list[Task]) -> str:
        """The suite's identity: a hash of its file, the generator's version and the tasks drawn."""
        digest = hashlib.sha256()
        digest.update(self.text.encode())
        digest.update(f"generator {GENERATORS[self.kind]}".encode())
        for t in tasks:
            digest.update(json.dumps([t.name, t.scenario, t.goal.__dict__], sort_keys=True).encode())
        return f"{self.name}-v{self.version}-{digest.hexdigest()[:12]}"


KNOBS: dict[str, dict[str, Any]] = {  # each generator's knobs and their defaults
    "tracks": {
        "margin": 1.25,
        "arcs": [2, 3],
        "line_m": [1.0, 2.5],
        "arc_angle_deg": [30.0, 100.0],
        "radius_m": [1.2, 3.0],
        "speed_mps": [0.08, 0.1],
        "goal_error_m": 0.05,
    },
    "dock": {
        "margin": 1.25,
        "approach_m": [1.5, 3.0],
        "arc_angle_deg": [60.0, 100.0],
        "radius_m": [1.5, 3.0],
        "bay_m": [2.5, 3.5],
        "speed_mps": [0.05, 0.08],
        "clearance_m": 0.1,
        "goal_position_m": 0.15,
        "goal_heading_rad": 0.1,
    },
    "recover": {
        "line_m": 6.0,
        "lateral_m": 0.3,
        "heading_rad": 0.3,
        "hitch_rad": 0.3,
        "speed_mps": [0.05, 0.1],
        "goal_error_m": 0.05,
    },
}
KNOBS["sensing"] = dict(  # the tracks' knobs and the faults'
    KNOBS["tracks"], goal_error_m=0.1, dropout_prob=[0.0, 0.2], dropout_burst_s=0.5, latency_s=[0.0, 0.2]
)


def read_suite(path: str | Path) -> Suite:
    """Read and check a suite file.

    Raises:
        ScenarioError: a bad key or value, naming the file and the key.
    """
    path = Path(path)
    raw = read_toml_file(path)
    where = str(path)

    def bad(key: str, expected: str, got: Any) -> ScenarioError:
        return ScenarioError(f"{where}: {key}: expected {expected}, got {got!r}")

    known = {"name", "suite", "version", "seed", "tasks", "vehicles", "knobs"}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise bad(unknown[0], f"one of {', '.join(sorted(known))}", unknown[0])
    kind = raw.get("suite")
    if kind not in KINDS:
        raise bad("suite", f"one of {', '.join(KINDS)}", kind)
    ints = {"version": (1, 10**6), "seed": (0, 2**31), "tasks": (1, 10_000)}
    values = {}
    for key, (lo, hi) in ints.items():
        v = raw.get(key)
        if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
            raise bad(key, f"an integer from {lo} to {hi}", v)
        values[key] = v
    vehicles = raw.get("vehicles", list(VEHICLES))
    if not isinstance(vehicles, list) or not vehicles or any(v not in VEHICLES for v in vehicles):
        raise bad("vehicles", f"a non-empty list of {', '.join(VEHICLES)}", vehicles)
    if len(set(vehicles)) != len(vehicles):
        raise bad("vehicles", "each vehicle once", vehicles)
    name = raw.get("name", path.stem)
    if not isinstance(name, str) or not name or any(c in name for c in "/\\"):
        raise bad("name", "a name without path separators", name)
    knobs = dict(KNOBS[kind])
    given = raw.get("knobs", {})
    if not isinstance(given, dict):
        raise bad("knobs", "a table", given)
    for key, value in given.items():
        if key not in knobs:
            raise bad(
                f"knobs.{key}", f"one of {', '.join(sorted(knobs))} (the {kind} generator's knobs)", key
            )
        default = knobs[key]
        if isinstance(default, list):
            ok = (
                isinstance(value, list)
                and len(value) == 2
                and all(_number(x) for x in value)
                and 0 <= value[0] <= value[1]
            )
            if not ok:
                raise bad(f"knobs.{key}", "a range [low, high] of two numbers, 0 ≤ low ≤ high", value)
            if isinstance(default[0], int) and not all(isinstance(x, int) for x in value):
                raise bad(f"knobs.{key}", "a range of two integers", value)
        elif not _number(value) or value <= 0:
            raise bad(f"knobs.{key}", "a number > 0", value)
        knobs[key] = value
    if "margin" in knobs and knobs["margin"] < 1.0:
        raise bad("knobs.margin", "a number ≥ 1 (the feasibility margin)", knobs["margin"])
    return Suite(
        source=where,
        name=name,
        kind=kind,
        version=values["version"],
        seed=values["seed"],
        tasks=values["tasks"],
        vehicles=tuple(vehicles),
        knobs=knobs,
        text=path.read_text(encoding="utf-8"),
    )


def _number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def find_suite(name: str) -> Path:
    """A suite named on the command line: a file, or the stem of one of the repository's suites.

    Raises:
        ScenarioError: neither.
    """
    p = Path(name)
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise ScenarioError(f"{name}: no such suite file")
        return p
    found = SUITES_DIR / f"{name}.toml"
    if not found.is_file():
        names = ", ".join(sorted(f.stem for f in SUITES_DIR.glob("*.toml"))) or "none"
        raise ScenarioError(f"{name}: no such suite (the repository's: {names}; or a suite file's path)")
    return found


def generate(suite: Suite, count: int | None = None, on_task: Callable[[], None] | None = None) -> list[Task]:
    """The suite's tasks, vehicle by vehicle (``count`` per vehicle: the first of them; default all);
    ``on_task()`` is called after each is drawn (a progress bar).

    Task ``k`` of a vehicle is drawn from its own stream (seed, vehicle, k), so a suite's first tasks are
    the same whatever ``count`` is.

    Raises:
        ScenarioError: a generator found no task its knobs admit in :data:`TRIES` draws.
    """
    n = suite.tasks if count is None else min(count, suite.tasks)
    draw = {"tracks": _track, "sensing": _sensing, "dock": _dock, "recover": _recover}[suite.kind]
    tasks = []
    for vi, vehicle in enumerate(suite.vehicles):
        for k in range(n):
            rng = np.random.default_rng([suite.seed, vi, k])
            name = f"{suite.name}_{vehicle}_{k:03d}"
            for _ in range(TRIES):
                task = draw(suite, vehicle, name, rng)
                if task is not None:
                    tasks.append(task)
                    if on_task is not None:
                        on_task()
                    break
            else:
                raise ScenarioError(
                    f"{suite.source}: knobs: no {suite.kind} task for {vehicle} in {TRIES} draws "
                    "(the ranges admit no feasible one: widen radius_m or lower margin)"
                )
    return tasks


# -- the generators ------------------------------------------------------------------------------------


def _uniform(rng: np.random.Generator, span) -> float:
    return float(rng.uniform(span[0], span[1]))


def _base(vehicle: str, name: str, seed: int) -> dict[str, Any]:
    return json.loads(json.dumps({"name": name, "seed": seed, **VEHICLES[vehicle]}))  # a deep copy


def arc_feasible(sc: Scenario, radius_m: float, margin: float) -> bool:
    """An arc of ``radius_m`` traced by the tracked point is feasible with ``margin``: its steady hitch
    angles under ``limits.hitch_max_rad / margin`` and (a car) the rear axle's steady radius over
    ``margin × L / tan δ_max``."""
    try:
        steady = steady_circle(sc.vehicle, radius_m, sc.controller.virtual_link_m, backward=True)
    except InfeasibleCircleError:
        return False
    if max(abs(p) for p in steady.hitch_rad) > sc.limits.hitch_max_rad / margin:
        return False
    car = sc.limits.steering
    if car is not None:
        turning = car.wheelbase_m / math.tan(car.steer_max_rad)
        return abs(steady.axle_radius_m[0]) > margin * turning
    return True


def _ends_at_goal(task: Task, drive_s: float) -> Task:
    """A task whose goal is the path's end stops there (``metrics.stop_at_goal_m``): a run that reached it
    would only hold still for the rest of its time. Its figures count as settled over the second half of
    the drive (``drive_s`` [s]: the path's length at its speed, or a track's planned time where longer),
    not the second half of ``duration_s``, which ends after the goal."""
    metrics = task.scenario.setdefault("metrics", {})
    metrics["stop_at_goal_m"] = task.goal.error_m
    metrics["settle_after_s"] = round(drive_s / 2, 1)
    return task


TIME_FACTOR, SPARE_S = 1.25, 15.0  # a task's time: 1.25 × its drive, plus 15 s


def _duration(length_m: float, speed: float, extra_s: float = SPARE_S) -> float:
    return round(TIME_FACTOR * length_m / speed + extra_s, 1)


def _track_segments(suite: Suite, scenario: dict, rng: np.random.Generator) -> list[dict] | None:
    k = suite.knobs
    train = scenario_from_dict(scenario)  # the vehicle's chain and limits, for every arc
    arcs = int(rng.integers(k["arcs"][0], k["arcs"][1] + 1))
    segments: list[dict] = [{"line_m": round(_uniform(rng, k["line_m"]), 3)}]
    for _ in range(arcs):
        radius = round(_uniform(rng, k["radius_m"]), 3)
        if not arc_feasible(train, radius, k["margin"]):
            return None
        angle = math.radians(_uniform(rng, k["arc_angle_deg"])) * (1 if rng.random() < 0.5 else -1)
        segments.append({"arc_radius_m": radius, "arc_angle_rad": round(angle, 6)})
        segments.append({"line_m": round(_uniform(rng, k["line_m"]), 3)})
    return segments


def _length(segments: list[dict]) -> float:
    return sum(
        s.get("line_m", 0.0) + s.get("arc_radius_m", 0.0) * abs(s.get("arc_angle_rad", 0.0)) for s in segments
    )


def _track(suite: Suite, vehicle: str, name: str, rng: np.random.Generator) -> Task | None:
    scenario = _base(vehicle, name, int(rng.integers(2**31)))
    segments = _track_segments(suite, scenario, rng)
    if segments is None:
        return None
    speed = round(_uniform(rng, suite.knobs["speed_mps"]), 4)
    scenario["duration_s"] = _duration(_length(segments), speed)
    scenario["path"] = {
        "kind": "segments",
        "start": [0.0, 0.0],
        "heading_rad": 0.0,
        "segments": segments,
        "speed_mps": speed,
    }
    # the reference's own plan slows it through tight arcs (the hitch-angle and rate limits): the task's
    # time is the plan's, where that is longer than the path at its speed
    drive = max(_length(segments) / speed, plan(scenario_from_dict(scenario)).planned_duration_s)
    scenario["duration_s"] = _duration(drive * speed, speed)
    goal = Goal("end", error_m=suite.knobs["goal_error_m"])
    return _ends_at_goal(Task(name, vehicle, scenario, goal), drive)


def _sensing(suite: Suite, vehicle: str, name: str, rng: np.random.Generator) -> Task | None:
    task = _track(suite, vehicle, name, rng)
    if task is None:
        return None
    k = suite.knobs
    n = task.scenario["vehicle"]["trailers"]
    bias = [round(float(b), 3) for b in rng.uniform(-1.0, 1.0, n)]
    task.scenario["sensors"] = {
        **PAPER_SENSORS,
        "pot_bias_deg": bias,
        "hitch_dropout_prob": round(_uniform(rng, k["dropout_prob"]), 3),
        "hitch_dropout_burst_s": k["dropout_burst_s"],
        "hitch_latency_s": round(_uniform(rng, k["latency_s"]), 2),  # whole periods at 100 Hz
    }
    return task


def _recover(suite: Suite, vehicle: str, name: str, rng: np.random.Generator) -> Task | None:
    k = suite.knobs
    scenario = _base(vehicle, name, int(rng.integers(2**31)))
    n = scenario["vehicle"]["trailers"]
    speed = round(_uniform(rng, k["speed_mps"]), 4)
    scenario["duration_s"] = _duration(k["line_m"], speed, 60.0)
    scenario["path"] = {
        "kind": "line",
        "start": [0.0, 0.0],
        "heading_rad": 0.0,
        "length_m": k["line_m"],
        "speed_mps": speed,
    }
    scenario["initial"] = {
        "lateral_offset_m": round(float(rng.uniform(-k["lateral_m"], k["lateral_m"])), 4),
        "heading_offset_rad": round(float(rng.uniform(-k["heading_rad"], k["heading_rad"])), 4),
        "hitch_rad": [round(float(h), 4) for h in rng.uniform(-k["hitch_rad"], k["hitch_rad"], n)],
    }
    try:
        scenario_from_dict(scenario)  # a start the check refuses (a body on another) is drawn again
    except ScenarioError:
        return None
    goal = Goal("end", error_m=k["goal_error_m"])
    return _ends_at_goal(Task(name, vehicle, scenario, goal), k["line_m"] / speed)


def _dock(suite: Suite, vehicle: str, name: str, rng: np.random.Generator) -> Task | None:
    k = suite.knobs
    scenario = _base(vehicle, name, int(rng.integers(2**31)))
    radius = round(_uniform(rng, k["radius_m"]), 3)
    if not arc_feasible(scenario_from_dict(scenario), radius, k["margin"]):
        return None
    angle = math.radians(_uniform(rng, k["arc_angle_deg"])) * (1 if rng.random() < 0.5 else -1)
    segments = [
        {"line_m": round(_uniform(rng, k["approach_m"]), 3)},
        {"arc_radius_m": radius, "arc_angle_rad": round(angle, 6)},
        {"line_m": round(_uniform(rng, k["bay_m"]), 3)},
    ]
    speed = round(_uniform(rng, k["speed_mps"]), 4)
    scenario["duration_s"] = _duration(_length(segments), speed)
    scenario["path"] = {
        "kind": "segments",
        "start": [0.0, 0.0],
        "heading_rad": 0.0,
        "segments": segments,
        "speed_mps": speed,
    }
    sc = scenario_from_dict(scenario)
    end = sc.path.evaluate(sc.path.length)
    ex, ey, travel = float(end[0]), float(end[1]), float(end[2])
    link = sc.controller.virtual_link_m
    pose = (
        ex - link * math.cos(travel),
        ey - link * math.sin(travel),
        math.remainder(travel + math.pi, 2 * math.pi),
    )
    goal = Goal(
        "pose",
        pose=tuple(round(p, 9) for p in pose),
        position_m=k["goal_position_m"],
        heading_rad=k["goal_heading_rad"],
    )
    bay_start = sc.path.length - segments[-1]["line_m"]
    walls = bay_walls(scenario, bay_start, k["clearance_m"])
    if walls is None:
        return None
    scenario["world"] = {"walls": walls}
    task = Task(name, vehicle, scenario, goal)
    return task if witness_docks(task) else None
