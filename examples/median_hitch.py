"""A user's hitch-angle estimator for trailersim: the median of the last readings of each potentiometer.

A running median throws away a spike that a mean would smear, at the price of
a lag of about half its window: ``WINDOW`` readings at the control rate. It
knows nothing of the chain (compare the built-in ``observer`` and ``kalman``,
which predict with it), so it is a baseline a user can beat.

Use it from a scenario file in this folder::

    [estimator]
    hitch = "median_hitch.py:make"
"""

from __future__ import annotations

import statistics
from collections import deque

from trailersim.control.protocol import Context, EstimatorObservation

WINDOW = 9  # readings in the median (90 ms at 100 Hz)


class MedianHitch:
    """Each hitch angle's estimate is the median of its last :data:`WINDOW` readings."""

    def __init__(self, trailers: int, window: int = WINDOW) -> None:
        self.history = [deque(maxlen=window) for _ in range(trailers)]

    def step(self, obs: EstimatorObservation) -> list[float]:
        for past, reading in zip(self.history, obs.hitch_meas, strict=True):
            past.append(reading)
        return [statistics.median(past) for past in self.history]


def make(context: Context) -> MedianHitch:
    """The factory trailersim calls with the controllers' context."""
    return MedianHitch(context.vehicle.trailers)
