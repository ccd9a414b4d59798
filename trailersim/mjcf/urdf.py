"""The vehicle as a URDF (``trailersim model --urdf``), for ``robot_state_publisher``, RViz and Foxglove.

Made from the same parameters as the MJCF and with its frames and names (:mod:`trailersim.mjcf.links`):
links ``robot``, ``trailer_1-chassis``, … with the chassis boxes, tongues, payloads and wheels as visuals
and collisions and their masses as inertials; the hitch joints revolute within their stops (continuous
without one) about ``−z``, so that a joint's position is the hitch angle ``φ_i`` of the CSVs and of a run's
``/ENGINE/joint_states``; a car-like tractor's steering knuckles revolute within the steering bound.
The wheels are fixed: a run logs no wheel angles. MuJoCo stays the simulator; the URDF is for drawing the
train from its joint states (``robot_state_publisher`` with ``frame_prefix`` ``ENGINE/``) and for other
tools' kinematics.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from trailersim.mjcf.links import Chain, Link, chain_of
from trailersim.mjcf.params import BodyParams, ModelParams

TONGUE_RADIUS_M = 0.015
TONGUE_KG = 0.5
PAYLOAD_SIZE_M = (0.3, 0.24, 0.12)
KNUCKLE_KG = 0.2
JOINT_SPEED_BOUND_RADPS = 100.0  # [rad/s] the URDF's velocity limit of the passive hinges
MATERIALS = {
    "robot": (0.85, 0.3, 0.25, 1.0),
    "trailer": (0.2, 0.45, 0.8, 1.0),
    "wheel": (0.1, 0.1, 0.1, 1.0),
    "payload": (0.8, 0.6, 0.2, 1.0),
    "steel": (0.6, 0.6, 0.6, 1.0),
}


def _num(*values: float) -> str:
    return " ".join(f"{v:.9g}" for v in values)


def _origin(parent: ET.Element, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> None:
    ET.SubElement(parent, "origin", xyz=_num(*xyz), rpy=_num(*rpy))


class _Shape:
    """One solid of a link: its geometry element, where it sits, its material and mass."""

    def __init__(self, kind: str, size: dict, xyz, rpy, material: str, mass: float, inertia) -> None:
        self.kind, self.size, self.xyz, self.rpy = kind, size, xyz, rpy
        self.material, self.mass, self.inertia = material, mass, inertia


def _box(size, xyz, material: str, mass: float) -> _Shape:
    a, b, c = size
    inertia = (mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12)
    return _Shape("box", {"size": _num(*size)}, xyz, (0.0, 0.0, 0.0), material, mass, inertia)


def _cylinder(radius: float, length: float, xyz, axis: int, material: str, mass: float) -> _Shape:
    """A cylinder along the link's ``axis`` (0 x, 1 y, 2 z), its inertia about the link's axes."""
    across = mass * (3 * radius * radius + length * length) / 12
    inertia = tuple(0.5 * mass * radius * radius if k == axis else across for k in range(3))
    rpy = ((0.0, math.pi / 2, 0.0), (math.pi / 2, 0.0, 0.0), (0.0, 0.0, 0.0))[axis]  # URDF's along z, turned
    return _Shape(
        "cylinder", {"radius": _num(radius), "length": _num(length)}, xyz, rpy, material, mass, inertia
    )


def _wheel(bp: BodyParams) -> list[_Shape]:
    return [_cylinder(bp.wheel_radius_m, bp.wheel_width_m, (0, 0, 0), 1, "wheel", bp.wheel_mass_kg)]


def _link(robot: ET.Element, name: str, shapes: list[_Shape]) -> None:
    link = ET.SubElement(robot, "link", name=name)
    mass = sum(s.mass for s in shapes)
    if mass > 0:  # one inertial: the shapes' masses at their centre, their own inertias summed (approximate)
        centre = [sum(s.mass * s.xyz[k] for s in shapes) / mass for k in range(3)]
        inertial = ET.SubElement(link, "inertial")
        _origin(inertial, centre)
        ET.SubElement(inertial, "mass", value=_num(mass))
        ixx, iyy, izz = (
            sum(
                s.inertia[k] + s.mass * sum((s.xyz[j] - centre[j]) ** 2 for j in range(3) if j != k)
                for s in shapes
            )
            for k in range(3)
        )
        ET.SubElement(
            inertial, "inertia", ixx=_num(ixx), ixy="0", ixz="0", iyy=_num(iyy), iyz="0", izz=_num(izz)
        )
    for tag in ("visual", "collision"):
        for s in shapes:
            part = ET.SubElement(link, tag)
            _origin(part, s.xyz, s.rpy)
            geometry = ET.SubElement(part, "geometry")
            ET.SubElement(geometry, s.kind, **s.size)
            if tag == "visual":
                ET.SubElement(part, "material", name=s.material)


def _joint(robot: ET.Element, j: Link, prefix: str) -> None:
    joint = ET.SubElement(robot, "joint", name=j.name, type=j.kind)
    _origin(joint, j.xyz, (0.0, 0.0, j.yaw))
    ET.SubElement(joint, "parent", link=prefix + j.parent)
    ET.SubElement(joint, "child", link=prefix + j.child)
    if j.kind != "fixed":
        ET.SubElement(joint, "axis", xyz=_num(*j.axis))
    if j.kind == "revolute":  # effort and velocity are required by the format; no drive acts on a hitch
        ET.SubElement(
            joint, "limit", lower=_num(-j.limit_rad), upper=_num(j.limit_rad), effort="0", velocity="0"
        )


def _shapes(p: ModelParams, chain: Chain) -> dict[str, list[_Shape]]:
    """Each link's solids, as the MJCF's geoms (the chassis on its footprint, tongues, payloads, wheels)."""
    v = p.vehicle
    fp = p.footprint(0)
    h = p.robot.size_m[2]
    out: dict[str, list[_Shape]] = {
        chain.root: [
            _box(
                (fp.front_m + fp.rear_m, fp.width_m, h),
                ((fp.front_m - fp.rear_m) / 2, 0, h / 2),
                "robot",
                p.robot.mass_kg,
            )
        ]
    }
    for i, j in enumerate(chain.hitches, start=1):
        fp, tb, f = p.footprint(i), p.trailer_body(i), v.hitch_front_m[i - 1]
        th = tb.size_m[2]
        shapes = [
            _box(
                (fp.front_m + fp.rear_m, fp.width_m, th),
                (-f + (fp.front_m - fp.rear_m) / 2, 0, th / 2),
                "trailer",
                tb.mass_kg,
            ),
            _cylinder(TONGUE_RADIUS_M, f, (-f / 2, 0, 0), 0, "steel", TONGUE_KG),
        ]
        if p.payload_kg[i - 1] > 0:
            shapes.append(
                _box(PAYLOAD_SIZE_M, (-f, 0, th + PAYLOAD_SIZE_M[2] / 2), "payload", p.payload_kg[i - 1])
            )
        out[j.child] = shapes
        for side in ("left", "right"):
            out[j.child.replace("chassis", f"wheel_{side}")] = _wheel(tb)
    for side in ("left", "right"):
        out[f"wheel_{side}"] = _wheel(p.robot)
    for j in chain.steering:
        out[j.child] = [_cylinder(0.02, 0.04, (0, 0, 0), 2, "steel", KNUCKLE_KG)]
        out[j.child.replace("knuckle", "front")] = _wheel(p.robot)
    return out


def urdf_xml(p: ModelParams, name: str = "trailersim", frame_prefix: str = "") -> str:
    """The URDF text of the vehicle that ``p`` describes (see the module's text), every link's name
    prefixed with ``frame_prefix`` (``"physics/"``: the links are then the frames of that engine's
    transforms in a run's MCAP file, for viewers that place a URDF's links by their frames)."""
    chain = chain_of(p)
    robot = ET.Element("robot", name=name)
    for material, rgba in MATERIALS.items():
        ET.SubElement(ET.SubElement(robot, "material", name=material), "color", rgba=_num(*rgba))
    shapes = _shapes(p, chain)
    _link(robot, frame_prefix + chain.root, shapes.get(chain.root, []))
    for j in chain.links:
        _link(robot, frame_prefix + j.child, shapes.get(j.child, []))
        _joint(robot, j, frame_prefix)
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"
