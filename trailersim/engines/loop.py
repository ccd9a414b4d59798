"""The closed loop shared by both engines: plant → sensors → estimator → controller → safety → plant.

An engine owns a *plant* (:class:`Plant`): it reports the true robot pose and
hitch angles and advances under a held command. Everything else — sensor
models, the estimator, the controller, the safety layer, logging and the
physical termination checks — is here, once, so the two engines differ only in
their plant.

The loop's work is compiled (numba): :func:`observe_kernel` (sensors and
estimators) and :func:`apply_kernel` (reference, safety layer, logging into a
preallocated trace, termination checks) are the two halves of a control step
around the controller. With built-in components (:mod:`trailersim.control.catalogue`)
the whole step is one compiled call: the kinematic engine runs its entire loop
compiled (:func:`trailersim.engines.kinematic.kinematic_kernel`), the physics
engine too (:func:`trailersim.engines.physics.physics_kernel`). User code (a
controller or an estimator) is called from Python between the two halves.

The step's three parts (:func:`observe_kernel`, :func:`controller_proposal`,
:func:`apply_kernel`) are compiled once each, into an *entry* (:func:`observe_entry`...), and every
loop (both engines', the environment's agent step) calls the entries by address
(:mod:`trailersim.engines.linked`, the addresses from :func:`entries_for`): numba would otherwise copy
the whole step into each loop's library and optimise it there again, and a loop could not compile
before the step had. A loop's library holds only the loop; the warm-up compiles the loops beside the
parts (:mod:`trailersim.runs.warmup`). Inlining the parts saved under 5 % of a kinematic step and cost
every loop the whole step's compile again; the call by address costs no more than the direct call.

Each component hands the kernels one NamedTuple of its settings and state, its
*face* (``Potentiometers.arrays``, ``HitchKalman.face`` and ``.state``...),
read by field name; :class:`Packed` gathers them once per run. The arrays in
a face are the component's own, so the Python objects always show where the
run is. The row layout of the log is :class:`~trailersim.engines.trace.TraceLayout`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import NamedTuple, Protocol

import numba
import numpy as np
from numba import njit, types
from numba._dispatcher import compute_fingerprint

from trailersim.control.catalogue import PYTHON
from trailersim.control.estimators.hitch import HitchState
from trailersim.control.estimators.pose import PoseState
from trailersim.control.protocol import EstimatorObservation, Observation
from trailersim.control.safety import SafetyFace, limit_kernel
from trailersim.control.stack import ControlStack, StepRecord
from trailersim.engines import Status, linked
from trailersim.engines.dispatch import (
    ControllerPart,
    HitchPart,
    PosePart,
    control_kernel,
    controller_part,
    estimate_hitch,
    estimate_pose,
    hitch_part,
    pose_part,
)
from trailersim.engines.trace import Trace, TraceLayout, trace_columns, trace_layout
from trailersim.kinematics.angles import hypot
from trailersim.kinematics.chain import (
    Vehicle,
    controlled_point,
    headings_from_hitch,
    headings_into,
    point_kernel,
)
from trailersim.kinematics.reference import END_REACHED_M, ReferenceFace, advance_kernel, bounds_kernel
from trailersim.kinematics.reference import point_kernel as ref_point
from trailersim.outcomes import (  # what a step's checks found (apply_kernel's first result)
    COLLISION,
    CONTINUE,
    DONE,
    FOLD,
    GOAL,
    JACKKNIFE,
    LOST_TRACK,
    NONFINITE_COMMAND,
    NONFINITE_STATE,
    PLANT_DIVERGED,
    STALLED,
)
from trailersim.sensors.camera import Camera, CameraFace, camera_kernel
from trailersim.sensors.encoders import EncoderFace, Encoders, odometry_kernel
from trailersim.sensors.localisation import Localisation, LocFace, fix_kernel
from trailersim.sensors.potentiometers import Potentiometers, PotFace, measure_kernel

__all__ = ["Trace", "trace_columns"]  # re-exported: where version 0.2 had them

CHUNK_STEPS = 500  # a compiled loop returns to Python this often (progress bars, time limits)
# The loop's own state ``lstate``: the step, the rows logged, the commands applied, the last command.
K, ROWS, APPLIED, LAST_V0, LAST_W0, STILL = range(6)
# What the controller sees of the reference in ``obs``: time, point, heading, curvature, arc length, and
# the reference speeds admissible for the next period.
T, REF_X, REF_Y, REF_PSI, REF_KAPPA, REF_S, SPEED_LO, SPEED_HI = range(8)


class Stop(NamedTuple):
    """What a plant's ``advance`` returns when the period ended the run other than by diverging:
    ``what`` (:data:`COLLISION` or :data:`FOLD`) and ``why`` (the bodies and the obstacle, in words)."""

    what: int
    why: str


class PlantError(RuntimeError):
    """The plant could not be set up (MuJoCo rejected the model, or it diverged while settling):
    the run is a result with status ``diverged``, not a crash."""


class Plant(Protocol):
    """What the loop needs from an engine.

    A plant may also have ``run_compiled(args: Packed, until: int, entries=None) -> (what, why)``: the loop
    compiled with its own stepping, up to step ``until``, calling the step's parts through ``entries``
    (:func:`entries_for`; None: looked up) (both engines have it); the loop uses it with a built-in
    controller.
    """

    extra_columns: tuple[str, ...]  # engine-specific columns appended to each row

    def pose(self) -> tuple[float, float, float]:
        """True robot pose ``(x0, y0, θ0)`` [m, m, rad] (θ0 continuous, not wrapped)."""

    def hitch(self) -> list[float]:
        """True hitch angles ``φ_1..φ_n`` [rad]."""

    def advance(self, v0: float, w0: float, dt: float) -> str | Stop | None:
        """Hold ``(v0, ω0)`` for ``dt`` seconds; return why the state diverged, a :class:`Stop` (the train
        touched an obstacle or itself), or None."""

    def read_into(self, buffers: Buffers) -> None:
        """Write the true and the sensed state of now into ``buffers`` (one call per control step)."""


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


class Geometry(NamedTuple):
    """The train and its tracked point, as the loop's kernels read them.

    Attributes:
        rear, front: ``R_0..R_n`` and ``F_1..F_n`` [m].
        period_s: control period [s].
        link_m: the tracked point lies this far behind the last axle (backward) or ahead of the robot's [m].
        backward: the last trailer leads.
    """

    rear: np.ndarray
    front: np.ndarray
    period_s: float
    link_m: float
    backward: bool


STOP_REACHED_RAD = 0.005  # [rad] a hitch this close to its stop has reached it
GOAL_REASON = "goal: "  # how the reason of a run that stopped at its goal begins


class Checks(NamedTuple):
    """What ends a run: ``|φ_i|`` beyond ``hitch_max_rad`` [rad] or at its stop ``hitch_stop_rad[i]``
    [rad] (within :data:`STOP_REACHED_RAD`), a hinge error beyond ``lost_track_m`` [m], ``steps``
    control periods done, or the goal: the reference at the path's end and the tracked point within ``goal_m``
    [m] of it (NaN: no goal ends the run)."""

    hitch_max_rad: float
    lost_track_m: float
    steps: int
    hitch_stop_rad: np.ndarray
    stall_steps: int
    goal_m: float


class Readings(NamedTuple):
    """What the sensor models gave at this step (written by :func:`observe_kernel`).

    Attributes:
        meas: the potentiometer readings ``φ_1..φ_n`` [rad], shape ``(n,)``.
        cam: the rear camera's readings ``ψ_1..ψ_n`` [rad], shape ``(n,)`` (NaN: none).
        fix: the last localisation fix ``(x0, y0, θ0)``, shape ``(3,)``.
        due: ``(a fix arrived, odometry over the last period exists)`` as 1.0 / 0.0, shape ``(2,)``.
        odometry: the wheel odometry ``(v0, ω0)`` of the last period [m/s, rad/s], shape ``(2,)``.
    """

    meas: np.ndarray
    cam: np.ndarray
    fix: np.ndarray
    due: np.ndarray
    odometry: np.ndarray


class Packed(NamedTuple):
    """The compiled step's arguments: each component's face (its settings and state, read by name), packed
    once per run by :meth:`ClosedLoop.packed` from the components' ``arrays``."""

    geometry: Geometry
    checks: Checks
    pot: PotFace
    cam: CameraFace
    loc: LocFace
    enc: EncoderFace
    hitch: HitchPart
    pose: PosePart
    ref: ReferenceFace
    safety: SafetyFace
    ctrl: ControllerPart
    layout: TraceLayout
    lstate: np.ndarray  # the loop's own state, indexed by K, ROWS, APPLIED, LAST_V0, LAST_W0
    obs: np.ndarray  # what the controller sees of the reference, indexed by T .. SPEED_HI
    readings: Readings
    trace: np.ndarray  # the preallocated log, laid out by ``layout``
    buffers: Buffers  # what the plant reads into


