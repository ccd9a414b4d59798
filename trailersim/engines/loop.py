"""The closed loop shared by both engines: plant → sensors → estimator → controller → safety → plant.

An engine owns a *plant* (:class:`Plant`): it reports the true robot pose and
hitch angles and advances under a held command. Everything else — sensor
models, the estimator, the controller, the safety layer, logging and the
physical termination checks — is here, once, so the two engines differ only in
their plant.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from trailersim.control.stack import ControlStack
from trailersim.engines import Status
from trailersim.kinematics.chain import Vehicle, controlled_point, headings_from_hitch
from trailersim.sensors.encoders import Encoders
from trailersim.sensors.localisation import Localisation
from trailersim.sensors.potentiometers import Potentiometers


class Plant(Protocol):
    """What the loop needs from an engine."""

    extra_columns: tuple[str, ...]  # engine-specific columns appended to each row

    def pose(self) -> tuple[float, float, float]:
        """True robot pose ``(x0, y0, θ0)`` [m, m, rad] (θ0 continuous, not wrapped)."""

    def hitch(self) -> list[float]:
        """True hitch angles ``φ_1..φ_n`` [rad]."""

    def sensed_pose(self) -> tuple[float, float, float]:
        """The raw pose sensor reading (before the localisation model)."""

    def sensed_hitch(self) -> list[float]:
        """The raw potentiometer readings as ``φ_1..φ_n`` (before the potentiometer model)."""

    def wheel_angles(self) -> tuple[float, float]:
        """Angles [rad] the driven wheels (left, right) have turned since the start (what encoders count)."""

    def advance(self, v0: float, w0: float, dt: float) -> str | None:
        """Hold ``(v0, ω0)`` for ``dt`` seconds; return why the state diverged, or None."""

    def extra(self) -> list[float]:
        """Values of :attr:`extra_columns` now."""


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

    def column(self, name: str) -> np.ndarray:
        """One column, shape ``(nrow,)``."""
        return self.data[:, self.columns.index(name)]

    def columns_like(self, prefix: str) -> np.ndarray:
        """Columns ``prefix1..prefixN`` stacked, shape ``(nrow, N)``."""
        idx = [i for i, c in enumerate(self.columns) if c.startswith(prefix) and c[len(prefix) :].isdigit()]
        return self.data[:, idx]


def trace_columns(trailers: int, extra: tuple[str, ...] = ()) -> tuple[str, ...]:
    """Column names of a trace (the CSV contract plus the estimates, reference speed and the safety layer)."""
    n = range(1, trailers + 1)
    return (
        "t",
        "ref_x",
        "ref_y",
        "ref_speed",
        "hinge_x",
        "hinge_y",
        "err_m",
        "x0",
        "y0",
        "theta0",
        *(f"phi_{i}" for i in n),
        *(f"phi_meas_{i}" for i in n),
        *(f"phi_est_{i}" for i in n),
        "est_x0",
        "est_y0",
        "est_theta0",
        "v0_cmd",
        "w0_cmd",
        "saturated",
        "speed_limited",
        "rate_limited",
        *extra,
    )


def run_closed_loop(
    plant: Plant,
    stack: ControlStack,
    pots: Potentiometers,
    loc: Localisation,
    encoders: Encoders,
    *,
    vehicle: Vehicle,
    steps: int,
    point_link_m: float,
    backward: bool,
    hitch_max_rad: float,
    lost_track_m: float,
    progress: Callable[[int], None] | None = None,
) -> Trace:
    """Run the loop for ``steps`` control periods or until the run fails physically.

    Row k logs the true state at ``t_k``, the measurements, the estimates, and
    the command computed from them (the controller's proposal after the safety
    layer), which is then held until ``t_{k+1}``. The last row (``t = steps ·
    period``, or the row at which the run failed) is logged but its command is
    not applied.

    Args:
        point_link_m, backward: where the tracked point ``h`` lies (see
            :func:`trailersim.kinematics.chain.controlled_point`).
        progress: called with the number of control steps done, every 500.
    """
    dt = stack.period_s
    n = vehicle.trailers
    columns = trace_columns(n, plant.extra_columns)
    rows: list[tuple[float, ...]] = []  # appending tuples is the cheapest per-step log
    link = point_link_m
    status, reason = Status.OK, ""
    last_cmd = (0.0, 0.0)
    applied = 0
    start = time.perf_counter()
    for k in range(steps + 1):
        t = k * dt
        x0, y0, th0 = plant.pose()
        phi = plant.hitch()
        phi_meas = pots.measure(plant.sensed_hitch())
        fix = loc.fix(t, plant.sensed_pose())
        odometry = encoders.odometry(plant.wheel_angles(), dt)
        cmd = stack.step(t, phi_meas, fix, odometry, last_cmd)
        hx, hy = controlled_point(vehicle, x0, y0, headings_from_hitch(th0, phi), link, backward)
        err = math.hypot(cmd.ref_x - hx, cmd.ref_y - hy)
        rows.append(
            (
                t,
                cmd.ref_x,
                cmd.ref_y,
                cmd.ref_speed,
                hx,
                hy,
                err,
                x0,
                y0,
                th0,
                *phi,
                *phi_meas,
                *cmd.hitch,
                *cmd.pose,
                cmd.v0,
                cmd.w0,
                float(cmd.saturated),
                float(cmd.speed_limited),
                float(cmd.rate_limited),
                *plant.extra(),
            )
        )
        if n and max(map(abs, phi)) > hitch_max_rad:
            worst = max(range(n), key=lambda i: abs(phi[i]))
            status = Status.JACKKNIFE
            reason = (
                f"|phi_{worst + 1}| = {abs(phi[worst]):.3f} rad exceeded hitch_max_rad "
                f"{hitch_max_rad:g} at t = {t:.2f} s"
            )
            break
        if not math.isfinite(err):
            status, reason = Status.DIVERGED, f"non-finite state or command at t = {t:.2f} s"
            break
        if err > lost_track_m:
            status = Status.LOST_TRACK
            reason = f"hinge error {err:.3f} m exceeded lost_track_m {lost_track_m:g} at t = {t:.2f} s"
            break
        if k == steps:
            break
        if not (math.isfinite(cmd.v0) and math.isfinite(cmd.w0)):
            status, reason = Status.DIVERGED, f"non-finite command at t = {t:.2f} s"
            break
        why = plant.advance(cmd.v0, cmd.w0, dt)
        applied += 1
        last_cmd = (cmd.v0, cmd.w0)
        if why is not None:  # the diverged state is not logged
            status, reason = Status.DIVERGED, f"{why} at t = {t + dt:.2f} s"
            break
        if progress is not None and applied % 500 == 0:
            progress(applied)
    data = np.array(rows, dtype=float).reshape(len(rows), len(columns))
    wall = time.perf_counter() - start  # the log's conversion included
    return Trace(
        columns=columns,
        data=data,
        status=status,
        reason=reason,
        control_steps=applied,
        wall_time_s=wall,
    )
