"""A ramp: an inclined plane climbing from the floor, ground that lifts the wheels."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from trailersim.keys import Key, Values
from trailersim.world.elements.base import Solid, rectangle_outline, yaw_key

MAX_GRADE = 0.25  # rise over length: 1:4 (14°), steeper than any wheelchair or service ramp
THICKNESS_M = 0.05  # [m] of the tilted box under a ramp's surface in the model


def _gentle(ramps: list, values: Values) -> str | None:
    for i, r in enumerate(ramps):
        grade = r["rise_m"] / r["size"][0]
        if grade > MAX_GRADE:
            return (
                f"ramps of grade rise_m / size[0] <= {MAX_GRADE:g} (1:{1 / MAX_GRADE:g}): ramp {i} climbs "
                f"{grade:.3g}"
            )
    return None


def _yaw_then_pitch(yaw: float, pitch: float) -> list[float]:
    """The quaternion ``(w, x, y, z)`` of a pitch about y, then a yaw about the world's z."""
    cz, sz, cy, sy = math.cos(yaw / 2), math.sin(yaw / 2), math.cos(pitch / 2), math.sin(pitch / 2)
    return [cz * cy, -sz * sy, cz * sy, sz * cy]


@dataclass(frozen=True, kw_only=True)
class Ramp:
    """An inclined plane: centre ``(x, y)``, full ``size`` ``(length, width)`` [m], rising by ``rise_m`` along
    its own +x (turned by ``yaw_rad``): its low edge is flush with the floor, its high edge a step down.

    In the model it is a box tilted by its slope whose top face rises from the floor at its low edge to
    ``rise_m`` at its high edge (the rest of the box is under the floor)."""

    KEY: ClassVar[str] = "ramps"
    LABEL: ClassVar[str] = "ramp"
    OBSTACLE: ClassVar[bool] = False
    DOC: ClassVar[str] = f"inclined planes climbing along their own +x, at most 1:{1 / MAX_GRADE:g}"
    KEYS: ClassVar[tuple[Key, ...]] = (
        Key(name="world.ramps[].center", type="point", doc="centre on the floor", unit="m"),
        Key(
            name="world.ramps[].size",
            type="numbers",
            count="2",
            doc="full length (along its climb) and width",
            unit="m",
            gt=0.05,
            le=100.0,
        ),
        yaw_key("ramps", "heading of its climb"),
        Key(
            name="world.ramps[].rise_m",
            type="number",
            doc="height of its high edge",
            unit="m",
            gt=0.0,
            le=5.0,
        ),
    )
    check: ClassVar = staticmethod(_gentle)

    center: tuple[float, float]
    size: tuple[float, float]
    yaw_rad: float
    rise_m: float

    @classmethod
    def from_table(cls, t: Mapping[str, Any]) -> Ramp:
        return cls(center=t["center"], size=t["size"], yaw_rad=t["yaw_rad"], rise_m=t["rise_m"])

    def anchors(self) -> list[tuple[float, float]]:
        return [self.center]

    @property
    def angle_rad(self) -> float:
        """Its slope [rad]."""
        return math.atan2(self.rise_m, self.size[0])

    @property
    def height_m(self) -> float:
        return self.rise_m

    def geom(self) -> dict[str, Any]:
        a, (length, width) = self.angle_rad, self.size
        half = 0.5 * math.hypot(length, self.rise_m)  # the top face's half length along the slope
        # the top face's centre is at (0, 0, rise/2) in the ramp's frame; the box's centre lies under it
        dz, dx = -THICKNESS_M / 2 * math.cos(a), THICKNESS_M / 2 * math.sin(a)
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return {
            "type": "box",
            "size": [half, width / 2, THICKNESS_M / 2],
            "pos": [self.center[0] + c * dx, self.center[1] + s * dx, self.rise_m / 2 + dz],
            "quat": _yaw_then_pitch(self.yaw_rad, -a),
        }

    def outline(self) -> np.ndarray:
        return rectangle_outline(*self.center, self.size[0] / 2, self.size[1] / 2, self.yaw_rad)

    def solid(self) -> Solid:
        h = 0.5 * self.rise_m
        return Solid("box", (*self.center, h), (0.5 * self.size[0], 0.5 * self.size[1], h), self.yaw_rad)
