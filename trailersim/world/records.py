"""The world and the bodies' footprints as small declarative records.

A :class:`World` holds the elements (each a type, a pose in the floor plane and its sizes, in metres and
radians: :mod:`trailersim.world.elements`, one module per type) and the height field; the scenario
loader builds it once from ``[world]`` (validated there), and both engines read the same records: the
physics engine builds MuJoCo geometry from them, the kinematic engine checks the obstacles against the
footprints.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from trailersim.world.elements import OBSTACLE_TYPES, ElementType
from trailersim.world.elements.base import SHAPE_WIDTH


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
    """Everything on the floor (all empty: the flat, empty floor of version 0.2).

    Attributes:
        elements: the walls, boxes, cylinders, ramps and sills, in the order of
            :data:`~trailersim.world.elements.ELEMENT_TYPES` (each type's in its list's order).
        heightfield: uneven ground, or None.
    """

    elements: tuple[ElementType, ...] = ()
    heightfield: HeightField | None = None

    def of(self, kind: type) -> tuple:
        """The elements of one type (``world.of(Wall)``), in their list's order."""
        return tuple(e for e in self.elements if type(e) is kind)

    @property
    def obstacles(self) -> list[tuple[str, ElementType]]:
        """The obstacles, each with its name (``"wall 1"``, ``"box 2"``): the walls, then the boxes, then the
        cylinders (the order of the kinematic engine's obstacle rows and the model's contact sensors)."""
        return [(f"{kind.LABEL} {i}", e) for kind in OBSTACLE_TYPES for i, e in enumerate(self.of(kind), 1)]

    @property
    def ground(self) -> tuple[ElementType, ...]:
        """The ramps and sills: what lifts the wheels, besides the height field."""
        return tuple(e for e in self.elements if not e.OBSTACLE)

    @property
    def has_elevation(self) -> bool:
        """Whether anything lifts the wheels: ramps, bumps or a height field."""
        return bool(self.ground or self.heightfield is not None)

    @property
    def empty(self) -> bool:
        return not (self.elements or self.heightfield is not None)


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
    """The obstacles' footprints as the kernels take them, shape ``(m, 6)``: rows ``(kind, cx, cy, a, b,
    yaw)`` (:data:`~trailersim.world.elements.RECT`: ``a, b`` the half length and width; ``DISC``: ``a``
    the radius)."""
    return np.array([e.shape for _, e in world.obstacles], dtype=float).reshape(-1, SHAPE_WIDTH)
