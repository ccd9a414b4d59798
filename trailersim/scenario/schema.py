"""The scenario schema: every key once, with its type, default, unit, range and meaning.

This table is the single source of truth for scenario files. It drives the
loader (:func:`read_values` reads and checks a parsed file against it, and
every error message comes from it) and generates ``docs/scenario.md``
(:mod:`trailersim.scenario.docs`). Defaults are the PSR2's.

A default is a value, or a :class:`Derived` computed from keys read before it
(the schema is read in order). A bound is a number, or a :class:`Derived`.
Some keys belong to a choice made in their table (the path's ``kind``, the
controller's ``kind``, the estimators): :attr:`Key.kinds` names the values of
the selecting key :attr:`Key.selector` for which the key exists; under another
choice it is unknown. A controller ``kind`` that is not built in takes every
other key of ``[controller]`` as its own parameters, unchecked. :data:`RULES`
are the checks that span keys; :data:`MOVED` names keys that moved.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from trailersim.control import catalogue, user_code
from trailersim.control.catalogue import controller_keys, estimator_keys
from trailersim.engines.trace import physics_columns, trace_layout
from trailersim.keys import OPTIONAL, REQUIRED, Derived, Key, Unmet, Values
from trailersim.mjcf.params import (
    GROUND_EXTENT_M,
    HITCH_STOP_RAD,
    PSR2_ROBOT,
    PSR2_TRAILER,
    BodyParams,
    CarBody,
    ModelParams,
)
from trailersim.mjcf.step import (
    AUTO,
    FINEST_S,
    LAW_INTEGRATOR,
    STEPS_PER_CONTACT,
    PhysicsStep,
    auto_step,
    declared_contact,
    spin,
)
from trailersim.scenario.reader import ScenarioError, Table, bounds_text
from trailersim.world.elements import ELEMENT_TYPES, GROUND_TYPES, OBSTACLE_TYPES
from trailersim.world.terrain import MAX_CELLS, grid_shape

PATH_KINDS = ("line", "circle", "polyline", "segments")
MAX_OBSTACLES = 200  # walls, boxes and cylinders: each is checked against every footprint every control step
MAX_TERRAIN = 100  # ramps and bumps
MAX_PATCHES = 20  # friction patches: the tiled floor has (2k + 1)² boxes
MAX_LOG_VALUES = 5e7  # floats in one run's log (about 2 GB while it is logged as Python tuples)
TWO_PI = 2 * math.pi


@dataclass(frozen=True)
class Rule:
    """A check that spans keys, run once every key is read.

    Attributes:
        key: the key an error names.
        doc: one line for the docs.
        test: ``test(values)`` returns ``(expected, got)`` when the rule is broken, else None.
    """

    key: str
    doc: str
    test: Callable[[Values], tuple[str, Any] | None]


def _n(values: Values) -> int:
    return values["vehicle.trailers"]


def _backward(values: Values) -> bool:
    return values["controller.direction"] == "backward"


def _virtual_link(values: Values) -> float:
    rear = values["vehicle.hitch_rear_m"]
    backward = _backward(values)
    link = rear[-1] if backward else rear[0]
    if link <= 0.0:
        raise Unmet(f"a length > 0 (the default, R_{_n(values) if backward else 0}, is 0)")
    return link


def _patches_fit(patches: list, values: Values) -> str | None:
    """The tiled floor is ±GROUND_EXTENT_M: a patch must lie on it; the tiles grow as the patches squared."""
    if len(patches) > MAX_PATCHES:
        return f"at most {MAX_PATCHES} patches (the floor is cut into (2k + 1)² tiles), got {len(patches)}"
    for i, p in enumerate(patches):
        (cx, cy), (sx, sy) = p["center"], p["size"]
        if max(abs(cx) + sx / 2, abs(cy) + sy / 2) > GROUND_EXTENT_M:
            return f"patches on the floor (|centre| + size / 2 <= {GROUND_EXTENT_M:g} m): patch {i} is not"
    return None


def _log_fits(values: Values) -> tuple[str, Any] | None:
    """What a run holds must fit in memory: the log (a row of floats per control step; the physics engine's
    is widest) and every white-noise draw made ahead (a potentiometer reading per trailer and step, two or
    three per localisation fix, one per trailer and camera frame)."""
    duration, rate = values["duration_s"], values["controller.rate_hz"]
    rows = duration * rate
    n = values["vehicle.trailers"]
    columns = trace_layout(n, physics_columns(n), camera=values["sensors.hitch_sensor"] == "camera")[1].width
    pots = (rows + 1) * n if values["sensors.pot_noise_deg"] else 0.0
    per_fix = (2 if values["sensors.loc_noise_m"] else 0) + (
        1 if values["sensors.loc_heading_noise_deg"] else 0
    )
    fixes = (duration * values["sensors.loc_rate_hz"] + 2) * per_fix
    camera = values["sensors.hitch_sensor"] == "camera" and values["sensors.camera_noise_deg_per_m"]
    frames = (duration * values["sensors.camera_rate_hz"] + 1) * n if camera else 0.0
    held = rows * columns + pots + fixes + frames
    if held > MAX_LOG_VALUES:
        most = duration * MAX_LOG_VALUES / held
        return (
            f"at most {most:.0f} s with these rates (the log would hold {rows * columns:.2g} values and "
            f"the noise drawn ahead {pots + fixes:.2g}: {held:.2g} in all, the limit {MAX_LOG_VALUES:.0e})",
            duration,
        )
    return None


MAX_NAME = 100  # characters of a scenario's name (it names a folder: file systems allow 255 bytes)


def _plain_name(name: str, values: Values) -> str | None:
    if "/" in name or "\\" in name or name.strip() in (".", "..") or name != name.strip():
        return "a name without path separators or surrounding spaces (it names the output folder)"
    if not name or len(name) > MAX_NAME or not name.isprintable():
        return f"a name of 1 to {MAX_NAME} printable characters (it names the output folder)"
    return None


def _footprint_length(body: str) -> Callable[[Any, Values], str | None]:
    def check(rear: Any, values: Values) -> str | None:
        fronts = values[f"vehicle.{body}.front_m"]
        pairs = zip(fronts, rear, strict=True) if body == "trailer" else [(fronts, rear)]
        if any(f + r <= 0.01 for f, r in pairs):
            return f"a footprint longer than 1 cm (vehicle.{body}.front_m + rear_m)"
        return None

    return check


def _on_floor(points: list, what: str) -> str | None:
    for i, (x, y) in points:
        if max(abs(x), abs(y)) > GROUND_EXTENT_M:
            return f"{what} on the floor (within ±{GROUND_EXTENT_M:g} m): {what.rstrip('s')} {i} is not"
    return None


def _listed(types: tuple) -> str:
    names = [t.KEY for t in types]
    return ", ".join(names[:-1]) + f" and {names[-1]}" if len(names) > 1 else names[0]


def _element_check(kind: type, cap: int, group: tuple):
    """The check of ``world.KIND``: the type's own, its anchors on the floor, and at most ``cap`` elements
    of the ``group`` (obstacles or ground) in the lists read so far."""

    def check(tables: list, values: Values) -> str | None:
        own = kind.check(tables, values) if kind.check is not None else None
        if own is not None:
            return own
        earlier = group[: group.index(kind)]
        count = len(tables) + sum(len(values[f"world.{t.KEY}"]) for t in earlier)
        if count > cap:
            return f"at most {cap} {_listed(group)} in all ({count} with this list)"
        anchors = [(i, p) for i, t in enumerate(tables) for p in kind.from_table(t).anchors()]
        return _on_floor(anchors, kind.KEY)

    return check


def _element_keys() -> list[Key]:
    """A ``[world]`` list of tables per element type, in :data:`~trailersim.world.elements.ELEMENT_TYPES`
    order."""
    out = []
    for kind in ELEMENT_TYPES:
        group, cap = (OBSTACLE_TYPES, MAX_OBSTACLES) if kind.OBSTACLE else (GROUND_TYPES, MAX_TERRAIN)
        out.append(
            Key(
                name=f"world.{kind.KEY}",
                type="tables",
                doc=f"{kind.DOC} (at most {cap} {_listed(group)} in all)",
                default=[],
                items=kind.KEYS,
                check=_element_check(kind, cap, group),
            )
        )
    return out


def _heightfield_file(file: str | None, values: Values) -> str | None:
    if file is None:
        return None
    if values["world.heightfield.roughness"] is not None:
        return "either world.heightfield.roughness or a file, not both"
    from pathlib import Path

    from trailersim.world.terrain import HeightsError, load_heights

    path = (Path(values.folder) / file).resolve()
    try:
        load_heights(path)
    except HeightsError as err:
        return str(err)
    return None


def _heightfield_grid(resolution: float, values: Values) -> str | None:
    size = values["world.heightfield.size"]
    if values["world.heightfield.file"] is not None or values["world.heightfield.roughness"] is None:
        return None
    rows, cols = grid_shape(size or (20.0, 20.0), resolution)
    if rows * cols > MAX_CELLS:
        return f"at most {MAX_CELLS:.0e} grid points (size / resolution_m), got {rows} x {cols}"
    return None


def _heightfield_size(values: Values) -> tuple[str, Any] | None:
    if values["world.heightfield.file"] is not None and values["world.heightfield.size"] is not None:
        return "no size with a file (its shape and resolution_m give it)", list(
            values["world.heightfield.size"]
        )
    return None


def _whole_periods(value: float, values: Values) -> str | None:
    """A duration that is a whole number of control periods."""
    periods = value * values["controller.rate_hz"]
    if abs(periods - round(periods)) > 1e-6 * max(1.0, periods):
        period = 1.0 / values["controller.rate_hz"]
        return f"a whole number of control periods ({period:g} s at controller.rate_hz)"
    return None


def _divides_rate(value: float, values: Values) -> str | None:
    """A reading rate the control rate divides into a whole number of periods (no faster than it)."""
    rate = values["controller.rate_hz"]
    every = rate / value
    if value > rate + 1e-9 or abs(every - round(every)) > 1e-6 * every:
        return f"the control rate ({rate:g} Hz) divided by a whole number"
    return None


def gaps_declared(values: Values) -> str | None:
    """The first key whose value leaves some hitch without a reading in some period (None: none)."""
    if not all(values["sensors.hitch_sensed"]):
        return "sensors.hitch_sensed"
    if values["sensors.range_mode"] == "drop" and values["sensors.hitch_range_deg"] is not None:
        return "sensors.range_mode"
    if values["sensors.hitch_dropout_prob"] > 0.0:
        return "sensors.hitch_dropout_prob"
    rate = values["sensors.hitch_rate_hz"]
    if rate is not None and rate < values["controller.rate_hz"] - 1e-9:
        return "sensors.hitch_rate_hz"
    return None


def _fielded(values: Values) -> bool:
    return (
        gaps_declared(values) is not None
        or values["sensors.hitch_sensor"] == "camera"
        or values["sensors.hitch_latency_s"] > 0.0
        or (values["sensors.hitch_range_deg"] is not None)
    )


def _estimator_copes(values: Values) -> tuple[str, Any] | None:
    """The raw readings cannot stand for a missing one; the observer corrects every angle towards its own
    sensor, so it needs one on every hitch."""
    kind = values["estimator.hitch"]
    if kind in ("raw", "observer") and values["sensors.hitch_sensor"] == "camera":
        return (
            '"kalman": sensors.hitch_sensor = "camera" gives readings of the trailers\' yaw, which only the '
            "Kalman filter fuses",
            kind,
        )
    gap = gaps_declared(values)
    if kind == "raw" and gap is not None:
        return (
            f'"kalman" or "observer": {gap} leaves periods without a hitch reading, and the raw readings '
            "have nothing to hold in their place",
            kind,
        )
    if kind == "observer" and not all(values["sensors.hitch_sensed"]):
        return (
            '"kalman": sensors.hitch_sensed leaves a hitch without a sensor, which the observer has no '
            "reading to correct",
            kind,
        )
    return None


def _default_hitch_estimator(values: Values) -> str:
    """The best stack measured: the Kalman filter under potentiometer error; with exact readings the
    observer follows them more closely in the physics engine (its model error is slip). Fielded sensing
    (missing, late or clipped readings) takes the Kalman filter, which predicts through the gaps."""
    keys = ("pot_noise_deg", "pot_backlash_deg", "pot_compliance_s")
    declared = any(values[f"sensors.{k}"] for k in keys) or any(values["sensors.pot_bias_deg"])
    return "kalman" if declared or _fielded(values) else "observer"


def _default_pose_estimator(values: Values) -> str:
    """The EKF under noisy fixes; with exact fixes dead reckoning between them is as good and simpler."""
    noisy = values["sensors.loc_noise_m"] or values["sensors.loc_heading_noise_deg"]
    return "ekf" if noisy else "dead_reckoning"


def _importable(choice: str) -> Callable[[str, Values], str | None]:
    """The check of a choice's key: a built-in's name, or user code that imports."""

    def check(kind: str, values: Values) -> str | None:
        if catalogue.is_builtin(kind, choice):
            return None
        try:
            user_code.import_factory(kind, values.folder, choice)
        except user_code.PluginImportError as err:
            return str(err)
        return None

    return check


def _controller_params(table: Table, values: Values) -> dict[str, Any]:
    """The kind's own keys: the schema's for a built-in, every other key of the table for a user's."""
    kind = values["controller.kind"]
    if catalogue.is_builtin(kind):
        return {k.leaf: values[k.name] for k in keys_of("controller") if k.kinds and k.applies(values)}
    return {key: table.value(key) for key in table.unused()}


