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

from trailersim.control.protocol import Observation
from trailersim.control.stack import ControlStack
from trailersim.engines import Status
from trailersim.kinematics.chain import Vehicle, controlled_point, headings_from_hitch
from trailersim.sensors.encoders import Encoders
from trailersim.sensors.localisation import Localisation
from trailersim.sensors.potentiometers import Potentiometers


class PlantError(RuntimeError):
    """The plant could not be set up (MuJoCo rejected the model, or it diverged while settling):
    the run is a result with status ``diverged``, not a crash."""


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


class ClosedLoop:
    """The loop of one run, a control step at a time: :meth:`observe`, then :meth:`apply` a command.

    Row k logs the true state at ``t_k``, the measurements, the estimates, and
    the command computed from them (the proposal after the safety layer),
    which is then held until ``t_{k+1}``. The last row (``t = steps · period``,
    or the row at which the run failed) is logged but its command is not
    applied. :func:`run_closed_loop` drives it with the stack's controller; the
    Gymnasium environment drives it with an agent's actions.

    Args:
        plant: the engine's plant.
        stack: estimators, controller, safety layer and reference.
        pots, loc, encoders: the sensor models.
        vehicle: link geometry.
        steps: control periods to run.
        point_link_m, backward: where the tracked point ``h`` lies (see
            :func:`trailersim.kinematics.chain.controlled_point`).
        hitch_max_rad: ``|φ_i|`` beyond it ends the run as a jackknife [rad].
        lost_track_m: hinge error beyond it ends the run as lost track [m].

    Attributes:
        k: the step now (rows logged so far).
        status, reason: how the run ended so far.
        done: the run is over (failed, or all steps applied).
        last_record, last_err: the last logged step's :class:`trailersim.control.stack.StepRecord` and
            hinge error ``err_m`` [m].
    """

    def __init__(
        self,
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
    ) -> None:
        self.plant, self.stack = plant, stack
        self.pots, self.loc, self.encoders = pots, loc, encoders
        self.vehicle, self.steps = vehicle, steps
        self.link, self.backward = point_link_m, backward
        self.hitch_max_rad, self.lost_track_m = hitch_max_rad, lost_track_m
        self.dt = stack.period_s
        self.columns = trace_columns(vehicle.trailers, plant.extra_columns)
        self.rows: list[tuple[float, ...]] = []  # appending tuples is the cheapest per-step log
        self.status, self.reason = Status.OK, ""
        self.done = False
        self.applied = 0
        self.k = 0
        self.last_cmd = (0.0, 0.0)
        self.last_err = 0.0
        self.last_record = None
        self._obs: Observation | None = None
        self._wall = 0.0

    def observe(self) -> Observation:
        """Measure the plant at ``t_k`` and update the estimators: what a controller sees."""
        plant = self.plant
        t = self.k * self.dt
        self._true = (plant.pose(), plant.hitch())
        self._meas = self.pots.measure(plant.sensed_hitch())
        fix = self.loc.fix(t, plant.sensed_pose())
        odometry = self.encoders.odometry(plant.wheel_angles(), self.dt)
        self._obs = self.stack.observe(t, self._meas, fix, odometry, self.last_cmd)
        return self._obs

    def tracked_point(self, x0: float, y0: float, theta0: float, phi) -> tuple[float, float]:
        """The tracked point ``h`` [m] of the configuration ``(x0, y0, θ0)``, ``φ`` (backward: the hinge)."""
        return controlled_point(
            self.vehicle, x0, y0, headings_from_hitch(theta0, phi), self.link, self.backward
        )

    def apply(self, v: float, w: float, ref_speed: float | None = None) -> bool:
        """Log step k with the command ``(v, w)`` (after the safety layer), check it, advance the plant.

        Returns:
            Whether the run is over.
        """
        start = time.perf_counter()
        obs, dt, n = self._obs, self.dt, self.vehicle.trailers
        t = obs.t
        (x0, y0, th0), phi = self._true
        cmd = self.stack.apply(obs, v, w, ref_speed)
        self.last_record = cmd
        hx, hy = self.tracked_point(x0, y0, th0, phi)
        err = math.hypot(cmd.ref_x - hx, cmd.ref_y - hy)
        self.last_err = err
        self.rows.append(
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
                *self._meas,
                *cmd.hitch,
                *cmd.pose,
                cmd.v0,
                cmd.w0,
                float(cmd.saturated),
                float(cmd.speed_limited),
                float(cmd.rate_limited),
                *self.plant.extra(),
            )
        )
        self.done = True
        if n and max(map(abs, phi)) > self.hitch_max_rad:
            worst = max(range(n), key=lambda i: abs(phi[i]))
            self.status = Status.JACKKNIFE
            self.reason = (
                f"|phi_{worst + 1}| = {abs(phi[worst]):.3f} rad exceeded hitch_max_rad "
                f"{self.hitch_max_rad:g} at t = {t:.2f} s"
            )
        elif not math.isfinite(err):
            self.status, self.reason = Status.DIVERGED, f"non-finite state or command at t = {t:.2f} s"
        elif err > self.lost_track_m:
            self.status = Status.LOST_TRACK
            self.reason = (
                f"hinge error {err:.3f} m exceeded lost_track_m {self.lost_track_m:g} at t = {t:.2f} s"
            )
        elif self.k == self.steps:
            pass
        elif not (math.isfinite(cmd.v0) and math.isfinite(cmd.w0)):
            self.status, self.reason = Status.DIVERGED, f"non-finite command at t = {t:.2f} s"
        else:
            why = self.plant.advance(cmd.v0, cmd.w0, dt)
            self.applied += 1
            self.last_cmd = (cmd.v0, cmd.w0)
            if why is not None:  # the diverged state is not logged
                self.status, self.reason = Status.DIVERGED, f"{why} at t = {t + dt:.2f} s"
            else:
                self.done = False
                self.k += 1
        self._wall += time.perf_counter() - start
        return self.done

    def trace(self, wall_time_s: float | None = None) -> Trace:
        """The rows so far as a :class:`Trace`."""
        data = np.array(self.rows, dtype=float).reshape(len(self.rows), len(self.columns))
        return Trace(
            columns=self.columns,
            data=data,
            status=self.status,
            reason=self.reason,
            control_steps=self.applied,
            wall_time_s=self._wall if wall_time_s is None else wall_time_s,
        )


def run_closed_loop(
    loop: ClosedLoop, *, progress: Callable[[int], None] | None = None, started: float | None = None
) -> Trace:
    """Drive ``loop`` with its stack's controller until the run ends (all steps, or a physical failure).

    Args:
        progress: called with the number of control steps done, every 500.
        started: ``time.perf_counter()`` when the run's set-up began (its wall time counts from there;
            default: now).
    """
    start = time.perf_counter() if started is None else started
    stack = loop.stack
    while True:
        obs = loop.observe()
        if loop.apply(*stack.decide(obs)):
            break
        if progress is not None and loop.applied % 500 == 0:
            progress(loop.applied)
    return loop.trace(wall_time_s=time.perf_counter() - start)  # the log's conversion included
