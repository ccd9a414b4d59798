"""The last safety layer: one common scale for the speed limits, then the rate limits.

Whatever a controller proposes passes here before the plant. The common scale
keeps the proposal's curvature ``ω0 / v0``; the rate limits bound the change
from the last command (the robot starts at rest).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from trailersim.kinematics.limits import Limits


class Limited(NamedTuple):
    """A command after the safety layer.

    Attributes:
        v0, w0: robot speed [m/s] and yaw rate [rad/s] to apply.
        saturated: the safety layer changed the proposal (by more than 1e-12).
        speed_limited: the common scale cut the proposal to the speed limits.
        rate_limited: a rate limit then bound ``v0`` or ``ω0``.
    """

    v0: float
    w0: float
    saturated: bool
    speed_limited: bool
    rate_limited: bool


class SafetyFace(NamedTuple):
    """The safety layer's settings and state, as the compiled loop reads them (by name).

    Attributes:
        v_max, w_max: the speed limits [m/s, rad/s].
        dv, dw: the changes allowed per period [m/s, rad/s].
        last: the last command ``(v0, ω0)``, shape ``(2,)`` (state; the robot starts at rest).
    """

    v_max: float
    w_max: float
    dv: float
    dw: float
    last: np.ndarray


@njit(cache=True, inline="always")
def limit_kernel(safety, v, w):
    """The safety layer on a proposal ``(v, w)``: ``(v0, ω0, saturated, speed_limited, rate_limited)``.

    ``safety`` is a :class:`SafetyFace`; its ``last`` command is replaced by this one.
    """
    last = safety.last
    pv, pw = last[0], last[1]
    scale = min(1.0, safety.v_max / abs(v) if v else math.inf, safety.w_max / abs(w) if w else math.inf)
    vs, ws = v * scale, w * scale
    v_cmd = min(max(vs, pv - safety.dv), pv + safety.dv)
    w_cmd = min(max(ws, pw - safety.dw), pw + safety.dw)
    saturated = abs(v_cmd - v) > 1e-12 or abs(w_cmd - w) > 1e-12
    speed_limited = abs(vs - v) > 1e-12 or abs(ws - w) > 1e-12
    rate_limited = abs(v_cmd - vs) > 1e-12 or abs(w_cmd - ws) > 1e-12
    last[0], last[1] = v_cmd, w_cmd
    return v_cmd, w_cmd, saturated, speed_limited, rate_limited


class SafetyLayer:
    """Speed scaling and rate limiting of ``(v0, ω0)`` proposals.

    Args:
        limits: the input limits.
        period_s: control period [s] (the rate limits allow this much change per step).

    Attributes:
        state: the last command ``(v0, ω0)``, shape ``(2,)`` (the robot starts at rest).
    """

    def __init__(self, limits: Limits, period_s: float) -> None:
        self.limits = limits
        self.period_s = period_s
        self.state = np.zeros(2)

    @property
    def arrays(self) -> SafetyFace:
        """The settings and state for the compiled loop (``last`` is this object's :attr:`state`)."""
        lim, dt = self.limits, self.period_s
        return SafetyFace(
            lim.v_max_mps, lim.w_max_radps, lim.dv_max_mps2 * dt, lim.dw_max_radps2 * dt, self.state
        )

    @property
    def last(self) -> tuple[float, float]:
        """The last command ``(v0, ω0)``."""
        return float(self.state[0]), float(self.state[1])

    def apply(self, v: float, w: float) -> Limited:
        """The command for a proposal ``(v [m/s], w [rad/s])``; it becomes :attr:`last`."""
        return Limited(*limit_kernel(self.arrays, float(v), float(w)))
