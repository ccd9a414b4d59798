"""The world's elements, one module each: the record, its footprint and distance, its geometry and drawing.

Every element type is a frozen record class with the same small protocol (:class:`ElementType`), and
:data:`ELEMENT_TYPES` is the one order everyone iterates: the scenario schema (a ``[world]`` list per
type), the loader, the kinematic engine's contact check, the MJCF generator, the plots, the recording and
the video. Obstacles (walls, boxes, cylinders) are checked against the bodies' footprints in the
kinematic engine and collide with the chassis in the physics engine; ground elements (ramps, sills) lift
the wheels in the physics engine only. The height field is the floor itself, not a list
(:mod:`trailersim.world.terrain`).

Adding an element type: its module here (the record and the protocol's members) and its place in
:data:`ELEMENT_TYPES`; an obstacle whose footprint is neither a rectangle nor a disc also needs its
distance in :func:`trailersim.world.geometry.shape_distance`.
"""

from __future__ import annotations

from trailersim.world.elements.base import DISC, RECT, ElementType, Solid, rectangle_outline
from trailersim.world.elements.box import Box
from trailersim.world.elements.bump import Bump
from trailersim.world.elements.cylinder import Cylinder
from trailersim.world.elements.ramp import Ramp
from trailersim.world.elements.wall import Wall

# The one order of the element types: the schema's keys, the model's geoms and the obstacles' indices
# follow it (obstacles: walls, then boxes, then cylinders).
ELEMENT_TYPES: tuple[type[ElementType], ...] = (Wall, Box, Cylinder, Ramp, Bump)
OBSTACLE_TYPES = tuple(t for t in ELEMENT_TYPES if t.OBSTACLE)
GROUND_TYPES = tuple(t for t in ELEMENT_TYPES if not t.OBSTACLE)

__all__ = [
    "DISC",
    "ELEMENT_TYPES",
    "GROUND_TYPES",
    "OBSTACLE_TYPES",
    "RECT",
    "Box",
    "Bump",
    "Cylinder",
    "ElementType",
    "Ramp",
    "Solid",
    "Wall",
    "rectangle_outline",
]
