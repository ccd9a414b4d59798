"""The vehicle's MJCF: the PSR2 with n passive trailers, built with dm_control's PyMJCF.

The robot is the root model; trailer i is a component (its own
``mjcf.RootElement`` named ``trailer_i``) attached at the rear-hitch site of
body i−1. Attachment nests the namespaces along the hitch chain, so the
elements of trailer i are named ``trailer_1/trailer_2/.../trailer_i/<part>``
(:func:`trailer_prefix`), the robot's are unprefixed. Parts are named the same
way in every trailer: ``chassis``, ``hitch`` (the hinge to the body ahead),
``hitch_pot`` (its potentiometer), ``axle`` (site at the axle midpoint),
``axle_vel`` (velocimeter there), ``wheel_left`` / ``wheel_right``,
``caster_1`` (front) / ``caster_2`` (rear), ``rear_hitch`` (site), ``payload``.

On a flat floor each hitch is a hinge about the vertical (the kingpin); where
the world has ramps, bumps or a height field (``ModelParams.uneven_ground``) it
also pitches and rolls within limits, as a trailer's coupling does (with a
kingpin alone the train would be one rigid plank in pitch, lifted off its
wheels by the first slope under a caster), and the robot's casters are sprung
(a rigid caster 0.22 m ahead of the axle lifts the driven wheels by 1.8 cm at
the foot of a 1:12 ramp: the robot loses its grip). The trailers' casters stay
rigid: with a hitch free in pitch, sprung casters would let a trailer see-saw
on its axle.

Body frames sit at hitch height above the floor projection of their
reference point: the robot's at its axle midpoint, a trailer's at its hitch,
with the axle ``F_i`` behind and the rear hitch a further ``R_i`` behind.

Hitch sensors: MuJoCo's hinge angle is child minus parent, ``q_i = θ_i −
θ_{i−1}``, so the paper's ``φ_i = −q_i`` (:data:`trailersim.mjcf.pose.HITCH_SIGN`).

Contact priorities: driven and trailer wheels 0, floor and friction patches
1 (their friction is used, not the element-wise maximum with the wheel's; see
:mod:`trailersim.mjcf.scene`), ball casters 2 (frictionless, ``condim = 1``,
so the floor's friction does not leak in).

The vehicle holds no floor, light or world camera: :mod:`trailersim.mjcf.scene`
adds those (Menagerie's robot / scene split).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from dm_control import mjcf

from trailersim.mjcf.links import portable_name, steer_range
from trailersim.mjcf.params import BodyParams, ModelParams
from trailersim.world.records import Footprint

XML_PRECISION = 8  # significant digits written to MJCF files
CHASSIS_BIT = 2  # collision bit of the chassis (the ground, wheels and casters have bit 1)


@dataclass(frozen=True)
class VehicleModel:
    """The generated model and handles to the elements the engines read and drive.

    Lists are indexed by body (0 = robot) or by trailer (index i − 1 for
    trailer i), in chain order.
    """

    root: mjcf.RootElement
    root_joint: object  # the robot's free joint
    hitch_joints: list  # hinge of trailers 1..n
    hitch_sensors: list  # jointpos of trailers 1..n
    axle_sensors: list  # velocimeter at the axle of bodies 0..n
    wheel_actuators: tuple  # driven (left, right)
    wheel_sensors: tuple  # driven wheel jointvel (left, right)
    wheel_centre_sensors: tuple  # velocimeter at the driven wheel centres (left, right)
    wheel_encoders: tuple  # jointpos of the driven wheels (left, right): what the encoders count
    pose_pos: object  # framepos of the robot's axle site
    pose_quat: object  # framequat of the robot's axle site
    chassis_sensors: list  # contact (found) of the chassis of bodies 0..n: an obstacle or another chassis
    ground_sensors: list  # contact (found) of each wheel tyre with the ground, robot's first (0: lifted)
    body_quats: list  # framequat of the axle sites of bodies 0..n (the robot's is pose_quat)
    robot_gyro: object = None  # gyro at the robot's axle site: its yaw rate (z) is what ω0 achieves
    motor_forces: tuple = ()  # actuatorfrc of the driven wheels' servos (left, right) [N·m]
    obstacle_sensors: list = ()  # contact (found) of each obstacle (the scene's: see add_world)
    steer_actuators: tuple = ()  # a car's steering servos (left, right)
    steer_sensors: tuple = ()  # jointpos of a car's steering hinges (left, right): the steering sensor


def _wheel(
    body, name: str, pos, radius: float, width: float, mass: float, passive_damping: float | None, tyres: list
):
    """A wheel body on a hinge about its axle (y).

    It touches the floor through a sphere of the wheel's radius: one contact
    point, like a crowned tyre. A flat cylinder would touch at both rim edges,
    and those two points scrub against each other whenever the body turns.
    The cylinder is only seen.
    """
    # the wheel's outline as the obstacles and the other chassis see it (its collision sphere is the tyre's,
    # for the ground): a massless box on the body, not turning with the wheel
    body.add(
        "geom",
        name=f"{name}_fender",
        type="box",
        size=[radius, width / 2, radius],
        pos=pos,
        mass=0.0,
        dclass="chassis",
        rgba=[0, 0, 0, 0],
        group=3,
    )
    wheel = body.add("body", name=name, pos=pos)
    joint = wheel.add("joint", name=name, type="hinge", axis=[0, 1, 0], damping=passive_damping or 0.0)
    tyres.append(
        wheel.add("geom", name=f"{name}_tyre", type="sphere", size=[radius], mass=mass, dclass="wheel")
    )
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


def _spring(body, p: ModelParams, name: str) -> None:
    """A caster's vertical spring (off a flat floor): the body slides on it within the caster's travel."""
    travel = p.caster_travel_m
    body.add(
        "joint",
        name=f"{name}_spring",
        type="slide",
        axis=[0, 0, 1],
        range=[-travel, travel],
        stiffness=p.caster_stiffness,
        damping=p.caster_damping,
    )


def _casters(body, p: ModelParams, bp: BodyParams, axle_x: float, sprung: bool = False) -> None:
    """The body's casters ahead of and behind its axle (``sprung``: each on a vertical spring)."""
    z = p.caster_radius_m - p.hitch_height_m
    for k, dx in ((1, bp.caster_offset_m), (2, -bp.caster_offset_m)):
        name = f"caster_{k}"
        pos = [axle_x + dx, 0.0, z]
        if p.caster == "ball":
            holder = body
            if sprung:  # a rigid caster ahead of the axle would lift the driven wheels off a slope
                holder = body.add("body", name=f"{name}_mount", pos=[pos[0], 0.0, 0.0])
                _spring(holder, p, name)
                pos = [0.0, 0.0, z]
            holder.add(
                "geom", name=name, type="sphere", size=[p.caster_radius_m], pos=pos, dclass="ball_caster"
            )
            continue
        # Swivel caster: a vertical pivot above the wheel, the wheel trailing it.
        pivot = body.add("body", name=name, pos=[pos[0], 0.0, 0.0])
        if sprung:
            _spring(pivot, p, name)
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


