"""Hitch-angle observer: the chain model predicts ``φ``, the potentiometers correct it.

With raw readings a quantised or stuck potentiometer makes the estimated
trailer heading turn rigidly with the robot, and that estimate, levered over
the train's length, closes a fast loop of the wrong sign (an odd number of
trailers inverts ``ω``) that the real chain does not have. The observer
integrates the chain kinematics under the applied command and pulls the
prediction towards the readings with a first-order time constant.

Assumptions: the command applied over the last period is known exactly (no
wheel slip), and the reading error averages out over the time constant.
"""

from __future__ import annotations

from collections.abc import Sequence

from trailersim.kinematics.chain import Vehicle, chain_velocities


class HitchObserver:
    """A complementary filter on ``φ_1..φ_n``: ``predict(v0, ω0, dt)`` then ``update(readings)``.

    Args:
        vehicle: link geometry (for the chain model).
        period_s: control period [s] (the step of the discrete correction).
        time_constant_s: correction time constant [s]; 0 follows the readings.

    Attributes:
        phi: the estimate ``φ_1..φ_n`` [rad], None before the first reading.
    """

    def __init__(self, vehicle: Vehicle, period_s: float, time_constant_s: float) -> None:
        self.vehicle = vehicle
        self._alpha = period_s / (time_constant_s + period_s)
        self.phi: list[float] | None = None

    def predict(self, v0: float, w0: float, dt: float) -> None:
        """Propagate the estimate over ``dt`` [s] under the applied ``(v0 [m/s], ω0 [rad/s])``."""
        if self.phi is None:
            return
        _, w = chain_velocities(self.vehicle, v0, w0, self.phi)
        self.phi = [p + (w[i] - w[i + 1]) * dt for i, p in enumerate(self.phi)]

    def update(self, readings: Sequence[float]) -> list[float]:
        """Correct towards the readings ``φ_1..φ_n`` [rad]; the first reading initialises."""
        if self.phi is None:
            self.phi = list(readings)
        else:
            a = self._alpha
            self.phi = [p + a * (m - p) for p, m in zip(self.phi, readings, strict=True)]
        return self.phi
