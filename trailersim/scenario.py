"""Scenario files (TOML, DESIGN §5): strict loading into frozen parameter objects.

One file is one experiment. Every key is checked once here, at the boundary:
unknown keys, wrong types, non-finite numbers, out-of-range values and
malformed paths raise :class:`ScenarioError`, whose one-line message names
the file, the key and what was expected. The rest of the package trusts the
objects built here.
"""

from __future__ import annotations

import copy
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path as FsPath
from typing import Any

from trailersim import paths
from trailersim.controller import ControllerParams
from trailersim.geometry import Vehicle
from trailersim.reference import Limits
from trailersim.sensors import SensorParams

_MISSING = object()


class ScenarioError(ValueError):
    """Bad input: the message names the file, the key and what was expected."""


@dataclass(frozen=True, kw_only=True)
class InitialParams:
    """Initial configuration relative to the path start (train straight by default)."""

    lateral_offset_m: float = 0.0  # [m] of the controlled point, left of the path
    heading_offset_rad: float = 0.0  # [rad] of the leading body, from the aligned heading
    hitch_rad: tuple[float, ...] = ()  # φ_1..φ_n [rad]


@dataclass(frozen=True, kw_only=True)
class Patch:
    """A rectangle of the floor with its own friction."""

    center_m: tuple[float, float]
    size_m: tuple[float, float]  # full side lengths [m]
    friction: float


@dataclass(frozen=True, kw_only=True)
class PhysicsParams:
    """MuJoCo settings of the physics engine."""

    timestep_s: float = 0.002
    floor_friction: float = 1.0
    patches: tuple[Patch, ...] = ()
    payload_kg: tuple[float, ...] = ()  # per trailer
    caster: str = "ball"  # "ball" (fast, frictionless) or "swivel"


@dataclass(frozen=True, kw_only=True)
class MetricsParams:
    """What the metrics count as settled, and when the track counts as lost."""

    settle_after_s: float
    lost_track_m: float = 1.0  # [m] hinge error beyond which the run stops: "lost_track"


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """A validated experiment."""

    source: str
    name: str
    duration_s: float
    seed: int
    vehicle: Vehicle
    limits: Limits
    controller: ControllerParams
    path: paths.Path
    path_kind: str
    speed_mps: float
    initial: InitialParams
    sensors: SensorParams
    physics: PhysicsParams
    metrics: MetricsParams
    raw: Mapping[str, Any] = field(repr=False, compare=False)


