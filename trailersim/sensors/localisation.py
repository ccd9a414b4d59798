"""Localisation of the robot: noisy pose fixes at a fixed rate (the paper's laser scanners).

Between fixes there is nothing new: what the controller sees then is the pose
estimator's business (:mod:`trailersim.control.estimators.pose`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numba import njit

from trailersim.sensors.noise import NormalStream, draw
from trailersim.sensors.params import SensorParams


class LocFace(NamedTuple):
    """The localisation's settings and state, as the compiled loop reads them (by name).

    Attributes:
        rate_hz: fixes per second.
        noise_m: position noise std per axis [m].
        heading_noise_rad: heading noise std [rad].
        last: index of the last fix (int64, shape ``(1,)``).
        noise, noise_pos: the white noise drawn ahead and the next draw's index.
    """

    rate_hz: float
    noise_m: float
    heading_noise_rad: float
    last: np.ndarray
    noise: np.ndarray
    noise_pos: np.ndarray


@njit(cache=True, inline="always")
def fix_kernel(loc, t, pose, out):
    """:meth:`Localisation.fix` into ``out`` (shape ``(3,)``); returns whether a fix was due. ``loc``
    (:class:`LocFace`) keeps the index of the last fix, updated in place."""
    index = math.floor(t * loc.rate_hz + 1e-9)
    if index <= loc.last[0]:
        return False
    loc.last[0] = index
    for i in range(3):
        out[i] = pose[i]
    if loc.noise_m:
        out[0] += draw(loc.noise, loc.noise_pos, loc.noise_m)
        out[1] += draw(loc.noise, loc.noise_pos, loc.noise_m)
    if loc.heading_noise_rad:
        out[2] += draw(loc.noise, loc.noise_pos, loc.heading_noise_rad)
    return True


class Localisation:
    """Pose fixes ``(x0, y0, θ0)`` at ``loc_rate_hz``, counted from ``t = 0``, with white noise."""

    def __init__(self, params: SensorParams, rng: np.random.Generator) -> None:
        self.rate_hz, self.noise_m = params.loc_rate_hz, params.loc_noise_m
        self.heading_noise_rad = params.loc_heading_noise_rad
        self.noise = NormalStream(rng)
        self.last = np.full(1, -1, dtype=np.int64)  # index of the last fix

    @property
    def arrays(self) -> LocFace:
        """The settings and state for the compiled loop (the arrays are this object's own)."""
        return LocFace(
            self.rate_hz, self.noise_m, self.heading_noise_rad, self.last, self.noise.buf, self.noise.pos
        )

    def reserve(self, duration_s: float) -> None:
        """Draw the white noise of the fixes of the next ``duration_s`` seconds ahead."""
        per_fix = (2 if self.noise_m else 0) + (1 if self.heading_noise_rad else 0)
        if per_fix:
            self.noise.reserve(per_fix * (math.floor(duration_s * self.rate_hz + 1e-9) + 2))

    def fix(self, t: float, pose: Sequence[float]) -> list[float] | None:
        """The fix taken at time ``t`` [s] from the true ``pose``, or None when no fix is due."""
        out = np.empty(3)
        self.noise.reserve(3)
        due = fix_kernel(self.arrays, float(t), np.asarray(pose, dtype=float), out)
        return out.tolist() if due else None
