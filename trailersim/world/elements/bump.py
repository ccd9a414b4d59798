"""A sill (a door threshold): a low box lying across the way, ground that lifts the wheels."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from trailersim.keys import Key
from trailersim.world.elements.base import Solid, rectangle_outline, yaw_key


@dataclass(frozen=True, kw_only=True)
class Bump:
    """A sill lying across the way: a box ``length_m`` long (along its own x, turned by ``yaw_rad``),
    ``width_m`` wide and ``height_m`` high on the floor, centred at ``(x, y)``."""

    KEY: ClassVar[str] = "bumps"
    LABEL: ClassVar[str] = "bump"
    OBSTACLE: ClassVar[bool] = False
    DOC: ClassVar[str] = "sills (door thresholds) lying across the way: boxes on the floor"
    KEYS: ClassVar[tuple[Key, ...]] = (
        Key(name="world.bumps[].center", type="point", doc="centre on the floor", unit="m"),
        Key(
            name="world.bumps[].length_m",
            type="number",
            doc="length (along its own x)",
            unit="m",
            gt=0.01,
            le=100.0,
        ),
        Key(name="world.bumps[].width_m", type="number", doc="width across it", unit="m", gt=0.005, le=10.0),
        Key(name="world.bumps[].height_m", type="number", doc="height", unit="m", gt=0.001, le=0.3),
        yaw_key("bumps"),
    )
    check: ClassVar = None

    center: tuple[float, float]
    length_m: float
    width_m: float
    height_m: float
    yaw_rad: float

    @classmethod
    def from_table(cls, t: Mapping[str, Any]) -> Bump:
        return cls(
            center=t["center"],
            length_m=t["length_m"],
            width_m=t["width_m"],
            height_m=t["height_m"],
            yaw_rad=t["yaw_rad"],
        )

    def anchors(self) -> list[tuple[float, float]]:
        return [self.center]

    def geom(self) -> dict[str, Any]:
        return {
            "type": "box",
            "size": [self.length_m / 2, self.width_m / 2, self.height_m / 2],
            "pos": [self.center[0], self.center[1], self.height_m / 2],
            "euler": [0.0, 0.0, self.yaw_rad],
        }

    def outline(self) -> np.ndarray:
        return rectangle_outline(*self.center, self.length_m / 2, self.width_m / 2, self.yaw_rad)

    def solid(self) -> Solid:
        h = 0.5 * self.height_m
        return Solid("box", (*self.center, h), (0.5 * self.length_m, 0.5 * self.width_m, h), self.yaw_rad)