def _estimator_params(values: Values) -> dict[str, Any]:
    """The chosen built-in estimators' own keys, by dotted name."""
    return {k.name: values[k.name] for k in keys_of("estimator") if k.kinds and k.applies(values)}


def _divides_period(timestep: float | str, values: Values) -> str | None:
    if isinstance(timestep, str):  # "auto": the rule takes divisors only
        return None
    period = 1.0 / values["controller.rate_hz"]
    ratio = period / timestep
    if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * ratio:
        return f"a divisor of the control period {period:g} s (controller.rate_hz)"
    return None


def physics_step(v: Values) -> PhysicsStep:
    """The physics step of the values read: the rule's for an ``"auto"`` timestep (with a declared contact,
    the coarsest step of at most half of it within the tolerance), else the declared one with its
    ``"auto"`` contact (:func:`~trailersim.mjcf.step.declared_contact`); an ``"auto"`` integrator resolved
    (:func:`~trailersim.mjcf.step.auto_step`; ``implicitfast`` with a declared step).

    The rule's speed is ``min(path.speed_mps, limits.v_max_mps)``, on the robot's (driven) wheels.
    """
    w, period = _spin(v), 1.0 / v["controller.rate_hz"]
    dt, tc = v["physics.timestep_s"], v["physics.ground_time_constant_s"]
    integrator = v["physics.integrator"]
    if dt == "auto":
        return auto_step(w, period, None if tc == "auto" else tc, integrator)
    if integrator == AUTO:  # a declared step: the integrator whose law covers any contact
        integrator = LAW_INTEGRATOR
    if tc == "auto":
        tc = declared_contact(dt, period)
    return PhysicsStep(dt, tc, "declared", w, integrator)


