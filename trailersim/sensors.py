"""Sensor models shared by both engines: potentiometers and localisation.

The engines hand over true values (the physics engine reads them from MuJoCo
sensors, which apply no noise themselves); these models add the error the
controller sees. All randomness comes from a ``numpy.random.Generator``
passed in, derived from the scenario seed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, kw_only=True)
class SensorParams:
    """Sensor error settings (defaults: ideal, apart from a 16-bit ADC).

    Attributes:
        pot_noise_rad: white noise std of each potentiometer [rad].
        pot_bias_rad: constant bias per potentiometer [rad], shape ``(n,)``.
        pot_backlash_rad: dead band of the flexible coupler [rad] (full width).
        adc_bits: ADC resolution over the pot's range; 0 disables quantisation.
        pot_range_rad: electrical range of a potentiometer [rad], centred on 0.
        loc_noise_m: localisation position noise std per axis [m].
        loc_heading_noise_rad: localisation heading noise std [rad].
        loc_rate_hz: localisation fix rate [Hz].
        loc_dead_reckoning: between fixes, propagate the estimate with the
            applied command (True) or hold the last fix (False).
    """

    pot_noise_rad: float = 0.0
    pot_bias_rad: tuple[float, ...] = ()
    pot_backlash_rad: float = 0.0
    adc_bits: int = 16
    pot_range_rad: float = 2.0 * math.pi
    loc_noise_m: float = 0.0
    loc_heading_noise_rad: float = 0.0
    loc_rate_hz: float = 10.0
    loc_dead_reckoning: bool = True


class Potentiometers:
    """Hitch angle sensors: backlash, bias, white noise, then ADC quantisation.

    The backlash is a play operator: the coupler's output follows the kingpin
    only once it has moved half the dead band away.
    """

    def __init__(self, params: SensorParams, trailers: int, rng: np.random.Generator) -> None:
        self._p = params
        self._rng = rng
        self._bias = list(params.pot_bias_rad) or [0.0] * trailers
        self._biased = any(self._bias)
        self._half_play = 0.5 * params.pot_backlash_rad
        self._quantum = params.pot_range_rad / 2**params.adc_bits if params.adc_bits else 0.0
        self._half_range = 0.5 * params.pot_range_rad
        self._coupler: list[float] | None = None

    def measure(self, phi: Sequence[float]) -> list[float]:
        """Measured ``φ_1..φ_n`` [rad] from the true ones."""
        h = self._half_play
        if h:
            if self._coupler is None:
                self._coupler = list(phi)
            self._coupler = [min(max(c, x - h), x + h) for c, x in zip(self._coupler, phi, strict=True)]
            phi = self._coupler
        out = [c + b for c, b in zip(phi, self._bias, strict=True)] if self._biased else list(phi)
        if self._p.pot_noise_rad:
            noise = self._rng.normal(0.0, self._p.pot_noise_rad, len(out))
            out = [o + float(e) for o, e in zip(out, noise, strict=True)]
        q, r = self._quantum, self._half_range
        if q:
            out = [min(max(round(o / q) * q, -r), r) for o in out]
        return out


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


def unicycle_step(pose: Sequence[float], v: float, w: float, dt: float) -> list[float]:
    """Exact pose after ``dt`` [s] at constant speed ``v`` [m/s] and yaw rate ``w`` [rad/s]."""
    x, y, th = pose
    dth = w * dt
    if abs(dth) < 1e-9:
        mid = th + 0.5 * dth
        return [x + v * dt * math.cos(mid), y + v * dt * math.sin(mid), th + dth]
    r = v / w
    return [
        x + r * (math.sin(th + dth) - math.sin(th)),
        y - r * (math.cos(th + dth) - math.cos(th)),
        th + dth,
    ]