class _Table:
    """Typed, range-checked access to one TOML table; :meth:`done` rejects leftovers."""

    def __init__(self, source: str, section: str, data: Any) -> None:
        self.source = source
        self.section = section
        if not isinstance(data, dict):
            raise self.error("", "a table", data)
        self.data = dict(data)
        self._used: set[str] = set()

    def _name(self, key: str) -> str:
        return f"{self.section}.{key}" if self.section and key else (key or self.section)

    def error(self, key: str, expected: str, got: Any = _MISSING) -> ScenarioError:
        got_text = "" if got is _MISSING else f", got {_show(got)}"
        return ScenarioError(f"{self.source}: {self._name(key)}: expected {expected}{got_text}")

    def _get(self, key: str, default: Any) -> Any:
        self._used.add(key)
        if key in self.data:
            return self.data[key]
        if default is _MISSING:
            raise self.error(key, "a value (the key is required)")
        return default

    def has(self, key: str) -> bool:
        return key in self.data

    def number(self, key: str, default: Any = _MISSING, **bounds: float) -> float:
        return self._check_number(key, self._get(key, default), **bounds)

    def _check_number(self, key: str, value: Any, *, gt=None, ge=None, lt=None, le=None) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(key, f"a number{_range(gt, ge, lt, le)}", value)
        value = float(value)
        if not math.isfinite(value):
            raise self.error(key, "a finite number", value)
        if (
            (gt is not None and not value > gt)
            or (ge is not None and not value >= ge)
            or (lt is not None and not value < lt)
            or (le is not None and not value <= le)
        ):
            raise self.error(key, f"a number{_range(gt, ge, lt, le)}", value)
        return value

    def integer(
        self, key: str, default: Any = _MISSING, *, ge: int | None = None, le: int | None = None
    ) -> int:
        value = self._get(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"an integer{_range(None, ge, None, le)}", value)
        if (ge is not None and value < ge) or (le is not None and value > le):
            raise self.error(key, f"an integer{_range(None, ge, None, le)}", value)
        return value

    def boolean(self, key: str, default: Any = _MISSING) -> bool:
        value = self._get(key, default)
        if not isinstance(value, bool):
            raise self.error(key, "true or false", value)
        return value

    def choice(self, key: str, default: Any, choices: tuple[str, ...]) -> str:
        value = self._get(key, default)
        if value not in choices:
            raise self.error(key, "one of " + ", ".join(f'"{c}"' for c in choices), value)
        return value

    def string(self, key: str, default: Any = _MISSING) -> str:
        value = self._get(key, default)
        if not isinstance(value, str) or not value.strip():
            raise self.error(key, "a non-empty string", value)
        return value

    def numbers(self, key: str, default: Any, count: int, **bounds: float) -> tuple[float, ...]:
        """A number (repeated ``count`` times) or a list of exactly ``count`` numbers."""
        value = self._get(key, default)
        if isinstance(value, list):
            if len(value) != count:
                raise self.error(key, f"a number or a list of {count} numbers", value)
            return tuple(self._check_number(key, v, **bounds) for v in value)
        return (self._check_number(key, value, **bounds),) * count

    def point(self, key: str, default: Any = _MISSING, **bounds: float) -> tuple[float, float]:
        value = self._get(key, default)
        if not isinstance(value, list) or len(value) != 2:
            raise self.error(key, "a list of two numbers [x, y]", value)
        return (self._check_number(key, value[0], **bounds), self._check_number(key, value[1], **bounds))

    def table(self, key: str) -> _Table:
        return _Table(self.source, self._name(key), self._get(key, {}))

    def tables(self, key: str) -> list[_Table]:
        value = self._get(key, [])
        if not isinstance(value, list):
            raise self.error(key, "a list of tables", value)
        return [_Table(self.source, f"{self._name(key)}[{i}]", v) for i, v in enumerate(value)]

    def done(self) -> None:
        unknown = sorted(set(self.data) - self._used)
        if unknown:
            raise ScenarioError(f"{self.source}: {self._name(unknown[0])}: unknown key")


def _range(gt, ge, lt, le) -> str:
    parts = []
    if gt is not None:
        parts.append(f"> {gt:g}")
    if ge is not None:
        parts.append(f">= {ge:g}")
    if lt is not None:
        parts.append(f"< {lt:g}")
    if le is not None:
        parts.append(f"<= {le:g}")
    return (" " + " and ".join(parts)) if parts else ""


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def read_scenario_file(path: str | FsPath) -> dict[str, Any]:
    """Parse a TOML file into a dict, turning I/O and syntax errors into :class:`ScenarioError`."""
    path = FsPath(path)
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ScenarioError(f"{path}: is a directory, expected a scenario file") from None
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{path}: invalid TOML: {err}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(f"{path}: cannot read: {err}") from None


def apply_overrides(raw: Mapping[str, Any], overrides: Mapping[str, Any], source: str) -> dict[str, Any]:
    """A copy of ``raw`` with dotted keys (``"vehicle.trailers"``) set to new values."""
    out = copy.deepcopy(dict(raw))
    for dotted, value in overrides.items():
        node = out
        *parents, last = dotted.split(".")
        for part in parents:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ScenarioError(f"{source}: {dotted}: cannot set a key inside a non-table")
            node = child
        node[last] = value
    return out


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
    source = str(path)
    data = read_scenario_file(path) if raw is None else dict(raw)
    if overrides:
        data = apply_overrides(data, overrides, source)
    return _build(source, FsPath(path).stem, data)


