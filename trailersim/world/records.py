"""The world's elements and the bodies' footprints as small declarative records.

Every element is a type, a pose in the floor plane and its sizes, in metres and radians; the
scenario loader builds them once from ``[world]`` (validated there), and both engines read the same
records: the physics engine builds MuJoCo geometry from them, the kinematic engine checks the walls and
boxes against the footprints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, kw_only=True)
class Wall:
    """A wall from ``start`` to ``end`` [m] (its centre line), ``thickness_m`` wide, ``height_m`` high."""

    start: tuple[float, float]
    end: tuple[float, float]
    thickness_m: float
    height_m: float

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


@dataclass(frozen=True, kw_only=True)
class Box:
    """A fixed box: centre ``(x, y)`` [m], full ``size`` ``(sx, sy, sz)`` [m], ``yaw_rad`` about z."""

    center: tuple[float, float]
    size: tuple[float, float, float]
    yaw_rad: float

    @property
    def rectangle(self) -> tuple[float, float, float, float, float]:
        """``(cx, cy, half_length, half_width, yaw)`` of its footprint."""
        return self.center[0], self.center[1], 0.5 * self.size[0], 0.5 * self.size[1], self.yaw_rad


@dataclass(frozen=True, kw_only=True)
class Ramp:
    """An inclined plane: centre ``(x, y)``, full ``size`` ``(length, width)`` [m], rising by ``rise_m`` along
    its own +x (turned by ``yaw_rad``): its low edge is flush with the floor, its high edge a step down."""

    center: tuple[float, float]
    size: tuple[float, float]
    yaw_rad: float
    rise_m: float

    @property
    def angle_rad(self) -> float:
        """Its slope [rad]."""
        return math.atan2(self.rise_m, self.size[0])


@dataclass(frozen=True, kw_only=True)
class Bump:
    """A sill lying across the way: a box ``length_m`` long (along its own x, turned by ``yaw_rad``),
    ``width_m`` wide and ``height_m`` high on the floor, centred at ``(x, y)``."""

    center: tuple[float, float]
    length_m: float
    width_m: float
    height_m: float
    yaw_rad: float


@dataclass(frozen=True, kw_only=True)
class HeightField:
    """Uneven ground: heights [m] on a regular grid centred at ``center``.

    Attributes:
        center: centre of the grid ``(x, y)`` [m].
        resolution_m: grid spacing [m].
        heights: ``z`` [m], shape ``(rows, cols)``: row ``i`` at ``y = center_y − size_y/2 + i·res``,
            column ``j`` at ``x = center_x − size_x/2 + j·res``; its minimum is 0 (the floor's level).
        source: how it was made (``"ISO 8608 class B, seed 0"`` or the file's name).
    """

    center: tuple[float, float]
    resolution_m: float
    heights: np.ndarray = field(repr=False, compare=False)
    source: str
    digest: str  # a hash of the heights: equal digests, equal fields

    @property
    def size(self) -> tuple[float, float]:
        """Its extent ``(size_x, size_y)`` [m]."""
        rows, cols = self.heights.shape
        return (cols - 1) * self.resolution_m, (rows - 1) * self.resolution_m


@dataclass(frozen=True, kw_only=True)
class World:
    """Everything on the floor (all empty: the flat, empty floor of version 0.2)."""

    walls: tuple[Wall, ...] = ()
    boxes: tuple[Box, ...] = ()
    ramps: tuple[Ramp, ...] = ()
    bumps: tuple[Bump, ...] = ()
    heightfield: HeightField | None = None

    @property
    def obstacles(self) -> list[tuple[str, tuple[float, float, float, float, float]]]:
        """The walls and boxes, each with its name (``"wall 1"``, ``"box 2"``) and footprint rectangle."""
        return [(f"wall {i}", w.rectangle) for i, w in enumerate(self.walls, 1)] + [
            (f"box {i}", b.rectangle) for i, b in enumerate(self.boxes, 1)
        ]

    @property
    def has_elevation(self) -> bool:
        """Whether anything lifts the wheels: ramps, bumps or a height field."""
        return bool(self.ramps or self.bumps or self.heightfield is not None)

    @property
    def empty(self) -> bool:
        return not (self.walls or self.boxes or self.has_elevation)


@dataclass(frozen=True, kw_only=True)
class Footprint:
    """A body's rectangle on the floor, on its axle: ``width_m``, ``front_m`` (axle to front edge) and
    ``rear_m`` (axle to rear edge) [m]."""

    width_m: float
    front_m: float
    rear_m: float


def footprint_array(footprints: tuple[Footprint, ...]) -> np.ndarray:
    """The footprints as the kernels take them: shape ``(n + 1, 3)``, rows ``(width, front, rear)``."""
    return np.array([[f.width_m, f.front_m, f.rear_m] for f in footprints], dtype=float).reshape(-1, 3)


def obstacle_array(world: World) -> np.ndarray:
    """The walls' and boxes' rectangles, shape ``(m, 5)``: ``(cx, cy, half_length, half_width, yaw)``."""
    return np.array([r for _, r in world.obstacles], dtype=float).reshape(-1, 5)