def _spin(v: Values) -> float:
    """The driven wheels' spin at the path's speed, within the speed limit [rad/s]."""
    return spin(min(v["path.speed_mps"], v["limits.v_max_mps"]), v["vehicle.robot.wheel_radius_m"])


def _two_steps(time_constant: float | str, values: Values) -> str | None:
    if isinstance(time_constant, str):
        return None
    step = values["physics.timestep_s"]
    if step == "auto":  # "auto" takes a step of at most half the contact, down to the finest
        step = FINEST_S
        expected = f"at least two of the finest timesteps, {STEPS_PER_CONTACT * step:g} s"
    else:
        expected = f"at least two timesteps, {STEPS_PER_CONTACT * step:g} s"
    if time_constant >= STEPS_PER_CONTACT * step * (1 - 1e-9):
        return None
    return f"{expected} (MuJoCo would raise it there unasked)"


def _words(key: Key) -> str:
    return " or ".join(f'"{w}"' for w in key.words)


def _non_empty_segments(segments: list, values: Values) -> str | None:
    return None if segments else "a non-empty list of {line_m = ...} or {arc_radius_m, arc_angle_rad}"


def _hitch_bound(sign: float) -> Derived:
    return Derived(
        f"{'' if sign > 0 else '−'}limits.hitch_max_rad", lambda values: sign * values["limits.hitch_max_rad"]
    )


REVERSING_ONLY = tuple(e.name for e in catalogue.CONTROLLERS.values() if e.backward_only)
INPUT_MAP = tuple(e.name for e in catalogue.CONTROLLERS.values() if e.input_map)


def _open_path(value: float | None, values: Values) -> str | None:
    """A goal at the path's end needs a path that ends: a closed one's reference never reaches it."""
    if value is None:
        return None
    if values["path.kind"] == "circle" or (values["path.kind"] == "polyline" and values["path.closed"]):
        return "absent on a closed path (a circle, a closed polyline): its reference never reaches an end"
    if value >= values["metrics.lost_track_m"]:
        return f"under metrics.lost_track_m ({values['metrics.lost_track_m']:g} m), which ends the run first"
    return None


def _reversing_controller(values: Values) -> tuple[str, Any] | None:
    kind = values["controller.kind"]
    if kind in REVERSING_ONLY and not _backward(values):
        expected = f'"backward": controller.kind = "{kind}" is a reversing controller'
        return expected, values["controller.direction"]
    return None


def _direct_hooked(values: Values) -> tuple[str, Any] | None:
    n, rear, kind = _n(values), values["vehicle.hitch_rear_m"], values["controller.kind"]
    if not (kind in INPUT_MAP and _backward(values) and n > 0 and 0.0 in rear[:-1]):
        return None
    i = rear[:-1].index(0.0)
    return (
        f'every R_0..R_{n - 1} ≠ 0 for controller.kind = "{kind}" reversing (R_{i} = 0 is an on-axle '
        "hitch: the backward input map it needs does not exist; lq_path and pursuit_lq do without it)",
        list(rear),
    )


def _rear_lengths(values: Values) -> tuple[str, Any] | None:
    rear = values["vehicle.hitch_rear_m"]
    if any(r < 0.0 for r in rear[1:]):
        return "R_1..R_n at least 0 (only R_0, a car's, may be negative)", list(rear)
    if rear[0] < 0.0 and values["vehicle.robot.kind"] != "car":
        return 'R_0 at least 0 (a hitch ahead of the axle needs vehicle.robot.kind = "car")', list(rear)
    return None


