"""Localisation of the robot: noisy pose fixes at a fixed rate (the paper's laser scanners).

Between fixes there is nothing new: what the controller sees then is the pose
estimator's business (:mod:`trailersim.control.estimators.pose`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from trailersim.sensors.params import SensorParams


class Localisation:
    """Pose fixes ``(x0, y0, θ0)`` at ``loc_rate_hz``, counted from ``t = 0``, with white noise."""

    def __init__(self, params: SensorParams, rng: np.random.Generator) -> None:
        self._p = params
        self._rng = rng
        self._last_fix = -1  # index of the last fix

    def fix(self, t: float, pose: Sequence[float]) -> list[float] | None:
        """The fix taken at time ``t`` [s] from the true ``pose``, or None when no fix is due."""
        index = math.floor(t * self._p.loc_rate_hz + 1e-9)
        if index <= self._last_fix:
            return None
        self._last_fix = index
        p = self._p
        est = list(pose)
        if p.loc_noise_m:
            e = self._rng.normal(0.0, p.loc_noise_m, 2)
            est[0] += float(e[0])
            est[1] += float(e[1])
        if p.loc_heading_noise_rad:
            est[2] += float(self._rng.normal(0.0, p.loc_heading_noise_rad))
        return est
