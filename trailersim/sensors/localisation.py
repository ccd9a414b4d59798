"""Localisation of the robot: noisy pose fixes at a fixed rate, dead-reckoned or held between."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from trailersim.kinematics.drive import unicycle_step
from trailersim.sensors.params import SensorParams


class Localisation:
    """Robot pose estimate: noisy fixes at ``loc_rate_hz``, dead-reckoned (or held) between."""

    def __init__(self, params: SensorParams, rng: np.random.Generator) -> None:
        self._p = params
        self._rng = rng
        self._last_fix = -1  # index of the last fix, counted at loc_rate_hz from t = 0
        self._est: list[float] = []

    def measure(
        self, t: float, pose: Sequence[float], last_cmd: tuple[float, float], dt: float
    ) -> list[float]:
        """Pose estimate ``(x0, y0, θ0)`` at time ``t`` [s].

        Args:
            t: time now [s].
            pose: true pose.
            last_cmd: ``(v0, ω0)`` applied over the last ``dt`` seconds.
            dt: time since the previous call [s].
        """
        fix = math.floor(t * self._p.loc_rate_hz + 1e-9)
        if fix > self._last_fix:
            self._last_fix = fix
            p = self._p
            est = list(pose)
            if p.loc_noise_m:
                e = self._rng.normal(0.0, p.loc_noise_m, 2)
                est[0] += float(e[0])
                est[1] += float(e[1])
            if p.loc_heading_noise_rad:
                est[2] += float(self._rng.normal(0.0, p.loc_heading_noise_rad))
            self._est = est
        elif self._p.loc_dead_reckoning:
            self._est = unicycle_step(self._est, last_cmd[0], last_cmd[1], dt)
        return list(self._est)
