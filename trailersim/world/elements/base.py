"""What every world element type has (:class:`ElementType`), and the shapes they are drawn and checked as."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, ClassVar, NamedTuple, Protocol

import numpy as np

from trailersim.keys import Key, Values

RECT, DISC = 0, 1  # an obstacle's footprint: a rectangle or a disc (the first entry of its shape row)
SHAPE_WIDTH = 6  # a shape row: (kind, cx, cy, a, b, yaw); a rectangle's a, b are its half length and width,
# a disc's a its radius (b and yaw 0)
OUTLINE_POINTS = 48  # points of a disc's outline


class Solid(NamedTuple):
    """An element as a 3-D primitive for the recording: ``kind`` ``"box"`` or ``"cylinder"``, its centre
    ``(x, y, z)`` [m], half sizes ``(hx, hy, hz)`` [m] (a cylinder: radius, radius, half height), its yaw
    [rad]."""

    kind: str
    center: tuple[float, float, float]
    half_size: tuple[float, float, float]
    yaw_rad: float


class ElementType(Protocol):
    """An element type: a frozen record class with these members.

    Class attributes:
        KEY: its ``[world]`` list (``"walls"``); its scenario keys are ``world.KEY[].…``.
        LABEL: one element in words (``"wall"``): ``"wall 2"`` in reasons, ``wall_2`` in the model.
        OBSTACLE: it collides with the train (else it is ground that lifts the wheels).
        DOC: the list key's line in ``docs/scenario.md``.
        KEYS: the keys of one table of the list.
        check: ``check(tables, values)`` → what was expected, or None (beyond each key's own bounds).

    Members:
        from_table: the record of one validated table (by leaf key).
        anchors: the points that must lie on the floor [m].
        shape: an obstacle's footprint row ``(kind, cx, cy, a, b, yaw)`` (:data:`RECT` or :data:`DISC`).
        height_m: its top above the floor [m].
        geom: its MJCF ``geom`` attributes (type, size, pose).
        outline: its outline on the floor, closed, shape ``(k, 2)`` [m].
        solid: its 3-D primitive (:class:`Solid`).
    """

    KEY: ClassVar[str]
    LABEL: ClassVar[str]
    OBSTACLE: ClassVar[bool]
    DOC: ClassVar[str]
    KEYS: ClassVar[tuple[Key, ...]]
    check: ClassVar[Callable[[list, Values], str | None] | None]

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> ElementType: ...

    def anchors(self) -> list[tuple[float, float]]: ...

    @property
    def shape(self) -> tuple[float, ...]: ...

    @property
    def height_m(self) -> float: ...

    def geom(self) -> dict[str, Any]: ...

    def outline(self) -> np.ndarray: ...

    def solid(self) -> Solid: ...


def rectangle_outline(cx: float, cy: float, hl: float, hw: float, yaw: float) -> np.ndarray:
    """The corners of a rectangle ``(cx, cy, half_length, half_width, yaw)``, closed, shape ``(5, 2)``."""
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw], [hl, hw]])
    return np.column_stack([cx + c * local[:, 0] - s * local[:, 1], cy + s * local[:, 0] + c * local[:, 1]])


def disc_outline(cx: float, cy: float, radius: float) -> np.ndarray:
    """A disc's outline as a closed polygon of :data:`OUTLINE_POINTS` sides, shape ``(k + 1, 2)``."""
    a = np.linspace(0.0, 2 * math.pi, OUTLINE_POINTS + 1)
    return np.column_stack([cx + radius * np.cos(a), cy + radius * np.sin(a)])


def yaw_key(section: str, doc: str = "turn about z") -> Key:
    """The ``yaw_rad`` key of a list's tables (within ±2π, default 0)."""
    return Key(
        name=f"world.{section}[].yaw_rad",
        type="number",
        doc=doc,
        default=0.0,
        unit="rad",
        ge=-2 * math.pi,
        le=2 * math.pi,
    )
