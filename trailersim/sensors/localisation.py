"""Localisation of the robot: noisy pose fixes at a fixed rate (the paper's laser scanners).

Between fixes there is nothing new: what the controller sees then is the pose
estimator's business (:mod:`trailersim.control.estimators.pose`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from trailersim.sensors.noise import NormalStream, draw
from trailersim.sensors.params import SensorParams


@njit(cache=True)
def fix_kernel(rate_hz, noise_m, heading_noise_rad, last, noise, noise_pos, t, pose, out):
    """:meth:`Localisation.fix` into ``out`` (shape ``(3,)``); returns whether a fix was due. ``last``
    (int64, shape ``(1,)``) is the index of the last fix, updated in place."""
    index = math.floor(t * rate_hz + 1e-9)
    if index <= last[0]:
        return False
    last[0] = index
    for i in range(3):
        out[i] = pose[i]
    if noise_m:
        out[0] += draw(noise, noise_pos, noise_m)
        out[1] += draw(noise, noise_pos, noise_m)
    if heading_noise_rad:
        out[2] += draw(noise, noise_pos, heading_noise_rad)
    return True


class Localisation:
    """Pose fixes ``(x0, y0, θ0)`` at ``loc_rate_hz``, counted from ``t = 0``, with white noise."""

    def __init__(self, params: SensorParams, rng: np.random.Generator) -> None:
        self.settings = (params.loc_rate_hz, params.loc_noise_m, params.loc_heading_noise_rad)
        self.noise = NormalStream(rng)
        self.last = np.full(1, -1, dtype=np.int64)  # index of the last fix

    def reserve(self, duration_s: float) -> None:
        """Draw the white noise of the fixes of the next ``duration_s`` seconds ahead."""
        rate, noise_m, heading = self.settings
        per_fix = (2 if noise_m else 0) + (1 if heading else 0)
        if per_fix:
            self.noise.reserve(per_fix * (math.floor(duration_s * rate + 1e-9) + 2))

    def fix(self, t: float, pose: Sequence[float]) -> list[float] | None:
        """The fix taken at time ``t`` [s] from the true ``pose``, or None when no fix is due."""
        out = np.empty(3)
        self.noise.reserve(3)
        due = fix_kernel(
            *self.settings,
            self.last,
            self.noise.buf,
            self.noise.pos,
            float(t),
            np.asarray(pose, dtype=float),
            out,
        )
        return out.tolist() if due else None
