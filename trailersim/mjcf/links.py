"""The vehicle's frames as a tree of links and joints, named as in the generated MJCF.

One description of the train's frames for the tools outside MuJoCo: the URDF (:mod:`trailersim.mjcf.urdf`)
and the ROS 2 transforms of a run (:mod:`trailersim.outputs.ros`) are both made from :func:`chain_of`,
from the same parameters as the MJCF (:mod:`trailersim.mjcf.vehicle`), with its frames and its portable
names (``trailersim model``'s, ``/`` written ``-``):

- ``robot``: the robot's frame, on its (rear) axle's midpoint at the hitch height, x forward;
- ``trailer_1-chassis``, ``trailer_1-trailer_2-chassis``, …: each trailer's frame, on its hitch, x along
  the trailer towards its tongue; joint ``…-hitch`` turns it about z by **minus** the hitch angle
  ``φ_i = θ_{i-1} − θ_i`` (the MJCF's hinge angle is ``−φ_i``; the URDF's axis is ``−z``, so that its
  joint position is ``φ_i`` itself, the CSV's ``phi_i``);
- fixed frames: each trailer's axle (``…-axle``), the last body's rear hitch (``…-rear_hitch``: the
  tracked hinge point, the CSV's ``hinge_x, hinge_y``), every wheel's centre;
- a car-like tractor: the steering knuckles ``knuckle_left``/``knuckle_right`` on joints
  ``steer_left``/``steer_right`` (about z, their positions the wheels' Ackermann angles), the front
  wheels on them.
"""

from __future__ import annotations

from dataclasses import dataclass

from trailersim.kinematics.drive import ackermann
from trailersim.mjcf.params import ModelParams


def trailer_prefix(i: int) -> str:
    """Name prefix of trailer ``i`` (1-based): ``trailer_1/.../trailer_i/``; ``""`` for the robot."""
    return "".join(f"trailer_{k}/" for k in range(1, i + 1))


def portable_name(value: str, model: str) -> str:
    """A PyMJCF scoped identifier as one that PyMJCF reads back: ``trailer_1/trailer_2/hitch`` →
    ``trailer_1-trailer_2-hitch``, the class ``trailer_1/`` → ``trailer_1``, the root class ``/`` →
    ``model``."""
    return value.rstrip("/").replace("/", "-") or model


@dataclass(frozen=True)
class Link:
    """A joint from ``parent`` to ``child``: the child's frame at ``xyz`` [m] in the parent's, turned by
    ``yaw`` [rad] (fixed frames) or by the joint's angle about ``axis`` (``kind`` ``"revolute"``, within
    ``±limit_rad``; ``"continuous"`` when the hinge has no stop)."""

    name: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    kind: str = "fixed"
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    limit_rad: float | None = None
    yaw: float = 0.0


@dataclass(frozen=True)
class Chain:
    """The link tree of one vehicle (:func:`chain_of`).

    Attributes:
        root: the robot's link.
        height_m: the body frames' height above a flat floor [m].
        hitches: the hitch joints, trailer 1 first.
        steering: a car-like tractor's steering joints (left, right); empty for a differential drive.
        fixed: the fixed frames.
        wheelbase_m, track_m: the car's wheelbase and the robot's track [m] (the Ackermann angles).
    """

    root: str
    height_m: float
    hitches: tuple[Link, ...]
    steering: tuple[Link, ...]
    fixed: tuple[Link, ...]
    wheelbase_m: float
    track_m: float

    @property
    def links(self) -> tuple[Link, ...]:
        """Every joint, in tree order (each parent before its children)."""
        moving = {j.child: j for j in (*self.hitches, *self.steering)}
        order: list[Link] = []
        seen = {self.root}
        pending = [*moving.values(), *self.fixed]
        while pending:  # a few dozen links: the simple fixed point is plenty
            ready = [j for j in pending if j.parent in seen]
            for j in ready:
                order.append(j)
                seen.add(j.child)
            pending = [j for j in pending if j not in ready]
        return tuple(order)

    def ackermann(self, steer_rad: float) -> tuple[float, float]:
        """The steering joints' angles (left, right) [rad] of the bicycle angle ``steer_rad``."""
        return ackermann(steer_rad, self.wheelbase_m, self.track_m)


def steer_range(p: ModelParams) -> float:
    """A steering hinge's range either way [rad]: the inner wheel's Ackermann angle at the bicycle's bound
    ``steer_max_rad`` (the inner wheel turns further than the bicycle angle; the outer one less)."""
    return ackermann(p.car.steer_max_rad, p.car.wheelbase_m, p.robot.track_m)[0]


def _name(scope: str, name: str) -> str:
    return portable_name(scope + name, "robot")


def chain_of(p: ModelParams) -> Chain:
    """The link tree of the vehicle that :func:`trailersim.mjcf.vehicle.build_vehicle` builds of ``p``."""
    v, bp = p.vehicle, p.robot
    n = v.trailers
    hitches, steering, fixed = [], [], []
    zw = bp.wheel_radius_m - p.hitch_height_m
    for side, y in (("left", bp.track_m / 2), ("right", -bp.track_m / 2)):
        fixed.append(Link(f"wheel_{side}_mount", "robot", f"wheel_{side}", (0.0, y, zw)))
    if p.car is not None:
        for side, y in (("left", bp.track_m / 2), ("right", -bp.track_m / 2)):
            knuckle = f"knuckle_{side}"
            steering.append(
                Link(
                    f"steer_{side}",
                    "robot",
                    knuckle,
                    (p.car.wheelbase_m, y, 0.0),
                    kind="revolute",
                    limit_rad=steer_range(p),
                )
            )
            fixed.append(Link(f"front_{side}_mount", knuckle, f"front_{side}", (0.0, 0.0, zw)))
    parent, axle = (
        "robot",
        0.0,
    )  # the parent's link and its axle in its frame (a trailer's frame is on its hitch)
    for i in range(1, n + 1):
        scope = trailer_prefix(i)
        chassis = _name(scope, "chassis")
        stop = p.hitch_stop_rad[i - 1] if p.hitch_stop_rad else None
        hitches.append(
            Link(
                _name(scope, "hitch"),
                parent,
                chassis,
                (axle - v.hitch_rear_m[i - 1], 0.0, 0.0),
                kind="continuous" if stop is None else "revolute",
                axis=(0.0, 0.0, -1.0),
                limit_rad=stop,
            )
        )
        f, tb = v.hitch_front_m[i - 1], p.trailer_body(i)
        fixed.append(Link(_name(scope, "axle_mount"), chassis, _name(scope, "axle"), (-f, 0.0, 0.0)))
        ztw = tb.wheel_radius_m - p.hitch_height_m
        for side, y in (("left", tb.track_m / 2), ("right", -tb.track_m / 2)):
            fixed.append(
                Link(
                    _name(scope, f"wheel_{side}_mount"), chassis, _name(scope, f"wheel_{side}"), (-f, y, ztw)
                )
            )
        parent, axle = chassis, -f
    scope = trailer_prefix(n)
    fixed.append(
        Link(
            _name(scope, "rear_hitch_mount"),
            parent,
            _name(scope, "rear_hitch"),
            (axle - v.hitch_rear_m[n], 0.0, 0.0),
        )
    )
    return Chain(
        root="robot",
        height_m=p.hitch_height_m,
        hitches=tuple(hitches),
        steering=tuple(steering),
        fixed=tuple(fixed),
        wheelbase_m=p.car.wheelbase_m if p.car is not None else 0.0,
        track_m=bp.track_m,
    )
