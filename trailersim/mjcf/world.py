"""The world's elements as MuJoCo geometry: walls, boxes, ramps, bumps and a height field, in the scene.

Each record of :mod:`trailersim.world.records` becomes one static geom of the world body (so
``python -m mujoco.viewer`` shows them in a model written by ``trailersim model``):

- walls and boxes are obstacles: they collide with the chassis and the wheels' outlines (collision bit 2,
  :data:`trailersim.mjcf.vehicle.CHASSIS_BIT`: the tyres' spheres, which roll on the ground, and the
  casters pass through them), never with the floor (both are the world body's), and each has a
  ``contact`` sensor that counts its contacts: any is a collision;
- ramps, bumps and the height field are ground: the floor's contact (priority 1, ``condim`` 3, the
  floor's friction and stiffness), touched by the wheels and casters only.

A ramp is a box tilted by its slope whose top face rises from the floor at its low edge to ``rise_m`` at
its high edge (the rest of the box is under the floor). The height field's lowest point is the floor's
level. Height-field contact: a wheel is a sphere, which MuJoCo collides with the field's triangular
prisms exactly (no sinking between grid points); the grid is fine against the wheels (5 cm against 7.5
and 10 cm radii by default).
"""

from __future__ import annotations

import math

import numpy as np
from dm_control import mjcf

from trailersim.world.records import World

OBSTACLE_CONTACT = {"contype": 2, "conaffinity": 2}  # the chassis and the wheels' outlines (bit 2) touch them
OBSTACLE_RGBA = [0.55, 0.5, 0.45, 1.0]
TERRAIN_RGBA = [0.62, 0.6, 0.55, 1.0]
RAMP_THICKNESS_M = 0.05  # [m] of the tilted box under a ramp's surface


def _yaw_then_pitch(yaw: float, pitch: float) -> list[float]:
    """The quaternion ``(w, x, y, z)`` of a pitch about y, then a yaw about the world's z."""
    cz, sz, cy, sy = math.cos(yaw / 2), math.sin(yaw / 2), math.cos(pitch / 2), math.sin(pitch / 2)
    return [cz * cy, -sz * sy, cz * sy, sz * cy]


def add_world(root: mjcf.RootElement, world: World, ground_contact: dict, friction: float) -> list:
    """Add the world's geoms to ``root``'s world body; returns the obstacles' contact sensors, in the order
    of :attr:`World.obstacles`."""
    wb = root.worldbody
    sensors = []
    for i, w in enumerate(world.walls, 1):
        cx, cy, hl, hw, yaw = w.rectangle
        geom = wb.add(
            "geom",
            name=f"wall_{i}",
            type="box",
            size=[hl, hw, w.height_m / 2],
            pos=[cx, cy, w.height_m / 2],
            euler=[0.0, 0.0, yaw],
            rgba=OBSTACLE_RGBA,
            **OBSTACLE_CONTACT,
        )
        sensors.append(root.sensor.add("contact", name=f"wall_{i}_touch", geom1=geom, data="found"))
    for i, b in enumerate(world.boxes, 1):
        geom = wb.add(
            "geom",
            name=f"box_{i}",
            type="box",
            size=[s / 2 for s in b.size],
            pos=[b.center[0], b.center[1], b.size[2] / 2],
            euler=[0.0, 0.0, b.yaw_rad],
            rgba=OBSTACLE_RGBA,
            **OBSTACLE_CONTACT,
        )
        sensors.append(root.sensor.add("contact", name=f"box_{i}_touch", geom1=geom, data="found"))
    ground = {**ground_contact, "friction": [friction, 0.005, 0.0001], "rgba": TERRAIN_RGBA}
    for i, r in enumerate(world.ramps, 1):
        a, (length, width) = r.angle_rad, r.size
        half = 0.5 * math.hypot(length, r.rise_m)  # the top face's half length along the slope
        # the top face's centre is at (0, 0, rise/2) in the ramp's frame; the box's centre lies under it
        dz, dx = -RAMP_THICKNESS_M / 2 * math.cos(a), RAMP_THICKNESS_M / 2 * math.sin(a)
        c, s = math.cos(r.yaw_rad), math.sin(r.yaw_rad)
        wb.add(
            "geom",
            name=f"ramp_{i}",
            type="box",
            size=[half, width / 2, RAMP_THICKNESS_M / 2],
            pos=[r.center[0] + c * dx, r.center[1] + s * dx, r.rise_m / 2 + dz],
            quat=_yaw_then_pitch(r.yaw_rad, -a),
            **ground,
        )
    for i, b in enumerate(world.bumps, 1):
        wb.add(
            "geom",
            name=f"bump_{i}",
            type="box",
            size=[b.length_m / 2, b.width_m / 2, b.height_m / 2],
            pos=[b.center[0], b.center[1], b.height_m / 2],
            euler=[0.0, 0.0, b.yaw_rad],
            **ground,
        )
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
