"""Scenario files (TOML): strict loading into frozen parameter objects.

One file is one experiment. :func:`trailersim.scenario.schema.read_values`
checks every key once, here at the boundary, against the schema; this module
turns the values into the parameter objects each layer takes (the vehicle,
limits, controller, path, sensors, the generator's :class:`ModelParams`,
metrics). The rest of the package trusts them.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path as FsPath
from typing import Any

import numpy as np

import trailersim
from trailersim.control import catalogue
from trailersim.control.params import ControllerParams, EstimatorParams
from trailersim.control.user_code import source_digest
from trailersim.kinematics import paths
from trailersim.kinematics.chain import Vehicle, axle_positions
from trailersim.kinematics.limits import Limits, Steering
from trailersim.kinematics.start import start_configuration
from trailersim.mjcf.params import (
    GROUND_EXTENT_M,
    PSR2_ROBOT,
    PSR2_TRAILER,
    BodyParams,
    CarBody,
    ModelParams,
    Patch,
)
from trailersim.mjcf.step import PhysicsStep
from trailersim.scenario.reader import ScenarioError, apply_overrides, read_toml_file
from trailersim.scenario.schema import KEYS, Values, physics_step, read_values
from trailersim.sensors.params import SensorParams
from trailersim.world import terrain
from trailersim.world.elements import ELEMENT_TYPES, OBSTACLE_TYPES
from trailersim.world.elements.base import RECT
from trailersim.world.records import Footprint, World, footprint_array

DEG = math.pi / 180.0  # [rad/deg]


@dataclass(frozen=True, kw_only=True)
class InitialParams:
    """Initial configuration relative to the path start (train straight by default).

    Attributes:
        lateral_offset_m: the controlled point starts this far left of the path start [m].
        heading_offset_rad: heading of the leading body from the path tangent [rad].
        hitch_rad: ``φ_1..φ_n`` [rad], shape ``(n,)``.
    """

    lateral_offset_m: float
    heading_offset_rad: float
    hitch_rad: tuple[float, ...]


@dataclass(frozen=True, kw_only=True)
class MetricsParams:
    """What the metrics count as settled, and when the track counts as lost.

    Attributes:
        settle_after_s: rows with ``t ≥`` this count as settled [s].
        lost_track_m: hinge error beyond which the run stops as ``lost_track`` [m].
        stall_s: the reference standing still this long short of the path's end stops the run as
            ``stalled`` [s].
        stop_at_goal_m: the run ends, ``ok``, once the reference has reached the path's end and the
            tracked point is within this distance of it [m] (None: it runs its whole duration).
    """

    settle_after_s: float
    lost_track_m: float
    stall_s: float = math.inf
    stop_at_goal_m: float | None = None


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """A validated experiment.

    Attributes:
        source: the file it came from (errors and summaries name it).
        name: the scenario's name.
        duration_s: simulated time [s].
        seed: seed of every random stream.
        vehicle: link geometry.
        limits: input limits and the jackknife threshold.
        controller: the controller and the control loop.
        estimator: the estimators.
        path: the controlled point's path.
        path_kind: ``"line"``, ``"circle"``, ``"polyline"`` or ``"segments"``.
        speed_mps: nominal reference speed [m/s].
        initial: the start relative to the path.
        sensors: sensor error settings.
        physics: the MJCF generator's parameters (vehicle, payloads, casters, floor, timestep).
        metrics: settled window and the lost-track bound.
        footprints: each body's rectangle on its axle, robot first (``[vehicle.robot]``,
            ``[vehicle.trailer]``).
        world: the walls, boxes, ramps, bumps and height field (``[world]``).
        chosen_step: the physics step the scenario chose and why (``"auto"`` by the rule of
            :mod:`trailersim.mjcf.step`, ``"declared"``, or ``"verify"`` in a verifying run's); ``physics``
            carries its settings (read it through :attr:`step`).
        fingerprint: a hash of every resolved key (defaults and overrides included, the seed too), a
            user controller's source and the trailersim version: two scenarios with equal
            fingerprints run the same experiment.
    """

    source: str
    name: str
    duration_s: float
    seed: int
    vehicle: Vehicle
    limits: Limits
    controller: ControllerParams
    estimator: EstimatorParams
    path: paths.Path
    path_kind: str
    speed_mps: float
    initial: InitialParams
    sensors: SensorParams
    physics: ModelParams
    metrics: MetricsParams
    footprints: tuple[Footprint, ...]
    world: World
    chosen_step: PhysicsStep
    fingerprint: str

    @property
    def step(self) -> PhysicsStep:
        """The physics step and why: :attr:`chosen_step` while ``physics`` still carries it, else (code that
        replaced ``physics``'s settings) ``"declared"`` with ``physics``'s."""
        p, chosen = self.physics, self.chosen_step
        if (p.timestep_s, p.ground_time_constant_s, p.integrator) == (
            chosen.timestep_s,
            chosen.ground_time_constant_s,
            chosen.integrator,
        ):
            return chosen
        return replace(
            chosen,
            timestep_s=p.timestep_s,
            ground_time_constant_s=p.ground_time_constant_s,
            integrator=p.integrator,
            rule="declared",
        )

    @property
    def control_steps(self) -> int:
        """Control periods in ``duration_s``."""
        return round(self.duration_s * self.controller.rate_hz)


def load_scenario(
    path: str | FsPath, overrides: Mapping[str, Any] | None = None, *, raw: Mapping[str, Any] | None = None
) -> Scenario:
    """Load and validate a scenario file.

    Args:
        path: the TOML file (also names the scenario and its errors).
        overrides: dotted keys to set before validation (``{"seed": 3}``).
        raw: already parsed contents of ``path`` (skips reading it).

    Raises:
        ScenarioError: on any bad input.
    """
    data = read_toml_file(path) if raw is None else dict(raw)
    path = FsPath(path)
    return scenario_from_dict(data, source=str(path), stem=path.stem, folder=path.parent, overrides=overrides)


def scenario_from_dict(
    data: Mapping[str, Any],
    *,
    source: str = "<scenario>",
    stem: str = "scenario",
    folder: str | FsPath = ".",
    overrides: Mapping[str, Any] | None = None,
) -> Scenario:
    """Validate parsed scenario contents (``{}``: the PSR2 defaults).

    Args:
        data: the file's contents as nested tables.
        source: what error messages call the input.
        stem: the default name.
        folder: where a controller ``file.py`` is looked for (the scenario file's folder).
        overrides: dotted keys to set before validation.
    """
    data = apply_overrides(data, overrides or {}, source)
    values = _read_tuned(source, stem, data, str(folder))
    return _build(source, values, FsPath(folder))


KIND_DEFAULT = next(k.default for k in KEYS if k.name == "controller.kind")


def _read_tuned(source: str, stem: str, data: Mapping[str, Any], folder: str) -> Values:
    """:func:`read_values` with the built-in controllers' own tables (``[controller.lq_path]``, …).

    A scenario may hold each built-in controller's settings in a table of its name; the running
    controller's are read as if written in ``[controller]`` (a key in both is an error), so a league
    runs each controller with its own tuning. Every other such table is checked as if its controller ran,
    and does not touch the run.
    """
    controller = data.get("controller")
    tables = {}
    if isinstance(controller, Mapping):
        tables = {
            k: t for k, t in controller.items() if k in catalogue.CONTROLLERS and isinstance(t, Mapping)
        }
    if not tables:
        return read_values(source, stem, dict(data), folder)
    base = {k: v for k, v in controller.items() if k not in tables}
    running = base.get("kind", KIND_DEFAULT)
    values = None
    for kind, table in sorted(tables.items(), key=lambda kv: kv[0] != running):
        if "kind" in table:
            raise ScenarioError(f"{source}: controller.{kind}.kind: the table's name is the kind")
        both = sorted(set(table) & set(base))
        if both:
            raise ScenarioError(
                f"{source}: controller.{kind}.{both[0]}: also set in [controller]; set it in one place"
            )
        shared = (
            base if kind == running else {k: v for k, v in base.items() if k not in _own_keys(running, kind)}
        )
        merged = {**data, "controller": {**shared, **table, "kind": kind}}
        try:
            read = read_values(source, stem, merged, folder)
        except ScenarioError as err:
            message = str(err)
            for key in table:
                message = message.replace(f"controller.{key}:", f"controller.{kind}.{key}:")
            raise ScenarioError(message) from None
        if kind == running:
            values = read
    if values is None:
        values = read_values(source, stem, {**data, "controller": base}, folder)
    return values


def _own_keys(kind: str, other: str) -> set[str]:
    """The keys of ``[controller]`` that built-in ``kind`` owns and ``other`` does not (``kind``'s settings,
    not ``other``'s)."""

    def owned(name: str) -> set[str]:
        entry = catalogue.CONTROLLERS.get(name)
        return {key.name.removeprefix("controller.") for key in entry.keys} if entry else set()

    return owned(kind) - owned(other)


def _build(source: str, v: Values, folder: FsPath) -> Scenario:
    vehicle = Vehicle(hitch_rear_m=v["vehicle.hitch_rear_m"], hitch_front_m=v["vehicle.hitch_front_m"])
    steering = _steering(v)
    footprints = _footprints(v)
    world = _world(v, folder)
    step = physics_step(v)
    sc = Scenario(
        source=source,
        name=v["name"],
        duration_s=v["duration_s"],
        seed=v["seed"],
        vehicle=vehicle,
        limits=Limits(
            v_max_mps=v["limits.v_max_mps"],
            w_max_radps=v["limits.w_max_radps"],
            dv_max_mps2=v["limits.dv_max_mps2"],
            dw_max_radps2=v["limits.dw_max_radps2"],
            hitch_max_rad=v["limits.hitch_max_rad"],
            steering=steering,
        ),
        controller=ControllerParams(
            kind=v["controller.kind"],
            folder=str(folder),
            backward=v["controller.direction"] == "backward",
            virtual_link_m=v["controller.virtual_link_m"],
            rate_hz=v["controller.rate_hz"],
            params=v["controller.params"],
        ),
        estimator=_estimator(v, folder),
        path=_build_path(source, v),
        path_kind=v["path.kind"],
        speed_mps=v["path.speed_mps"],
        initial=InitialParams(
            lateral_offset_m=v["initial.lateral_offset_m"],
            heading_offset_rad=v["initial.heading_offset_rad"],
            hitch_rad=v["initial.hitch_rad"],
        ),
        sensors=SensorParams(
            pot_noise_rad=v["sensors.pot_noise_deg"] * DEG,
            pot_bias_rad=tuple(b * DEG for b in v["sensors.pot_bias_deg"]),
            pot_backlash_rad=v["sensors.pot_backlash_deg"] * DEG,
            pot_compliance_s=v["sensors.pot_compliance_s"],
            adc_bits=v["sensors.adc_bits"],
            pot_range_rad=v["sensors.pot_range_deg"] * DEG,
            loc_noise_m=v["sensors.loc_noise_m"],
            loc_heading_noise_rad=v["sensors.loc_heading_noise_deg"] * DEG,
            loc_rate_hz=v["sensors.loc_rate_hz"],
            encoder_ticks_per_rev=v["sensors.encoder_ticks_per_rev"],
            encoder_scale_std=v["sensors.encoder_scale_std"],
            hitch_sensed=tuple(v["sensors.hitch_sensed"]),
            hitch_range_rad=math.inf
            if v["sensors.hitch_range_deg"] is None
            else v["sensors.hitch_range_deg"] * DEG,
            hitch_range_drop=v["sensors.range_mode"] == "drop",
            hitch_dropout_prob=v["sensors.hitch_dropout_prob"],
            hitch_dropout_burst_s=v["sensors.hitch_dropout_burst_s"],
            hitch_latency_s=v["sensors.hitch_latency_s"],
            hitch_rate_hz=v["sensors.hitch_rate_hz"] or 0.0,
            **_camera_params(v),
        ),
        physics=ModelParams(
            vehicle=vehicle,
            footprints=footprints,
            robot=_body(v, "robot", PSR2_ROBOT),
            trailers=tuple(_body(v, "trailer", PSR2_TRAILER, i) for i in range(vehicle.trailers)),
            **_drive(v),
            hitch_stop_rad=tuple(v["vehicle.trailer.hitch_stop_rad"]),
            car=_car_body(v, steering),
            world=world,
            uneven_ground=world.has_elevation,
            payload_kg=v["physics.payload_kg"],
            caster=v["physics.caster"],
            integrator=step.integrator,
            timestep_s=step.timestep_s,
            ground_time_constant_s=step.ground_time_constant_s,
            floor_friction=v["physics.floor_friction"],
            patches=tuple(
                Patch(center_m=p["center"], size_m=p["size"], friction=p["friction"])
                for p in v["physics.patches"]
            ),
        ),
        metrics=MetricsParams(
            settle_after_s=v["metrics.settle_after_s"],
            lost_track_m=v["metrics.lost_track_m"],
            stall_s=v["metrics.stall_s"],
            stop_at_goal_m=v["metrics.stop_at_goal_m"],
        ),
        footprints=footprints,
        world=world,
        chosen_step=step,
        fingerprint=fingerprint(v, _user_sources(v, folder), _data_digest(v, world)),
    )
    _check_world(source, sc)
    return sc


def _camera_params(v: Values) -> dict[str, Any]:
    """The rear camera's fields of :class:`SensorParams` (none without it: the defaults stand)."""
    if v["sensors.hitch_sensor"] != "camera":
        return {}
    keys = ("fov_deg", "range_m", "noise_deg_per_m", "rate_hz", "latency_s")
    return {"camera": True, **{f"camera_{k}": v[f"sensors.camera_{k}"] for k in keys}}


def _steering(v: Values) -> Steering | None:
    """A car-like tractor's steering (None: the differential drive)."""
    if v["vehicle.robot.kind"] != "car":
        return None
    return Steering(
        wheelbase_m=v["vehicle.robot.wheelbase_m"],
        steer_max_rad=v["vehicle.robot.steer_max_rad"],
        steer_rate_max_radps=v["vehicle.robot.steer_rate_max_radps"],
    )


def _car_body(v: Values, steering: Steering | None) -> CarBody | None:
    """A car-like tractor's front axle for the physics model, from its ``steering`` (None: the differential
    drive)."""
    if steering is None:
        return None
    return CarBody(
        wheelbase_m=steering.wheelbase_m,
        steer_max_rad=steering.steer_max_rad,
        steer_time_constant_s=v["vehicle.robot.steer_time_constant_s"],
        steer_kp=v["vehicle.robot.steer_kp_nm_per_rad"],
        steer_damping=v["vehicle.robot.steer_damping_nms_per_rad"],
    )


def _drive(v: Values) -> dict[str, Any]:
    """The driven wheels' drive: the servo's gain and torque bound, or the DC motor's figures."""
    if v["physics.drive"] == "dc_motor":
        return {
            "drive": "dc_motor",
            "motor_torque_constant": v["physics.motor_torque_constant"],
            "motor_resistance_ohm": v["physics.motor_resistance_ohm"],
            "motor_voltage_v": v["physics.motor_voltage_v"],
        }
    return {"wheel_kv": v["physics.wheel_kv"], "wheel_torque_max_nm": v["physics.wheel_torque_max_nm"]}


def _body(v: Values, kind: str, standard: BodyParams, index: int | None = None) -> BodyParams:
    """The declared body of ``kind`` (``robot``, or trailer ``index + 1``): the chassis box is its footprint,
    its height and mass, its wheels and casters from ``[vehicle.KIND]`` (the PSR2's by default)."""

    def value(field: str) -> float:
        x = v[f"vehicle.{kind}.{field}"]
        return x if index is None else x[index]

    return BodyParams(
        mass_kg=value("mass_kg"),
        size_m=(standard.size_m[0], standard.size_m[1], value("height_m")),
        wheel_radius_m=value("wheel_radius_m"),
        wheel_width_m=value("wheel_width_m"),
        track_m=value("track_m"),
        wheel_mass_kg=value("wheel_mass_kg"),
        caster_offset_m=value("caster_offset_m"),
    )


def _footprints(v: Values) -> tuple[Footprint, ...]:
    robot = Footprint(
        width_m=v["vehicle.robot.width_m"],
        front_m=v["vehicle.robot.front_m"],
        rear_m=v["vehicle.robot.rear_m"],
    )
    trailers = zip(
        v["vehicle.trailer.width_m"], v["vehicle.trailer.front_m"], v["vehicle.trailer.rear_m"], strict=True
    )
    return (robot, *(Footprint(width_m=w, front_m=f, rear_m=r) for w, f, r in trailers))


def _world(v: Values, folder: FsPath) -> World:
    field = None
    if v["world.heightfield.roughness"] is not None:
        size = tuple(v["world.heightfield.size"] or (20.0, 20.0))
        # its own stream of the seed, beside the sensors' three (trailersim.build.sensor_models)
        rng = np.random.default_rng(np.random.SeedSequence(v["seed"], spawn_key=(3,)))
        heights = terrain.iso8608_heights(
            size, v["world.heightfield.resolution_m"], v["world.heightfield.roughness"], rng
        )
        source = f"ISO 8608 class {v['world.heightfield.roughness']}, seed {v['seed']}"
        field = terrain.heightfield(
            heights, v["world.heightfield.center"], v["world.heightfield.resolution_m"], source
        )
    elif v["world.heightfield.file"] is not None:
        path = (folder / v["world.heightfield.file"]).resolve()
        heights = terrain.load_heights(path)
        field = terrain.heightfield(
            heights, v["world.heightfield.center"], v["world.heightfield.resolution_m"], path.name
        )
    elements = tuple(kind.from_table(t) for kind in ELEMENT_TYPES for t in v[f"world.{kind.KEY}"])
    return World(elements=elements, heightfield=field)


def scenario_start(sc: Scenario) -> list[float]:
    """``q0 = (x0, y0, θ0..θn)``: where the engines start ``sc`` (see
    :func:`~trailersim.kinematics.start.start_configuration`)."""
    ini, c = sc.initial, sc.controller
    return start_configuration(
        sc.path,
        sc.vehicle,
        lateral_offset_m=ini.lateral_offset_m,
        heading_offset_rad=ini.heading_offset_rad,
        hitch_rad=ini.hitch_rad,
        link_m=c.virtual_link_m,
        backward=c.backward,
    )


def _who(body: int) -> str:
    return "the robot" if body == 0 else f"trailer {body}"


def wheel_rects(sc: Scenario, q0: np.ndarray) -> list[tuple[int, np.ndarray]]:
    """Every wheel's rectangle on the floor at the start ``(cx, cy, half length, half width, yaw)``, with its
    body: the physics body's wheels, which may stand out of the footprints."""
    p, v = sc.physics, sc.vehicle
    axles = axle_positions(v, q0[0], q0[1], q0[2:])
    out = []
    for body, ((ax, ay), th) in enumerate(zip(axles, q0[2:], strict=True)):
        bp = p.robot if body == 0 else p.trailer_body(body)
        ahead = [0.0] if body or p.car is None else [0.0, p.car.wheelbase_m]
        for forward in ahead:
            for side in (0.5, -0.5):
                cx = ax + forward * math.cos(th) - side * bp.track_m * math.sin(th)
                cy = ay + forward * math.sin(th) + side * bp.track_m * math.cos(th)
                out.append((body, np.array([cx, cy, bp.wheel_radius_m, 0.5 * bp.wheel_width_m, th])))
    return out


def _check_start(source: str, sc: Scenario, q0: np.ndarray) -> None:
    """A start the run could not leave: a hitch at or past its stop or the jackknife limit, two bodies that
    are not neighbours overlapping (a fold)."""
    from trailersim.engines.loop import STOP_REACHED_RAD
    from trailersim.world.geometry import rect_distance, rects_into

    phi = q0[2:-1] - q0[3:]
    stops = sc.physics.hitch_stop_rad or (math.inf,) * len(phi)
    for i, (angle, stop) in enumerate(zip(phi, stops, strict=True), start=1):
        if abs(angle) > sc.limits.hitch_max_rad or abs(angle) >= stop - STOP_REACHED_RAD:
            raise ScenarioError(
                f"{source}: initial.hitch_rad: expected start angles within limits.hitch_max_rad "
                f"({sc.limits.hitch_max_rad:g}) and short of each hitch's stop "
                f"(vehicle.trailer.hitch_stop_rad, {stop:g}): hitch {i} starts at {angle:.3g} rad, "
                "a jackknife at once"
            )
    rects = np.empty((sc.vehicle.trailers + 1, 5))
    rects_into(sc.vehicle.rear, sc.vehicle.front, footprint_array(sc.footprints), q0[0], q0[1], q0[2:], rects)
    for i in range(len(rects)):
        for j in range(i + 2, len(rects)):
            if rect_distance(rects[i], rects[j]) == 0.0:
                raise ScenarioError(
                    f"{source}: vehicle.trailer: expected footprints (front_m, rear_m, width_m) of bodies "
                    f"that are not neighbours that do not overlap at the start, {_who(i)}'s and "
                    f"{_who(j)}'s do (a fold at once)"
                )


def _check_world(source: str, sc: Scenario) -> None:
    """What the schema cannot see alone: a start the run could not leave, an obstacle on the train's
    start (its footprints or its wheels), ground (a ramp, a sill) under its wheels, a path off the height
    field."""
    q0 = np.array(scenario_start(sc))
    _check_start(source, sc, q0)
    world = sc.world
    if world.empty:
        return
    from trailersim.world.geometry import rects_into, shape_distance

    rects = np.empty((sc.vehicle.trailers + 1, 5))
    fps = footprint_array(sc.footprints)
    rects_into(sc.vehicle.rear, sc.vehicle.front, fps, q0[0], q0[1], q0[2:], rects)
    parts = [(body, rects[body], "") for body in range(len(rects))]
    parts += [(body, rect, "the wheels of ") for body, rect in wheel_rects(sc, q0)]
    named = [(f"world.{kind.KEY}[{i}]", e) for kind in OBSTACLE_TYPES for i, e in enumerate(world.of(kind))]
    for key, element in named:
        for body, rect, what in parts:
            if shape_distance(rect, np.array(element.shape, dtype=float)) == 0.0:
                raise ScenarioError(
                    f"{source}: {key}: expected an obstacle clear of the train's start, it overlaps "
                    f"{what}{_who(body)}"
                )
    ground = [
        (f"world.{kind.KEY}[{i}]", e)
        for kind in ELEMENT_TYPES
        if not kind.OBSTACLE
        for i, e in enumerate(world.of(kind))
    ]
    for key, element in ground:
        solid = element.solid()
        shape = np.array(
            [RECT, solid.center[0], solid.center[1], solid.half_size[0], solid.half_size[1], solid.yaw_rad]
        )
        for body, rect in wheel_rects(sc, q0):
            if shape_distance(rect, shape) == 0.0:
                raise ScenarioError(
                    f"{source}: {key}: expected ground clear of the wheels at the train's start (the "
                    f"train starts on the flat floor), it is under the wheels of {_who(body)}"
                )
    field = world.heightfield
    if field is not None:
        (cx, cy), (sx, sy) = field.center, field.size
        points = sc.path.sample(np.linspace(0.0, sc.path.length, 257))[:, :2]
        axles = np.array(axle_positions(sc.vehicle, q0[0], q0[1], q0[2:]))
        reach = np.vstack([points, axles])
        if np.any(np.abs(reach[:, 0] - cx) > sx / 2 - 0.5) or np.any(np.abs(reach[:, 1] - cy) > sy / 2 - 0.5):
            raise ScenarioError(
                f"{source}: world.heightfield.size: expected a height field under the whole path and the "
                f"train's start (0.5 m inside its edges), it spans {sx:g} x {sy:g} m "
                f"around {list(field.center)}"
            )


def fingerprint(values: Values, controller_source: str = "", data: str = "") -> str:
    """SHA-256 of the resolved values (canonical JSON), the user code's sources, the digest of the data
    files the scenario reads (a height field's heights: an edited file is a new run) and the version."""
    content = {"values": dict(values), "controller": controller_source, "trailersim": trailersim.__version__}
    if data:  # absent from the scenarios that read no file: their fingerprints stay what they were
        content["data"] = data
    text = json.dumps(content, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _estimator(v: Values, folder: FsPath) -> EstimatorParams:
    return EstimatorParams(
        hitch=v["estimator.hitch"], pose=v["estimator.pose"], folder=str(folder), params=v["estimator.params"]
    )


def _data_digest(v: Values, world: World) -> str:
    """The digest of the data files the scenario reads: a height field's file, by its heights."""
    return world.heightfield.digest if v["world.heightfield.file"] is not None else ""


def _user_sources(v: Values, folder: FsPath) -> str:
    """The digests of the user code a scenario names (controller, estimators): edited code is a new run."""
    return ",".join(
        source_digest(v[choice], folder, choice)
        for choice in ("controller.kind", "estimator.hitch", "estimator.pose")
    )


def _segment_spec(source: str, index: int, seg: Mapping[str, float | None]) -> tuple[float, float]:
    """``(length, curvature)`` of one ``path.segments`` table."""
    where = f"{source}: path.segments[{index}]"
    line, radius, angle = seg["line_m"], seg["arc_radius_m"], seg["arc_angle_rad"]
    if line is not None and radius is None and angle is None:
        return line, 0.0
    if line is None and radius is not None and angle is not None:
        if angle == 0.0:
            raise ScenarioError(f"{where}.arc_angle_rad: expected a non-zero angle, got {angle!r}")
        return radius * abs(angle), math.copysign(1.0 / radius, angle)
    raise ScenarioError(f"{where}: expected line_m, or arc_radius_m and arc_angle_rad")


MAX_PATH_M = 5000.0  # [m] the planner samples the path every centimetre
MAX_REACH_M = 1000.0  # [m] from the origin: farther, float precision spoils the physics


def _build_path(source: str, v: Values) -> paths.Path:
    path = _path(source, v)
    if path.length > MAX_PATH_M:
        raise ScenarioError(
            f"{source}: path: expected a path of at most {MAX_PATH_M:g} m (the planner samples it every "
            f"centimetre), got {path.length:.4g} m"
        )
    points = path.sample(np.linspace(0.0, path.length, 257))[:, :2]
    reach = float(np.max(np.abs(points)))
    limit = GROUND_EXTENT_M - 10.0 if v["physics.patches"] else MAX_REACH_M
    # the train trails the path by at most its length: all of it must stay on the floor
    vehicle = Vehicle(hitch_rear_m=v["vehicle.hitch_rear_m"], hitch_front_m=v["vehicle.hitch_front_m"])
    train = vehicle.length_m + v["controller.virtual_link_m"]
    floor = GROUND_EXTENT_M if v["physics.patches"] else MAX_REACH_M
    if reach <= limit and reach + train > floor:
        why = (
            "the tiled floor of friction patches"
            if v["physics.patches"]
            else "float precision in the physics"
        )
        raise ScenarioError(
            f"{source}: vehicle.hitch_front_m: expected a train that stays within {floor:g} m of the origin "
            f"({why}): it is {train:.4g} m long behind a path that reaches {reach:.4g} m"
        )
    if reach > limit:
        why = (
            "the tiled floor of friction patches"
            if v["physics.patches"]
            else "float precision in the physics"
        )
        raise ScenarioError(
            f"{source}: path: expected a path within {limit:g} m of the origin ({why}), "
            f"it reaches {reach:.4g} m"
        )
    return path


def _path(source: str, v: Values) -> paths.Path:
    kind = v["path.kind"]
    try:
        if kind == "line":
            return paths.line(v["path.start"], v["path.heading_rad"], v["path.length_m"])
        if kind == "circle":
            return paths.circle(
                v["path.center"], v["path.radius_m"], v["path.clockwise"], v["path.start_angle_rad"]
            )
        if kind == "polyline":
            return paths.polyline(v["path.points"], v["path.corner_radius_m"], v["path.closed"])
        specs = [_segment_spec(source, i, seg) for i, seg in enumerate(v["path.segments"])]
        return paths.segments(v["path.start"], v["path.heading_rad"], specs)
    except paths.PathError as err:
        raise ScenarioError(f"{source}: path.{err.key}: {err}") from None