def _chassis_geoms(body, bp: BodyParams, fp: Footprint, axle_x: float, colour):
    """The chassis box on the footprint (its height the body's): it collides with the obstacles and with the
    other chassis (``contype`` = ``conaffinity`` = 2), never with the floor or the wheels."""
    height = bp.size_m[2]
    return body.add(
        "geom",
        name="chassis",
        type="box",
        size=[(fp.front_m + fp.rear_m) / 2, fp.width_m / 2, height / 2],
        pos=[axle_x + (fp.front_m - fp.rear_m) / 2, 0.0, height / 2],
        mass=bp.mass_kg,
        rgba=colour,
        dclass="chassis",
    )


def _add_defaults(model: mjcf.RootElement) -> None:
    """Default classes of a model or component (each component carries its own)."""
    d_body = model.default.add("default", dclass="body")
    d_body.geom.contype = 0  # tongues and payloads never touch anything
    d_body.geom.conaffinity = 0
    d_chassis = model.default.add("default", dclass="chassis")
    d_chassis.geom.contype = CHASSIS_BIT  # the chassis touch obstacles and each other, not the ground
    d_chassis.geom.conaffinity = CHASSIS_BIT
    d_wheel = model.default.add("default", dclass="wheel")
    d_wheel.geom.friction = [1.0, 0.005, 0.0001]
    d_wheel.geom.condim = 3
    d_wheel.geom.priority = 0
    d_wheel.geom.group = 3  # collision only: hidden in the viewer's default groups
    d_wheel.geom.rgba = [0.1, 0.1, 0.1, 0.3]
    d_visual = model.default.add("default", dclass="visual")
    d_visual.geom.contype = 0
    d_visual.geom.conaffinity = 0
    d_visual.geom.group = 2  # Menagerie's visual group (collision geoms are in group 3)
    d_visual.geom.rgba = [0.1, 0.1, 0.1, 1]
    d_ball = model.default.add("default", dclass="ball_caster")
    d_ball.geom.condim = 1
    d_ball.geom.priority = 2
    d_ball.geom.friction = [0.0, 0.0, 0.0]
    d_ball.geom.mass = 0.1
    d_ball.geom.rgba = [0.6, 0.6, 0.6, 1]