_PATCH = (
    Key(name="physics.patches[].center", type="point", doc="centre of the patch", unit="m"),
    Key(name="physics.patches[].size", type="point", doc="full side lengths (x, y)", unit="m", gt=0.0),
    Key(name="physics.patches[].friction", type="number", doc="sliding friction", gt=0.0, le=10.0),
)
_SEGMENT = (
    Key(
        name="path.segments[].line_m",
        type="number",
        doc="a straight piece of this length",
        default=OPTIONAL,
        unit="m",
        ge=0.01,
        le=1e5,
    ),
    Key(
        name="path.segments[].arc_radius_m",
        type="number",
        doc="an arc of this radius (with arc_angle_rad)",
        default=OPTIONAL,
        unit="m",
        ge=0.01,
        le=1e4,
    ),
    Key(
        name="path.segments[].arc_angle_rad",
        type="number",
        doc="the arc's signed angle, positive turning left (with arc_radius_m)",
        default=OPTIONAL,
        unit="rad",
        ge=-8 * math.pi,
        le=8 * math.pi,
    ),
)

BODY_FIELDS = (  # the declared body's keys per body kind: field of BodyParams, what it is, unit, bounds
    ("mass_kg", "chassis mass, wheels excluded", "kg", 0.1, 10_000.0),
    ("height_m", "chassis height", "m", 0.01, 5.0),
    ("wheel_radius_m", "radius of the wheels", "m", 0.01, 2.0),
    ("wheel_width_m", "width of the wheels", "m", 0.005, 1.0),
    ("track_m", "distance between the wheel centres", "m", 0.05, 10.0),
    ("wheel_mass_kg", "mass of one wheel", "kg", 0.01, 1_000.0),
    ("caster_offset_m", "the casters lie this far ahead of and behind the axle", "m", 0.0, 10.0),
)


def _body_value(body: BodyParams, field: str) -> float:
    return body.size_m[2] if field == "height_m" else getattr(body, field)


def _body_keys(kind: str, body: BodyParams, whose: str) -> tuple[Key, ...]:
    """``vehicle.KIND.*``: the footprint (``width_m``, ``front_m``, ``rear_m``), then every field of
    :data:`BODY_FIELDS`, the PSR2's as defaults; one number for the robot, one per trailer (or one for all)
    for the trailers."""
    per_trailer = kind == "trailer"

    def key(field: str, doc: str, default: float, **bounds: Any) -> Key:
        return Key(
            name=f"vehicle.{kind}.{field}",
            type="numbers" if per_trailer else "number",
            count="n" if per_trailer else "",
            doc=doc,
            default=default,
            **bounds,
        )

    half = body.size_m[0] / 2
    return (
        key("width_m", f"{whose} footprint (and chassis) width", body.size_m[1], unit="m", gt=0.01, le=20.0),
        key(
            "front_m", f"from {whose} axle to the front edge of its footprint", half, unit="m", ge=0.0, le=20
        ),
        key(
            "rear_m",
            f"from {whose} axle to the rear edge of its footprint",
            half,
            unit="m",
            ge=0.0,
            le=20.0,
            check=_footprint_length(kind),
        ),
        *(
            key(field, f"{whose} {text}", _body_value(body, field), unit=unit, gt=low, le=high)
            for field, text, unit, low, high in BODY_FIELDS
        ),
    )


