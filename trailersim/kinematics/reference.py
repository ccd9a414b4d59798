"""Reference generation under limits: the paper's "saturation as trajectory generation".

The reference point moves along the path at a speed ``ṡ`` chosen so that the
robot never has to exceed its limits:

1. **Planning** (once, :func:`plan_speed_profile`): on a grid along the path,
   the nominal robot inputs per unit ``ṡ`` follow from the steady state of the
   train on the local curvature (:func:`trailersim.kinematics.chain.steady_circle`).
   That caps ``ṡ`` by the speed and yaw-rate limits, caps it again where the
   curvature jumps (so the transition does not ask for more than the rate
   limits), and a backward pass makes every cap reachable under the planned
   longitudinal acceleration (the reference stops at the end of an open path).
   Speed does not change the kinematic hitch angles (the chain is geometric in
   arc length), so a path whose steady-state hitch angle exceeds the limit is
   reported as infeasible instead of slowed.
2. **Online** (every control step, :class:`Reference`): the controller picks
   the fastest ``ṡ`` within the planned cap and acceleration whose commands stay
   inside the limits (see :mod:`trailersim.control.vltm`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from trailersim.kinematics.angles import square
from trailersim.kinematics.chain import InfeasibleCircleError, SteadyCircle, Vehicle, steady_circle
from trailersim.kinematics.limits import Limits
from trailersim.kinematics.paths import Path, PathArrays, evaluate_kernel

PLAN_MARGIN = 0.8  # fraction of each limit the nominal plan may use; the rest is feedback headroom
GRID_STEP_M = 0.01  # [m] planning grid (the paper samples its trajectories every 0.01 m)


@njit(cache=True)
def cap_kernel(grid, speed, closed, s):
    """:meth:`SpeedProfile.cap` over its grid ``s_m`` and caps ``speed_mps``."""
    last = grid.shape[0] - 1
    s = s % grid[last] if closed else min(max(s, 0.0), grid[last])
    j = min(np.searchsorted(grid, s, side="right"), last)
    s0, s1 = grid[j - 1], grid[j]
    return speed[j - 1] + (speed[j] - speed[j - 1]) * (s - s0) / (s1 - s0)


class ReferenceFace(NamedTuple):
    """The moving reference as the compiled loop reads it (by name).

    Attributes:
        path: the path's arrays.
        length_m: the path's length [m].
        grid: the profile's arc lengths [m], shape ``(m,)``.
        cap: the profile's speed caps [m/s], shape ``(m,)``.
        accel: the profile's acceleration cap [m/s²].
        state: ``(s [m], ṡ [m/s])``, shape ``(2,)`` (the reference's own, updated in place).
    """

    path: PathArrays
    length_m: float
    grid: np.ndarray
    cap: np.ndarray
    accel: float
    state: np.ndarray


@njit(cache=True, inline="always")
def bounds_kernel(ref, dt):
    """:meth:`Reference.speed_bounds` of a :class:`ReferenceFace`."""
    state = ref.state
    closed = ref.path.closed
    if not closed and state[0] >= ref.length_m:
        return 0.0, 0.0
    return 0.0, min(cap_kernel(ref.grid, ref.cap, closed, state[0]), state[1] + ref.accel * dt)


END_REACHED_M = 1e-6  # [m] a reference this close to an open path's end has reached it (it slows to reach it)


@njit(cache=True, inline="always")
def advance_kernel(ref, speed, dt):
    """:meth:`Reference.advance` of a :class:`ReferenceFace`."""
    state = ref.state
    state[1] = speed
    state[0] += speed * dt
    if not ref.path.closed:
        state[0] = min(state[0], ref.length_m)


@njit(cache=True, inline="always")
def point_kernel(ref):
    """``(x, y, ψ, κ)`` of the reference now."""
    return evaluate_kernel(ref.path, ref.state[0])


@dataclass(frozen=True, kw_only=True)
class SpeedProfile:
    """Planned cap on the reference speed along the path.

    Attributes:
        s_m: grid of arc lengths [m], shape ``(m,)``, from 0 to the path length.
        speed_mps: cap on ``ṡ`` at each grid point [m/s], shape ``(m,)``.
        accel_mps2: cap on ``|s̈|`` [m/s²].
        closed: whether the grid wraps.
        max_nominal_hitch_rad: largest steady-state ``|φ_i|`` along the path.
        feasible: False when the path asks for more than the hitch limit (or
            is tighter than the links allow at all).
        reason: why it is infeasible ("" when feasible).
    """

    s_m: np.ndarray
    speed_mps: np.ndarray
    accel_mps2: float
    closed: bool
    max_nominal_hitch_rad: float
    feasible: bool
    reason: str

    def cap(self, s: float) -> float:
        """Planned speed cap at arc length ``s`` [m/s] (linear interpolation)."""
        return cap_kernel(self.s_m, self.speed_mps, self.closed, float(s))

    @property
    def planned_duration_s(self) -> float:
        """Time to run the whole path once at the cap [s]."""
        v = np.maximum(0.5 * (self.speed_mps[1:] + self.speed_mps[:-1]), 1e-9)
        return float(np.sum(np.diff(self.s_m) / v))


@njit(cache=True)
def brake_kernel(cap, ds, accel):
    """The backward pass of the plan: every cap reachable from the next under ``accel`` (in place)."""
    for j in range(cap.shape[0] - 2, -1, -1):
        cap[j] = min(cap[j], math.sqrt(square(cap[j + 1]) + 2.0 * accel * ds[j]))


def cap_near_breaks(
    cap: np.ndarray, s: np.ndarray, breaks: list[tuple[float, float]], reach_m: float, wrap_m: float | None
) -> None:
    """Cap ``cap`` (on the uniform grid ``s``) at each break's limit within ``reach_m`` of it (in place).

    ``breaks`` are ``(s_break, limit)``; ``wrap_m`` the length of a closed path (None: open). Only the grid
    points near each break are looked at (a window a point wider than the reach, and its wrap), so the
    cost is linear in the breaks; within it the test is the one over the whole grid, so the same points.
    """
    m, step = len(s), s[1] - s[0]
    for s_break, limit in breaks:
        near = [(s_break - reach_m - step, s_break + reach_m + step)]
        if wrap_m is not None:
            near += [(s_break - reach_m - step + wrap_m, wrap_m), (0.0, s_break + reach_m + step - wrap_m)]
        for a, b in near:
            lo, hi = max(int(a // step), 0), min(int(b // step) + 2, m)
            if lo >= hi:
                continue
            d = np.abs(s[lo:hi] - s_break)
            if wrap_m is not None:
                d = np.minimum(d, wrap_m - d)
            cap[lo:hi] = np.where(d <= reach_m, np.minimum(cap[lo:hi], limit), cap[lo:hi])


def plan_speed_profile(
    path: Path,
    vehicle: Vehicle,
    limits: Limits,
    *,
    nominal_speed_mps: float,
    link_m: float,
    backward: bool,
) -> SpeedProfile:
    """Plan the cap on the reference speed ``ṡ(s)`` for ``path`` (see the module docstring)."""
    m = max(math.ceil(path.length / GRID_STEP_M), 2) + 1
    s = np.linspace(0.0, path.length, m)
    kappa = path.sample(s)[:, 3]
    speed_ratio = np.ones(m)  # |v0| / ṡ
    rate_ratio = np.abs(kappa)  # |ω0| / ṡ
    max_hitch = 0.0
    reason = ""
    steady: dict[float, SteadyCircle | InfeasibleCircleError] = {}  # paths have few curvatures
    for j, k in enumerate(kappa.tolist()):
        if k == 0.0:
            continue
        ss = steady.get(k)
        if ss is None:
            # The body frame faces against the travel direction when reversing.
            radius = (-1.0 if backward else 1.0) / k
            try:
                ss = steady[k] = steady_circle(vehicle, radius, link_m, backward=backward)
            except InfeasibleCircleError as err:
                ss = steady[k] = err
        if isinstance(ss, InfeasibleCircleError):
            reason = reason or f"at s = {s[j]:.2f} m: {ss}"
            max_hitch = max(max_hitch, math.pi)
            continue
        speed_ratio[j] = ss.robot_speed_ratio
        max_hitch = max(max_hitch, max((abs(p) for p in ss.hitch_rad), default=0.0))
        tightest = limits.steering.min_radius_m if limits.steering is not None else 0.0
        if not reason and abs(ss.axle_radius_m[0]) < tightest:
            reason = (
                f"at s = {s[j]:.2f} m: the tractor's rear axle would turn on a radius of "
                f"{abs(ss.axle_radius_m[0]):.3f} m, tighter than its turning radius "
                f"L / tan(steer_max_rad) = {tightest:.3f} m"
            )
    if not reason and max_hitch > limits.hitch_max_rad:
        reason = (
            f"the path's steady-state hitch angle {max_hitch:.3f} rad exceeds "
            f"hitch_max_rad {limits.hitch_max_rad} (slowing down does not change it)"
        )

    cap = np.full(m, float(nominal_speed_mps))
    cap = np.minimum(cap, PLAN_MARGIN * limits.v_max_mps / speed_ratio)
    with np.errstate(divide="ignore"):
        cap = np.minimum(cap, np.where(rate_ratio > 0, PLAN_MARGIN * limits.w_max_radps / rate_ratio, np.inf))

    # A curvature jump Δκ is taken over roughly the shortest link ℓ of arc
    # length, so |dω0/dt| ≈ ṡ² Δκ / ℓ; cap ṡ there, over a train's length on either side.
    shortest = min((link_m, *vehicle.hitch_front_m))
    train = vehicle.length_m + link_m
    limits_at = [
        (s_break, math.sqrt(PLAN_MARGIN * limits.dw_max_radps2 * shortest / jump))
        for s_break, jump in path.curvature_breaks()
    ]
    if limits.steering is not None:  # and a car's steering turns over that arc at its rate: ṡ Δδ / ℓ
        limits_at += [
            (s_break, PLAN_MARGIN * limits.steering.steer_rate_max_radps * shortest / delta)
            for s_break, delta in _steering_jumps(path, vehicle, limits, link_m, backward)
            if delta > 0.0
        ]
    cap_near_breaks(cap, s, limits_at, train, path.length if path.closed else None)

    accel = PLAN_MARGIN * limits.dv_max_mps2 / float(speed_ratio.max())
    ds = np.diff(s)
    if not path.closed:
        cap[-1] = 0.0
    for _ in range(2 if path.closed else 1):
        if path.closed:
            cap[-1] = cap[0] = min(cap[0], cap[-1])
        brake_kernel(cap, ds, accel)
    return SpeedProfile(
        s_m=s,
        speed_mps=cap,
        accel_mps2=accel,
        closed=path.closed,
        max_nominal_hitch_rad=max_hitch,
        feasible=not reason,
        reason=reason,
    )


def _steering_jumps(
    path: Path, vehicle: Vehicle, limits: Limits, link_m: float, backward: bool
) -> list[tuple[float, float]]:
    """``(s, |Δδ|)`` at each curvature break: the change of a car's steady steering angle there."""
    assert limits.steering is not None
    wheelbase = limits.steering.wheelbase_m

    def steer(kappa: float) -> float:
        if kappa == 0.0:
            return 0.0
        try:
            ss = steady_circle(vehicle, (-1.0 if backward else 1.0) / kappa, link_m, backward=backward)
        except InfeasibleCircleError:
            return 0.0  # reported as infeasible already
        return math.atan(wheelbase / ss.axle_radius_m[0])

    return [(s, abs(steer(after) - steer(before))) for s, before, after in path.curvature_steps()]


class Reference:
    """The moving reference point ``p_d(t)``: arc length ``s`` and speed ``ṡ`` along the path.

    Attributes:
        state: ``(s [m], ṡ [m/s])``, shape ``(2,)``, what the compiled loops update in place; ``s`` is
            unbounded on closed paths (laps = s / length). Both start at 0: the reference starts at
            rest, like the robot.
    """

    def __init__(self, path: Path, profile: SpeedProfile) -> None:
        self.path = path
        self.profile = profile
        self.state = np.zeros(2)

    @property
    def s(self) -> float:
        """Arc length [m]."""
        return float(self.state[0])

    @property
    def speed(self) -> float:
        """Speed ``ṡ`` over the last period [m/s]."""
        return float(self.state[1])

    @property
    def arrays(self) -> ReferenceFace:
        """The reference for the compiled loop (``state`` is this object's own)."""
        p = self.profile
        return ReferenceFace(
            self.path.arrays, float(self.path.length), p.s_m, p.speed_mps, float(p.accel_mps2), self.state
        )

    def point(self) -> tuple[float, float, float, float]:
        """``(x, y, ψ, κ)`` of the reference now."""
        return self.path.evaluate(self.state[0])

    def speed_bounds(self, dt: float) -> tuple[float, float]:
        """Admissible ``ṡ`` for the next period: any braking, acceleration up to the plan's."""
        return bounds_kernel(self.arrays, float(dt))

    def advance(self, speed: float, dt: float) -> None:
        """Move on at ``speed`` [m/s] for ``dt`` [s]."""
        advance_kernel(self.arrays, float(speed), float(dt))