def _trailer(i: int, p: ModelParams, parent_site) -> dict:
    """Build trailer ``i`` as a component and attach it at ``parent_site``."""
    v, bp = p.vehicle, p.trailer_body(i)
    f, r = v.hitch_front_m[i - 1], v.hitch_rear_m[i]
    model = mjcf.RootElement(model=f"trailer_{i}")
    _add_defaults(model)
    chassis = model.worldbody.add("body", name="chassis")
    stop = p.hitch_stop_rad[i - 1] if p.hitch_stop_rad else None
    limits = {"range": [-stop, stop]} if stop is not None else {}  # a mechanical stop, either way
    hitch = chassis.add(
        "joint", name="hitch", type="hinge", axis=[0, 0, 1], damping=p.hitch_damping, **limits
    )
    if (
        p.uneven_ground
    ):  # off a flat floor the trailer pitches and rolls about its hitch (a ball-like coupling)
        for name, axis, limit in (
            ("hitch_pitch", [0, 1, 0], p.hitch_pitch_range_rad),
            ("hitch_roll", [1, 0, 0], p.hitch_roll_range_rad),
        ):
            chassis.add(
                "joint", name=name, type="hinge", axis=axis, range=[-limit, limit], damping=p.hitch_damping
            )
    chassis.add(
        "geom",
        name="tongue",
        type="capsule",
        fromto=[0.0, 0.0, 0.0, -f, 0.0, 0.0],
        size=[0.015],
        mass=0.5,
        dclass="body",
    )
    chassis_geom = _chassis_geoms(chassis, bp, p.footprint(i), -f, [0.2, 0.45, 0.8, 1])
    payload = p.payload_kg[i - 1]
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
    tyres = []
    for side, y in (("left", bp.track_m / 2), ("right", -bp.track_m / 2)):
        _wheel(
            chassis,
            f"wheel_{side}",
            [-f, y, zw],
            bp.wheel_radius_m,
            bp.wheel_width_m,
            bp.wheel_mass_kg,
            p.wheel_damping,
            tyres,
        )
    _casters(chassis, p, bp, -f)
    axle = chassis.add("site", name="axle", pos=[-f, 0.0, 0.0], size=[0.02])
    rear = chassis.add("site", name="rear_hitch", pos=[-f - r, 0.0, 0.0], size=[0.015])
    pot = model.sensor.add("jointpos", name="hitch_pot", joint=hitch)
    axle_vel = model.sensor.add("velocimeter", name="axle_vel", site=axle)
    touch, ground = _contact_sensors(model, chassis_geom, tyres)
    quat = model.sensor.add("framequat", name="axle_quat", objtype="site", objname=axle)
    parent_site.attach(model)
    return {
        "hitch": hitch,
        "pot": pot,
        "axle_vel": axle_vel,
        "rear": rear,
        "touch": touch,
        "ground": ground,
        "quat": quat,
    }


