"""Hitch-angle potentiometers: the flexible coupler (backlash, torsional compliance), bias, noise, ADC.

The paper blames its 2-3° hitch-angle error on the flexible coupler between
kingpin and potentiometer shaft. Two of its effects are modelled from that
cause: a dead band (*backlash*, a play operator: the coupler's output follows
the kingpin only once it has moved half the dead band away) and *torsional
compliance* (the shaft, held back by the potentiometer's own friction, follows
the coupler with a first-order lag). Together they give a slowly varying,
hysteretic error. A constant bias per potentiometer, white noise (a stress
case: a real pot is not that noisy at 100 Hz) and ADC quantisation follow.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from trailersim.sensors.params import SensorParams


class Potentiometers:
    """Hitch angle sensors: backlash, compliance, bias, white noise, then ADC quantisation.

    Args:
        params: the error settings.
        trailers: number of potentiometers n.
        rng: the stream of the white noise.
        period_s: time between readings [s] (the compliance's step).
    """

    def __init__(
        self, params: SensorParams, trailers: int, rng: np.random.Generator, period_s: float
    ) -> None:
        self._p = params
        self._rng = rng
        self._bias = list(params.pot_bias_rad) or [0.0] * trailers
        self._biased = any(self._bias)
        self._half_play = 0.5 * params.pot_backlash_rad
        tau = params.pot_compliance_s
        self._lag = 1.0 - math.exp(-period_s / tau) if tau > 0 else 1.0  # shaft's step towards the coupler
        self._quantum = params.pot_range_rad / 2**params.adc_bits if params.adc_bits else 0.0
        self._half_range = 0.5 * params.pot_range_rad
        self._coupler: list[float] | None = None
        self._shaft: list[float] | None = None

    def measure(self, phi: Sequence[float]) -> list[float]:
        """Measured ``φ_1..φ_n`` [rad] from the true ones."""
        h = self._half_play
        if h:
            if self._coupler is None:
                self._coupler = list(phi)
            self._coupler = [min(max(c, x - h), x + h) for c, x in zip(self._coupler, phi, strict=True)]
            phi = self._coupler
        if self._lag < 1.0:
            if self._shaft is None:
                self._shaft = list(phi)
            a = self._lag
            self._shaft = [s + a * (c - s) for s, c in zip(self._shaft, phi, strict=True)]
            phi = self._shaft
        out = [c + b for c, b in zip(phi, self._bias, strict=True)] if self._biased else list(phi)
        if self._p.pot_noise_rad:
            noise = self._rng.normal(0.0, self._p.pot_noise_rad, len(out))
            out = [o + float(e) for o, e in zip(out, noise, strict=True)]
        q, r = self._quantum, self._half_range
        if q:
            out = [min(max(round(o / q) * q, -r), r) for o in out]
        return out
