"""The robot's differential drive: wheel speeds of a command, and the exact unicycle step."""

from __future__ import annotations

import math
from collections.abc import Sequence

from numba import njit


@njit(cache=True)
def wheel_speeds(v0: float, w0: float, wheel_radius_m: float, track_m: float) -> tuple[float, float]:
    """Angular speeds ``(left, right)`` [rad/s] of the driven wheels for ``(v0 [m/s], ω0 [rad/s])``."""
    half = 0.5 * track_m
    return (v0 - w0 * half) / wheel_radius_m, (v0 + w0 * half) / wheel_radius_m


@njit(cache=True)
def unicycle_kernel(x, y, th, v, w, dt):
    """Exact pose ``(x, y, θ)`` after ``dt`` [s] at constant speed ``v`` [m/s] and yaw rate ``w`` [rad/s]."""
    dth = w * dt
    if abs(dth) < 1e-9:
        mid = th + 0.5 * dth
        return x + v * dt * math.cos(mid), y + v * dt * math.sin(mid), th + dth
    r = v / w
    return x + r * (math.sin(th + dth) - math.sin(th)), y - r * (math.cos(th + dth) - math.cos(th)), th + dth


def unicycle_step(pose: Sequence[float], v: float, w: float, dt: float) -> list[float]:
    """Exact pose after ``dt`` [s] at constant speed ``v`` [m/s] and yaw rate ``w`` [rad/s]."""
    x, y, th = pose
    return list(unicycle_kernel(float(x), float(y), float(th), float(v), float(w), float(dt)))
