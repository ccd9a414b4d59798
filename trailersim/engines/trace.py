"""A run's log: its columns, the one layout the kernels write them in, and the :class:`Trace` of a run.

:func:`trace_layout` is the single source of the row layout: the column names
(the CSV contract plus the estimates, the reference speed and the safety
layer's flags) and a :class:`TraceLayout` of the columns' positions that the
compiled loop writes by name, the loop decodes by name, and the scenario
schema's memory rule counts. This module imports neither numba nor MuJoCo.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from trailersim.engines import Status


class TraceLayout(NamedTuple):
    """Where each quantity sits in a row of the log (column indices; a block's first column).

    Attributes:
        t, ref_x, ref_y, ref_speed, hinge_x, hinge_y, err_m: single columns.
        true: the true state ``x0, y0, θ0, φ_1..φ_n`` (``n + 3`` columns).
        phi_meas, phi_est: the readings and the estimates (``n`` columns each).
        psi_cam: a rear camera's readings of each trailer's yaw relative to the robot (``n`` columns; −1:
            no camera, no columns).
        est_pose: the pose estimate ``x̂0, ŷ0, θ̂0`` (3 columns).
        v0_cmd, w0_cmd: the command applied.
        saturated, speed_limited, rate_limited: the safety layer's flags (1.0 or 0.0).
        steer_cmd, curvature_limited: a car-like tractor's steering angle for the command [rad] and the
            safety layer's flag that its steering changed the command (−1: a differential drive's trace,
            which has neither column).
        extra: the plant's own columns (to :attr:`width`).
        trailers: ``n``.
        width: columns in all.
    """

    t: int
    ref_x: int
    ref_y: int
    ref_speed: int
    hinge_x: int
    hinge_y: int
    err_m: int
    true: int
    phi_meas: int
    phi_est: int
    psi_cam: int
    est_pose: int
    v0_cmd: int
    w0_cmd: int
    saturated: int
    speed_limited: int
    rate_limited: int
    steer_cmd: int
    curvature_limited: int
    extra: int
    trailers: int
    width: int


def trace_layout(
    trailers: int, extra: tuple[str, ...] = (), car: bool = False, camera: bool = False
) -> tuple[tuple[str, ...], TraceLayout]:
    """The column names of a trace of ``trailers`` trailers with the plant's ``extra`` columns (and a
    car-like tractor's steering columns, with ``car``; a rear camera's readings, with ``camera``), and
    their :class:`TraceLayout`."""
    n = range(1, trailers + 1)
    blocks = {  # block name → its columns, in row order
        "t": ("t",),
        "ref_x": ("ref_x",),
        "ref_y": ("ref_y",),
        "ref_speed": ("ref_speed",),
        "hinge_x": ("hinge_x",),
        "hinge_y": ("hinge_y",),
        "err_m": ("err_m",),
        "true": ("x0", "y0", "theta0", *(f"phi_{i}" for i in n)),
        "phi_meas": tuple(f"phi_meas_{i}" for i in n),
        "phi_est": tuple(f"phi_est_{i}" for i in n),
        "psi_cam": tuple(f"psi_cam_{i}" for i in n) if camera else (),
        "est_pose": ("est_x0", "est_y0", "est_theta0"),
        "v0_cmd": ("v0_cmd",),
        "w0_cmd": ("w0_cmd",),
        "saturated": ("saturated",),
        "speed_limited": ("speed_limited",),
        "rate_limited": ("rate_limited",),
        "steer_cmd": ("steer_cmd",) if car else (),
        "curvature_limited": ("curvature_limited",) if car else (),
        "extra": tuple(extra),
    }
    starts, columns = {}, []
    for name, names in blocks.items():
        starts[name] = len(columns) if names or name == "extra" else -1
        columns.extend(names)
    return tuple(columns), TraceLayout(**starts, trailers=trailers, width=len(columns))


def trace_columns(
    trailers: int, extra: tuple[str, ...] = (), car: bool = False, camera: bool = False
) -> tuple[str, ...]:
    """Column names of a trace (see :func:`trace_layout`)."""
    return trace_layout(trailers, extra, car, camera)[0]


class PhysicsColumn(NamedTuple):
    """One quantity of the physics plant's own columns.

    Attributes:
        slot: its field in :class:`PhysicsLayout` (where the read kernel writes it).
        names: its CSV columns for ``n`` trailers, ``names(n)``.
        sensors: the :class:`~trailersim.mjcf.vehicle.VehicleModel` field of the MJCF sensors it is read
            from, and their MuJoCo kind (``("axle_sensors", "velocimeter")``).
        unit: its unit.
        meaning: one line for the docs.
    """

    slot: str
    names: Callable[[int], tuple[str, ...]]
    sensors: tuple[tuple[str, str], ...]
    unit: str
    meaning: str


# The physics plant's own columns, in row order: the one table that names them, places them (the read
# kernel writes each by its slot), and says which sensors of the model they are read from.
PHYSICS_COLUMNS: tuple[PhysicsColumn, ...] = (
    PhysicsColumn(
        "lat_vel",
        lambda n: tuple(f"lat_vel_{i}" for i in range(n + 1)),
        (("axle_sensors", "velocimeter"),),
        "m/s",
        "each axle midpoint's sideways speed (the violated non-holonomic constraint)",
    ),
    PhysicsColumn(
        "wheel_slip",
        lambda n: ("wheel_slip_left", "wheel_slip_right"),
        (("wheel_sensors", "jointvel"), ("wheel_centre_sensors", "velocimeter")),
        "m/s",
        "the driven wheels' rim speed minus their centres' ground speed",
    ),
    PhysicsColumn(
        "pitch_max", lambda n: ("pitch_max",), (("body_quats", "framequat"),), "rad", "the largest pitch"
    ),
    PhysicsColumn(
        "roll_max", lambda n: ("roll_max",), (("body_quats", "framequat"),), "rad", "the largest roll"
    ),
    PhysicsColumn(
        "wheels_off",
        lambda n: ("wheels_off",),
        (("ground_sensors", "contact"),),
        "",
        "how many wheels are off the ground",
    ),
    PhysicsColumn(
        "v0_actual",
        lambda n: ("v0_actual",),
        (("axle_sensors", "velocimeter"),),
        "m/s",
        "the robot's achieved forward speed at its axle",
    ),
    PhysicsColumn(
        "w0_actual",
        lambda n: ("w0_actual",),
        (("robot_gyro", "gyro"),),
        "rad/s",
        "the robot's achieved yaw rate",
    ),
    PhysicsColumn(
        "torque",
        lambda n: ("torque_left", "torque_right"),
        (("motor_forces", "actuatorfrc"),),
        "N·m",
        "the driven wheels' drive torques",
    ),
    PhysicsColumn(
        "torque_saturated",
        lambda n: ("torque_saturated",),
        (("motor_forces", "actuatorfrc"), ("wheel_sensors", "jointvel")),
        "",
        "1 when either drive is at its torque bound (the servo's, or the motor's speed–torque line)",
    ),
    PhysicsColumn(
        "steer_actual",
        lambda n: ("steer_actual",),
        (("steer_sensors", "jointpos"),),
        "rad",
        "a car's steering angle, the bicycle's, from its two steering hinges' angles (a car's trace only)",
    ),
)
CAR_ONLY = ("steer_actual",)  # the slots of a car-like tractor's traces only


class PhysicsLayout(NamedTuple):
    """Where each of :data:`PHYSICS_COLUMNS` starts in the plant's extra columns; ``width`` their count."""

    lat_vel: int
    wheel_slip: int
    pitch_max: int
    roll_max: int
    wheels_off: int
    v0_actual: int
    w0_actual: int
    torque: int
    torque_saturated: int
    steer_actual: int
    width: int