def _build(source: str, stem: str, data: dict[str, Any]) -> Scenario:
    top = _Table(source, "", data)
    name = top.string("name", stem)
    duration = top.number("duration_s", 300.0, gt=0.0, le=1e6)
    seed = top.integer("seed", 0, ge=0, le=2**63 - 1)

    vt = top.table("vehicle")
    n = vt.integer("trailers", 3, ge=0, le=20)
    front = vt.numbers("hitch_front_m", 0.52, n, gt=0.0, le=100.0)
    rear = vt.numbers("hitch_rear_m", 0.52, n + 1, ge=0.0, le=100.0)
    vt.done()
    vehicle = Vehicle(hitch_rear_m=rear, hitch_front_m=front)

    lt = top.table("limits")
    limits = Limits(
        v_max_mps=lt.number("v_max_mps", 0.1, gt=0.0, le=100.0),
        w_max_radps=lt.number("w_max_radps", 0.1, gt=0.0, le=100.0),
        dv_max_mps2=lt.number("dv_max_mps2", 0.1, gt=0.0, le=1000.0),
        dw_max_radps2=lt.number("dw_max_radps2", 0.1, gt=0.0, le=1000.0),
        hitch_max_rad=lt.number("hitch_max_rad", 1.2, gt=0.0, lt=math.pi),
    )
    lt.done()

    ct = top.table("controller")
    direction = ct.choice("direction", "backward", ("backward", "forward"))
    backward = direction == "backward"
    if backward and n > 0 and min(rear[:-1]) <= 0.0:
        i = rear[:-1].index(min(rear[:-1]))
        raise vt.error(
            "hitch_rear_m",
            f"every R_0..R_{n - 1} > 0 for backward control (R_{i} = 0 is direct-hooked: "
            "the backward input map does not exist)",
            list(rear),
        )
    default_link = rear[-1] if backward else rear[0]
    if not ct.has("virtual_link_m") and default_link <= 0.0:
        raise ct.error("virtual_link_m", f"a length > 0 (the default, R_{n if backward else 0}, is 0)")
    controller = ControllerParams(
        backward=backward,
        gain=ct.number("gain", 1.0, gt=0.0, le=1000.0),
        feedforward=ct.boolean("feedforward", True),
        virtual_link_m=ct.number("virtual_link_m", default_link, gt=0.0, le=100.0),
        rate_hz=ct.number("rate_hz", 100.0, ge=1.0, le=10000.0),
        hitch_filter_s=ct.number("hitch_filter_s", 0.3, ge=0.0, le=100.0),
    )
    ct.done()

    pt = top.table("path")
    kind = pt.choice("kind", "circle", ("line", "circle", "polyline", "segments"))
    speed = pt.number("speed_mps", 0.05, gt=0.0, le=100.0)
    path = _build_path(pt, kind)
    pt.done()

    it = top.table("initial")
    initial = InitialParams(
        lateral_offset_m=it.number("lateral_offset_m", 0.0, ge=-100.0, le=100.0),
        heading_offset_rad=it.number("heading_offset_rad", 0.0, gt=-math.pi, lt=math.pi),
        hitch_rad=it.numbers("hitch_rad", 0.0, n, gt=-limits.hitch_max_rad, lt=limits.hitch_max_rad),
    )
    it.done()

    st = top.table("sensors")
    deg = math.pi / 180.0
    sensors = SensorParams(
        pot_noise_rad=st.number("pot_noise_deg", 0.0, ge=0.0, le=90.0) * deg,
        pot_bias_rad=tuple(b * deg for b in st.numbers("pot_bias_deg", 0.0, n, ge=-90.0, le=90.0)),
        pot_backlash_rad=st.number("pot_backlash_deg", 0.0, ge=0.0, le=90.0) * deg,
        adc_bits=st.integer("adc_bits", 16, ge=0, le=32),
        pot_range_rad=st.number("pot_range_deg", 360.0, gt=0.0, le=360.0) * deg,
        loc_noise_m=st.number("loc_noise_m", 0.0, ge=0.0, le=10.0),
        loc_heading_noise_rad=st.number("loc_heading_noise_deg", 0.0, ge=0.0, le=90.0) * deg,
        loc_rate_hz=st.number("loc_rate_hz", 10.0, gt=0.0, le=10000.0),
        loc_dead_reckoning=st.choice("loc_mode", "dead_reckoning", ("dead_reckoning", "hold"))
        == "dead_reckoning",
    )
    st.done()

    ht = top.table("physics")
    timestep = ht.number("timestep_s", 0.002, gt=0.0, le=0.1)
    period = controller.period_s
    ratio = period / timestep
    if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * ratio:
        raise ht.error(
            "timestep_s", f"a divisor of the control period {period:g} s (controller.rate_hz)", timestep
        )
    patches = []
    for pt_i in ht.tables("patches"):
        patches.append(
            Patch(
                center_m=pt_i.point("center"),
                size_m=pt_i.point("size", gt=0.0),
                friction=pt_i.number("friction", gt=0.0, le=10.0),
            )
        )
        pt_i.done()
    physics = PhysicsParams(
        timestep_s=timestep,
        floor_friction=ht.number("floor_friction", 1.0, gt=0.0, le=10.0),
        patches=tuple(patches),
        payload_kg=ht.numbers("payload_kg", 0.0, n, ge=0.0, le=1000.0),
        caster=ht.choice("caster", "ball", ("ball", "swivel")),
    )
    ht.done()

    mt = top.table("metrics")
    metrics = MetricsParams(
        settle_after_s=mt.number("settle_after_s", duration / 2.0, ge=0.0, le=1e6),
        lost_track_m=mt.number("lost_track_m", 1.0, gt=0.0, le=1000.0),
    )
    mt.done()
    top.done()

    return Scenario(
        source=source,
        name=name,
        duration_s=duration,
        seed=seed,
        vehicle=vehicle,
        limits=limits,
        controller=controller,
        path=path,
        path_kind=kind,
        speed_mps=speed,
        initial=initial,
        sensors=sensors,
        physics=physics,
        metrics=metrics,
        raw=data,
    )