@njit(cache=True, inline="always")  # compiled once, into observe_entry: the loops call that by address
def observe_kernel(args):
    """Sensors and the built-in estimators at step ``k``; what the controller sees of the reference goes
    into ``args.obs``, the readings into ``args.readings``, the estimates into the estimators' states.

    ``args`` is :class:`Packed`. An estimator of user code (code
    :data:`~trailersim.control.catalogue.PYTHON`) is left to :meth:`ClosedLoop.observe`.
    """
    geo, lstate, obs, rd = args.geometry, args.lstate, args.obs, args.readings
    dt = geo.period_s
    t = lstate[K] * dt
    sensed, wheels = args.buffers.sensed, args.buffers.wheels
    measure_kernel(args.pot, sensed[3:], rd.meas)
    camera_kernel(args.cam, geo.rear, geo.front, sensed[3:], rd.cam)
    due = fix_kernel(args.loc, t, sensed[:3], rd.fix)
    odometry, ov, ow = odometry_kernel(args.enc, wheels, dt)
    rd.due[0], rd.due[1] = 1.0 if due else 0.0, 1.0 if odometry else 0.0
    rd.odometry[0], rd.odometry[1] = ov, ow
    # the chain moved as the robot did: the odometry (else the applied command) times the scales the pose
    # EKF learns for it (1 otherwise)
    scales = args.pose.state.scales
    hv, hw = (ov, ow) if odometry else (lstate[LAST_V0], lstate[LAST_W0])
    estimate_hitch(args.hitch, geo.rear, geo.front, hv * scales[0], hw * scales[1], dt, rd.meas, rd.cam)
    estimate_pose(args.pose, odometry, ov, ow, dt, due, rd.fix)
    ref = args.ref
    obs[T] = t
    obs[REF_X], obs[REF_Y], obs[REF_PSI], obs[REF_KAPPA] = ref_point(ref)
    obs[REF_S] = ref.state[0]
    obs[SPEED_LO], obs[SPEED_HI] = bounds_kernel(ref, dt)


