"""The world's elements as MuJoCo geometry: walls, boxes, cylinders, ramps, bumps and a height field.

Each element (:mod:`trailersim.world.elements`, whose ``geom()`` gives its type, size and pose) becomes
one static geom of the world body (so ``python -m mujoco.viewer`` shows them in a model written by
``trailersim model``):

- walls, boxes and cylinders are obstacles: they collide with the chassis and the wheels' outlines
  (collision bit 2, :data:`trailersim.mjcf.vehicle.CHASSIS_BIT`: the tyres' spheres, which roll on the
  ground, and the casters pass through them), never with the floor (both are the world body's), and
  each has a ``contact`` sensor that counts its contacts: any is a collision;
- ramps, bumps and the height field are ground: the floor's contact (priority 1, ``condim`` 3, the
  floor's friction and stiffness), touched by the wheels and casters only.

The height field's lowest point is the floor's level. Height-field contact: a wheel is a sphere, which
MuJoCo collides with the field's triangular
prisms exactly (no sinking between grid points); the grid is fine against the wheels (5 cm against 7.5
and 10 cm radii by default).
"""

from __future__ import annotations

import numpy as np
from dm_control import mjcf

from trailersim.world.elements import ELEMENT_TYPES
from trailersim.world.records import World

OBSTACLE_CONTACT = {"contype": 2, "conaffinity": 2}  # the chassis and the wheels' outlines (bit 2) touch them
OBSTACLE_RGBA = [0.55, 0.5, 0.45, 1.0]
TERRAIN_RGBA = [0.62, 0.6, 0.55, 1.0]


def add_world(root: mjcf.RootElement, world: World, ground_contact: dict, friction: float) -> list:
    """Add the world's geoms to ``root``'s world body; returns the obstacles' contact sensors, in the order
    of :attr:`World.obstacles`."""
    wb = root.worldbody
    sensors = []
    ground = {**ground_contact, "friction": [friction, 0.005, 0.0001], "rgba": TERRAIN_RGBA}
    for kind in ELEMENT_TYPES:
        for i, element in enumerate(world.of(kind), 1):
            name = f"{kind.LABEL}_{i}"
            if kind.OBSTACLE:
                geom = wb.add("geom", name=name, **element.geom(), rgba=OBSTACLE_RGBA, **OBSTACLE_CONTACT)
                sensors.append(root.sensor.add("contact", name=f"{name}_touch", geom1=geom, data="found"))
            else:
                wb.add("geom", name=name, **element.geom(), **ground)
    field = world.heightfield
    if field is not None:
        rows, cols = field.heights.shape
        top = max(float(field.heights.max()), 1e-6)
        (sx, sy), (cx, cy) = field.size, field.center
        asset = root.asset.add(
            "hfield",
            name="terrain",
            nrow=rows,
            ncol=cols,
            size=[sx / 2, sy / 2, top, 0.05],
            elevation=np.round(field.heights[::-1] / top, 9).ravel().tolist(),  # MuJoCo: first row at +y
        )
        wb.add("geom", name="terrain", type="hfield", hfield=asset, pos=[cx, cy, 0.0], **ground)
    return sensors
