"""A box standing on the floor, an obstacle."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from trailersim.keys import Key
from trailersim.world.elements.base import RECT, Solid, rectangle_outline, yaw_key


@dataclass(frozen=True, kw_only=True)
class Box:
    """A fixed box: centre ``(x, y)`` [m], full ``size`` ``(sx, sy, sz)`` [m], ``yaw_rad`` about z."""

    KEY: ClassVar[str] = "boxes"
    LABEL: ClassVar[str] = "box"
    OBSTACLE: ClassVar[bool] = True
    DOC: ClassVar[str] = "fixed boxes standing on the floor"
    KEYS: ClassVar[tuple[Key, ...]] = (
        Key(name="world.boxes[].center", type="point", doc="centre on the floor", unit="m"),
        Key(
            name="world.boxes[].size",
            type="numbers",
            count="3",
            doc="full size (x, y, z)",
            unit="m",
            gt=0.005,
            le=100.0,
        ),
        yaw_key("boxes"),
    )
    check: ClassVar = None

    center: tuple[float, float]
    size: tuple[float, float, float]
    yaw_rad: float

    @classmethod
    def from_table(cls, t: Mapping[str, Any]) -> Box:
        return cls(center=t["center"], size=t["size"], yaw_rad=t["yaw_rad"])

    def anchors(self) -> list[tuple[float, float]]:
        return [self.center]

    @property
    def rectangle(self) -> tuple[float, float, float, float, float]:
        """``(cx, cy, half_length, half_width, yaw)`` of its footprint."""
        return self.center[0], self.center[1], 0.5 * self.size[0], 0.5 * self.size[1], self.yaw_rad

    @property
    def shape(self) -> tuple[float, ...]:
        return (RECT, *self.rectangle)

    @property
    def height_m(self) -> float:
        return self.size[2]

    def geom(self) -> dict[str, Any]:
        return {
            "type": "box",
            "size": [s / 2 for s in self.size],
            "pos": [self.center[0], self.center[1], self.size[2] / 2],
            "euler": [0.0, 0.0, self.yaw_rad],
        }

    def outline(self) -> np.ndarray:
        return rectangle_outline(*self.rectangle)

    def solid(self) -> Solid:
        cx, cy, hl, hw, yaw = self.rectangle
        h = 0.5 * self.size[2]
        return Solid("box", (cx, cy, h), (hl, hw, h), yaw)