def _drive(root: mjcf.RootElement, p: ModelParams, joint):
    """A driven wheel's actuator; its control is the commanded wheel speed [rad/s].

    The servo: ``τ = kv (ω_cmd − ω)`` within ± the torque bound. The DC motor: the voltage is
    ``kt ω_cmd`` up to the supply ``V``, and ``τ = kt i = (kt / R)(V_a − kt ω)``; so a general actuator
    of gain ``kt² / R`` on the command (clamped at the no-load speed ``V / kt``) and bias ``−kt² / R``
    on the speed: below the clamp a servo of gain ``kt² / R``, at it the motor's speed–torque line.
    """
    name = f"{joint.name}_motor"
    if p.drive != "dc_motor":
        return root.actuator.add(
            "velocity",
            name=name,
            joint=joint,
            kv=p.wheel_kv,
            forcerange=[-p.wheel_torque_max_nm, p.wheel_torque_max_nm],  # limited: MuJoCo's "auto"
        )
    gain, top = p.drive_gain, p.no_load_speed_radps
    return root.actuator.add(
        "general",
        name=name,
        joint=joint,
        gainprm=[gain],
        biasprm=[0.0, 0.0, -gain],
        biastype="affine",
        ctrlrange=[-top, top],
    )


def _front_axle(robot, p: ModelParams, zw: float, tyres: list) -> tuple:
    """A car's front axle, ``L`` ahead of the driven one: on each side a steering knuckle on a vertical
    hinge (its range the inner wheel's Ackermann angle at the bicycle's steering bound, so that full lock is
    reachable), and on it a free-rolling wheel of the robot's size. Returns the steering hinges (left,
    right)."""
    car, bp = p.car, p.robot
    joints = []
    for side, y in (("left", bp.track_m / 2), ("right", -bp.track_m / 2)):
        knuckle = robot.add("body", name=f"knuckle_{side}", pos=[car.wheelbase_m, y, 0.0])
        knuckle.add("inertial", pos=[0, 0, zw], mass=0.2, diaginertia=[1e-3, 1e-3, 1e-3])
        joints.append(
            knuckle.add(
                "joint",
                name=f"steer_{side}",
                type="hinge",
                axis=[0, 0, 1],
                range=[-steer_range(p), steer_range(p)],
                damping=car.steer_damping,
                armature=0.01,
            )
        )
        _wheel(
            knuckle,
            f"front_{side}",
            [0.0, 0.0, zw],
            bp.wheel_radius_m,
            bp.wheel_width_m,
            bp.wheel_mass_kg,
            p.wheel_damping,
            tyres,
        )
    return tuple(joints)


def _steer_servo(root: mjcf.RootElement, p: ModelParams, joint):
    """A steering hinge's position servo; its control is the wheel's Ackermann angle [rad], followed with
    the declared first-order lag (MuJoCo's ``timeconst``: the control filtered exactly)."""
    car = p.car
    return root.actuator.add(
        "position",
        name=f"{joint.name}_servo",
        joint=joint,
        kp=car.steer_kp,
        timeconst=car.steer_time_constant_s,
        ctrlrange=[-steer_range(p), steer_range(p)],
    )


def _contact_sensors(model: mjcf.RootElement, chassis, tyres: list) -> tuple:
    """A body's ``contact`` sensors: its chassis' contacts (with an obstacle or another chassis) and each
    wheel's with the ground (0: lifted)."""
    touch = model.sensor.add("contact", name="chassis_touch", geom1=chassis, data="found")
    ground = [model.sensor.add("contact", name=f"{t.name}_ground", geom1=t, data="found") for t in tyres]
    return touch, ground


