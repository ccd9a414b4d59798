"""Angle arithmetic for the compiled kernels (numba has no ``math.remainder``)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def remainder(x, y):
    """IEEE 754 remainder of ``x`` by ``y``, exactly as :func:`math.remainder` (CPython's algorithm)."""
    if not (math.isfinite(x) and math.isfinite(y)) or y == 0.0:
        return math.nan if not math.isnan(x) else x
    absx, absy = abs(x), abs(y)
    m = np.fmod(absx, absy)
    c = absy - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:  # half-way: the even multiple wins
        r = m - 2.0 * np.fmod(0.5 * (absx - m), absy)
    return math.copysign(1.0, x) * r


@njit(cache=True)
def wrap_pi(angle):
    """``angle`` [rad] in ``[−π, π]`` (:func:`remainder` by ``2π``)."""
    return remainder(angle, 2.0 * math.pi)
