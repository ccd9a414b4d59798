"""Parameters of the MJCF generator.

The scenario loader builds a :class:`ModelParams` from a scenario's
``[vehicle]`` and ``[physics]`` tables; the body dimensions and masses below
are the generator's own (PSR2-like: the paper gives no masses) and are not
scenario keys.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from trailersim.kinematics.chain import Vehicle
from trailersim.world.records import Footprint, World

GROUND_EXTENT_M = 100.0  # [m] half-size of the collision floor when it is tiled (friction patches)


@dataclass(frozen=True, kw_only=True)
class BodyParams:
    """Mass properties and wheel geometry of one body.

    Attributes:
        mass_kg: chassis mass, wheels excluded [kg].
        size_m: chassis box full size (length, width, height) [m].
        wheel_radius_m: radius of the body's wheels [m].
        wheel_width_m: width of the body's wheels [m].
        track_m: distance between the wheel centres [m].
        wheel_mass_kg: mass of one wheel [kg].
        caster_offset_m: casters this far ahead of and behind the axle [m].
    """

    mass_kg: float
    size_m: tuple[float, float, float]
    wheel_radius_m: float
    wheel_width_m: float
    track_m: float
    wheel_mass_kg: float
    caster_offset_m: float


HITCH_STOP_RAD = 1.5  # [rad] a hitch's mechanical stop by default: past the jackknife check's 1.2


PSR2_ROBOT = BodyParams(
    mass_kg=60.0,
    size_m=(0.6, 0.45, 0.35),
    wheel_radius_m=0.1,
    wheel_width_m=0.04,
    track_m=0.5,
    wheel_mass_kg=1.5,
    caster_offset_m=0.22,
)
PSR2_TRAILER = BodyParams(
    mass_kg=12.0,
    size_m=(0.5, 0.36, 0.12),
    wheel_radius_m=0.075,
    wheel_width_m=0.03,
    track_m=0.4,
    wheel_mass_kg=0.5,
    caster_offset_m=0.2,
)


@dataclass(frozen=True, kw_only=True)
class Patch:
    """A rectangle of the floor with its own friction.

    Attributes:
        center_m: centre ``(x, y)`` [m].
        size_m: full side lengths ``(sx, sy)`` [m].
        friction: sliding friction coefficient.
    """

    center_m: tuple[float, float]
    size_m: tuple[float, float]
    friction: float


@dataclass(frozen=True, kw_only=True)
class CarBody:
    """A car-like tractor's front axle: two steered wheels on steering hinges, ``wheelbase_m`` ahead of the
    driven rear axle (the robot frame's origin), in Ackermann geometry on the robot's track.

    Attributes:
        wheelbase_m: ``L`` [m].
        steer_max_rad: the bicycle angle's bound either way [rad]; each steering hinge's range is the inner
            wheel's Ackermann angle at it (:func:`trailersim.mjcf.links.steer_range`).
        steer_time_constant_s: the steering servo's first-order lag [s] (0: none).
        steer_kp: the steering servo's stiffness [N·m/rad].
        steer_damping: each steering hinge's damping [N·m·s/rad].
    """

    wheelbase_m: float
    steer_max_rad: float
    steer_time_constant_s: float = 0.05
    steer_kp: float = 40.0
    steer_damping: float = 1.0


@dataclass(frozen=True, kw_only=True)
class ModelParams:
    """Everything the generator needs.

    The first eight fields come from the scenario; the rest are the PSR2-like
    body: a 60 kg robot with 0.1 m driven wheels on a 0.5 m track, 12 kg
    trailers with 0.075 m wheels on a 0.4 m track, all hitches 0.12 m above the
    floor.

    Attributes:
        vehicle: link geometry.
        payload_kg: payload per trailer [kg], shape ``(n,)``.
        caster: ``"ball"`` (fast, frictionless) or ``"swivel"``.
        timestep_s: MuJoCo timestep [s].
        floor_friction: sliding friction of the floor.
        patches: floor rectangles with their own friction.
        footprints: each body's chassis box on the floor, robot first (None: ``robot`` and ``trailer``'s
            ``size_m``, centred on the axle).
        world: the walls, boxes, ramps, bumps and height field of the scene.
        car: a car-like tractor's steered front axle (None: the PSR2's differential drive and casters).
    """

    vehicle: Vehicle
    payload_kg: tuple[float, ...]
    caster: str
    timestep_s: float
    floor_friction: float
    patches: tuple[Patch, ...]
    footprints: tuple[Footprint, ...] | None = None  # each body's chassis on the floor (None: the bodies')
    world: World = field(default_factory=World)
    robot: BodyParams = field(default=PSR2_ROBOT)
    trailer: BodyParams = field(default=PSR2_TRAILER)
    trailers: tuple[BodyParams, ...] = ()  # each trailer's own body, trailer 1 first (empty: ``trailer``'s)
    hitch_stop_rad: tuple[float, ...] = ()  # [rad] each hitch's stop, either way (empty: none)
    hitch_height_m: float = 0.12  # [m] of every body frame
    caster_radius_m: float = 0.03  # [m] ball radius / swivel wheel radius
    swivel_trail_m: float = 0.03  # [m] swivel wheel centre behind its pivot
    wheel_kv: float = 60.0  # [N·m·s/rad] velocity servo gain of a driven wheel
    wheel_torque_max_nm: float = 25.0  # [N·m] torque bound of a driven wheel
    drive: str = "servo"  # "servo" (kv, torque bound) or "dc_motor" (the motor_* figures)
    motor_torque_constant: float = 2.0  # [N·m/A] at the wheel
    motor_resistance_ohm: float = 1.0  # [Ω]
    motor_voltage_v: float = 24.0  # [V] supply
    wheel_damping: float = 0.02  # [N·m·s/rad] bearing damping of passive wheels
    hitch_damping: float = 0.05  # [N·m·s/rad] kingpin damping
    uneven_ground: bool = False  # hitches that also pitch and roll, sprung casters (see mjcf.vehicle)
    hitch_pitch_range_rad: float = 0.6  # [rad] either way
    hitch_roll_range_rad: float = 0.3  # [rad] either way
    caster_travel_m: float = 0.03  # [m] a sprung caster's travel either way
    caster_stiffness: float = 3000.0  # [N/m] a sprung caster's spring (no preload: it only steadies)
    caster_damping: float = 60.0  # [N·s/m]
    car: CarBody | None = None  # a car-like tractor's front axle (None: the differential drive)
    # [s] the ground contact's time constant (critically damped): stiffer than MuJoCo's 20 ms default
    # (why: see mjcf.scene); a verification run divides it as it divides the timestep
    ground_time_constant_s: float = 0.008

    def trailer_body(self, i: int) -> BodyParams:
        """Trailer ``i``'s body (1-based): its own when declared, else the common ``trailer``."""
        return self.trailers[i - 1] if self.trailers else self.trailer

    @property
    def drive_gain(self) -> float:
        """The drive's torque per rad/s of speed error [N·m·s/rad]: ``kv``, or a DC motor's ``kt² / R``."""
        if self.drive == "dc_motor":
            return self.motor_torque_constant**2 / self.motor_resistance_ohm
        return self.wheel_kv

    @property
    def no_load_speed_radps(self) -> float:
        """A DC motor's speed at full voltage with no load, ``V / kt`` [rad/s] (inf for the servo)."""
        if self.drive == "dc_motor":
            return self.motor_voltage_v / self.motor_torque_constant
        return float("inf")

    def footprint(self, body: int) -> Footprint:
        """Body ``body``'s chassis on the floor (0: the robot)."""
        if self.footprints is not None:
            return self.footprints[body]
        length, width, _ = (self.robot if body == 0 else self.trailer_body(body)).size_m
        return Footprint(width_m=width, front_m=length / 2, rear_m=length / 2)

    impratio: float = 10.0  # elliptic-cone friction-to-normal impedance ratio: stiff rolling
    ground_solimp: tuple[float, ...] = ()  # the ground contact's impedance (empty: MuJoCo's default)
    integrator: str = "implicitfast"  # MuJoCo's integrator (physics.integrator)
    cone: str = "elliptic"  # MuJoCo's friction cone
    noslip_iterations: int = 0  # MuJoCo's no-slip post-solver passes per step (0: off, MuJoCo's default)
