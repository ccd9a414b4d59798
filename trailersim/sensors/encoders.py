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

from trailersim.sensors.params import SensorParams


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
        self._r = wheel_radius_m
        self._track = track_m
        ticks = params.encoder_ticks_per_rev
        self._tick = 2 * math.pi / ticks if ticks else 0.0
        std = params.encoder_scale_std
        self._scale = (1.0 + rng.normal(0.0, std, 2)).tolist() if std else [1.0, 1.0]
        self._last: list[float] | None = None

    def _count(self, angles: Sequence[float]) -> list[float]:
        counted = [s * a for s, a in zip(self._scale, angles, strict=True)]
        if self._tick:
            counted = [math.floor(a / self._tick) * self._tick for a in counted]
        return counted

    def odometry(self, angles: Sequence[float], dt: float) -> tuple[float, float] | None:
        """``(v0, ω0)`` since the last call, from the wheel angles ``(left, right)`` [rad]; None at first."""
        counted = self._count(angles)
        last, self._last = self._last, counted
        if last is None:
            return None
        left, right = ((c - p) / dt for c, p in zip(counted, last, strict=True))
        return 0.5 * self._r * (left + right), self._r * (right - left) / self._track
