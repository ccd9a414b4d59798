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
from numba import njit

from trailersim.sensors.noise import NormalStream, draw
from trailersim.sensors.params import SensorParams


@njit(cache=True)
def measure_kernel(
    half_play,
    lag,
    noise_std,
    quantum,
    half_range,
    biased,
    bias,
    coupler,
    shaft,
    started,
    noise,
    noise_pos,
    phi,
    out,
):
    """:meth:`Potentiometers.measure` into ``out`` (shape ``(n,)``); ``coupler``, ``shaft`` and ``started``
    (shape ``(1,)``: the first reading initialises them) are the models' state, updated in place."""
    n = phi.shape[0]
    for i in range(n):
        out[i] = phi[i]
    first = started[0] == 0.0
    started[0] = 1.0
    if half_play:
        for i in range(n):
            c = out[i] if first else coupler[i]
            coupler[i] = min(max(c, out[i] - half_play), out[i] + half_play)
            out[i] = coupler[i]
    if lag < 1.0:
        for i in range(n):
            sh = out[i] if first else shaft[i]
            shaft[i] = sh + lag * (out[i] - sh)
            out[i] = shaft[i]
    if biased:
        for i in range(n):
            out[i] = out[i] + bias[i]
    if noise_std:
        for i in range(n):
            out[i] = out[i] + draw(noise, noise_pos, noise_std)
    if quantum:
        for i in range(n):
            out[i] = min(max(round(out[i] / quantum) * quantum, -half_range), half_range)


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
        self.noise = NormalStream(rng)
        self.trailers = trailers
        bias = list(params.pot_bias_rad) or [0.0] * trailers
        tau = params.pot_compliance_s
        self.settings = (
            0.5 * params.pot_backlash_rad,  # half the coupler's dead band
            1.0 - math.exp(-period_s / tau) if tau > 0 else 1.0,  # the shaft's step towards the coupler
            params.pot_noise_rad,
            params.pot_range_rad / 2**params.adc_bits if params.adc_bits else 0.0,  # ADC quantum
            0.5 * params.pot_range_rad,
            any(bias),
            np.array(bias, dtype=float),
        )
        self.coupler, self.shaft, self.started = np.zeros(trailers), np.zeros(trailers), np.zeros(1)

    def reserve(self, readings: int) -> None:
        """Draw the white noise of ``readings`` more readings ahead (see :mod:`trailersim.sensors.noise`)."""
        if self.settings[2]:
            self.noise.reserve(readings * self.trailers)

    def measure(self, phi: Sequence[float]) -> list[float]:
        """Measured ``φ_1..φ_n`` [rad] from the true ones."""
        out = np.empty(len(phi))
        self.reserve(1)
        measure_kernel(
            *self.settings,
            self.coupler,
            self.shaft,
            self.started,
            self.noise.buf,
            self.noise.pos,
            np.asarray(phi, dtype=float),
            out,
        )
        return out.tolist()