@njit(cache=True, inline="always")  # compiled once, into apply_entry
def apply_kernel(args, v, w, ref_speed):
    """Log step k with the proposal ``(v, w)`` after the safety layer, and check it.

    Moves the reference on at ``ref_speed`` (NaN: the planned speed), writes row k of the trace, and
    returns ``(what, v0, ω0)``: :data:`CONTINUE` (hold ``(v0, ω0)`` for a period, then call
    :func:`stepped`), :data:`DONE` or the failure found.
    """
    geo, checks, lay, lstate, obs = args.geometry, args.checks, args.layout, args.lstate, args.obs
    dt = geo.period_s
    n = geo.front.shape[0]
    k = int(lstate[K])
    true, extra = args.buffers.true, args.buffers.extra
    lo, hi = obs[SPEED_LO], obs[SPEED_HI]
    speed = hi if not math.isfinite(ref_speed) else min(max(ref_speed, lo), hi)
    s_now, closed = args.ref.state[0], args.ref.path.closed
    short = closed or s_now < args.ref.length_m  # the path's end not reached
    at_end = not closed and s_now > args.ref.length_m - END_REACHED_M  # as the summary's path_end_s
    lstate[STILL] = lstate[STILL] + 1 if speed == 0.0 and short else 0
    advance_kernel(args.ref, speed, dt)
    v0, w0, saturated, speed_limited, rate_limited, curvature_limited, steer = limit_kernel(args.safety, v, w)
    thetas = np.empty(n + 1)
    headings_into(true[2], true[3:], thetas)
    hx, hy = point_kernel(geo.rear, geo.front, true[0], true[1], thetas, geo.link_m, geo.backward)
    err = hypot(obs[REF_X] - hx, obs[REF_Y] - hy)
    row = args.trace[k]
    row[lay.t], row[lay.ref_x], row[lay.ref_y], row[lay.ref_speed] = obs[T], obs[REF_X], obs[REF_Y], speed
    row[lay.hinge_x], row[lay.hinge_y], row[lay.err_m] = hx, hy, err
    row[lay.true : lay.true + n + 3] = true  # x0, y0, θ0, φ
    row[lay.phi_meas : lay.phi_meas + n] = args.readings.meas
    row[lay.phi_est : lay.phi_est + n] = args.hitch.state.phi
    if lay.psi_cam >= 0:
        row[lay.psi_cam : lay.psi_cam + n] = args.readings.cam
    row[lay.est_pose : lay.est_pose + 3] = args.pose.state.pose
    row[lay.v0_cmd], row[lay.w0_cmd] = v0, w0
    row[lay.saturated] = 1.0 if saturated else 0.0
    row[lay.speed_limited] = 1.0 if speed_limited else 0.0
    row[lay.rate_limited] = 1.0 if rate_limited else 0.0
    if lay.steer_cmd >= 0:  # a car-like tractor's
        row[lay.steer_cmd] = steer
        row[lay.curvature_limited] = 1.0 if curvature_limited else 0.0
    row[lay.extra : lay.width] = extra
    lstate[ROWS] = k + 1
    worst, stopped = 0.0, False
    for i in range(n):
        worst = max(worst, abs(true[3 + i]))
        stopped = stopped or abs(true[3 + i]) >= checks.hitch_stop_rad[i] - STOP_REACHED_RAD
    if n and (worst > checks.hitch_max_rad or stopped):
        return JACKKNIFE, v0, w0
    if not math.isfinite(err):
        return NONFINITE_STATE, v0, w0
    if err > checks.lost_track_m:
        return LOST_TRACK, v0, w0
    if lstate[STILL] >= checks.stall_steps:
        return STALLED, v0, w0
    if at_end and err <= checks.goal_m:  # never under NaN, nor on a closed path
        return GOAL, v0, w0
    if k == checks.steps:
        return DONE, v0, w0
    if not (math.isfinite(v0) and math.isfinite(w0)):
        return NONFINITE_COMMAND, v0, w0
    lstate[APPLIED] += 1
    lstate[LAST_V0], lstate[LAST_W0] = v0, w0
    return CONTINUE, v0, w0


