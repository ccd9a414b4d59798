"""A user's controller for trailersim: pure pursuit on the last trailer, then the input map.

Reversing, the last trailer is the vehicle that is steered: its axle chases a
point ``lookahead_m`` ahead along the path of the framework's reference, with
the pure-pursuit curvature ``κ = 2 sin α / ℓ`` (``α``: the angle from the
trailer's direction of travel to the lookahead point, ``ℓ``: its distance).
The trailer's ``(v_n, ω_n) = (−V, V κ)`` at the reference speed ``V`` then go
through the recursive input map to the robot's ``(v0, ω0)``. The safety layer
keeps the result inside the limits, as for any controller.

Use it from a scenario file in this folder (or give the path relative to the
scenario's folder)::

    [controller]
    kind = "pure_pursuit.py:make"
    lookahead_m = 1.0
"""

from __future__ import annotations

import math

from trailersim.control.protocol import Context, Observation
from trailersim.kinematics.chain import axle_positions, headings_from_hitch, input_map


class PurePursuit:
    """Pure pursuit of the path by the last trailer's axle, reversing."""

    def __init__(self, context: Context, lookahead_m: float) -> None:
        self.vehicle = context.vehicle
        self.path = context.path
        self.lookahead_m = lookahead_m

    def step(self, obs: Observation) -> tuple[float, float]:
        x0, y0, theta0 = obs.pose
        thetas = headings_from_hitch(theta0, obs.hitch)
        ax, ay = axle_positions(self.vehicle, x0, y0, thetas)[-1]
        gx, gy, _, _ = self.path.evaluate(obs.ref_s + self.lookahead_m)
        travel = thetas[-1] + math.pi  # reversing: the trailer moves against its heading
        dx, dy = gx - ax, gy - ay
        alpha = math.atan2(dy, dx) - travel
        distance = max(math.hypot(dx, dy), 1e-6)
        curvature = 2.0 * math.sin(alpha) / distance
        speed = obs.ref_speed_bounds[1]  # the planned reference speed
        return input_map(self.vehicle, obs.hitch, -speed, speed * curvature)


def make(context: Context) -> PurePursuit:
    """The factory trailersim calls: ``[controller] lookahead_m`` (default 1.0 m), backward only."""
    if not context.backward:
        raise ValueError("pure_pursuit drives backward only (controller.direction = 'backward')")
    extra = set(context.params) - {"lookahead_m"}
    if extra:
        raise ValueError(f"unknown key(s) {sorted(extra)}: pure_pursuit takes lookahead_m")
    lookahead = float(context.params.get("lookahead_m", 1.0))
    if not lookahead > 0:
        raise ValueError(f"lookahead_m must be > 0, got {lookahead}")
    return PurePursuit(context, lookahead)
