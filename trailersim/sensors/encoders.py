"""Wheel encoders of the driven wheels, and the odometry they give.

An encoder counts ticks of its wheel's angle; the odometry of a control period
is the counted angle over the period, turned into ``(v0, ω0)`` with the wheel
radius and track the robot *believes* it has. Errors: quantisation to
``encoder_ticks_per_rev`` (0: none), and a per-wheel scale error (the
effective rolling radius differs from the nominal one), drawn once per run
from the seeded stream with std ``encoder_scale_std``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from trailersim.sensors.params import SensorParams


@njit(cache=True)
def count_kernel(scale, angle, tick):
    """The angle an encoder counts [rad]: scaled by its error, down to whole ticks (``tick = 0``: exact)."""
    counted = scale * angle
    return math.floor(counted / tick) * tick if tick else counted


@njit(cache=True)
def odometry_kernel(radius_m, track_m, tick, scale, last, started, angles, dt):
    """:meth:`Encoders.odometry`: ``(due, v0, ω0)``; ``last`` (shape ``(2,)``, the last counted angles) and
    ``started`` (shape ``(1,)``) are updated in place."""
    first = started[0] == 0.0
    started[0] = 1.0
    left_count, right_count = count_kernel(scale[0], angles[0], tick), count_kernel(scale[1], angles[1], tick)
    left, right = (left_count - last[0]) / dt, (right_count - last[1]) / dt
    last[0], last[1] = left_count, right_count
    if first:
        return False, 0.0, 0.0
    return True, 0.5 * radius_m * (left + right), radius_m * (right - left) / track_m


class Encoders:
    """Odometry ``(v0 [m/s], ω0 [rad/s])`` over each control period from the driven wheels' angles.

    Args:
        params: the error settings.
        wheel_radius_m, track_m: the nominal wheel geometry the odometry uses.
        rng: the stream of the scale errors.
    """

    def __init__(
        self, params: SensorParams, wheel_radius_m: float, track_m: float, rng: np.random.Generator
    ) -> None:
        ticks = params.encoder_ticks_per_rev
        std = params.encoder_scale_std
        scale = (1.0 + rng.normal(0.0, std, 2)) if std else np.ones(2)
        self.settings = (wheel_radius_m, track_m, 2 * math.pi / ticks if ticks else 0.0, scale)
        self.last, self.started = np.zeros(2), np.zeros(1)

    def odometry(self, angles: Sequence[float], dt: float) -> tuple[float, float] | None:
        """``(v0, ω0)`` since the last call, from the wheel angles ``(left, right)`` [rad]; None at first."""
        due, v, w = odometry_kernel(
            *self.settings, self.last, self.started, np.asarray(angles, dtype=float), float(dt)
        )
        return (v, w) if due else None