def python_driven(
    plant: Plant, args: Packed, until: int, entries: np.ndarray | None = None
) -> tuple[int, str | None]:
    """Steps up to ``until`` with the plant's own (Python) ``read_into`` and ``advance`` around each compiled
    step (through ``entries``, by default :func:`entries_for` of ``args``): for plants whose subclass or
    patch changes them. Returns ``(what, the plant's reason or None)``."""
    lstate, buffers, dt = args.lstate, args.buffers, float(args.geometry.period_s)
    if entries is None:
        entries = entries_for(args)
    while lstate[K] < until:
        plant.read_into(buffers)
        what, v0, w0 = step_via(entries, args)
        if what != CONTINUE:
            return what, None
        why = plant.advance(v0, w0, dt)
        if isinstance(why, Stop):
            return why
        if why is not None:
            return PLANT_DIVERGED, why
        stepped(lstate)
    return CONTINUE, None


@njit(cache=True)
def stepped(lstate):
    """The plant held the command for a period: on to the next step."""
    lstate[K] += 1


# the slots of the step's parts in a loop's entries (:func:`entries_for`; slot 0 is the types' key)
OBSERVE, CONTROL, APPLY = 1, 2, 3
# what the loops read of each part's result: their calls are compiled to these types
OBSERVE_RESULT = types.none
CONTROL_RESULT = types.UniTuple(types.float64, 3)
APPLY_RESULT = types.Tuple((types.int64, types.float64, types.float64))


@njit(cache=True)
def observe_entry(ref):
    """:func:`observe_kernel` of the packed arguments ``ref`` refers to: what a loop calls by address."""
    observe_kernel(linked.deref(ref))


@njit(cache=True)
def control_entry(ref):
    """:func:`controller_proposal`, called by address."""
    return controller_proposal(linked.deref(ref))


@njit(cache=True)
def apply_entry(ref, v, w, ref_speed):
    """:func:`apply_kernel`, called by address."""
    return apply_kernel(linked.deref(ref), v, w, ref_speed)


# the parts a loop calls by address: each one's slot in the entries, its entry, the types of its arguments
# after the reference, and its result's
LINKED_PARTS = {
    "observe": (OBSERVE, observe_entry, (), OBSERVE_RESULT),
    "control": (CONTROL, control_entry, (), CONTROL_RESULT),
    "apply": (APPLY, apply_entry, (types.float64,) * 3, APPLY_RESULT),
}


def _caller(part: str):
    slot, entry, rest, result = LINKED_PARTS[part]
    return linked.caller(slot, result, rest, python=entry)


call_observe, call_control, call_apply = _caller("observe"), _caller("control"), _caller("apply")


@njit(cache=True, inline="always")
def observe_linked(entries, ref):
    """:func:`observe_kernel` through ``entries`` (:func:`entries_for`) on the packed arguments ``ref``
    refers to (:func:`~trailersim.engines.linked.ref_of`): the caller does not compile it."""
    call_observe(entries, (ref,))


@njit(cache=True, inline="always")
def control_linked(entries, ref):
    """:func:`controller_proposal` through ``entries``."""
    return call_control(entries, (ref,))


