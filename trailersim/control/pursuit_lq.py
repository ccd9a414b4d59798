"""Pure pursuit on the last trailer, LQ stabilisation of the hitch angles: ``kind = "pursuit_lq"``.

After N. Evestedt, O. Ljungqvist and D. Axehill, "Path tracking and
stabilization for a reversing general 2-trailer configuration using a cascaded
control approach", IEEE Intelligent Vehicles Symposium (IV), 2016. The cascade
has two loops:

- **outer, pure pursuit** on the last trailer: the circle through the trailer,
  tangent to its direction of travel, that reaches a point a look-ahead
  distance ahead on the path gives the curvature the last trailer should
  drive, and with it the equilibrium (steady-state) hitch angles as the
  reference of the inner loop;
- **inner, LQ** on the linearised hitch-angle dynamics around that
  equilibrium, with the equilibrium input as feedforward:
  ``u = u*(κ) − K(κ) (φ − φ*(κ))``.

Here the vehicle is this package's, for any n and ``R_i, F_i`` (off-axle,
backward); the input is the robot's yaw rate per unit speed. The paper's pure
pursuit steers the trailer's axle; this one steers the framework's tracked
point ``h`` (``L`` behind the axle), so that in the steady state ``h`` and not
the axle runs on the path: with the axle at the origin of the trailer's travel
frame (x along its direction of travel) and the goal ``(g_x, g_y)``, the circle
of the axle whose point ``h`` passes through the goal has curvature::

    κ_n = 2 g_y / (g_x² + g_y² − L²)

(``L = 0`` is the classical ``2 sin α / ℓ``). The tracked point then runs on the
concentric circle of radius ``sqrt(1/κ_n² + L²)``, whose equilibrium
(:func:`trailersim.control.linear.equilibrium`) the inner loop holds. The
curvature is capped where the equilibrium hitch angles would reach 90 % of
``limits.hitch_max_rad``. The speed is governed by
:class:`trailersim.control.linear.SpeedGovernor`.

Assumptions: backward motion, off-axle hitching (every ``R_0..R_{n−1} > 0``), an
inner loop faster than the outer one (a look-ahead long against the links).
"""

from __future__ import annotations

import math

from trailersim.control.linear import (
    FootPoint,
    GainSchedule,
    SpeedGovernor,
    equilibrium,
    hitch_feedback,
    max_curvature,
)
from trailersim.control.protocol import Context, Observation, Proposal
from trailersim.kinematics.chain import Vehicle, axle_positions, headings_from_hitch
from trailersim.kinematics.limits import Limits
from trailersim.kinematics.paths import Path

HITCH_MARGIN = 0.9  # the pursued curvature keeps the steady hitch angles within this share of the limit


class PursuitLQController:
    """Pure pursuit of the tracked point on the last trailer, cascaded with LQ on the hitch angles.

    Args:
        vehicle: link geometry (off-axle).
        limits: input limits (``hitch_max_rad`` caps the pursuit's curvature).
        path: the tracked point's path.
        link_m: ``L`` [m] from the last axle to the tracked point.
        lookahead_m: look-ahead distance along the path from the tracked point's foot point [m].
        hitch_weight: ``Q = hitch_weight · I`` on ``φ − φ*`` [1/rad²].
        input_weight: ``r`` for ``ω0`` per unit speed [m²].
        speed_gain: along-track feedback [1/s].
    """

    def __init__(
        self,
        vehicle: Vehicle,
        limits: Limits,
        path: Path,
        *,
        link_m: float,
        lookahead_m: float,
        hitch_weight: float,
        input_weight: float,
        speed_gain: float,
    ) -> None:
        vehicle.require_input_map()
        self.vehicle, self.path, self.link_m = vehicle, path, link_m
        self.lookahead_m = lookahead_m
        weights = (0.0, 0.0, *(hitch_weight,) * vehicle.trailers)
        self.gains = GainSchedule(vehicle, link_m, weights, input_weight, slice(2, None), step=0.01)
        self.governor = SpeedGovernor(limits, speed_gain)
        self.max_curvature = max_curvature(vehicle, link_m, HITCH_MARGIN * limits.hitch_max_rad)
        self.foot = FootPoint(path)

    def pursuit_curvature(self, axle: tuple[float, float], travel: float, goal: tuple[float, float]) -> float:
        """The curvature of the tracked point's circle that reaches ``goal`` [1/m], capped."""
        c, s = math.cos(travel), math.sin(travel)
        dx, dy = goal[0] - axle[0], goal[1] - axle[1]
        gx, gy = dx * c + dy * s, -dx * s + dy * c
        denominator = gx * gx + gy * gy - self.link_m**2
        if denominator <= 1e-9:  # the goal is behind the tracked point: turn as hard as allowed
            return math.copysign(self.max_curvature, gy)
        axle_curvature = 2.0 * gy / denominator
        if axle_curvature == 0.0:
            return 0.0
        curvature = math.copysign(1.0 / math.hypot(1.0 / axle_curvature, self.link_m), axle_curvature)
        return max(-self.max_curvature, min(self.max_curvature, curvature))

    def step(self, obs: Observation) -> Proposal:
        """The command: the equilibrium input of the pursued curvature minus the LQ hitch feedback."""
        x0, y0, theta0 = obs.pose
        phi = obs.hitch
        thetas = headings_from_hitch(theta0, phi)
        axle = axle_positions(self.vehicle, x0, y0, thetas)[-1]
        travel = thetas[-1] + math.pi  # reversing: the trailer moves against its heading
        h = (axle[0] + self.link_m * math.cos(travel), axle[1] + self.link_m * math.sin(travel))
        s, _, _, _ = self.foot.locate(h, obs.ref_s)
        gx, gy, _, _ = self.path.evaluate(s + self.lookahead_m)
        curvature = self.pursuit_curvature(axle, travel, (gx, gy))
        eq = equilibrium(self.vehicle, curvature, self.link_m)
        feedback = hitch_feedback(self.gains.gain(curvature), phi, eq)
        return self.governor.propose(eq, feedback, obs.ref_s - s, obs.ref_speed_bounds)


def make(context: Context) -> PursuitLQController:
    """The factory of ``kind = "pursuit_lq"`` (its keys: see ``docs/scenario.md``)."""
    p = context.params
    return PursuitLQController(
        context.vehicle,
        context.limits,
        context.path,
        link_m=context.point_link_m,
        lookahead_m=p["lookahead_m"],
        hitch_weight=p["hitch_weight"],
        input_weight=p["input_weight"],
        speed_gain=p["speed_gain"],
    )