def physics_layout(trailers: int, car: bool = False) -> tuple[tuple[str, ...], PhysicsLayout]:
    """The physics plant's own column names for ``trailers`` trailers (a car-like tractor's, with ``car``)
    and their :class:`PhysicsLayout` (−1: a slot the trace does not have)."""
    starts, columns = {}, []
    for column in PHYSICS_COLUMNS:
        if column.slot in CAR_ONLY and not car:
            starts[column.slot] = -1
            continue
        starts[column.slot] = len(columns)
        columns.extend(column.names(trailers))
    return tuple(columns), PhysicsLayout(**starts, width=len(columns))


def physics_columns(trailers: int, car: bool = False) -> tuple[str, ...]:
    """The physics plant's own columns (:data:`PHYSICS_COLUMNS`): each axle's sideways speed, the driven
    wheels' slip, the largest pitch and roll of any body [rad], how many wheels are off the ground, the
    robot's achieved forward speed and yaw rate (``v0_actual`` [m/s], ``w0_actual`` [rad/s], measured at its
    axle), the driven wheels' servo torques [N·m] and whether either is at its limit (``torque_saturated``,
    0 or 1)."""
    return physics_layout(trailers, car)[0]


@dataclass(frozen=True, kw_only=True)
class Trace:
    """A closed-loop run: one row per control step.

    Attributes:
        columns: column names, shape ``(ncol,)``.
        data: the rows, shape ``(nrow, ncol)``; row k is at ``t = k / rate``.
        status: how the run ended (never ``Status.ERROR``).
        reason: human-readable cause ("" when ok).
        control_steps: commands applied to the plant.
        wall_time_s: wall-clock time of the loop [s].
    """

    columns: tuple[str, ...]
    data: np.ndarray
    status: Status
    reason: str
    control_steps: int
    wall_time_s: float

    @classmethod
    def empty(cls, columns: tuple[str, ...], status: Status, reason: str) -> Trace:
        """A run that ended before its first row (its plant could not be set up)."""
        return cls(
            columns=columns,
            data=np.empty((0, len(columns))),
            status=status,
            reason=reason,
            control_steps=0,
            wall_time_s=0.0,
        )

    def column(self, name: str) -> np.ndarray:
        """One column, shape ``(nrow,)``."""
        return self.data[:, self.columns.index(name)]

    def configurations(self) -> np.ndarray:
        """The true configuration of every row, ``(x0, y0, θ0..θn)``, shape ``(nrow, n + 3)``: the headings
        from the hitch angles, ``θ_i = θ_0 − Σ_{j≤i} φ_j`` (the one place they are turned into headings)."""
        n = sum(1 for c in self.columns if c.startswith("phi_") and c[4:].isdigit())
        names = ["x0", "y0", "theta0", *(f"phi_{i}" for i in range(1, n + 1))]
        cols = self.data[:, [self.columns.index(c) for c in names]]
        states = np.empty((len(cols), n + 3))
        states[:, :3] = cols[:, :3]
        states[:, 3:] = cols[:, 2:3] - np.cumsum(cols[:, 3:], axis=1)
        return states

    def columns_like(self, prefix: str) -> np.ndarray:
        """Columns ``prefix1..prefixN`` stacked, shape ``(nrow, N)``."""
        idx = [i for i, c in enumerate(self.columns) if c.startswith(prefix) and c[len(prefix) :].isdigit()]
        return self.data[:, idx]
