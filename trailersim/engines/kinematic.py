"""The kinematic engine: the exact chain ODE as a plant.

Each command is held over its control period and integrated with classical
RK4 on substeps of at most :data:`MAX_SUBSTEP_S`, and more where an error
bound asks: no heading may turn by more than :data:`MAX_TURN_RAD` per
substep (at the rates of the period's start). RK4's local error is of fifth
order in that turn. At the PSR2's speeds the substep bound decides (four
substeps per 10 ms period, a period's error below 1e-14 m, round-off, against a
reference on a hundred times finer steps); at 2 m/s the turn bound adds
substeps (a period's error below 1e-11 m).

Fewer substeps at slow speeds would be as accurate for the physics (one
substep: below 1e-12 m per period) and 15 % cheaper, but under the ADC's
quantisation (16 bits by default, so in every scenario) an error of 1e-13 m
flips a reading by a quantum within minutes, and the summaries of the
repository's scenarios move by a quantum (1e-4 rad): the step is kept.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from trailersim.engines import linked
from trailersim.engines.loop import (
    COLLISION,
    CONTINUE,
    FOLD,
    PLANT_DIVERGED,
    Buffers,
    K,
    Packed,
    Stop,
    compiled_step,
    entries_for,
    python_driven,
    stepped,
)
from trailersim.kinematics.chain import Vehicle, derivative_into
from trailersim.kinematics.drive import wheel_speeds
from trailersim.world.geometry import WorldFace, check_kernel, check_reason, sweep_checks
from trailersim.world.records import World

MAX_TURN_RAD = 0.005  # [rad] the fastest heading's turn per RK4 substep
MAX_SUBSTEP_S = 0.0025  # [s] the longest RK4 substep
DIVERGED_WHY = "non-finite kinematic state"


@njit(cache=True, inline="always")
def integrate_into(rear, front, q, v0, w0, dt):
    """Hold ``(v0, ω0)`` for ``dt`` [s]: ``q`` (shape ``(n + 3,)``) advanced in place by RK4 substeps, as
    many as keep every heading's turn per substep within :data:`MAX_TURN_RAD` (at the period's start) and
    every substep within :data:`MAX_SUBSTEP_S`."""
    m = q.shape[0]
    scratch = np.empty((5, m))  # one allocation for the stages and the trial state
    k1, k2, k3, k4, tmp = scratch[0], scratch[1], scratch[2], scratch[3], scratch[4]
    derivative_into(rear, front, q, v0, w0, k1)
    fastest = 0.0
    for j in range(2, m):
        fastest = max(fastest, abs(k1[j]))
    substeps = max(1, math.ceil(dt / MAX_SUBSTEP_S - 1e-9), math.ceil(fastest * dt / MAX_TURN_RAD))
    h = dt / substeps
    for sub in range(substeps):
        if sub:
            derivative_into(rear, front, q, v0, w0, k1)
        for j in range(m):
            tmp[j] = q[j] + 0.5 * h * k1[j]
        derivative_into(rear, front, tmp, v0, w0, k2)
        for j in range(m):
            tmp[j] = q[j] + 0.5 * h * k2[j]
        derivative_into(rear, front, tmp, v0, w0, k3)
        for j in range(m):
            tmp[j] = q[j] + h * k3[j]
        derivative_into(rear, front, tmp, v0, w0, k4)
        for j in range(m):
            q[j] = q[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


def integrate(vehicle: Vehicle, q: Sequence[float], v0: float, w0: float, dt: float) -> list[float]:
    """Configuration after holding ``(v0, ω0)`` for ``dt`` seconds (classical RK4 substeps, see
    :func:`integrate_into`)."""
    out = np.array(q, dtype=float)
    integrate_into(vehicle.rear, vehicle.front, out, float(v0), float(w0), float(dt))
    return out.tolist()


@njit(cache=True, inline="always")
def kinematic_read(q, angles, buffers):
    """The kinematic plant's state ``q = (x0, y0, θ0..θn)`` and wheel angles into ``buffers``."""
    true, sensed, wheels = buffers.true, buffers.sensed, buffers.wheels
    true[0], true[1], true[2] = q[0], q[1], q[2]
    for i in range(3, true.shape[0]):
        true[i] = q[i - 1] - q[i]  # φ_i = θ_{i−1} − θ_i
    sensed[:] = true  # ideal sensors: the models in trailersim.sensors add the error
    wheels[:] = angles


@njit(cache=True, inline="always")
def kinematic_advance(rear, front, wheel, q, angles, v0, w0, dt):
    """Hold ``(v0, ω0)`` for ``dt`` [s]: the wheels turn at the commanded speeds, the chain by RK4.

    Returns whether the state stayed finite.
    """
    left, right = wheel_speeds(v0, w0, wheel[0], wheel[1])
    angles[0], angles[1] = angles[0] + left * dt, angles[1] + right * dt
    integrate_into(rear, front, q, v0, w0, dt)
    for x in q:
        if not math.isfinite(x):
            return False
    return True


