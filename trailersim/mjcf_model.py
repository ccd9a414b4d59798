"""MJCF generator: the PSR2 with n passive trailers, built with dm_control's PyMJCF.

The robot is the root model; trailer i is a component (its own
``mjcf.RootElement`` named ``trailer_i``) attached at the rear-hitch site of
body i−1. Attachment nests the namespaces along the hitch chain, so the
elements of trailer i are named ``trailer_1/trailer_2/.../trailer_i/<part>``
(:func:`trailer_prefix`), the robot's are unprefixed. Parts are named the same
way in every trailer: ``chassis``, ``hitch`` (the hinge to the body ahead),
``hitch_pot`` (its potentiometer), ``axle`` (site at the axle midpoint),
``axle_vel`` (velocimeter there), ``wheel_left`` / ``wheel_right``,
``caster_1`` (front) / ``caster_2`` (rear), ``rear_hitch`` (site), ``payload``.

Body frames sit at hitch height above the floor projection of their
reference point: the robot's at its axle midpoint, a trailer's at its hitch,
with the axle ``F_i`` behind and the rear hitch a further ``R_i`` behind.

Hitch sensors: MuJoCo's hinge angle is child minus parent, ``q_i = θ_i −
θ_{i−1}``, so the paper's ``φ_i = −q_i`` (:data:`HITCH_SIGN`).

Contact priorities: driven and trailer wheels 0, floor and friction patches
1 (their friction is used, not the element-wise maximum with the wheel's),
ball casters 2 (frictionless, ``condim = 1``, so the floor's friction does not
leak in).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from dm_control import mjcf

from trailersim.geometry import Vehicle

HITCH_SIGN = -1.0  # φ_i = HITCH_SIGN · (MuJoCo hinge angle of hitch i)
XML_PRECISION = 8  # significant digits written to MJCF files
GROUND_SOLREF_S = 0.008  # [s] time constant of the ground contact


@dataclass(frozen=True, kw_only=True)
class BodyParams:
    """Mass properties and wheel geometry of one body (PSR2-like defaults are in ModelParams)."""

    mass_kg: float  # chassis mass, wheels excluded
    size_m: tuple[float, float, float]  # chassis box full size (length, width, height)
    wheel_radius_m: float
    wheel_width_m: float
    track_m: float  # distance between the wheel centres
    wheel_mass_kg: float
    caster_offset_m: float  # casters this far ahead of and behind the axle


@dataclass(frozen=True, kw_only=True)
class ModelParams:
    """Everything the generator needs.

    Defaults are PSR2-like (the paper gives no masses): a 60 kg robot with
    0.1 m driven wheels on a 0.5 m track, 12 kg trailers with 0.075 m wheels on
    a 0.4 m track, all hitches 0.12 m above the floor.
    """

    vehicle: Vehicle
    robot: BodyParams = field(
        default_factory=lambda: BodyParams(
            mass_kg=60.0,
            size_m=(0.6, 0.45, 0.35),
            wheel_radius_m=0.1,
            wheel_width_m=0.04,
            track_m=0.5,
            wheel_mass_kg=1.5,
            caster_offset_m=0.22,
        )
    )
    trailer: BodyParams = field(
        default_factory=lambda: BodyParams(
            mass_kg=12.0,
            size_m=(0.5, 0.36, 0.12),
            wheel_radius_m=0.075,
            wheel_width_m=0.03,
            track_m=0.4,
            wheel_mass_kg=0.5,
            caster_offset_m=0.2,
        )
    )
    payload_kg: tuple[float, ...] = ()  # per trailer, a box on the chassis
    hitch_height_m: float = 0.12  # [m] of every body frame
    caster: str = "ball"  # "ball" or "swivel"
    caster_radius_m: float = 0.03  # ball radius / swivel wheel radius
    swivel_trail_m: float = 0.03  # [m] swivel wheel centre behind its pivot
    timestep_s: float = 0.002
    floor_friction: float = 1.0
    patches: tuple[tuple[tuple[float, float], tuple[float, float], float], ...] = ()  # (centre, size, μ)
    wheel_kv: float = 60.0  # [N·m·s/rad] velocity servo gain of a driven wheel
    wheel_torque_max_nm: float = 25.0  # [N·m] torque bound of a driven wheel
    wheel_damping: float = 0.02  # [N·m·s/rad] bearing damping of passive wheels
    hitch_damping: float = 0.05  # [N·m·s/rad] kingpin damping
    impratio: float = 10.0  # elliptic-cone friction-to-normal impedance ratio: stiff rolling

    @classmethod
    def psr2(cls, trailers: int, **overrides) -> ModelParams:
        """The standard PSR2 (R = F = 0.52 m) with ``trailers`` trailers."""
        return cls(vehicle=Vehicle.uniform(trailers), **overrides)

    def payloads(self) -> tuple[float, ...]:
        return self.payload_kg or (0.0,) * self.vehicle.trailers


def trailer_prefix(i: int) -> str:
    """Name prefix of trailer ``i`` (1-based): ``trailer_1/.../trailer_i/``; ``""`` for the robot."""
    return "".join(f"trailer_{k}/" for k in range(1, i + 1))


@dataclass(frozen=True)
class VehicleModel:
    """The generated model and handles to the elements the engines read and drive.

    Lists are indexed by body (0 = robot) or by trailer (index i − 1 for
    trailer i), in chain order.
    """

    root: mjcf.RootElement
    bodies: list  # chassis bodies 0..n
    hitch_joints: list  # hinge of trailers 1..n
    hitch_sensors: list  # jointpos of trailers 1..n
    axle_sensors: list  # velocimeter at the axle of bodies 0..n
    wheel_joints: tuple  # driven (left, right)
    wheel_actuators: tuple  # driven (left, right)
    wheel_sensors: tuple  # driven wheel jointvel (left, right)
    wheel_centre_sensors: tuple  # velocimeter at the driven wheel centres (left, right)
    pose_pos: object  # framepos of the robot's axle site
    pose_quat: object  # framequat of the robot's axle site
    params: ModelParams


def _wheel(body, name: str, pos, radius: float, width: float, mass: float, passive_damping: float | None):
    """A wheel body on a hinge about its axle (y).

    It touches the floor through a sphere of the wheel's radius: one contact
    point, like a crowned tyre. A flat cylinder would touch at both rim edges,
    and those two points scrub against each other whenever the body turns.
    The cylinder is only seen.
    """
    wheel = body.add("body", name=name, pos=pos)
    joint = wheel.add("joint", name=name, type="hinge", axis=[0, 1, 0], damping=passive_damping or 0.0)
    wheel.add("geom", name=f"{name}_tyre", type="sphere", size=[radius], mass=mass, dclass="wheel")
    wheel.add(
        "geom",
        name=f"{name}_visual",
        type="cylinder",
        size=[radius, width / 2],
        zaxis=[0, 1, 0],
        mass=0.0,
        dclass="visual",
    )
    return joint


def _casters(body, p: ModelParams, bp: BodyParams, axle_x: float) -> None:
    z = p.caster_radius_m - p.hitch_height_m
    for k, dx in ((1, bp.caster_offset_m), (2, -bp.caster_offset_m)):
        name = f"caster_{k}"
        pos = [axle_x + dx, 0.0, z]
        if p.caster == "ball":
            body.add(
                "geom", name=name, type="sphere", size=[p.caster_radius_m], pos=pos, dclass="ball_caster"
            )
            continue
        # Swivel caster: a vertical pivot above the wheel, the wheel trailing it.
        pivot = body.add("body", name=name, pos=[pos[0], 0.0, 0.0])
        pivot.add("joint", name=f"{name}_swivel", type="hinge", axis=[0, 0, 1], damping=0.002)
        pivot.add(
            "geom", name=f"{name}_fork", type="box", size=[0.01, 0.02, 0.04], pos=[0, 0, z / 2], mass=0.05
        )
        wheel = pivot.add("body", name=f"{name}_wheel", pos=[-p.swivel_trail_m, 0.0, z])
        wheel.add("joint", name=f"{name}_roll", type="hinge", axis=[0, 1, 0], damping=0.001)
        wheel.add(
            "geom", name=f"{name}_tyre", type="sphere", size=[p.caster_radius_m], mass=0.05, dclass="wheel"
        )
        wheel.add(
            "geom",
            name=f"{name}_visual",
            type="cylinder",
            size=[p.caster_radius_m, 0.01],
            zaxis=[0, 1, 0],
            mass=0.0,
            dclass="visual",
        )


def _chassis_geoms(body, bp: BodyParams, axle_x: float, p: ModelParams, colour) -> None:
    length, width, height = bp.size_m
    body.add(
        "geom",
        name="chassis",
        type="box",
        size=[length / 2, width / 2, height / 2],
        pos=[axle_x, 0.0, height / 2],
        mass=bp.mass_kg,
        rgba=colour,
        dclass="body",
    )


def _add_defaults(model: mjcf.RootElement) -> None:
    """Default classes of a model or component (each component carries its own)."""
    d_body = model.default.add("default", dclass="body")
    d_body.geom.contype = 0  # chassis, tongues and payloads never touch anything
    d_body.geom.conaffinity = 0
    d_wheel = model.default.add("default", dclass="wheel")
    d_wheel.geom.friction = [1.0, 0.005, 0.0001]
    d_wheel.geom.condim = 3
    d_wheel.geom.priority = 0
    d_wheel.geom.group = 3  # collision only: hidden in the viewer's default groups
    d_wheel.geom.rgba = [0.1, 0.1, 0.1, 0.3]
    d_visual = model.default.add("default", dclass="visual")
    d_visual.geom.contype = 0
    d_visual.geom.conaffinity = 0
    d_visual.geom.group = 1
    d_visual.geom.rgba = [0.1, 0.1, 0.1, 1]
    d_ball = model.default.add("default", dclass="ball_caster")
    d_ball.geom.condim = 1
    d_ball.geom.priority = 2
    d_ball.geom.friction = [0.0, 0.0, 0.0]
    d_ball.geom.mass = 0.1
    d_ball.geom.rgba = [0.6, 0.6, 0.6, 1]
    d_ground = model.default.add("default", dclass="ground")
    d_ground.geom.priority = 1
    d_ground.geom.condim = 3
    # Stiffer ground contact than MuJoCo's default (8 ms time constant instead of 20 ms, critically
    # damped; refsafe keeps it at least two timesteps): at 20 ms the wheels creep and ring at ~10 Hz
    # on the contact spring, a 2 mm/s slip figure no floor would show; at 4 ms sliding on low
    # friction chatters and the robot hops.
    d_ground.geom.solref = [GROUND_SOLREF_S, 1.0]


def _trailer(i: int, p: ModelParams, parent_site) -> dict:
    """Build trailer ``i`` as a component and attach it at ``parent_site``."""
    v, bp = p.vehicle, p.trailer
    f, r = v.hitch_front_m[i - 1], v.hitch_rear_m[i]
    model = mjcf.RootElement(model=f"trailer_{i}")
    _add_defaults(model)
    chassis = model.worldbody.add("body", name="chassis")
    hitch = chassis.add("joint", name="hitch", type="hinge", axis=[0, 0, 1], damping=p.hitch_damping)
    chassis.add(
        "geom",
        name="tongue",
        type="capsule",
        fromto=[0.0, 0.0, 0.0, -f, 0.0, 0.0],
        size=[0.015],
        mass=0.5,
        dclass="body",
    )
    _chassis_geoms(chassis, bp, -f, p, [0.2, 0.45, 0.8, 1])
    payload = p.payloads()[i - 1]
    if payload > 0:
        chassis.add(
            "geom",
            name="payload",
            type="box",
            size=[0.15, 0.12, 0.06],
            pos=[-f, 0.0, bp.size_m[2] + 0.06],
            mass=payload,
            rgba=[0.8, 0.6, 0.2, 1],
            dclass="body",
        )
    zw = bp.wheel_radius_m - p.hitch_height_m
    for side, y in (("left", bp.track_m / 2), ("right", -bp.track_m / 2)):
        _wheel(
            chassis,
            f"wheel_{side}",
            [-f, y, zw],
            bp.wheel_radius_m,
            bp.wheel_width_m,
            bp.wheel_mass_kg,
            p.wheel_damping,
        )
    _casters(chassis, p, bp, -f)
    axle = chassis.add("site", name="axle", pos=[-f, 0.0, 0.0], size=[0.02])
    rear = chassis.add("site", name="rear_hitch", pos=[-f - r, 0.0, 0.0], size=[0.015])
    pot = model.sensor.add("jointpos", name="hitch_pot", joint=hitch)
    axle_vel = model.sensor.add("velocimeter", name="axle_vel", site=axle)
    parent_site.attach(model)
    return {"body": chassis, "hitch": hitch, "pot": pot, "axle_vel": axle_vel, "rear": rear}


GROUND_EXTENT_M = 100.0  # [m] half-size of the collision floor when it is tiled


def _look_at_xyaxes(eye: np.ndarray, target: np.ndarray) -> list[float]:
    """Camera ``xyaxes`` (right, up) for a camera at ``eye`` looking at ``target`` (MuJoCo looks along −z)."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return [*right.tolist(), *up.tolist()]


