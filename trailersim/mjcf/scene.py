"""The scene around the vehicle: floor (with friction patches), light, sky, world camera.

Following MuJoCo Menagerie, the vehicle and the scene are separate:
``models/psr2_N.xml`` is the vehicle alone and ``models/scene_psr2_N.xml``
``<include>``s it with the floor, light and cameras (:func:`scene_xml`). A
scenario's run needs no files: :func:`build_model` adds the scene, its world
(:mod:`trailersim.mjcf.world`) and the vehicle to one generated tree.

Contact: the floor and patches have priority 1 (their friction is used, not
the element-wise maximum with a wheel's), ``condim = 3``, and a ground contact
stiffer than MuJoCo's default (:data:`GROUND_SOLREF_S`, ``ModelParams.ground_time_constant_s``).
"""

from __future__ import annotations

import dataclasses
import itertools

from dm_control import mjcf
from lxml import etree

from trailersim.mjcf.params import GROUND_EXTENT_M, ModelParams
from trailersim.mjcf.vehicle import XML_PRECISION, VehicleModel, add_vehicle, new_root
from trailersim.mjcf.world import add_world

# Stiffer ground contact than MuJoCo's default (8 ms time constant instead of 20 ms, critically
# damped; refsafe keeps it at least two timesteps): at 20 ms the wheels creep and ring at ~10 Hz
# on the contact spring, a 2 mm/s slip figure no floor would show; at 4 ms sliding on low
# friction chatters and the robot hops.
GROUND_SOLREF_S = ModelParams.ground_time_constant_s  # [s] the ground contact's default time constant
OFFSCREEN_SIZE_PX = (1280, 720)  # largest off-screen frame (width, height)


def _ground_contact(p: ModelParams) -> dict:
    out = {"priority": 1, "condim": 3, "solref": [p.ground_time_constant_s, 1.0]}
    if p.ground_solimp:
        out["solimp"] = list(p.ground_solimp)
    return out


def _ground(wb, p: ModelParams) -> None:
    """The floor: one plane, or flush tiles when friction patches are present.

    A patch on top of the floor would be a step that wheels and casters bump
    into, and a patch flush with the plane would not stop the plane's own
    contact. So with patches the plane is only seen, and the floor that is
    touched is a grid of boxes, all with their tops at z = 0, cut along every
    patch edge; each tile has the friction of the last patch covering it, or
    the floor's.
    """
    if not p.patches:
        wb.add(
            "geom",
            name="floor",
            type="plane",
            size=[0, 0, 0.05],
            material="floor",
            friction=[p.floor_friction, 0.005, 0.0001],
            **_ground_contact(p),
        )
        return
    wb.add(
        "geom",
        name="floor",
        type="plane",
        size=[0, 0, 0.05],
        material="floor",
        pos=[0, 0, -0.0005],
        contype=0,
        conaffinity=0,
        group=1,
        rgba=[1, 1, 1, 1],
    )
    e = GROUND_EXTENT_M
    edges_x = (pa.center_m[0] + sx * pa.size_m[0] / 2 for pa in p.patches for sx in (-1, 1))
    edges_y = (pa.center_m[1] + sy * pa.size_m[1] / 2 for pa in p.patches for sy in (-1, 1))
    xs, ys = sorted({-e, e, *edges_x}), sorted({-e, e, *edges_y})
    k = 0
    for x0, x1 in itertools.pairwise(xs):
        for y0, y1 in itertools.pairwise(ys):
            mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
            mu, inside = p.floor_friction, False
            for pa in p.patches:
                (cx, cy), (sx, sy) = pa.center_m, pa.size_m
                if abs(mx - cx) < sx / 2 and abs(my - cy) < sy / 2:
                    mu, inside = pa.friction, True
            k += 1
            wb.add(
                "geom",
                name=f"ground_{k}",
                type="box",
                size=[0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.05],
                pos=[mx, my, -0.05],
                friction=[mu, 0.005, 0.0001],
                rgba=[0.3, 0.5, 0.9, 0.45] if inside else [0, 0, 0, 0],
                group=1 if inside else 3,
                **_ground_contact(p),
            )


def add_scene(root: mjcf.RootElement, p: ModelParams) -> list:
    """Add the off-screen buffer, sky and floor textures, light, floor, the world's elements and the ``top``
    camera to ``root``; returns the obstacles' contact sensors (:func:`trailersim.mjcf.world.add_world`)."""
    root.visual.__getattr__("global").offwidth = OFFSCREEN_SIZE_PX[0]
    root.visual.__getattr__("global").offheight = OFFSCREEN_SIZE_PX[1]
    root.visual.quality.shadowsize = 2048
    root.asset.add(
        "texture",
        name="grid",
        type="2d",
        builtin="checker",
        width=512,
        height=512,
        rgb1=[0.82, 0.82, 0.8],
        rgb2=[0.72, 0.72, 0.7],
    )
    root.asset.add(
        "texture",
        name="sky",
        type="skybox",
        builtin="gradient",
        width=256,
        height=256,
        rgb1=[0.55, 0.7, 0.9],
        rgb2=[0.95, 0.95, 0.97],
    )
    root.asset.add("material", name="floor", texture="grid", texrepeat=[1, 1], texuniform=True)
    wb = root.worldbody
    wb.add("light", name="sun", pos=[0, 0, 6], dir=[0, 0, -1], directional=True, diffuse=[0.7, 0.7, 0.7])
    _ground(wb, p)
    wb.add("camera", name="top", pos=[0, 0, 14], xyaxes=[1, 0, 0, 0, 1, 0], fovy=45)
    return add_world(root, p.world, _ground_contact(p), p.floor_friction)


def build_model(p: ModelParams) -> VehicleModel:
    """A scenario's whole model: the scene (with its world) and the vehicle in one generated tree."""
    root = new_root(p)
    obstacles = add_scene(root, p)
    return dataclasses.replace(add_vehicle(root, p), obstacle_sensors=list(obstacles))


def scene_xml(vehicle_file: str, p: ModelParams) -> str:
    """The MJCF text of a scene that ``<include>``s ``vehicle_file`` (a path relative to the scene).

    PyMJCF has no ``include`` element (it resolves includes when it parses),
    so the scene is generated with PyMJCF and the ``include`` is inserted into
    its XML tree. The scene uses no default class: PyMJCF's empty root class
    ``"/"`` is dropped, as the included vehicle defines it.
    """
    root = mjcf.RootElement(model=f"psr2_{p.vehicle.trailers}_trailers_scene")
    add_scene(root, p)
    tree = root.to_xml(precision=XML_PRECISION)
    for default in tree.findall("default"):
        tree.remove(default)
    for element in tree.iter():
        element.attrib.pop("class", None)
    tree.insert(0, etree.Element("include", file=vehicle_file))
    return etree.tostring(tree, pretty_print=True, encoding="unicode")
