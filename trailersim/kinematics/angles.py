"""Scalar math for the compiled kernels that must give CPython's bits: ``math.remainder`` (numba has
none), ``math.hypot`` (numba's is libm's, which can differ from CPython's by an ulp: enough, through a
gain schedule's bins or an ADC, to change a run) and ``x**2`` (CPython's is libm's ``pow``, not always
the rounded ``x * x`` that numba makes of it)."""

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


@njit(cache=True)
def _split_product(x, y):
    """``(x·y, error)``: the product and its exact rounding error (Dekker's product, Veltkamp's split)."""
    z = x * y
    c = 134217729.0  # 2**27 + 1
    t = c * x
    xh = t - (t - x)
    xl = x - xh
    t = c * y
    yh = t - (t - y)
    yl = y - yh
    return z, ((xh * yh - z) + xh * yl + xl * yh) + xl * yl


@njit(cache=True)
def hypot(x, y):
    """``sqrt(x² + y²)`` exactly as CPython's :func:`math.hypot` (its ``vector_norm`` for two values)."""
    x, y = abs(x), abs(y)
    if math.isinf(x) or math.isinf(y):
        return math.inf
    if math.isnan(x) or math.isnan(y):
        return math.nan
    biggest = max(x, y)
    if biggest == 0.0:
        return biggest
    _, max_e = math.frexp(biggest)
    if max_e < -1023:  # subnormal: scale up first
        return 2.2250738585072014e-308 * hypot(x / 2.2250738585072014e-308, y / 2.2250738585072014e-308)
    scale = math.ldexp(1.0, -max_e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (x, y):
        v *= scale  # lossless scaling
        hi, lo = _split_product(v, v)  # lossless squaring
        total = csum + hi  # lossless addition (|csum| >= |hi|)
        frac2 += (csum - total) + hi
        csum = total
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _split_product(-h, h)
    total = csum + hi
    frac2 += (csum - total) + hi
    csum = total
    frac1 += lo
    v = csum - 1.0 + (frac1 + frac2)
    h += v / (2.0 * h)  # differential correction
    return h / scale


@njit(cache=True)
def square(x):
    """``x**2`` as CPython computes it: libm's ``pow(x, 2.0)`` (the exponent is kept from the compiler,
    which would turn it into ``x * x``; the two differ by an ulp about once in a thousand)."""
    if not math.isfinite(x):
        return x * x
    return math.pow(x, 2.0 + 0.0 * x)
