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
from typing import NamedTuple

import numpy as np
from numba import njit

from trailersim.sensors.noise import NormalStream, draw
from trailersim.sensors.params import SensorParams


class PotFace(NamedTuple):
    """The potentiometers' settings and state, as the compiled loop reads them (by name).

    Attributes:
        half_play: half the coupler's dead band [rad].
        lag: the shaft's step towards the coupler per reading (1: no compliance).
        noise_std: white-noise std [rad].
        quantum: the ADC step [rad] (0: none).
        half_range: half the measuring range [rad] (readings clip to it).
        biased: whether any bias is declared.
        bias: each potentiometer's bias [rad], shape ``(n,)``.
        coupler, shaft: the couplers' outputs and the shafts [rad], shape ``(n,)`` (state).
        started: ``(1,)`` once the first reading initialised them.
        noise: the white noise drawn ahead (standard normals), shape ``(m,)``; ``noise_pos`` (int64,
            shape ``(1,)``) is the next one to use.
    """

    half_play: float
    lag: float
    noise_std: float
    quantum: float
    half_range: float
    biased: bool
    bias: np.ndarray
    coupler: np.ndarray
    shaft: np.ndarray
    started: np.ndarray
    noise: np.ndarray
    noise_pos: np.ndarray


@njit(cache=True, inline="always")
def measure_kernel(pot, phi, out):
    """:meth:`Potentiometers.measure` into ``out`` (shape ``(n,)``) from the true ``phi``; the state of
    ``pot`` (:class:`PotFace`) is updated in place (the first reading initialises it)."""
    n = phi.shape[0]
    for i in range(n):
        out[i] = phi[i]
    first = pot.started[0] == 0.0
    pot.started[0] = 1.0
    half_play = pot.half_play
    if half_play:
        coupler = pot.coupler
        for i in range(n):
            c = out[i] if first else coupler[i]
            coupler[i] = min(max(c, out[i] - half_play), out[i] + half_play)
            out[i] = coupler[i]
    if pot.lag < 1.0:
        shaft = pot.shaft
        for i in range(n):
            sh = out[i] if first else shaft[i]
            shaft[i] = sh + pot.lag * (out[i] - sh)
            out[i] = shaft[i]
    if pot.biased:
        for i in range(n):
            out[i] = out[i] + pot.bias[i]
    if pot.noise_std:
        for i in range(n):
            out[i] = out[i] + draw(pot.noise, pot.noise_pos, pot.noise_std)
    quantum, half_range = pot.quantum, pot.half_range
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
        self.half_play = 0.5 * params.pot_backlash_rad
        self.lag = 1.0 - math.exp(-period_s / tau) if tau > 0 else 1.0
        self.noise_std = params.pot_noise_rad
        self.quantum = params.pot_range_rad / 2**params.adc_bits if params.adc_bits else 0.0
        self.half_range = 0.5 * params.pot_range_rad
        self.bias = np.array(bias, dtype=float)
        self.coupler, self.shaft, self.started = np.zeros(trailers), np.zeros(trailers), np.zeros(1)

    @property
    def arrays(self) -> PotFace:
        """The settings and state for the compiled loop (the arrays are this object's own)."""
        return PotFace(
            half_play=self.half_play,
            lag=self.lag,
            noise_std=self.noise_std,
            quantum=self.quantum,
            half_range=self.half_range,
            biased=bool(np.any(self.bias)),
            bias=self.bias,
            coupler=self.coupler,
            shaft=self.shaft,
            started=self.started,
            noise=self.noise.buf,
            noise_pos=self.noise.pos,
        )

    def reserve(self, readings: int) -> None:
        """Draw the white noise of ``readings`` more readings ahead (see :mod:`trailersim.sensors.noise`)."""
        if self.noise_std:
            self.noise.reserve(readings * self.trailers)

    def measure(self, phi: Sequence[float]) -> list[float]:
        """Measured ``φ_1..φ_n`` [rad] from the true ones."""
        out = np.empty(len(phi))
        self.reserve(1)
        measure_kernel(self.arrays, np.asarray(phi, dtype=float), out)
        return out.tolist()