@njit(cache=True, inline="always")
def apply_linked(entries, ref, v, w, ref_speed):
    """:func:`apply_kernel` through ``entries``."""
    return call_apply(entries, (ref, v, w, ref_speed))


@njit(cache=True, inline="always")
def compiled_step(ref, entries):
    """One whole control step with built-in components (after the plant has read into ``args.buffers``).

    ``ref`` refers to the :class:`Packed` arguments (:func:`~trailersim.engines.linked.ref_of`),
    ``entries`` are theirs (:func:`entries_for`); returns as :func:`apply_kernel`.
    """
    observe_linked(entries, ref)
    v, w, ref_speed = control_linked(entries, ref)
    return apply_linked(entries, ref, v, w, ref_speed)


@njit(cache=True)
def observe_via(entries, args):
    """:func:`observe_kernel` from Python, through ``entries`` (nothing more to compile)."""
    observe_linked(entries, linked.ref_of(args))


@njit(cache=True)
def apply_via(entries, args, v, w, ref_speed):
    """:func:`apply_kernel` from Python, through ``entries``."""
    return apply_linked(entries, linked.ref_of(args), v, w, ref_speed)


@njit(cache=True)
def step_via(entries, args):
    """:func:`compiled_step` from Python, through ``entries``."""
    return compiled_step(linked.ref_of(args), entries)


ENTRIES_SIZE = 1 + len(LINKED_PARTS)  # the key, then an address per part
_ENTRIES: dict = {}  # numba's type of a Packed → its entries, in this process
_BY_FINGERPRINT: dict = {}  # numba's fingerprint of a Packed → the same entries (a shortcut, see below)
# entries of no part: a call through them raises ValueError (writeable, as every entries array: a read-only
# one is another type to numba, and would compile the loops again)
UNLINKED = np.zeros(ENTRIES_SIZE, dtype=np.int64)


def part_address(part: str, args: Packed) -> int:
    """The address of the entry of one part of :data:`LINKED_PARTS` for arguments like ``args``, compiled
    (or loaded from the cache) now."""
    _, entry, rest, result = LINKED_PARTS[part]
    return linked.address(entry, (linked.Ref(numba.typeof(args)), *rest), result)


def entries_for(args: Packed) -> np.ndarray:
    """The addresses of the step's compiled parts for arguments like ``args`` (a loop's entries, see
    :mod:`trailersim.engines.linked`): compiled, or loaded from the cache, at the first call of a process.

    The loops (both engines', the environment's) call the parts through them, so each loop's library
    holds only its own code. Not to be written; valid in this process only.
    """
    # numba.typeof of a Packed takes about a millisecond; the fingerprint numba's dispatcher keys its own
    # type lookup by, tens of microseconds
    try:
        fingerprint = compute_fingerprint(args)
    except (TypeError, ValueError):
        fingerprint = None
    entries = _BY_FINGERPRINT.get(fingerprint)
    if entries is not None:
        return entries
    ty = numba.typeof(args)
    entries = _ENTRIES.get(ty)
    if entries is None:
        entries = np.zeros(ENTRIES_SIZE, dtype=np.int64)
        entries[linked.KEY] = linked.type_key(ty)
        for part, (slot, *_) in LINKED_PARTS.items():
            entries[slot] = part_address(part, args)
        _ENTRIES[ty] = entries
    if fingerprint is not None:
        _BY_FINGERPRINT[fingerprint] = entries
    return entries