def _ground(wb, p: ModelParams) -> None:
    """The floor: one plane, or flush tiles when friction patches are present.

    A patch on top of the floor would be a step that wheels and casters bump
    into, and a patch flush with the plane would not stop the plane's own
    contact. So with patches the plane is only seen, and the floor that is
    touched is a grid of boxes, all with their tops at z = 0, cut along every
    patch edge; each tile has the friction of the last patch covering it, or
    the floor's.
    """
    friction = [p.floor_friction, 0.005, 0.0001]
    if not p.patches:
        wb.add(
            "geom",
            name="floor",
            type="plane",
            size=[0, 0, 0.05],
            material="floor",
            friction=friction,
            dclass="ground",
        )
        return
    wb.add(
        "geom",
        name="floor",
        type="plane",
        size=[0, 0, 0.05],
        material="floor",
        pos=[0, 0, -0.0005],
        dclass="visual",
        rgba=[1, 1, 1, 1],
    )
    e = GROUND_EXTENT_M
    xs = sorted({-e, e, *(c[0] + sx * size[0] / 2 for c, size, _ in p.patches for sx in (-1, 1))})
    ys = sorted({-e, e, *(c[1] + sy * size[1] / 2 for c, size, _ in p.patches for sy in (-1, 1))})
    k = 0
    for x0, x1 in itertools.pairwise(xs):
        for y0, y1 in itertools.pairwise(ys):
            mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
            mu, inside = p.floor_friction, False
            for c, size, patch_mu in p.patches:
                if abs(mx - c[0]) < size[0] / 2 and abs(my - c[1]) < size[1] / 2:
                    mu, inside = patch_mu, True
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
                dclass="ground",
            )


