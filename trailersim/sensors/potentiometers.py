"""Hitch-angle potentiometers: backlash of the flexible coupler, bias, white noise, ADC."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from trailersim.sensors.params import SensorParams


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