def _build_path(pt: _Table, kind: str) -> paths.Path:
    try:
        if kind == "line":
            return paths.line(
                pt.point("start", [0.0, 0.0]),
                pt.number("heading_rad", 0.0, ge=-2 * math.pi, le=2 * math.pi),
                pt.number("length_m", 10.0, gt=0.0, le=1e5),
            )
        if kind == "circle":
            return paths.circle(
                pt.point("center", [0.0, 0.0]),
                pt.number("radius_m", 2.0, gt=0.0, le=1e4),
                pt.boolean("clockwise", True),
                pt.number("start_angle_rad", 0.0, ge=-2 * math.pi, le=2 * math.pi),
            )
        if kind == "polyline":
            raw_points = pt._get("points", _MISSING)
            if not isinstance(raw_points, list) or not all(
                isinstance(p, list) and len(p) == 2 for p in raw_points
            ):
                raise pt.error("points", "a list of [x, y] points", raw_points)
            points = [
                (pt._check_number("points", p[0]), pt._check_number("points", p[1])) for p in raw_points
            ]
            return paths.polyline(
                points, pt.number("corner_radius_m", 0.5, gt=0.0, le=1e4), pt.boolean("closed", False)
            )
        specs = []
        tables = pt.tables("segments")
        if not tables:
            raise pt.error("segments", "a non-empty list of {line_m = ...} or {arc_radius_m, arc_angle_rad}")
        for seg in tables:
            if seg.has("line_m"):
                specs.append((seg.number("line_m", gt=0.0, le=1e5), 0.0))
            elif seg.has("arc_radius_m") or seg.has("arc_angle_rad"):
                r = seg.number("arc_radius_m", gt=0.0, le=1e4)
                a = seg.number("arc_angle_rad", ge=-8 * math.pi, le=8 * math.pi)
                if a == 0.0:
                    raise seg.error("arc_angle_rad", "a non-zero angle", a)
                specs.append((r * abs(a), math.copysign(1.0 / r, a)))
            else:
                raise seg.error("", "line_m, or arc_radius_m and arc_angle_rad")
            seg.done()
        return paths.segments(
            pt.point("start", [0.0, 0.0]),
            pt.number("heading_rad", 0.0, ge=-2 * math.pi, le=2 * math.pi),
            specs,
        )
    except paths.PathError as err:
        raise ScenarioError(f"{pt.source}: {pt._name(err.key)}: {err}") from None
