"""The kinematic engine: the exact chain ODE as a plant.

Each command is held over its control period and integrated with classical
RK4 on substeps of at most :data:`MAX_SUBSTEP_S`; at the PSR2's speeds the
local error per period is below 1e-15 m, invisible in every metric.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from trailersim.kinematics.chain import Vehicle, state_derivative
from trailersim.kinematics.drive import wheel_speeds

MAX_SUBSTEP_S = 0.0025  # [s] RK4 substep bound


def rk4_step(vehicle: Vehicle, q: Sequence[float], v0: float, w0: float, h: float) -> list[float]:
    """One classical Runge-Kutta step of length ``h`` [s] of the chain ODE."""
    k1 = state_derivative(vehicle, q, v0, w0)
    k2 = state_derivative(vehicle, [a + 0.5 * h * b for a, b in zip(q, k1, strict=True)], v0, w0)
    k3 = state_derivative(vehicle, [a + 0.5 * h * b for a, b in zip(q, k2, strict=True)], v0, w0)
    k4 = state_derivative(vehicle, [a + h * b for a, b in zip(q, k3, strict=True)], v0, w0)
    return [
        a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        for a, b1, b2, b3, b4 in zip(q, k1, k2, k3, k4, strict=True)
    ]


def integrate(vehicle: Vehicle, q: Sequence[float], v0: float, w0: float, dt: float) -> list[float]:
    """Configuration after holding ``(v0, ω0)`` for ``dt`` seconds (RK4 substeps)."""
    substeps = max(1, math.ceil(dt / MAX_SUBSTEP_S - 1e-9))
    h = dt / substeps
    q = list(q)
    for _ in range(substeps):
        q = rk4_step(vehicle, q, v0, w0, h)
    return q


class KinematicPlant:
    """The chain ODE as a :class:`trailersim.engines.loop.Plant`.

    The chain has no wheels, but the robot's are turned at the commanded speeds
    (no slip), so wheel encoders read the commands.

    Args:
        vehicle: link geometry.
        q0: initial configuration ``(x0, y0, θ0..θn)``, shape ``(n + 3,)``.
        wheel_radius_m, track_m: the robot's driven wheels (for :meth:`wheel_angles`).
    """

    extra_columns: tuple[str, ...] = ()

    def __init__(self, vehicle: Vehicle, q0: Sequence[float], wheel_radius_m: float, track_m: float) -> None:
        self.vehicle = vehicle
        self.q = list(q0)
        self._wheel = (wheel_radius_m, track_m)
        self._angles = (0.0, 0.0)

    def pose(self) -> tuple[float, float, float]:
        return self.q[0], self.q[1], self.q[2]

    def hitch(self) -> list[float]:
        th = self.q[2:]
        return [th[i - 1] - th[i] for i in range(1, len(th))]

    sensed_pose = pose  # ideal sensors: the models in trailersim.sensors add the error
    sensed_hitch = hitch

    def wheel_angles(self) -> tuple[float, float]:
        """Angles [rad] the driven wheels (left, right) have turned at the commanded speeds."""
        return self._angles

    def advance(self, v0: float, w0: float, dt: float) -> str | None:
        left, right = wheel_speeds(v0, w0, *self._wheel)
        self._angles = (self._angles[0] + left * dt, self._angles[1] + right * dt)
        self.q = integrate(self.vehicle, self.q, v0, w0, dt)
        if not all(math.isfinite(x) for x in self.q):
            return "non-finite kinematic state"
        return None

    def extra(self) -> list[float]:
        return []
