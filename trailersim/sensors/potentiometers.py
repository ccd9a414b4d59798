"""Hitch-angle potentiometers: the flexible coupler (backlash, torsional compliance), bias, noise, ADC.

The paper blames its 2-3° hitch-angle error on the flexible coupler between
kingpin and potentiometer shaft. Two of its effects are modelled from that
cause: a dead band (*backlash*, a play operator: the coupler's output follows
the kingpin only once it has moved half the dead band away) and *torsional
compliance* (the shaft, held back by the potentiometer's own friction, follows
the coupler with a first-order lag). Together they give a slowly varying,
hysteretic error. A constant bias per potentiometer, white noise (a stress
case: a real pot is not that noisy at 100 Hz) and ADC quantisation follow.

Then the sensing as fielded (all off by default): a hitch without a sensor, a
readable range beyond which the reading saturates at its edge or is missing, a
reading only every few control periods, readings missing in bursts (each
hitch a two-state Markov chain, seeded: the share missing and the bursts' mean
length as declared), and a latency (a reading arrives whole control periods
after it was taken). A missing reading is NaN: the estimators predict through
it (:mod:`trailersim.control.estimators.hitch`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from statistics import NormalDist
from typing import NamedTuple

import numpy as np
from numba import njit

from trailersim.sensors.latency import delay_kernel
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
        fielded: any of the fielded sensing below is declared (else none of it runs).
        sensed: 1 for a hitch with a sensor, 0 without, shape ``(n,)``.
        read_range: the readable range either way [rad] (inf: none); ``range_drop``: beyond it no
            reading (else its edge).
        every: control periods between readings (1: every period); ``tick`` (int64, ``(1,)``) counts the
            periods.
        history: the readings taken, the last ``delay + 1`` periods, shape ``(delay + 1, n)``, row
            ``period % (delay + 1)``; a reading is given ``delay`` periods late.
        enter_z, leave_z: a hitch's chance of starting and of ending a burst of missing readings per
            reading, as standard-normal thresholds (a draw below it happens); ``bursting`` (``(n,)``)
            whether each is in one; ``drops`` and ``drops_pos`` their draws (another stream).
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
    fielded: bool
    sensed: np.ndarray
    read_range: float
    range_drop: bool
    every: int
    tick: np.ndarray
    history: np.ndarray
    enter_z: float
    leave_z: float
    bursting: np.ndarray
    drops: np.ndarray
    drops_pos: np.ndarray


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
    if pot.fielded:
        fielded_kernel(pot, phi, out)


@njit(cache=True)
def fielded_kernel(pot, phi, out):
    """The fielded sensing on this period's readings ``out`` (see the module): range, rate, dropouts,
    unsensed hitches (NaN: no reading), then the latency."""
    n = phi.shape[0]
    edge = pot.read_range
    for i in range(n):
        if abs(phi[i]) > edge:
            out[i] = np.nan if pot.range_drop else min(max(out[i], -edge), edge)
    k = pot.tick[0]  # this period's number
    pot.tick[0] = k + 1
    taken = k % pot.every == 0
    for i in range(n):
        if not taken or pot.sensed[i] == 0.0:
            out[i] = np.nan
        elif pot.enter_z > -np.inf:  # bursts of missing readings, drawn per reading taken
            z = draw(pot.drops, pot.drops_pos, 1.0)
            if pot.bursting[i] != 0.0:
                pot.bursting[i] = 0.0 if z < pot.leave_z else 1.0
            else:
                pot.bursting[i] = 1.0 if z < pot.enter_z else 0.0
            if pot.bursting[i] != 0.0:
                out[i] = np.nan
    delay_kernel(pot.history, k, out)


def _threshold(p: float) -> float:
    """The standard-normal threshold a draw falls below with probability ``p``."""
    return math.inf if p >= 1.0 else -math.inf if p <= 0.0 else NormalDist().inv_cdf(p)


class Potentiometers:
    """Hitch angle sensors: backlash, compliance, bias, white noise, then ADC quantisation.

    Args:
        params: the error settings.
        trailers: number of potentiometers n.
        rng: the stream of the white noise.
        period_s: time between readings [s] (the compliance's step).
    """

    def __init__(
        self,
        params: SensorParams,
        trailers: int,
        rng: np.random.Generator,
        period_s: float,
        drops_rng: np.random.Generator | None = None,
    ) -> None:
        self.noise = NormalStream(rng)
        self.drops = NormalStream(drops_rng if drops_rng is not None else np.random.default_rng(0))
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
        sensed = params.hitch_sensed or (True,) * trailers
        self.sensed = np.array([1.0 if on else 0.0 for on in sensed])
        self.read_range, self.range_drop = params.hitch_range_rad, params.hitch_range_drop
        self.every = round(1.0 / (params.hitch_rate_hz * period_s)) if params.hitch_rate_hz else 1
        delay = round(params.hitch_latency_s / period_s)
        self.history, self.tick = np.zeros((delay + 1, trailers)), np.zeros(1, np.int64)
        self.dropout = params.hitch_dropout_prob
        self.enter_z = self.leave_z = -math.inf
        if self.dropout > 0.0:  # the Markov chain's stationary share missing: enter / (enter + leave)
            leave = min(1.0, self.every * period_s / params.hitch_dropout_burst_s)
            enter = min(1.0, self.dropout * leave / (1.0 - self.dropout))
            self.enter_z, self.leave_z = _threshold(enter), _threshold(leave)
        self.bursting = np.zeros(trailers)
        self.fielded = bool(
            not np.all(self.sensed)
            or math.isfinite(self.read_range)
            or self.every > 1
            or delay > 0
            or self.dropout > 0.0
        )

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
            fielded=self.fielded,
            sensed=self.sensed,
            read_range=self.read_range,
            range_drop=self.range_drop,
            every=self.every,
            tick=self.tick,
            history=self.history,
            enter_z=self.enter_z,
            leave_z=self.leave_z,
            bursting=self.bursting,
            drops=self.drops.buf,
            drops_pos=self.drops.pos,
        )

    def reserve(self, readings: int) -> None:
        """Draw the white noise of ``readings`` more readings ahead (see :mod:`trailersim.sensors.noise`)."""
        if self.noise_std:
            self.noise.reserve(readings * self.trailers)
        if self.dropout > 0.0:
            self.drops.reserve(readings * self.trailers)

    def measure(self, phi: Sequence[float]) -> list[float]:
        """Measured ``φ_1..φ_n`` [rad] from the true ones."""
        out = np.empty(len(phi))
        self.reserve(1)
        measure_kernel(self.arrays, np.asarray(phi, dtype=float), out)
        return out.tolist()