KEYS: tuple[Key, ...] = (
    Key(
        name="name",
        type="string",
        doc="the scenario's name (also the default output folder's: no path separators)",
        default=Derived("the file's stem", lambda v: v.stem),
        check=_plain_name,
    ),
    Key(name="duration_s", type="number", doc="simulated time", default=300.0, unit="s", gt=0.0, le=1e6),
    Key(name="seed", type="integer", doc="seed of every random stream", default=0, ge=0, le=2**63 - 1),
    # [vehicle]
    Key(name="vehicle.trailers", type="integer", doc="number of trailers n", default=3, ge=0, le=20),
    Key(
        name="vehicle.hitch_front_m",
        type="numbers",
        count="n",
        doc="F_1..F_n: from hitch i back to the axle of trailer i",
        default=0.52,
        unit="m",
        ge=0.01,  # [m] shorter is no trailer (and MuJoCo cannot build the tongue)
        le=100.0,
    ),
    Key(
        name="vehicle.robot.kind",
        type="choice",
        doc='the tractor: "differential" (the PSR2: two driven wheels, turns in place) or "car" (driven '
        "rear axle, steered front wheels; body 0's reference point is its rear axle)",
        default="differential",
        choices=("differential", "car"),
    ),
    Key(
        name="vehicle.robot.wheelbase_m",
        type="number",
        doc="the car's wheelbase L: rear (driven) axle to front (steered) axle",
        default=0.33,
        unit="m",
        gt=0.01,
        le=20.0,
        kinds=("car",),
    ),
    Key(
        name="vehicle.robot.steer_max_rad",
        type="number",
        doc="the car's steering bound: |δ| ≤ steer_max_rad (ω0 = v0 tan δ / L)",
        default=0.45,
        unit="rad",
        gt=0.01,
        le=1.4,
        kinds=("car",),
    ),
    Key(
        name="vehicle.robot.steer_rate_max_radps",
        type="number",
        doc="the car's steering-rate bound |dδ/dt|",
        default=1.0,
        unit="rad/s",
        gt=0.0,
        le=100.0,
        kinds=("car",),
    ),
    Key(
        name="vehicle.robot.steer_kp_nm_per_rad",
        type="number",
        doc="physics: the stiffness of each steering hinge's position servo (a heavier wheel needs more)",
        default=CarBody.steer_kp,
        unit="N·m/rad",
        gt=0.0,
        le=1e7,
        kinds=("car",),
    ),
    Key(
        name="vehicle.robot.steer_damping_nms_per_rad",
        type="number",
        doc="physics: the damping of each steering hinge",
        default=CarBody.steer_damping,
        unit="N·m·s/rad",
        ge=0.0,
        le=1e6,
        kinds=("car",),
    ),
    Key(
        name="vehicle.robot.steer_time_constant_s",
        type="number",
        doc="physics: the first-order lag of the car's steering servo",
        default=0.05,
        unit="s",
        ge=0.0,
        le=10.0,
        kinds=("car",),
    ),
    Key(
        name="vehicle.hitch_rear_m",
        type="numbers",
        count="n+1",
        doc="R_0..R_n: from the axle of body i back to its rear hitch (R_n: the rear hinge point); a car's "
        "R_0 is from its rear axle and may be negative (a hitch ahead of it, like a fifth wheel)",
        default=0.52,
        unit="m",
        ge=-100.0,
        le=100.0,
    ),
    # [vehicle.robot], [vehicle.trailer]: the footprints (the generated chassis boxes) and the bodies
    *_body_keys("robot", PSR2_ROBOT, "the robot's"),
    *_body_keys("trailer", PSR2_TRAILER, "each trailer's"),
    Key(
        name="vehicle.trailer.hitch_stop_rad",
        type="numbers",
        count="n",
        doc="each hitch's mechanical stop, either way (reaching it is a jackknife)",
        default=HITCH_STOP_RAD,
        unit="rad",
        gt=0.05,
        lt=math.pi,
    ),
    # [limits]
    Key(
        name="limits.v_max_mps", type="number", doc="bound on |v0|", default=0.1, unit="m/s", gt=0.0, le=100.0
    ),
    Key(
        name="limits.w_max_radps",
        type="number",
        doc="bound on |ω0|",
        default=0.1,
        unit="rad/s",
        gt=0.0,
        le=100.0,
    ),
    Key(
        name="limits.dv_max_mps2",
        type="number",
        doc="bound on |dv0/dt|",
        default=0.1,
        unit="m/s²",
        gt=0.0,
        le=1000.0,
    ),
    Key(
        name="limits.dw_max_radps2",
        type="number",
        doc="bound on |dω0/dt|",
        default=0.1,
        unit="rad/s²",
        gt=0.0,
        le=1000.0,
    ),
    Key(
        name="limits.hitch_max_rad",
        type="number",
        doc='|φ_i| beyond it ends the run as "jackknife"',
        default=1.2,
        unit="rad",
        gt=0.0,
        lt=math.pi,
    ),
    # [controller]
    Key(
        name="controller.kind",
        type="string",
        doc="a built-in controller (`trailersim controllers`), or package.module:factory or file.py:factory",
        default="vltm",
        check=_importable("controller.kind"),
    ),
    Key(
        name="controller.direction",
        type="choice",
        doc="which end leads: the last trailer (backward) or the robot (forward)",
        default="backward",
        choices=("backward", "forward"),
    ),
    Key(
        name="controller.virtual_link_m",
        type="number",
        doc="L: the tracked point lies this far behind the last axle (backward) or ahead of the robot's",
        default=Derived("R_n (backward) / R_0 (forward)", _virtual_link),
        unit="m",
        ge=0.01,
        le=100.0,
    ),
    Key(
        name="controller.rate_hz",
        type="number",
        doc="control rate",
        default=100.0,
        unit="Hz",
        ge=1.0,
        le=10000.0,
    ),
    *controller_keys(),
    # [path]
    Key(
        name="path.kind",
        type="choice",
        doc="the path of the controlled point (backward: the rear hinge)",
        default="circle",
        choices=PATH_KINDS,
    ),
    Key(
        name="path.speed_mps",
        type="number",
        doc="nominal reference speed",
        default=0.05,
        unit="m/s",
        gt=0.0,
        le=100.0,
    ),
    Key(
        name="path.center",
        type="point",
        doc="centre of the circle",
        default=[0.0, 0.0],
        unit="m",
        kinds=("circle",),
    ),
    Key(
        name="path.radius_m",
        type="number",
        doc="radius of the controlled point's circle",
        default=2.0,
        unit="m",
        ge=0.01,
        le=1e4,
        kinds=("circle",),
    ),
    Key(name="path.clockwise", type="boolean", doc="direction of travel", default=True, kinds=("circle",)),
    Key(
        name="path.start_angle_rad",
        type="number",
        doc="where on the circle the path starts, from +x",
        default=0.0,
        unit="rad",
        ge=-TWO_PI,
        le=TWO_PI,
        kinds=("circle",),
    ),
    Key(
        name="path.start",
        type="point",
        doc="start point",
        default=[0.0, 0.0],
        unit="m",
        kinds=("line", "segments"),
    ),
    Key(
        name="path.heading_rad",
        type="number",
        doc="start heading, from +x",
        default=0.0,
        unit="rad",
        ge=-TWO_PI,
        le=TWO_PI,
        kinds=("line", "segments"),
    ),
    Key(
        name="path.length_m",
        type="number",
        doc="length of the line",
        default=10.0,
        unit="m",
        ge=0.01,
        le=1e5,
        kinds=("line",),
    ),
    Key(
        name="path.points",
        type="points",
        doc="corners of the polyline (rectangular turns: 90° corners)",
        unit="m",
        kinds=("polyline",),
    ),
    Key(
        name="path.corner_radius_m",
        type="number",
        doc="radius of the arcs that round the corners",
        default=0.5,
        unit="m",
        ge=0.01,
        le=1e4,
        kinds=("polyline",),
    ),
    Key(
        name="path.closed",
        type="boolean",
        doc="the polyline returns to its first point",
        default=False,
        kinds=("polyline",),
    ),
    Key(
        name="path.segments",
        type="tables",
        doc="lines and arcs in order, each {line_m} or {arc_radius_m, arc_angle_rad}",
        kinds=("segments",),
        items=_SEGMENT,
        check=_non_empty_segments,
    ),
    # [initial]
    Key(
        name="initial.lateral_offset_m",
        type="number",
        doc="start of the controlled point, left of the path start",
        default=0.0,
        unit="m",
        ge=-100.0,
        le=100.0,
    ),
    Key(
        name="initial.heading_offset_rad",
        type="number",
        doc="heading of the leading body, from the path tangent",
        default=0.0,
        unit="rad",
        gt=-math.pi,
        lt=math.pi,
    ),
    Key(
        name="initial.hitch_rad",
        type="numbers",
        count="n",
        doc="φ_1..φ_n at the start",
        default=0.0,
        unit="rad",
        gt=_hitch_bound(-1.0),
        lt=_hitch_bound(1.0),
    ),
    # [sensors]
    Key(
        name="sensors.pot_noise_deg",
        type="number",
        doc="potentiometer white noise, std",
        default=0.0,
        unit="deg",
        ge=0.0,
        le=90.0,
    ),
    Key(
        name="sensors.pot_bias_deg",
        type="numbers",
        count="n",
        doc="constant potentiometer bias",
        default=0.0,
        unit="deg",
        ge=-90.0,
        le=90.0,
    ),
    Key(
        name="sensors.pot_backlash_deg",
        type="number",
        doc="dead band (full width) of the flexible coupler",
        default=0.0,
        unit="deg",
        ge=0.0,
        le=90.0,
    ),
    Key(
        name="sensors.pot_compliance_s",
        type="number",
        doc="torsional compliance of the coupler: the pot shaft lags the kingpin with this time constant",
        default=0.0,
        unit="s",
        ge=0.0,
        le=100.0,
    ),
    Key(
        name="sensors.adc_bits",
        type="integer",
        doc="ADC resolution over the pot's range (0: none)",
        default=16,
        ge=0,
        le=32,
    ),
    Key(
        name="sensors.pot_range_deg",
        type="number",
        doc="electrical range of a potentiometer, centred on 0",
        default=360.0,
        unit="deg",
        gt=0.0,
        le=360.0,
    ),
    Key(
        name="sensors.loc_noise_m",
        type="number",
        doc="localisation position noise per axis, std",
        default=0.0,
        unit="m",
        ge=0.0,
        le=10.0,
    ),
    Key(
        name="sensors.loc_heading_noise_deg",
        type="number",
        doc="localisation heading noise, std",
        default=0.0,
        unit="deg",
        ge=0.0,
        le=90.0,
    ),
    Key(
        name="sensors.loc_rate_hz",
        type="number",
        doc="localisation fix rate",
        default=10.0,
        unit="Hz",
        gt=0.0,
        le=10000.0,
    ),
    Key(
        name="sensors.encoder_ticks_per_rev",
        type="integer",
        doc="resolution of the driven wheels' encoders (0: exact angles)",
        default=0,
        ge=0,
        le=10**7,
    ),
    Key(
        name="sensors.encoder_scale_std",
        type="number",
        doc="std of each driven wheel's odometry scale error (rolling radius), drawn per run",
        default=0.0,
        ge=0.0,
        le=0.5,
    ),
    Key(
        name="sensors.hitch_sensor",
        type="choice",
        doc="what reads the hitch angles: a potentiometer on each sensed hitch, or a rear camera on the "
        "robot reading each trailer it sees (plus potentiometers where hitch_sensed says)",
        default="potentiometer",
        choices=("potentiometer", "camera"),
    ),
    Key(
        name="sensors.hitch_sensed",
        type="booleans",
        count="n",
        doc="which hitches carry an angle sensor (a potentiometer; an unsensed angle is the estimator's, "
        "from the chain model and the camera's view)",
        default=Derived(
            "true (every hitch) with potentiometers, false (none) with the camera",
            lambda v: v["sensors.hitch_sensor"] == "potentiometer",
        ),
    ),
    Key(
        name="sensors.camera_fov_deg",
        type="number",
        doc="the rear camera's horizontal field of view",
        default=120.0,
        unit="deg",
        gt=0.0,
        le=180.0,
        kinds=("camera",),
        selector="hitch_sensor",
    ),
    Key(
        name="sensors.camera_range_m",
        type="number",
        doc="the farthest trailer marker the camera reads",
        default=20.0,
        unit="m",
        gt=0.0,
        le=1000.0,
        kinds=("camera",),
        selector="hitch_sensor",
    ),
    Key(
        name="sensors.camera_noise_deg_per_m",
        type="number",
        doc="the std of a camera reading of a trailer's yaw, per metre of its marker's distance",
        default=0.5,
        unit="deg/m",
        ge=0.0,
        le=90.0,
        kinds=("camera",),
        selector="hitch_sensor",
    ),
    Key(
        name="sensors.camera_rate_hz",
        type="number",
        doc="camera frames per second (the control rate divided by a whole number)",
        default=Derived(
            "the fastest rate of at most 30 Hz that divides the control rate",
            lambda v: v["controller.rate_hz"] / math.ceil(v["controller.rate_hz"] / 30.0 - 1e-9),
        ),
        unit="Hz",
        gt=0.0,
        le=10000.0,
        check=_divides_rate,
        kinds=("camera",),
        selector="hitch_sensor",
    ),
    Key(
        name="sensors.camera_latency_s",
        type="number",
        doc="a camera frame arrives this late (a whole number of control periods)",
        default=Derived(
            "0.05 s in whole control periods",
            lambda v: round(0.05 * v["controller.rate_hz"]) / v["controller.rate_hz"],
        ),
        unit="s",
        ge=0.0,
        le=5.0,
        check=_whole_periods,
        kinds=("camera",),
        selector="hitch_sensor",
    ),
    Key(
        name="sensors.hitch_range_deg",
        type="number",
        doc="the hitch sensors' readable range either way (a laser sensor's is about 14°; beyond it see "
        "range_mode; absent: the whole circle)",
        default=OPTIONAL,
        unit="deg",
        gt=0.0,
        le=180.0,
    ),
    Key(
        name="sensors.range_mode",
        type="choice",
        doc="a hitch angle beyond hitch_range_deg reads as the range's edge (saturate) or not at all (drop)",
        default="saturate",
        choices=("saturate", "drop"),
    ),
    Key(
        name="sensors.hitch_dropout_prob",
        type="number",
        doc="the share of hitch readings missing, in bursts (each hitch's own, drawn from the seed)",
        default=0.0,
        ge=0.0,
        le=0.9,
    ),
    Key(
        name="sensors.hitch_dropout_burst_s",
        type="number",
        doc="the mean length of a burst of missing hitch readings",
        default=0.2,
        unit="s",
        gt=0.0,
        le=100.0,
    ),
    Key(
        name="sensors.hitch_latency_s",
        type="number",
        doc="a hitch reading arrives this late (a whole number of control periods)",
        default=0.0,
        unit="s",
        ge=0.0,
        le=5.0,
        check=_whole_periods,
    ),
    Key(
        name="sensors.hitch_rate_hz",
        type="number",
        doc="hitch readings per second (the control rate divided by a whole number; absent: the control "
        "rate)",
        default=OPTIONAL,
        unit="Hz",
        gt=0.0,
        le=10000.0,
        check=_divides_rate,
    ),
    # [estimator]
    Key(
        name="estimator.hitch",
        type="string",
        doc="how the potentiometer readings become the hitch angles the controller sees: a built-in "
        f"({', '.join(catalogue.HITCH_ESTIMATORS)}), or package.module:factory or file.py:factory",
        default=Derived(
            '"kalman" when [sensors] declares pot error, else "observer"', _default_hitch_estimator
        ),
        check=_importable("estimator.hitch"),
    ),
    Key(
        name="estimator.pose",
        type="string",
        doc="how the localisation fixes (and odometry) become the pose the controller sees: a built-in "
        f"({', '.join(catalogue.POSE_ESTIMATORS)}), or package.module:factory or file.py:factory",
        default=Derived(
            '"ekf" when [sensors] declares fix noise, else "dead_reckoning"', _default_pose_estimator
        ),
        check=_importable("estimator.pose"),
    ),
    *estimator_keys(),
    # [physics]
    Key(
        name="physics.drive",
        type="choice",
        doc="the driven wheels' drive: a velocity servo with a torque bound, or a DC motor",
        default="servo",
        choices=("servo", "dc_motor"),
    ),
    Key(
        name="physics.wheel_kv",
        type="number",
        doc="velocity servo gain of each driven wheel (torque per rad/s of speed error)",
        default=ModelParams.wheel_kv,
        unit="N·m·s/rad",
        gt=0.0,
        le=1e5,
        kinds=("servo",),
        selector="drive",
    ),
    Key(
        name="physics.wheel_torque_max_nm",
        type="number",
        doc="torque bound of each driven wheel's servo",
        default=ModelParams.wheel_torque_max_nm,
        unit="N·m",
        gt=0.0,
        le=1e5,
        kinds=("servo",),
        selector="drive",
    ),
    Key(
        name="physics.motor_torque_constant",
        type="number",
        doc="each driven wheel's DC motor: torque per ampere at the wheel (gearing included)",
        default=2.0,
        unit="N·m/A",
        gt=0.0,
        le=1e3,
        kinds=("dc_motor",),
        selector="drive",
    ),
    Key(
        name="physics.motor_resistance_ohm",
        type="number",
        doc="the DC motor's armature resistance",
        default=1.0,
        unit="Ω",
        gt=0.0,
        le=1e4,
        kinds=("dc_motor",),
        selector="drive",
    ),
    Key(
        name="physics.motor_voltage_v",
        type="number",
        doc="the DC motor's supply voltage: the voltage is the commanded speed times the torque constant, "
        "up to it",
        default=24.0,
        unit="V",
        gt=0.0,
        le=1e4,
        kinds=("dc_motor",),
        selector="drive",
    ),
    Key(
        name="physics.timestep_s",
        type="number",
        words=("auto",),
        doc='MuJoCo timestep, a divisor of the control period; "auto": the coarsest that the convergence '
        "rule puts within 2 mm of converged at the path's speed on the driven wheels (docs/design.md, the "
        "physics step)",
        default="auto",
        unit="s",
        ge=FINEST_S,  # [s] finer would take hours per run: the program cannot honour it
        le=0.1,
        check=_divides_period,
    ),
    Key(
        name="physics.ground_time_constant_s",
        type="number",
        words=("auto",),
        doc='the ground contact\'s time constant (critically damped), at least two timesteps; "auto": the '
        'rule\'s with an "auto" timestep; with a declared one 8 ms from 2 ms up, else two timesteps',
        default="auto",
        unit="s",
        gt=0.0,
        le=1.0,
        check=_two_steps,
    ),
    Key(
        name="physics.patches",
        type="tables",
        doc=f"floor rectangles with their own friction: at most {MAX_PATCHES}, within ±{GROUND_EXTENT_M:g} m",
        default=[],
        items=_PATCH,
        check=_patches_fit,
    ),
    Key(
        name="physics.floor_friction",
        type="number",
        doc="sliding friction of the floor",
        default=1.0,
        gt=0.0,
        le=10.0,
    ),
    Key(
        name="physics.payload_kg",
        type="numbers",
        count="n",
        doc="payload on each trailer",
        default=0.0,
        unit="kg",
        ge=0.0,
        le=1000.0,
    ),
    Key(
        name="physics.caster",
        type="choice",
        doc="casters: frictionless balls (fast) or swivel wheels (realistic drag)",
        default="ball",
        choices=("ball", "swivel"),
    ),
    Key(
        name="physics.integrator",
        type="choice",
        doc='MuJoCo\'s integrator; "auto": "implicitfast" on the step rule\'s first rung (2 ms, 8 ms), '
        '"Euler" on its finer ones (implicitfast\'s wheel servos creep on the ground contact there)',
        default="auto",
        choices=("auto", "implicitfast", "Euler", "RK4", "implicit"),
    ),
    # [world]
    *_element_keys(),
    Key(
        name="world.heightfield.roughness",
        type="choice",
        doc="uneven ground of an ISO 8608 roughness class (A: very good … H: very poor), drawn from the seed",
        default=OPTIONAL,
        choices=tuple("ABCDEFGH"),
    ),
    Key(
        name="world.heightfield.file",
        type="string",
        doc="or heights read from a .npy file of shape (rows, cols), relative to the scenario file",
        default=OPTIONAL,
        check=_heightfield_file,
    ),
    Key(
        name="world.heightfield.size",
        type="numbers",
        count="2",
        doc="extent (x, y) of a generated height field: [20, 20] m if not given (a file's follows from its "
        "shape and resolution_m)",
        default=OPTIONAL,
        unit="m",
        gt=0.0,
        le=2 * GROUND_EXTENT_M,
    ),
    Key(
        name="world.heightfield.center",
        type="point",
        doc="centre of the height field",
        default=[0.0, 0.0],
        unit="m",
        ge=-GROUND_EXTENT_M,
        le=GROUND_EXTENT_M,
    ),
    Key(
        name="world.heightfield.resolution_m",
        type="number",
        doc=f"grid spacing of the height field (at most {MAX_CELLS:.0e} grid points)",
        default=0.05,
        unit="m",
        ge=0.01,
        le=5.0,
        check=_heightfield_grid,
    ),
    # [metrics]
    Key(
        name="metrics.settle_after_s",
        type="number",
        doc="samples from this time on count as settled",
        default=Derived("duration_s / 2", lambda v: v["duration_s"] / 2.0),
        unit="s",
        ge=0.0,
        le=1e6,
    ),
    Key(
        name="metrics.lost_track_m",
        type="number",
        doc='hinge error beyond which the run ends as "lost_track"',
        default=1.0,
        unit="m",
        gt=0.0,
        le=1000.0,
    ),
    Key(
        name="metrics.stall_s",
        type="number",
        doc='the reference standing still this long short of the path\'s end ends the run as "stalled" (the '
        "vehicle cannot do what the controller asks, and the controller waits)",
        default=30.0,
        unit="s",
        gt=0.0,
        le=1e6,
    ),
    Key(
        name="metrics.stop_at_goal_m",
        type="number",
        doc='the run ends, "ok", once the reference has reached the path\'s end and the tracked point is '
        "within this distance of it (a benchmark's goal; absent: the run takes its whole duration_s)",
        default=OPTIONAL,
        unit="m",
        gt=0.0,
        le=1000.0,
        check=_open_path,
    ),
)