def build_model(p: ModelParams) -> VehicleModel:
    """Generate the MJCF model of the robot with ``p.vehicle.trailers`` trailers."""
    v, bp = p.vehicle, p.robot
    n = v.trailers
    root = mjcf.RootElement(model=f"psr2_{n}_trailers")
    root.compiler.angle = "radian"
    root.option.timestep = p.timestep_s
    root.option.integrator = "implicitfast"
    root.option.cone = "elliptic"
    root.option.impratio = p.impratio
    root.option.flag.autoreset = "disable"  # a divergence must be seen, not silently reset
    root.visual.__getattr__("global").offwidth = 1280
    root.visual.__getattr__("global").offheight = 720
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

    _add_defaults(root)

    wb = root.worldbody
    wb.add("light", name="sun", pos=[0, 0, 6], dir=[0, 0, -1], directional=True, diffuse=[0.7, 0.7, 0.7])
    _ground(wb, p)
    wb.add("camera", name="top", pos=[0, 0, 14], xyaxes=[1, 0, 0, 0, 1, 0], fovy=45)

    robot = wb.add("body", name="robot", pos=[0, 0, p.hitch_height_m])
    robot.add("freejoint", name="root")
    _chassis_geoms(robot, bp, 0.0, p, [0.85, 0.3, 0.25, 1])
    zw = bp.wheel_radius_m - p.hitch_height_m
    wheel_joints = tuple(
        _wheel(
            robot, f"wheel_{side}", [0.0, y, zw], bp.wheel_radius_m, bp.wheel_width_m, bp.wheel_mass_kg, None
        )
        for side, y in (("left", bp.track_m / 2), ("right", -bp.track_m / 2))
    )
    _casters(robot, p, bp, 0.0)
    axle = robot.add("site", name="axle", pos=[0, 0, 0], size=[0.02])
    centres = [
        robot.add("site", name=f"wheel_{side}_centre", pos=[0.0, y, zw], size=[0.01])
        for side, y in (("left", bp.track_m / 2), ("right", -bp.track_m / 2))
    ]
    rear = robot.add("site", name="rear_hitch", pos=[-v.hitch_rear_m[0], 0, 0], size=[0.015])
    # Tracking camera: keeps its offset from the whole train's centre of mass, seen from the right side.
    length = sum(v.hitch_rear_m) + sum(v.hitch_front_m)
    target = np.array([-0.5 * length, 0.0, 0.0])
    eye = target + np.array([-0.4 * length - 1.0, -0.9 * length - 2.5, 0.6 * length + 2.0])
    robot.add("camera", name="track", mode="trackcom", pos=eye, xyaxes=_look_at_xyaxes(eye, target), fovy=45)

    actuators = tuple(
        root.actuator.add(
            "velocity",
            name=f"{j.name}_motor",
            joint=j,
            kv=p.wheel_kv,
            forcelimited=True,
            forcerange=[-p.wheel_torque_max_nm, p.wheel_torque_max_nm],
        )
        for j in wheel_joints
    )
    pose_pos = root.sensor.add("framepos", name="robot_pos", objtype="site", objname=axle)
    pose_quat = root.sensor.add("framequat", name="robot_quat", objtype="site", objname=axle)
    wheel_sensors = tuple(root.sensor.add("jointvel", name=f"{j.name}_vel", joint=j) for j in wheel_joints)
    centre_sensors = tuple(root.sensor.add("velocimeter", name=f"{s.name}_vel", site=s) for s in centres)
    axle_sensors = [root.sensor.add("velocimeter", name="axle_vel", site=axle)]

    bodies, hitches, pots = [robot], [], []
    site = rear
    for i in range(1, n + 1):
        t = _trailer(i, p, site)
        bodies.append(t["body"])
        hitches.append(t["hitch"])
        pots.append(t["pot"])
        axle_sensors.append(t["axle_vel"])
        site = t["rear"]
    return VehicleModel(
        root=root,
        bodies=bodies,
        hitch_joints=hitches,
        hitch_sensors=pots,
        axle_sensors=axle_sensors,
        wheel_joints=wheel_joints,
        wheel_actuators=actuators,
        wheel_sensors=wheel_sensors,
        wheel_centre_sensors=centre_sensors,
        pose_pos=pose_pos,
        pose_quat=pose_quat,
        params=p,
    )


def to_xml(model: VehicleModel | mjcf.RootElement) -> str:
    """The MJCF text of a generated model (what ``models/`` holds)."""
    root = model.root if isinstance(model, VehicleModel) else model
    return root.to_xml_string(precision=XML_PRECISION)


def yaw_quat(theta: float) -> list[float]:
    """Unit quaternion ``(w, x, y, z)`` of a rotation by ``theta`` [rad] about z."""
    return [math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2)]