@njit(cache=True, inline="always")
def touched(world_face, rear, front, q, q_start, v0, w0, dt):
    """After a period from ``q_start`` to ``q``: :data:`COLLISION`, :data:`FOLD` or :data:`CONTINUE` (the
    codes of :mod:`trailersim.outcomes`, which :func:`trailersim.world.geometry.check_kernel` answers in).

    A fast train moves farther in a period than the thinnest obstacle is thick: then the period's motion
    is checked along the way too (:func:`~trailersim.world.geometry.sweep_checks` states, re-integrated
    from ``q_start`` on a copy: the run's own integration is untouched), so that no wall is passed
    through between two checks.
    """
    what = check_kernel(world_face, rear, front, q)
    if what != CONTINUE:
        return what
    checks = sweep_checks(world_face, rear, front, q_start, q)
    if checks > 1:
        along = q_start.copy()
        for _ in range(checks - 1):
            integrate_into(rear, front, along, v0, w0, dt / checks)
            what = check_kernel(world_face, rear, front, along)
            if what != CONTINUE:
                return what
    return CONTINUE


@njit(cache=True)
def kinematic_kernel(args, entries, wheel, q, angles, world_face, until):
    """The kinematic engine's whole loop, compiled, from step ``args.lstate[0]`` to at most step ``until``
    (``entries``: the step's parts, :func:`~trailersim.engines.loop.entries_for`).

    Returns :data:`CONTINUE` when it stopped at ``until``, else how the run ended.
    """
    lstate, geo = args.lstate, args.geometry
    ref = linked.ref_of(args)
    start = np.empty_like(q)  # the period's start (the swept check's)
    while lstate[K] < until:
        kinematic_read(q, angles, args.buffers)
        what, v0, w0 = compiled_step(ref, entries)
        if what != CONTINUE:
            return what
        start[:] = q
        if not kinematic_advance(geo.rear, geo.front, wheel, q, angles, v0, w0, geo.period_s):
            return PLANT_DIVERGED
        what = touched(world_face, geo.rear, geo.front, q, start, v0, w0, geo.period_s)
        if what != CONTINUE:
            return what
        stepped(lstate)
    return CONTINUE


class KinematicPlant:
    """The chain ODE as a :class:`trailersim.engines.loop.Plant`.

    The chain has no wheels, but the robot's are turned at the commanded speeds
    (no slip), so wheel encoders read the commands.

    Args:
        vehicle: link geometry.
        q0: initial configuration ``(x0, y0, θ0..θn)``, shape ``(n + 3,)``.
        wheel_radius_m, track_m: the robot's driven wheels (their angles are what the encoders count).
        world, face: the obstacles and the footprints, checked after every period and, when the train moves
            farther than the thinnest obstacle is thick, along it (None: an empty
            floor, no footprints).

    The engine is flat: it ignores the world's ramps, bumps and height field.

    Attributes:
        q: the configuration, shape ``(n + 3,)`` (float64, advanced in place).
        angles: the driven wheels' angles (left, right) [rad], shape ``(2,)``.
    """

    extra_columns: tuple[str, ...] = ()

    def __init__(
        self,
        vehicle: Vehicle,
        q0: Sequence[float],
        wheel_radius_m: float,
        track_m: float,
        world: World | None = None,
        face: WorldFace | None = None,
    ) -> None:
        self.vehicle = vehicle
        self.q = np.array(q0, dtype=float)
        self.wheel = np.array([wheel_radius_m, track_m], dtype=float)
        self.angles = np.zeros(2)
        self.world = world or World()
        self.face = face or WorldFace(np.zeros((0, 3)), np.zeros((0, 5)), np.zeros(3, dtype=np.int64))

    def pose(self) -> tuple[float, float, float]:
        return float(self.q[0]), float(self.q[1]), float(self.q[2])

    def hitch(self) -> list[float]:
        th = self.q[2:]
        return (th[:-1] - th[1:]).tolist()

    def read_into(self, buffers: Buffers) -> None:
        kinematic_read(self.q, self.angles, buffers)

    def advance(self, v0: float, w0: float, dt: float) -> str | Stop | None:
        v = self.vehicle
        start = self.q.copy()
        if not kinematic_advance(
            v.rear, v.front, self.wheel, self.q, self.angles, float(v0), float(w0), float(dt)
        ):
            return DIVERGED_WHY
        what = touched(self.face, v.rear, v.front, self.q, start, float(v0), float(w0), float(dt))
        return None if what == CONTINUE else Stop(what, check_reason(self.face, self.world))

    def run_compiled(
        self, args: Packed, until: int, entries: np.ndarray | None = None
    ) -> tuple[int, str | None]:
        """The whole loop compiled up to step ``until`` (``args``: :meth:`ClosedLoop.packed`; ``entries``:
        the step's parts, by default :func:`~trailersim.engines.loop.entries_for` of ``args``).

        A subclass (or a patch) that changes :meth:`advance` or :meth:`read_into` runs them from Python.
        """
        cls = type(self)
        if cls.advance is not _ADVANCE or cls.read_into is not _READ_INTO:
            return python_driven(self, args, until, entries)
        if entries is None:
            entries = entries_for(args)
        what = kinematic_kernel(args, entries, self.wheel, self.q, self.angles, self.face, until)
        return what, self.reason_for(what)

    def reason_for(self, what: int) -> str | None:
        """Why a compiled loop of this plant stopped with ``what``, in words (None: the loop's own check)."""
        if what in (COLLISION, FOLD):
            return check_reason(self.face, self.world)
        return DIVERGED_WHY if what == PLANT_DIVERGED else None


_ADVANCE, _READ_INTO = KinematicPlant.advance, KinematicPlant.read_into