RULES: tuple[Rule, ...] = (
    Rule(
        key="world.heightfield.size",
        doc="a height field read from a file takes its size from its shape and resolution_m",
        test=_heightfield_size,
    ),
    Rule(
        key="duration_s",
        doc="what a run holds must fit in memory: its log (duration × rate × columns) and the noise drawn "
        "ahead (readings and fixes) ≤ 5e7 values",
        test=_log_fits,
    ),
    Rule(
        key="controller.direction",
        doc=f"the reversing controllers ({', '.join(REVERSING_ONLY)}) drive backward only",
        test=_reversing_controller,
    ),
    Rule(
        key="estimator.hitch",
        doc="raw readings need a reading every period on every hitch; the observer a sensor on every hitch",
        test=_estimator_copes,
    ),
    Rule(
        key="vehicle.hitch_rear_m",
        doc="R_1..R_n ≥ 0; R_0 < 0 (a hitch ahead of the rear axle) only for a car-like tractor",
        test=_rear_lengths,
    ),
    Rule(
        key="vehicle.hitch_rear_m",
        doc=f"reversing, {', '.join(INPUT_MAP)} needs every R_0..R_{{n−1}} ≠ 0 (off-hooked): an on-axle "
        "hitch has no input map",
        test=_direct_hooked,
    ),
)

