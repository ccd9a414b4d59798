"""Where a run starts: the train placed with its controlled point on the path's start.

Both engines, the scenario loader's start-overlap check and the environment
start a run here, so it is one function below all of them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from trailersim.kinematics.chain import Vehicle, train_from_point
from trailersim.kinematics.paths import Path


def start_configuration(
    path: Path,
    vehicle: Vehicle,
    *,
    lateral_offset_m: float,
    heading_offset_rad: float,
    hitch_rad: Sequence[float],
    link_m: float,
    backward: bool,
) -> list[float]:
    """``q0 = (x0, y0, θ0..θn)``: the controlled point at the path start, ``lateral_offset_m`` [m] left of it.

    The leading body (backward: the last trailer, whose rear faces the travel
    direction; forward: the robot) is aligned with the path tangent plus
    ``heading_offset_rad`` [rad]; the others follow through ``hitch_rad`` (``φ_1..φ_n`` [rad]).
    """
    x, y, psi, _ = path.evaluate(0.0)
    point = (x - lateral_offset_m * math.sin(psi), y + lateral_offset_m * math.cos(psi))
    heading = psi + (math.pi if backward else 0.0) + heading_offset_rad
    return train_from_point(vehicle, point, heading, hitch_rad, link_m, backward)
