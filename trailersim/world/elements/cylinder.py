"""A cylinder standing on the floor (a post, a pillar, a bollard), an obstacle with a disc footprint."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from trailersim.keys import Key
from trailersim.world.elements.base import DISC, Solid, disc_outline


@dataclass(frozen=True, kw_only=True)
class Cylinder:
    """An upright cylinder: centre ``(x, y)`` [m], ``radius_m``, ``height_m``."""

    KEY: ClassVar[str] = "cylinders"
    LABEL: ClassVar[str] = "cylinder"
    OBSTACLE: ClassVar[bool] = True
    DOC: ClassVar[str] = "upright cylinders standing on the floor (posts, pillars, bollards)"
    KEYS: ClassVar[tuple[Key, ...]] = (
        Key(name="world.cylinders[].center", type="point", doc="centre on the floor", unit="m"),
        Key(name="world.cylinders[].radius_m", type="number", doc="radius", unit="m", gt=0.005, le=50.0),
        Key(
            name="world.cylinders[].height_m",
            type="number",
            doc="height",
            default=1.0,
            unit="m",
            gt=0.01,
            le=20.0,
        ),
    )
    check: ClassVar = None

    center: tuple[float, float]
    radius_m: float
    height_m: float

    @classmethod
    def from_table(cls, t: Mapping[str, Any]) -> Cylinder:
        return cls(center=t["center"], radius_m=t["radius_m"], height_m=t["height_m"])

    def anchors(self) -> list[tuple[float, float]]:
        return [self.center]

    @property
    def shape(self) -> tuple[float, ...]:
        return (DISC, self.center[0], self.center[1], self.radius_m, 0.0, 0.0)

    def geom(self) -> dict[str, Any]:
        return {
            "type": "cylinder",
            "size": [self.radius_m, self.height_m / 2],
            "pos": [self.center[0], self.center[1], self.height_m / 2],
        }

    def outline(self) -> np.ndarray:
        return disc_outline(*self.center, self.radius_m)

    def solid(self) -> Solid:
        r, h = self.radius_m, 0.5 * self.height_m
        return Solid("cylinder", (self.center[0], self.center[1], h), (r, r, h), 0.0)