def _look_at_xyaxes(eye: np.ndarray, target: np.ndarray) -> list[float]:
    """Camera ``xyaxes`` (right, up) for a camera at ``eye`` looking at ``target`` (MuJoCo looks along −z)."""
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return [*right.tolist(), *up.tolist()]


def new_root(p: ModelParams, model_name: str | None = None) -> mjcf.RootElement:
    """An empty model with the compiler and simulation options the vehicle needs."""
    root = mjcf.RootElement(model=model_name or f"psr2_{p.vehicle.trailers}_trailers")
    root.compiler.angle = "radian"
    root.option.timestep = p.timestep_s
    root.option.integrator = p.integrator
    root.option.cone = p.cone
    root.option.impratio = p.impratio
    if p.noslip_iterations:
        root.option.noslip_iterations = p.noslip_iterations
    root.option.flag.autoreset = "disable"  # a divergence must be seen, not silently reset
    return root


def add_vehicle(root: mjcf.RootElement, p: ModelParams) -> VehicleModel:
    """Add the robot with ``p.vehicle.trailers`` trailers, its actuators and sensors to ``root``."""
    v, bp = p.vehicle, p.robot
    n = v.trailers
    _add_defaults(root)
    robot = root.worldbody.add("body", name="robot", pos=[0, 0, p.hitch_height_m])
    root_joint = robot.add("freejoint", name="root")
    chassis = _chassis_geoms(robot, bp, p.footprint(0), 0.0, [0.85, 0.3, 0.25, 1])
    zw = bp.wheel_radius_m - p.hitch_height_m
    tyres: list = []
    wheel_joints = tuple(
        _wheel(
            robot,
            f"wheel_{side}",
            [0.0, y, zw],
            bp.wheel_radius_m,
            bp.wheel_width_m,
            bp.wheel_mass_kg,
            None,
            tyres,
        )
        for side, y in (("left", bp.track_m / 2), ("right", -bp.track_m / 2))
    )
    steer_joints: tuple = ()
    if p.car is None:
        _casters(robot, p, bp, 0.0, sprung=p.uneven_ground)
    else:  # a car: the steered front axle instead of the casters
        steer_joints = _front_axle(robot, p, zw, tyres)
    axle = robot.add("site", name="axle", pos=[0, 0, 0], size=[0.02])
    centres = [
        robot.add("site", name=f"wheel_{side}_centre", pos=[0.0, y, zw], size=[0.01])
        for side, y in (("left", bp.track_m / 2), ("right", -bp.track_m / 2))
    ]
    rear = robot.add("site", name="rear_hitch", pos=[-v.hitch_rear_m[0], 0, 0], size=[0.015])
    # Tracking camera: keeps its offset from the whole train's centre of mass, seen from the right side.
    length = v.length_m
    target = np.array([-0.5 * length, 0.0, 0.0])
    eye = target + np.array([-0.4 * length - 1.0, -0.9 * length - 2.5, 0.6 * length + 2.0])
    robot.add("camera", name="track", mode="trackcom", pos=eye, xyaxes=_look_at_xyaxes(eye, target), fovy=45)

    actuators = tuple(_drive(root, p, j) for j in wheel_joints)
    pose_pos = root.sensor.add("framepos", name="robot_pos", objtype="site", objname=axle)
    pose_quat = root.sensor.add("framequat", name="robot_quat", objtype="site", objname=axle)
    wheel_sensors = tuple(root.sensor.add("jointvel", name=f"{j.name}_vel", joint=j) for j in wheel_joints)
    centre_sensors = tuple(root.sensor.add("velocimeter", name=f"{s.name}_vel", site=s) for s in centres)
    axle_sensors = [root.sensor.add("velocimeter", name="axle_vel", site=axle)]
    encoders = tuple(root.sensor.add("jointpos", name=f"{j.name}_angle", joint=j) for j in wheel_joints)
    gyro = root.sensor.add("gyro", name="robot_gyro", site=axle)
    forces = tuple(root.sensor.add("actuatorfrc", name=f"{a.name}_torque", actuator=a) for a in actuators)
    touch, ground = _contact_sensors(root, chassis, tyres)
    chassis_sensors, ground_sensors, quats = [touch], list(ground), [pose_quat]
    steer_servos = tuple(_steer_servo(root, p, j) for j in steer_joints)
    steer_sensors = tuple(root.sensor.add("jointpos", name=f"{j.name}_angle", joint=j) for j in steer_joints)

    hitches, pots = [], []
    site = rear
    for i in range(1, n + 1):
        t = _trailer(i, p, site)
        hitches.append(t["hitch"])
        pots.append(t["pot"])
        axle_sensors.append(t["axle_vel"])
        chassis_sensors.append(t["touch"])
        ground_sensors.extend(t["ground"])
        quats.append(t["quat"])
        site = t["rear"]
    return VehicleModel(
        root=root,
        root_joint=root_joint,
        hitch_joints=hitches,
        hitch_sensors=pots,
        axle_sensors=axle_sensors,
        wheel_actuators=actuators,
        wheel_sensors=wheel_sensors,
        wheel_centre_sensors=centre_sensors,
        wheel_encoders=encoders,
        pose_pos=pose_pos,
        pose_quat=pose_quat,
        chassis_sensors=chassis_sensors,
        ground_sensors=ground_sensors,
        body_quats=quats,
        robot_gyro=gyro,
        motor_forces=forces,
        steer_actuators=steer_servos,
        steer_sensors=steer_sensors,
    )


