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
from typing import NamedTuple

import numpy as np
from numba import njit

from trailersim.sensors.params import SensorParams


@njit(cache=True)
def count_kernel(scale, angle, tick):
    """The angle an encoder counts [rad]: scaled by its error, down to whole ticks (``tick = 0``: exact)."""
    counted = scale * angle
    return math.floor(counted / tick) * tick if tick else counted


class EncoderFace(NamedTuple):
    """The encoders' settings and state, as the compiled loop reads them (by name).

    Attributes:
        radius_m, track_m: the nominal wheel radius and track the odometry uses [m].
        tick: one tick's angle [rad] (0: exact counts).
        scale: each wheel's scale error (left, right), shape ``(2,)``.
        last: the last counted angles [rad], shape ``(2,)`` (state).
        started: ``(1,)`` once the first count was taken.
    """

    radius_m: float
    track_m: float
    tick: float
    scale: np.ndarray
    last: np.ndarray
    started: np.ndarray


@njit(cache=True, inline="always")
def odometry_kernel(enc, angles, dt):
    """:meth:`Encoders.odometry`: ``(due, v0, ω0)``; the state of ``enc`` (:class:`EncoderFace`) is
    updated in place."""
    first = enc.started[0] == 0.0
    enc.started[0] = 1.0
    last = enc.last
    left_count = count_kernel(enc.scale[0], angles[0], enc.tick)
    right_count = count_kernel(enc.scale[1], angles[1], enc.tick)
    left, right = (left_count - last[0]) / dt, (right_count - last[1]) / dt
    last[0], last[1] = left_count, right_count
    if first:
        return False, 0.0, 0.0
    return True, 0.5 * enc.radius_m * (left + right), enc.radius_m * (right - left) / enc.track_m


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
        self.scale = (1.0 + rng.normal(0.0, std, 2)) if std else np.ones(2)
        self.radius_m, self.track_m = wheel_radius_m, track_m
        self.tick = 2 * math.pi / ticks if ticks else 0.0
        self.last, self.started = np.zeros(2), np.zeros(1)

    @property
    def arrays(self) -> EncoderFace:
        """The settings and state for the compiled loop (the arrays are this object's own)."""
        return EncoderFace(self.radius_m, self.track_m, self.tick, self.scale, self.last, self.started)

    def odometry(self, angles: Sequence[float], dt: float) -> tuple[float, float] | None:
        """``(v0, ω0)`` since the last call, from the wheel angles ``(left, right)`` [rad]; None at first."""
        due, v, w = odometry_kernel(self.arrays, np.asarray(angles, dtype=float), float(dt))
        return (v, w) if due else None
