"""A wall: a straight slab from one point to another, an obstacle."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from trailersim.keys import Key, Values
from trailersim.world.elements.base import RECT, Solid, rectangle_outline

MIN_LENGTH_M = 0.005  # [m] a wall's least length (as its least thickness): shorter, its direction is noise


def _nonzero(walls: list, values: Values) -> str | None:
    for i, w in enumerate(walls):
        length = math.dist(w["from"], w["to"])
        if w["from"] == w["to"]:
            return f"walls of non-zero length: wall {i} goes from {list(w['from'])} to the same point"
        if not length >= MIN_LENGTH_M:
            return (
                f"walls of non-zero length, at least {MIN_LENGTH_M:g} m: wall {i} from {list(w['from'])} to "
                f"{list(w['to'])} is {length:.3g} m long"
            )
    return None


@dataclass(frozen=True, kw_only=True)
class Wall:
    """A wall from ``start`` to ``end`` [m] (its centre line), ``thickness_m`` wide, ``height_m`` high."""

    KEY: ClassVar[str] = "walls"
    LABEL: ClassVar[str] = "wall"
    OBSTACLE: ClassVar[bool] = True
    DOC: ClassVar[str] = "walls, each from its centre line's start to its end"
    KEYS: ClassVar[tuple[Key, ...]] = (
        Key(name="world.walls[].from", type="point", doc="start of the wall's centre line", unit="m"),
        Key(name="world.walls[].to", type="point", doc="end of the wall's centre line", unit="m"),
        Key(
            name="world.walls[].thickness_m",
            type="number",
            doc="thickness",
            default=0.1,
            unit="m",
            gt=0.005,
            le=10.0,
        ),
        Key(
            name="world.walls[].height_m",
            type="number",
            doc="height",
            default=1.0,
            unit="m",
            gt=0.01,
            le=20.0,
        ),
    )
    check: ClassVar = staticmethod(_nonzero)

    start: tuple[float, float]
    end: tuple[float, float]
    thickness_m: float
    height_m: float

    @classmethod
    def from_table(cls, t: Mapping[str, Any]) -> Wall:
        return cls(start=t["from"], end=t["to"], thickness_m=t["thickness_m"], height_m=t["height_m"])

    def anchors(self) -> list[tuple[float, float]]:
        return [self.start, self.end]

    @property
    def rectangle(self) -> tuple[float, float, float, float, float]:
        """``(cx, cy, half_length, half_width, yaw)`` of its footprint [m, m, m, m, rad]."""
        (x0, y0), (x1, y1) = self.start, self.end
        length = math.hypot(x1 - x0, y1 - y0)
        return (
            0.5 * (x0 + x1),
            0.5 * (y0 + y1),
            0.5 * length,
            0.5 * self.thickness_m,
            math.atan2(y1 - y0, x1 - x0),
        )

    @property
    def shape(self) -> tuple[float, ...]:
        return (RECT, *self.rectangle)

    def geom(self) -> dict[str, Any]:
        cx, cy, hl, hw, yaw = self.rectangle
        return {
            "type": "box",
            "size": [hl, hw, self.height_m / 2],
            "pos": [cx, cy, self.height_m / 2],
            "euler": [0.0, 0.0, yaw],
        }

    def outline(self) -> np.ndarray:
        return rectangle_outline(*self.rectangle)

    def solid(self) -> Solid:
        cx, cy, hl, hw, yaw = self.rectangle
        h = 0.5 * self.height_m
        return Solid("box", (cx, cy, h), (hl, hw, h), yaw)