def build_vehicle(p: ModelParams) -> VehicleModel:
    """The vehicle alone (what ``models/psr2_N.xml`` holds): no floor, light or world camera."""
    return add_vehicle(new_root(p), p)


def to_xml(root: mjcf.RootElement) -> str:
    """The MJCF text of a generated model, as PyMJCF writes it (its scoped names: ``trailer_1/hitch``)."""
    return root.to_xml_string(precision=XML_PRECISION)


def portable_xml(root: mjcf.RootElement, wheel_speed_max_radps: float) -> str:
    """The model as a file others can use (``models/``, ``trailersim model``).

    PyMJCF scopes the names of attached components with ``/``, which no MJCF parser of PyMJCF's reads
    back (``dm_control.mjcf.from_path``: "an identifier cannot contain a '/'"); here every identifier and
    reference has its ``/`` replaced (:func:`portable_name`), file paths excepted. Following MuJoCo
    Menagerie, the wheel servos get a ``ctrlrange`` (± ``wheel_speed_max_radps``, the fastest wheel speed
    the limits allow) and the model a ``home`` keyframe (at rest, as generated).
    """
    import mujoco
    from lxml import etree

    tree = root.to_xml(precision=XML_PRECISION)
    model = tree.get("model", "model")
    for element in tree.iter():
        for key, value in element.attrib.items():
            if key != "file" and "/" in value:
                element.set(key, portable_name(value, model))
    actuators = tree.find("actuator")
    for servo in actuators if actuators is not None else ():
        limit = float(wheel_speed_max_radps)
        if servo.get("ctrlrange") is None:  # a DC motor's is its no-load speed already
            servo.set("ctrlrange", f"{-limit:.6g} {limit:.6g}")
    text = etree.tostring(tree, pretty_print=True, encoding="unicode")
    qpos0 = mujoco.MjModel.from_xml_string(text).qpos0
    keyframe = etree.SubElement(tree, "keyframe")
    etree.SubElement(keyframe, "key", name="home", qpos=" ".join(f"{q:.9g}" for q in qpos0))
    return etree.tostring(tree, pretty_print=True, encoding="unicode")
