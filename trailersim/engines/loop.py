"""The closed loop shared by both engines: plant → sensors → estimator → controller → safety → plant.

An engine owns a *plant* (:class:`Plant`): it reports the true robot pose and
hitch angles and advances under a held command. Everything else — sensor
models, the estimator, the controller, the safety layer, logging and the
physical termination checks — is here, once, so the two engines differ only in
their plant.

The loop's work is compiled (numba): :func:`observe_kernel` (sensors and
estimators) and :func:`apply_kernel` (reference, safety layer, logging into a
preallocated trace, termination checks) are the two halves of a control step
around the controller. With a built-in controller
(:mod:`trailersim.control.compiled`) the whole step is one compiled call: the
kinematic engine runs its entire loop compiled
(:func:`trailersim.engines.kinematic.kinematic_kernel`), the physics engine too
(:func:`trailersim.engines.physics.physics_kernel`). Any other controller is
called from Python between the two halves. The kernels' state is the components' own
arrays (the estimators' ``x`` and ``P``, the reference's ``state``...), packed
once by :class:`ClosedLoop`, so the Python objects always show where the run is.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np
from numba import njit

from trailersim.control.compiled import PYTHON, controller_kernel, kernel_code
from trailersim.control.estimators.hitch import hitch_predict, hitch_update
from trailersim.control.estimators.pose import pose_predict, pose_update
from trailersim.control.protocol import Observation
from trailersim.control.safety import limit_kernel
from trailersim.control.stack import ControlStack, StepRecord
from trailersim.engines import Status
from trailersim.kinematics.angles import hypot
from trailersim.kinematics.chain import Vehicle, headings_into, point_kernel
from trailersim.kinematics.paths import evaluate_kernel
from trailersim.kinematics.reference import advance_kernel, bounds_kernel
from trailersim.sensors.encoders import Encoders, odometry_kernel
from trailersim.sensors.localisation import Localisation, fix_kernel
from trailersim.sensors.potentiometers import Potentiometers, measure_kernel

# What a step's checks found (apply_kernel's first result).
CONTINUE, DONE, JACKKNIFE, NONFINITE_STATE, LOST_TRACK, NONFINITE_COMMAND, PLANT_DIVERGED = range(7)
CHUNK_STEPS = 500  # a compiled loop returns to Python this often (progress bars, time limits)


class PlantError(RuntimeError):
    """The plant could not be set up (MuJoCo rejected the model, or it diverged while settling):
    the run is a result with status ``diverged``, not a crash."""


class Plant(Protocol):
    """What the loop needs from an engine.

    A plant may also have ``run_compiled(args: Packed, until: int) -> (what, why)``: the loop compiled with
    its own stepping, up to step ``until`` (both engines have it); the loop uses it with a built-in
    controller.
    """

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

    def read_into(self, buffers: Buffers) -> None:
        """Write the true and the sensed state of now into ``buffers`` (one call per control step)."""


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


class Buffers(NamedTuple):
    """What a plant reads into, each step (float64 arrays).

    Attributes:
        true: ``(x0, y0, θ0, φ_1..φ_n)``, shape ``(n + 3,)``: the true state.
        sensed: the same as the sensors see it (before their error models), shape ``(n + 3,)``.
        wheels: the driven wheels' angles (left, right) [rad], shape ``(2,)``.
        extra: the plant's :attr:`Plant.extra_columns` values, shape ``(e,)``.
    """

    true: np.ndarray
    sensed: np.ndarray
    wheels: np.ndarray
    extra: np.ndarray


class Packed(NamedTuple):
    """The compiled step's arguments: each component's settings and state arrays, packed once per run by
    :meth:`ClosedLoop.packed` (tuples, read by position in the kernels; see each kernel for its part)."""

    geom: tuple  # rear, front, period, point link, backward
    checks: tuple  # hitch_max_rad, lost_track_m, steps
    pot: tuple  # the potentiometers' settings, coupler, shaft, started, noise draws and position
    loc: tuple  # the localisation's settings, last fix index, noise draws and position
    enc: tuple  # the encoders' settings, last counts, started
    hitch: tuple  # the hitch estimator's kind, prm, x, P, started
    pose: tuple  # the pose estimator's kind, prm, x, P, started
    ref: tuple  # the path's arrays, the profile's grid, caps and acceleration, the reference's state
    safety: tuple  # the limits per period and the last command
    ctrl: tuple  # the controller's kernel code, prm, table, state
    lstate: np.ndarray  # (k, rows, applied, v0, ω0)
    obs: np.ndarray  # what the controller sees (see observe_kernel)
    meas: np.ndarray  # the potentiometer readings
    fix: np.ndarray  # the last localisation fix
    trace: np.ndarray  # the preallocated log
    buffers: Buffers  # what the plant reads into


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


@njit(cache=True)
def observe_kernel(geom, pot, loc, enc, hitch, pose, ref, lstate, obs, meas, fix, buffers):
    """Sensors and estimators at step ``k = lstate[0]``; what the controller sees goes into ``obs``.

    ``obs`` (shape ``(8,)``) becomes ``(t, ref_x, ref_y, ref_ψ, ref_κ, ref_s, lo, hi)``, ``meas`` the
    potentiometer readings; the estimates are ``hitch[2][:n]`` and ``pose[2][:3]``. The tuples are packed by
    :meth:`ClosedLoop.packed`.
    """
    rear, front, dt = geom[0], geom[1], geom[2]
    n = front.shape[0]
    t = lstate[0] * dt
    sensed, wheels = buffers[1], buffers[2]
    measure_kernel(
        pot[0],
        pot[1],
        pot[2],
        pot[3],
        pot[4],
        pot[5],
        pot[6],
        pot[7],
        pot[8],
        pot[9],
        pot[10],
        pot[11],
        sensed[3:],
        meas,
    )
    due = fix_kernel(loc[0], loc[1], loc[2], loc[3], loc[4], loc[5], t, sensed[:3], fix)
    odometry, ov, ow = odometry_kernel(enc[0], enc[1], enc[2], enc[3], enc[4], enc[5], wheels, dt)
    # the chain moved as the robot did: the odometry (else the applied command) times the scales the pose
    # EKF learns for it (1 otherwise)
    scales = pose[2]
    hv, hw = (ov, ow) if odometry else (lstate[3], lstate[4])
    hv, hw = hv * scales[3], hw * scales[4]
    hitch_predict(hitch[0], rear, front, hitch[1], hitch[2], hitch[3], hitch[4], hv, hw, dt)
    hitch_update(hitch[0], hitch[1], hitch[2], hitch[3], hitch[4], meas)
    pose_predict(pose[0], pose[1], pose[2], pose[3], pose[4], odometry, ov, ow, dt)
    pose_update(pose[0], pose[1], pose[2], pose[3], pose[4], due, fix)
    path, grid, speed, accel, state = ref[0], ref[1], ref[2], ref[3], ref[4]
    length = path.starts[path.starts.shape[0] - 1]
    obs[0] = t
    obs[1], obs[2], obs[3], obs[4] = evaluate_kernel(path, state[0])
    obs[5] = state[0]
    obs[6], obs[7] = bounds_kernel(grid, speed, path.closed, length, accel, state, dt)
    return n


@njit(cache=True)
def apply_kernel(geom, checks, hitch, pose, ref, safety, lstate, obs, meas, trace, buffers, v, w, ref_speed):
    """Log step k with the proposal ``(v, w)`` after the safety layer, and check it.

    Moves the reference on at ``ref_speed`` (NaN: the planned speed), writes row k of ``trace``, and
    returns ``(what, v0, ω0)``: :data:`CONTINUE` (hold ``(v0, ω0)`` for a period, then call
    :func:`stepped`), :data:`DONE` or the failure found.
    """
    rear, front, dt, link, backward = geom[0], geom[1], geom[2], geom[3], geom[4]
    hitch_max, lost_track, steps = checks[0], checks[1], checks[2]
    n = front.shape[0]
    k = int(lstate[0])
    true, extra = buffers[0], buffers[3]
    lo, hi = obs[6], obs[7]
    speed = hi if not math.isfinite(ref_speed) else min(max(ref_speed, lo), hi)
    path, state = ref[0], ref[4]
    advance_kernel(path.closed, path.starts[path.starts.shape[0] - 1], state, speed, dt)
    v0, w0, saturated, speed_limited, rate_limited = limit_kernel(
        safety[0], safety[1], safety[2], safety[3], safety[4], v, w
    )
    thetas = np.empty(n + 1)
    headings_into(true[2], true[3:], thetas)
    hx, hy = point_kernel(rear, front, true[0], true[1], thetas, link, backward)
    err = hypot(obs[1] - hx, obs[2] - hy)
    row = trace[k]
    row[0], row[1], row[2], row[3], row[4], row[5], row[6] = obs[0], obs[1], obs[2], speed, hx, hy, err
    row[7 : 10 + n] = true  # x0, y0, θ0, φ
    c = 10 + n
    row[c : c + n] = meas
    row[c + n : c + 2 * n] = hitch[2][:n]
    row[c + 2 * n : c + 2 * n + 3] = pose[2][:3]
    c += 2 * n + 3
    row[c], row[c + 1] = v0, w0
    row[c + 2] = 1.0 if saturated else 0.0
    row[c + 3] = 1.0 if speed_limited else 0.0
    row[c + 4] = 1.0 if rate_limited else 0.0
    row[c + 5 :] = extra
    lstate[1] = k + 1  # rows logged
    worst = 0.0
    for i in range(n):
        worst = max(worst, abs(true[3 + i]))
    if n and worst > hitch_max:
        return JACKKNIFE, v0, w0
    if not math.isfinite(err):
        return NONFINITE_STATE, v0, w0
    if err > lost_track:
        return LOST_TRACK, v0, w0
    if k == steps:
        return DONE, v0, w0
    if not (math.isfinite(v0) and math.isfinite(w0)):
        return NONFINITE_COMMAND, v0, w0
    lstate[2] += 1  # commands applied
    lstate[3], lstate[4] = v0, w0
    return CONTINUE, v0, w0


def python_driven(plant: Plant, args: Packed, until: int) -> tuple[int, str | None]:
    """Steps up to ``until`` with the plant's own (Python) ``read_into`` and ``advance`` around each compiled
    step: for plants whose subclass or patch changes them. Returns ``(what, the plant's reason or None)``."""
    lstate, buffers, dt = args.lstate, args.buffers, float(args.geom[2])
    while lstate[0] < until:
        plant.read_into(buffers)
        what, v0, w0 = compiled_step(args)
        if what != CONTINUE:
            return what, None
        why = plant.advance(v0, w0, dt)
        if why is not None:
            return PLANT_DIVERGED, why
        stepped(lstate)
    return CONTINUE, None


@njit(cache=True)
def stepped(lstate):
    """The plant held the command for a period: on to the next step."""
    lstate[0] += 1


@njit(cache=True)
def compiled_step(args):
    """One whole control step with a built-in controller (after the plant has read into ``args.buffers``).

    ``args`` is :class:`Packed`; returns as :func:`apply_kernel`.
    """
    (geom, checks, pot, loc, enc, hitch, pose, ref, safety, ctrl, lstate, obs, meas, fix, trace, buffers) = (
        args
    )
    n = observe_kernel(geom, pot, loc, enc, hitch, pose, ref, lstate, obs, meas, fix, buffers)
    v, w, ref_speed = controller_kernel(
        ctrl[0],
        ctrl[1],
        ctrl[2],
        ctrl[3],
        geom[0],
        geom[1],
        ref[0],
        pose[2],
        hitch[2][:n],
        obs[1],
        obs[2],
        obs[3],
        obs[5],
        obs[6],
        obs[7],
    )
    return apply_kernel(
        geom, checks, hitch, pose, ref, safety, lstate, obs, meas, trace, buffers, v, w, ref_speed
    )


class ClosedLoop:
    """The loop of one run, a control step at a time: :meth:`observe`, then :meth:`apply` a command.

    Row k logs the true state at ``t_k``, the measurements, the estimates, and
    the command computed from them (the proposal after the safety layer),
    which is then held until ``t_{k+1}``. The last row (``t = steps · period``,
    or the row at which the run failed) is logged but its command is not
    applied. :func:`run_closed_loop` drives it with the stack's controller (compiled when it is a
    built-in and the plant has a compiled loop); the Gymnasium environment drives it with an agent's
    actions.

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
        k: the step now (rows logged so far, but for the last one).
        status, reason: how the run ended so far.
        done: the run is over (failed, or all steps applied).
        last_record, last_err: the last logged step's :class:`trailersim.control.stack.StepRecord` and
            hinge error ``err_m`` [m].
        data: the preallocated log, shape ``(steps + 1, ncol)`` (rows beyond :attr:`rows` unused).
        lstate: ``(k, rows, applied, v0, ω0)``, shape ``(5,)``: the step, the rows logged, the commands
            applied and the last one (what the kernels update).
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
        n = vehicle.trailers
        self.columns = trace_columns(n, plant.extra_columns)
        self.data = np.full((steps + 1, len(self.columns)), np.nan)
        self.buffers = Buffers(
            np.zeros(n + 3), np.zeros(n + 3), np.zeros(2), np.zeros(len(plant.extra_columns))
        )
        self.lstate = np.zeros(5)
        self._obs_buf, self._meas, self._fix = np.zeros(8), np.zeros(n), np.zeros(3)
        self.status, self.reason = Status.OK, ""
        self.done = False
        self._obs: Observation | None = None
        self._wall = 0.0
        self._packed: Packed | None = None
        self._packed_for = None
        pots.reserve(steps + 1)  # every step's white noise drawn now: the kernels read it in order
        loc.reserve((steps + 1) * self.dt)

    @property
    def k(self) -> int:
        return int(self.lstate[0])

    @property
    def rows(self) -> int:
        """Rows logged so far."""
        return int(self.lstate[1])

    @property
    def applied(self) -> int:
        """Commands applied to the plant so far."""
        return int(self.lstate[2])

    @property
    def last_cmd(self) -> tuple[float, float]:
        """The command applied over the last period (``(0, 0)`` at the start)."""
        return float(self.lstate[3]), float(self.lstate[4])

    def packed(self) -> Packed:
        """The kernels' arguments: the components' own state arrays and settings, packed as tuples.

        The controller's part (``ctrl``) is read now, so a controller swapped in
        after construction counts.
        """
        st, v = self.stack, self.vehicle
        h, p, ref, prof = st.hitch, st.pose, st.reference, st.reference.profile
        controller = st.controller
        code = kernel_code(controller)
        if code == PYTHON:
            ctrl = (PYTHON, np.zeros(0), np.zeros((0, 0)), np.zeros(0))
        else:
            ctrl = (code, controller.prm, controller.table, controller.state)
        return Packed(
            (v.rear, v.front, float(self.dt), float(self.link), bool(self.backward)),
            (float(self.hitch_max_rad), float(self.lost_track_m), int(self.steps)),
            (
                *self.pots.settings,
                self.pots.coupler,
                self.pots.shaft,
                self.pots.started,
                *self._noise(self.pots),
            ),
            (*self.loc.settings, self.loc.last, *self._noise(self.loc)),
            (*self.encoders.settings, self.encoders.last, self.encoders.started),
            (h.kind, h.prm, h.x, h.P, h.started),
            (p.kind, p.prm, p.x, p.P, p.started),
            (ref.path.arrays, prof.s_m, prof.speed_mps, float(prof.accel_mps2), ref.state),
            (*st.safety.settings, st.safety.state),
            ctrl,
            self.lstate,
            self._obs_buf,
            self._meas,
            self._fix,
            self.data,
            self.buffers,
        )

    def compiled(self) -> bool:
        """Whether the whole step runs compiled: a built-in controller and a plant with a compiled loop."""
        return kernel_code(self.stack.controller) != PYTHON and hasattr(self.plant, "run_compiled")

    def observe(self) -> Observation:
        """Measure the plant at ``t_k`` and update the estimators: what a controller sees."""
        self.plant.read_into(self.buffers)
        (geom, _, pot, loc, enc, hitch, pose, ref, _, _, lstate, obs, meas, fix, _, buffers) = self._args()
        n = observe_kernel(geom, pot, loc, enc, hitch, pose, ref, lstate, obs, meas, fix, buffers)
        o = obs.tolist()
        self._obs = Observation(
            o[0],
            tuple(pose[2][:3].tolist()),
            hitch[2][:n].tolist(),
            meas.tolist(),
            tuple(o[1:5]),
            o[5],
            (o[6], o[7]),
        )
        return self._obs

    def _args(self) -> Packed:
        """:meth:`packed`, again only when the controller or a noise buffer was replaced."""
        packed = self._packed
        if (
            packed is None
            or packed.pot[10] is not self.pots.noise.buf
            or packed.loc[4] is not self.loc.noise.buf
            or self._packed_for is not self.stack.controller
        ):
            packed = self._packed = self.packed()
            self._packed_for = self.stack.controller
        return packed

    @staticmethod
    def _noise(model: Potentiometers | Localisation) -> tuple[np.ndarray, np.ndarray]:
        return model.noise.buf, model.noise.pos

    def tracked_point(self, x0: float, y0: float, theta0: float, phi) -> tuple[float, float]:
        """The tracked point ``h`` [m] of the configuration ``(x0, y0, θ0)``, ``φ`` (backward: the hinge)."""
        thetas = np.empty(len(phi) + 1)
        headings_into(float(theta0), np.asarray(phi, dtype=float), thetas)
        v = self.vehicle
        return point_kernel(v.rear, v.front, float(x0), float(y0), thetas, float(self.link), self.backward)

    def apply(self, v: float, w: float, ref_speed: float | None = None) -> bool:
        """Log step k with the command ``(v, w)`` (after the safety layer), check it, advance the plant.

        Returns:
            Whether the run is over.
        """
        start = time.perf_counter()
        (geom, checks, _, _, _, hitch, pose, ref, safety, _, lstate, obs, meas, _, trace, buffers) = (
            self._args()
        )
        speed = math.nan if ref_speed is None else float(ref_speed)
        what, v0, w0 = apply_kernel(
            geom,
            checks,
            hitch,
            pose,
            ref,
            safety,
            lstate,
            obs,
            meas,
            trace,
            buffers,
            float(v),
            float(w),
            speed,
        )
        if what == CONTINUE:
            why = self.plant.advance(v0, w0, self.dt)
            if why is not None:  # the diverged state is not logged
                self._conclude(PLANT_DIVERGED, why)
            else:
                stepped(self.lstate)
        else:
            self._conclude(what)
        self._wall += time.perf_counter() - start
        return self.done

    @property
    def last_err(self) -> float:
        """The hinge error ``err_m`` [m] of the last logged step (0 before the first)."""
        return float(self.data[self.rows - 1, 6]) if self.rows else 0.0

    @property
    def last_record(self) -> StepRecord | None:
        """The last logged step as a :class:`trailersim.control.stack.StepRecord` (None before the first)."""
        if not self.rows:
            return None
        n = self.vehicle.trailers
        row = self.data[self.rows - 1].tolist()
        c = 10 + 2 * n  # the estimates' first column
        return StepRecord(
            row[1],
            row[2],
            row[3],
            row[c + n : c + n + 3],
            row[c : c + n],
            row[c + n + 3],
            row[c + n + 4],
            bool(row[c + n + 5]),
            bool(row[c + n + 6]),
            bool(row[c + n + 7]),
        )

    def _conclude(self, what: int, why: str | None = None) -> None:
        """The run is over: its status and reason from what the checks found (``why``: the plant's)."""
        self.done = True
        n = self.vehicle.trailers
        row = self.data[self.rows - 1]
        t = float(row[0])
        if what == JACKKNIFE:
            phi = np.abs(row[10 : 10 + n])
            worst = int(np.argmax(phi))
            self.status = Status.JACKKNIFE
            self.reason = (
                f"|phi_{worst + 1}| = {phi[worst]:.3f} rad exceeded hitch_max_rad "
                f"{self.hitch_max_rad:g} at t = {t:.2f} s"
            )
        elif what == NONFINITE_STATE:
            self.status, self.reason = Status.DIVERGED, f"non-finite state or command at t = {t:.2f} s"
        elif what == LOST_TRACK:
            self.status = Status.LOST_TRACK
            self.reason = (
                f"hinge error {row[6]:.3f} m exceeded lost_track_m {self.lost_track_m:g} at t = {t:.2f} s"
            )
        elif what == NONFINITE_COMMAND:
            self.status, self.reason = Status.DIVERGED, f"non-finite command at t = {t:.2f} s"
        elif what == PLANT_DIVERGED:
            self.status, self.reason = Status.DIVERGED, f"{why} at t = {t + self.dt:.2f} s"

    def run_compiled(self, progress: Callable[[int], None] | None = None) -> None:
        """Run to the end with the compiled step, in chunks of :data:`CHUNK_STEPS` (see :meth:`compiled`)."""
        args = self._args()
        while not self.done:
            start = time.perf_counter()
            until = min(self.k + CHUNK_STEPS, self.steps + 1)
            what, why = self.plant.run_compiled(args, until)
            if what != CONTINUE:
                self._conclude(what, why)
            self._wall += time.perf_counter() - start
            if progress is not None:
                progress(self.applied)

    def trace(self, wall_time_s: float | None = None) -> Trace:
        """The rows so far as a :class:`Trace`."""
        return Trace(
            columns=self.columns,
            data=self.data[: self.rows].copy(),
            status=self.status,
            reason=self.reason,
            control_steps=self.applied,
            wall_time_s=self._wall if wall_time_s is None else wall_time_s,
        )


def run_closed_loop(
    loop: ClosedLoop, *, progress: Callable[[int], None] | None = None, started: float | None = None
) -> Trace:
    """Drive ``loop`` with its stack's controller until the run ends (all steps, or a physical failure).

    A built-in controller on a plant with a compiled loop runs compiled (:meth:`ClosedLoop.run_compiled`);
    any other controller is called from Python each step, between the compiled halves.

    Args:
        progress: called with the number of control steps done, every 500.
        started: ``time.perf_counter()`` when the run's set-up began (its wall time counts from there;
            default: now).
    """
    start = time.perf_counter() if started is None else started
    if loop.compiled():
        loop.run_compiled(progress)
        return loop.trace(wall_time_s=time.perf_counter() - start)
    stack = loop.stack
    while True:
        obs = loop.observe()
        if loop.apply(*stack.decide(obs)):
            break
        if progress is not None and loop.applied % CHUNK_STEPS == 0:
            progress(loop.applied)
    return loop.trace(wall_time_s=time.perf_counter() - start)
