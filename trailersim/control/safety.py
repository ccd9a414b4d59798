"""The last safety layer: one common scale for the speed limits, then the rate limits.

Whatever a controller proposes passes here before the plant. The common scale
keeps the proposal's curvature ``ω0 / v0``; the rate limits bound the change
from the last command (the robot starts at rest).
"""

from __future__ import annotations

import math
from typing import NamedTuple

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


class SafetyLayer:
    """Speed scaling and rate limiting of ``(v0, ω0)`` proposals.

    Args:
        limits: the input limits.
        period_s: control period [s] (the rate limits allow this much change per step).
    """

    def __init__(self, limits: Limits, period_s: float) -> None:
        self.limits = limits
        self._dv = limits.dv_max_mps2 * period_s
        self._dw = limits.dw_max_radps2 * period_s
        self.last = (0.0, 0.0)  # the robot starts at rest

    def apply(self, v: float, w: float) -> Limited:
        """The command for a proposal ``(v [m/s], w [rad/s])``; it becomes :attr:`last`."""
        lim = self.limits
        pv, pw = self.last
        dv, dw = self._dv, self._dw
        scale = min(
            1.0,
            lim.v_max_mps / abs(v) if v else math.inf,
            lim.w_max_radps / abs(w) if w else math.inf,
        )
        vs, ws = v * scale, w * scale
        v_cmd = min(max(vs, pv - dv), pv + dv)
        w_cmd = min(max(ws, pw - dw), pw + dw)
        saturated = abs(v_cmd - v) > 1e-12 or abs(w_cmd - w) > 1e-12
        speed_limited = abs(vs - v) > 1e-12 or abs(ws - w) > 1e-12
        rate_limited = abs(v_cmd - vs) > 1e-12 or abs(w_cmd - ws) > 1e-12
        self.last = (v_cmd, w_cmd)
        return Limited(v_cmd, w_cmd, saturated, speed_limited, rate_limited)