SECTIONS: tuple[str, ...] = (
    "",
    "vehicle",
    "vehicle.robot",
    "vehicle.trailer",
    "limits",
    "controller",
    "path",
    "initial",
    "sensors",
    "estimator",
    "physics",
    "world",
    "world.heightfield",
    "metrics",
)
MOVED = {  # keys of version 0.1 that moved
    "controller.hitch_filter_s": 'estimator.hitch_filter_s, with estimator.hitch = "observer"',
    "sensors.loc_mode": 'estimator.pose = "dead_reckoning", or "raw" to hold the last fix',
}


def keys_of(section: str) -> Iterator[Key]:
    """The keys of one section (``""``: the top level), in schema order."""
    return (k for k in KEYS if k.section == section)


def _count(key: Key, values: Values) -> int:
    if key.count.isdigit():
        return int(key.count)
    return _n(values) + (1 if key.count == "n+1" else 0)


def _default(key: Key, table: Table, values: Values) -> Any:
    if not isinstance(key.default, Derived) or table.has(key.leaf):
        return key.default
    try:
        return key.default.fn(values)
    except Unmet as err:
        raise table.error(key.leaf, str(err)) from None


def read_key(key: Key, table: Table, values: Values) -> Any:
    """Read and check one key of ``table``; the value is returned as the loader uses it."""
    leaf, default = key.leaf, _default(key, table, values)
    if default is OPTIONAL and not table.has(leaf):
        table.value(leaf, None)
        return None
    bounds = key.bounds(values)
    kind = key.type
    raw = table.value(leaf, default) if key.words else None
    if key.words and isinstance(raw, str) and raw in key.words:
        value = raw
    elif key.words and (isinstance(raw, bool) or not isinstance(raw, int | float)):
        raise table.error(leaf, f"a number{bounds_text(**bounds)} or {_words(key)}", raw)
    elif kind == "number":
        value = table.number(leaf, default, **bounds)
    elif kind == "integer":
        value = table.integer(leaf, default, **bounds)
    elif kind == "boolean":
        value = table.boolean(leaf, default)
    elif kind == "string":
        value = table.string(leaf, default)
    elif kind == "choice":
        value = table.choice(leaf, default, key.choices)
    elif kind == "numbers":
        value = table.numbers(leaf, default, _count(key, values), **bounds)
    elif kind == "booleans":
        value = table.booleans(leaf, default, _count(key, values))
    elif kind == "point":
        value = table.point(leaf, default, **bounds)
    elif kind == "points":
        value = table.points(leaf, default)
    elif kind == "tables":
        value = []
        for item in table.tables(leaf) if table.has(leaf) or default is REQUIRED else []:
            value.append({k.leaf: read_key(k, item, values) for k in key.items})
            item.done()
    else:  # pragma: no cover - a schema bug
        raise AssertionError(f"unknown key type {kind!r}")
    if key.check is not None:
        expected = key.check(value, values)
        if expected is not None:
            raise table.error(leaf, expected, table.value(leaf, default))
    return value