@njit(cache=True, inline="always")  # compiled once, into control_entry
def controller_proposal(args):
    """The built-in controller's ``(v, w, ref_speed)`` for the step just observed (``args``: Packed)."""
    geo, obs = args.geometry, args.obs
    return control_kernel(
        args.ctrl,
        geo.rear,
        geo.front,
        args.ref.path,
        args.pose.state.pose,
        args.hitch.state.phi,
        obs[REF_X],
        obs[REF_Y],
        obs[REF_PSI],
        obs[REF_S],
        obs[SPEED_LO],
        obs[SPEED_HI],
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
        camera: the rear camera (None: none).
        vehicle: link geometry.
        steps: control periods to run.
        point_link_m, backward: where the tracked point ``h`` lies (see
            :func:`trailersim.kinematics.chain.controlled_point`).
        hitch_max_rad: ``|φ_i|`` beyond it ends the run as a jackknife [rad].
        hitch_stop_rad: each hitch's mechanical stop [rad]: reaching it is a jackknife too (empty: none).
        lost_track_m: hinge error beyond it ends the run as lost track [m].

    Attributes:
        k: the step now (rows logged so far, but for the last one).
        status, reason: how the run ended so far.
        done: the run is over (failed, or all steps applied).
        last_record, last_err: the last logged step's :class:`trailersim.control.stack.StepRecord` and
            hinge error ``err_m`` [m].
        data: the preallocated log, shape ``(steps + 1, ncol)`` (rows beyond :attr:`rows` unused), laid
            out by :attr:`layout`.
        lstate: ``(k, rows, applied, v0, ω0)``, shape ``(5,)``: the step, the rows logged, the commands
            applied and the last one (what the kernels update; indices :data:`K` .. :data:`LAST_W0`).
        hitch_state, pose_state: the estimators' states (a built-in's own; user code's estimates go there).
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
        hitch_stop_rad: Sequence[float] = (),
        stall_s: float = math.inf,
        goal_m: float | None = None,
        camera: Camera | None = None,
    ) -> None:
        self.plant, self.stack = plant, stack
        if camera is None:  # one that reads nothing
            camera = Camera(np.zeros((vehicle.trailers + 1, 3)), np.random.default_rng(), 1.0, on=False)
        self.camera = camera
        self.pots, self.loc, self.encoders = pots, loc, encoders
        self.vehicle, self.steps = vehicle, steps
        self.link, self.backward = point_link_m, backward
        self.hitch_max_rad, self.lost_track_m = hitch_max_rad, lost_track_m
        stops = (
            np.asarray(hitch_stop_rad, dtype=float)
            if len(hitch_stop_rad)
            else np.full(vehicle.trailers, np.inf)
        )
        self.hitch_stop_rad = stops
        self.dt = stack.period_s
        self.stall_steps = steps + 1 if math.isinf(stall_s) else max(1, round(stall_s / self.dt))
        self.goal_m = math.nan if goal_m is None else float(goal_m)
        n = vehicle.trailers
        car = stack.safety.limits.steering is not None
        self.columns, self.layout = trace_layout(n, plant.extra_columns, car, self.camera.on)
        self.data = np.full((steps + 1, len(self.columns)), np.nan)
        self.buffers = Buffers(
            np.zeros(n + 3), np.zeros(n + 3), np.zeros(2), np.zeros(len(plant.extra_columns))
        )
        self.lstate = np.zeros(6)
        self._obs_buf = np.zeros(8)
        self.readings = Readings(np.zeros(n), np.full(n, np.nan), np.zeros(3), np.zeros(2), np.zeros(2))
        # the estimators' states: a built-in's own, or where user code's estimates go
        self.hitch_state = getattr(stack.hitch, "state", None) or HitchState.zeros(n)
        self.pose_state = getattr(stack.pose, "state", None) or PoseState.initial()
        self.status, self.reason = Status.OK, ""
        self.done = False
        self._obs: Observation | None = None
        self._wall = 0.0
        self._packed: Packed | None = None
        self._packed_for = None
        self._entries: np.ndarray | None = None  # kernel_entries(): the packed args' type does not change
        pots.reserve(steps + 1)  # every step's white noise drawn now: the kernels read it in order
        self.camera.reserve(steps + 1)
        loc.reserve((steps + 1) * self.dt)

    @property
    def k(self) -> int:
        return int(self.lstate[K])

    @property
    def rows(self) -> int:
        """Rows logged so far."""
        return int(self.lstate[ROWS])

    @property
    def applied(self) -> int:
        """Commands applied to the plant so far."""
        return int(self.lstate[APPLIED])

    @property
    def last_cmd(self) -> tuple[float, float]:
        """The command applied over the last period (``(0, 0)`` at the start)."""
        return float(self.lstate[LAST_V0]), float(self.lstate[LAST_W0])

    def packed(self) -> Packed:
        """The kernels' arguments: every component's face (``.arrays``, ``.face``), gathered.

        The controller's part is read now, so a controller swapped in after construction counts.
        """
        st, v = self.stack, self.vehicle
        return Packed(
            geometry=Geometry(v.rear, v.front, float(self.dt), float(self.link), bool(self.backward)),
            checks=Checks(
                float(self.hitch_max_rad),
                float(self.lost_track_m),
                int(self.steps),
                self.hitch_stop_rad,
                int(self.stall_steps),
                float(self.goal_m),
            ),
            pot=self.pots.arrays,
            cam=self.camera.arrays,
            loc=self.loc.arrays,
            enc=self.encoders.arrays,
            hitch=hitch_part(st.hitch, self.hitch_state),
            pose=pose_part(st.pose, self.pose_state),
            ref=st.reference.arrays,
            safety=st.safety.arrays,
            ctrl=controller_part(st.controller),
            layout=self.layout,
            lstate=self.lstate,
            obs=self._obs_buf,
            readings=self.readings,
            trace=self.data,
            buffers=self.buffers,
        )

    def compiled(self) -> bool:
        """Whether the whole step runs compiled: built-in components and a plant with a compiled loop."""
        args = self._args()
        codes = (args.ctrl.code, args.hitch.code, args.pose.code)
        return PYTHON not in codes and hasattr(self.plant, "run_compiled")

    def observe(self) -> Observation:
        """Measure the plant at ``t_k`` and update the estimators: what a controller sees."""
        self.plant.read_into(self.buffers)
        args = self._args()
        observe_via(self.kernel_entries(), args)
        obs, rd, n = args.obs.tolist(), args.readings, self.vehicle.trailers
        if PYTHON in (args.hitch.code, args.pose.code):
            seen = EstimatorObservation(
                t=obs[T],
                hitch_meas=rd.meas.tolist(),
                fix=tuple(rd.fix.tolist()) if rd.due[0] else None,
                odometry=tuple(rd.odometry.tolist()) if rd.due[1] else None,
                camera_meas=rd.cam.tolist() if self.camera.on else None,
            )
            if args.hitch.code == PYTHON:
                self.hitch_state.phi[:] = self.stack.estimate_hitch(seen, n)
                self.hitch_state.started[0] = 1.0
            if args.pose.code == PYTHON:
                self.pose_state.pose[:] = self.stack.estimate_pose(seen)
                self.pose_state.started[0] = 1.0
        self._obs = Observation(
            obs[T],
            tuple(self.pose_state.pose.tolist()),
            self.hitch_state.phi.tolist(),
            rd.meas.tolist(),
            (obs[REF_X], obs[REF_Y], obs[REF_PSI], obs[REF_KAPPA]),
            obs[REF_S],
            (obs[SPEED_LO], obs[SPEED_HI]),
        )
        return self._obs

    def _args(self) -> Packed:
        """:meth:`packed`, again only when the controller or a noise buffer was replaced."""
        packed = self._packed
        if (
            packed is None
            or packed.pot.noise is not self.pots.noise.buf
            or packed.pot.drops is not self.pots.drops.buf
            or packed.cam.noise is not self.camera.noise.buf
            or packed.loc.noise is not self.loc.noise.buf
            or self._packed_for is not self.stack.controller
        ):
            packed = self._packed = self.packed()
            self._packed_for = self.stack.controller
        return packed

    def kernel_args(self) -> Packed:
        """The compiled step's arguments, as the loop's own kernels get them (for drivers of the loop
        outside this module: the Gymnasium environment's agent step)."""
        return self._args()

    def kernel_entries(self) -> np.ndarray:
        """The step's parts for :meth:`kernel_args` (:func:`entries_for`), looked up once per loop."""
        if self._entries is None:
            self._entries = entries_for(self._args())
        return self._entries

    @property
    def last_observation(self) -> Observation | None:
        """What :meth:`observe` last returned."""
        return self._obs

    def conclude(self, what: int, why: str | None = None) -> None:
        """End the run with what a compiled step found (a code of this module) and the plant's reason."""
        self._conclude(what, why)

    def tracked_point(self, x0: float, y0: float, theta0: float, phi) -> tuple[float, float]:
        """The tracked point ``h`` [m] of the configuration ``(x0, y0, θ0)``, ``φ`` (backward: the hinge)."""
        thetas = headings_from_hitch(theta0, phi)
        return controlled_point(self.vehicle, x0, y0, thetas, self.link, self.backward)

    def apply(self, v: float, w: float, ref_speed: float | None = None) -> bool:
        """Log step k with the command ``(v, w)`` (after the safety layer), check it, advance the plant.

        Returns:
            Whether the run is over.
        """
        start = time.perf_counter()
        speed = math.nan if ref_speed is None else float(ref_speed)
        what, v0, w0 = apply_via(self.kernel_entries(), self._args(), float(v), float(w), speed)
        if what == CONTINUE:
            why = self.plant.advance(v0, w0, self.dt)
            if isinstance(why, Stop):  # the touching state is not logged
                self._conclude(*why)
            elif why is not None:  # the diverged state is not logged
                self._conclude(PLANT_DIVERGED, why)
            else:
                stepped(self.lstate)
        else:
            self._conclude(what)
        self._wall += time.perf_counter() - start
        return self.done

    def _last_row(self) -> np.ndarray | None:
        return self.data[self.rows - 1] if self.rows else None

    @property
    def last_err(self) -> float:
        """The hinge error ``err_m`` [m] of the last logged step (0 before the first)."""
        row = self._last_row()
        return 0.0 if row is None else float(row[self.layout.err_m])

    @property
    def last_record(self) -> StepRecord | None:
        """The last logged step as a :class:`trailersim.control.stack.StepRecord` (None before the first)."""
        row = self._last_row()
        if row is None:
            return None
        lay, n = self.layout, self.vehicle.trailers
        return StepRecord(
            float(row[lay.ref_x]),
            float(row[lay.ref_y]),
            float(row[lay.ref_speed]),
            row[lay.est_pose : lay.est_pose + 3].tolist(),
            row[lay.phi_est : lay.phi_est + n].tolist(),
            float(row[lay.v0_cmd]),
            float(row[lay.w0_cmd]),
            bool(row[lay.saturated]),
            bool(row[lay.speed_limited]),
            bool(row[lay.rate_limited]),
        )

    def _conclude(self, what: int, why: str | None = None) -> None:
        """The run is over: its status and reason from what the checks found (``why``: the plant's)."""
        self.done = True
        lay, n = self.layout, self.vehicle.trailers
        row = self.data[self.rows - 1]
        t = float(row[lay.t])
        if what == JACKKNIFE:
            phi = np.abs(row[lay.true + 3 : lay.true + 3 + n])
            at_stop = np.flatnonzero(phi >= self.hitch_stop_rad - STOP_REACHED_RAD)
            worst = int(np.argmax(phi))
            self.status = Status.JACKKNIFE
            if at_stop.size and phi[worst] <= self.hitch_max_rad:
                i = int(at_stop[0])
                self.reason = (
                    f"|phi_{i + 1}| = {phi[i]:.3f} rad reached its stop (hitch_stop_rad "
                    f"{self.hitch_stop_rad[i]:g}) at t = {t:.2f} s"
                )
            else:
                self.reason = (
                    f"|phi_{worst + 1}| = {phi[worst]:.3f} rad exceeded hitch_max_rad "
                    f"{self.hitch_max_rad:g} at t = {t:.2f} s"
                )
        elif what == NONFINITE_STATE:
            self.status, self.reason = Status.DIVERGED, f"non-finite state or command at t = {t:.2f} s"
        elif what == LOST_TRACK:
            self.status = Status.LOST_TRACK
            self.reason = (
                f"hinge error {row[lay.err_m]:.3f} m exceeded lost_track_m {self.lost_track_m:g} "
                f"at t = {t:.2f} s"
            )
        elif what == STALLED:
            self.status = Status.STALLED
            ref = self.stack.reference
            self.reason = (
                f"the reference stood still for {self.stall_steps * self.dt:g} s (metrics.stall_s) at "
                f"s = {ref.s:.2f} m of a {ref.path.length:.2f} m path, t = {t:.2f} s: the vehicle made no "
                "progress"
            )
        elif what == GOAL:  # the run is ok: it ended early, at its goal
            self.reason = (
                f"{GOAL_REASON}the path's end reached with the tracked point {row[lay.err_m] * 1e3:.3g} mm "
                f"from it (metrics.stop_at_goal_m {self.goal_m:g}) at t = {t:.2f} s"
            )
        elif what == NONFINITE_COMMAND:
            self.status, self.reason = Status.DIVERGED, f"non-finite command at t = {t:.2f} s"
        elif what == PLANT_DIVERGED:
            self.status, self.reason = Status.DIVERGED, f"{why} at t = {t + self.dt:.2f} s"
        elif what == COLLISION:
            self.status, self.reason = Status.COLLISION, f"{why} at t = {t + self.dt:.2f} s"
        elif what == FOLD:
            self.status, self.reason = Status.JACKKNIFE, f"{why} at t = {t + self.dt:.2f} s"

    def compile_loop(self) -> None:
        """Compile (or load) the plant's compiled loop for this run's arguments, and run no step: the loop
        calls the step's parts through entries (:func:`entries_for`), so this needs none of them compiled
        (the entries given are :data:`UNLINKED`, which no part is called through)."""
        self.plant.run_compiled(self._args(), self.k, entries=UNLINKED)

    def run_compiled(self, progress: Callable[[int], None] | None = None) -> None:
        """Run to the end with the compiled step, in chunks of :data:`CHUNK_STEPS` (see :meth:`compiled`)."""
        args = self._args()
        while not self.done:
            start = time.perf_counter()
            until = min(self.k + CHUNK_STEPS, self.steps + 1)
            what, why = self.plant.run_compiled(args, until, entries=self.kernel_entries())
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