def _other_kinds(values: Values) -> dict[str, str]:
    """For each key that does not apply under the choices read: under which it would."""
    return {
        k.name: f"{k.selected_by} = {' or '.join(repr(c) for c in k.kinds)}"
        for k in KEYS
        if k.kinds and k.selected_by in values and not k.applies(values)
    }


def read_values(source: str, stem: str, data: dict[str, Any], folder: str = ".") -> Values:
    """Read a parsed scenario file against the schema.

    Returns:
        Every key's value by dotted name (the path keys of its kind only).

    Raises:
        ScenarioError: unknown keys, wrong types, out-of-range values, broken rules.
    """
    values = Values(stem, folder)
    top = Table(source, "", data)
    tables: dict[str, Table] = {"": top}  # the open tables: a parent stays open until its subtables are read

    def table_of(section: str) -> Table:
        if section not in tables:
            parent, _, leaf = section.rpartition(".")
            tables[section] = table_of(parent).table(leaf)
        return tables[section]

    for k, section in enumerate(SECTIONS):
        table = table_of(section)
        for key in keys_of(section):
            if key.applies(values):
                values[key.name] = read_key(key, table, values)
        if section == "controller":
            values["controller.params"] = _controller_params(table, values)
        if section == "estimator":
            values["estimator.params"] = _estimator_params(values)
        following = SECTIONS[k + 1] if k + 1 < len(SECTIONS) else ""
        for name in [t for t in tables if t and not following.startswith(t + ".") and t != following]:
            tables.pop(name).done(moved=MOVED, elsewhere=_other_kinds(values))
    for rule in RULES:
        broken = rule.test(values)
        if broken is not None:
            expected, got = broken
            section, _, leaf = rule.key.rpartition(".")
            raise Table(source, section, {}).error(leaf, expected, got)
    top.done()
    return values


__all__ = [
    "KEYS",
    "OPTIONAL",
    "REQUIRED",
    "RULES",
    "SECTIONS",
    "Derived",
    "Key",
    "Rule",
    "ScenarioError",
    "Values",
    "read_values",
]
