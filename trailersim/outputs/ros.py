"""A run as ROS 2 messages in one MCAP file (``DIR/run.mcap``), for Foxglove, rerun, RViz and rosbag2.

The file is what ``ros2 bag record`` would have written of a ROS 2 system running the scenario: MCAP's
``ros2`` profile, messages in CDR under the standard definitions of ROS 2 Jazzy (``ros2msg`` schemas),
stamped on the simulation clock (t = 0 at the first row). Per engine ``E`` (``kinematic``, ``physics``),
every control step:

- ``/E/tf`` (tf2_msgs/TFMessage): ``map → E/robot`` (the true pose), each hitch ``E/PARENT → E/trailer``
  by its angle and, with a car-like tractor, each steering knuckle by its wheel's Ackermann angle;
  ``/E/tf_static`` (once) the fixed frames: each trailer's axle, the last body's rear hitch (the tracked
  hinge point) and the wheels. The frames are the links of ``trailersim model --urdf`` prefixed ``E/``:
  one tree rooted at ``map`` holds both trains;
- ``/E/joint_states`` (sensor_msgs/JointState): the true hitch angles ``φ_i`` [rad] under the model's
  joint names (and a car's two steering angles);
- ``/E/hitch_measured`` and ``/E/hitch_estimated`` (sensor_msgs/JointState): the hitch sensors'
  readings and the estimator's estimates;
- ``/E/odom`` (nav_msgs/Odometry): the pose estimate in ``map``, its twist the estimate's rate in the
  robot's frame;
- ``/E/cmd_vel`` (geometry_msgs/Twist): the command applied, ``v0`` and ``ω0``; with a car-like tractor
  also ``/E/cmd_steer`` (std_msgs/Float64): the bicycle steering angle it was applied with [rad];

and once, at t = 0: ``/path`` (nav_msgs/Path, the reference), ``/world`` (visualization_msgs/MarkerArray:
walls, boxes, cylinders, ramps, sills); ``/clock`` (rosgraph_msgs/Clock) every control step. Heights are
the body frames' (the traces carry no pitch, roll or height). The messages are built and serialised by
``rosbags`` (its typestore holds the ROS 2 distributions' definitions) and written by ``mcap`` in
zstd-compressed chunks: the ``ros`` extra (``pip install "trailersim[ros]"``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from trailersim.engines import Engine
from trailersim.engines.trace import Trace
from trailersim.mjcf.links import Chain, chain_of
from trailersim.outputs.files import write_whole
from trailersim.scenario import Scenario

INSTALL_HINT = 'MCAP files need the mcap and rosbags packages: pip install "trailersim[ros]"'
PATH_SAMPLES = 400
CHUNK_BYTES = 1 << 20
NO_COVARIANCE = np.zeros(36)  # the estimators give no covariance
MAP = "map"
OBSTACLE_RGBA = (0.55, 0.55, 0.55, 1.0)
ELEVATION_RGBA = (0.75, 0.67, 0.47, 1.0)
# topic → its message type (the file's schemas); ENGINE stands for each engine's name
TOPICS = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/path": "nav_msgs/msg/Path",
    "/world": "visualization_msgs/msg/MarkerArray",
    "/ENGINE/tf": "tf2_msgs/msg/TFMessage",
    "/ENGINE/tf_static": "tf2_msgs/msg/TFMessage",
    "/ENGINE/joint_states": "sensor_msgs/msg/JointState",
    "/ENGINE/hitch_measured": "sensor_msgs/msg/JointState",
    "/ENGINE/hitch_estimated": "sensor_msgs/msg/JointState",
    "/ENGINE/odom": "nav_msgs/msg/Odometry",
    "/ENGINE/cmd_vel": "geometry_msgs/msg/Twist",
}
CAR_TOPICS = {"/ENGINE/cmd_steer": "std_msgs/msg/Float64"}


LATCHED = ("/path", "/world", "tf_static")  # topics written once: offered transient_local, as tf2 expects


def qos_profiles(topic: str) -> str:
    """The ``offered_qos_profiles`` the ``ros2`` profile asks of each channel (rosbag2's YAML, as Jazzy
    writes it): reliable, keep-last; the topics written once are transient-local (a late subscriber, such as
    tf2's on ``/tf_static``, still gets them), the rest volatile."""
    from io import StringIO

    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    from rosbags.rosbag2.metadata import dump_qos_v9
    from ruamel.yaml import YAML

    latched = topic.endswith(LATCHED)
    never = QosTime(sec=9223372036, nsec=854775807)  # rclcpp's "infinite" duration
    qos = Qos(
        history=QosHistory.KEEP_LAST,
        depth=1 if latched else 10,
        reliability=QosReliability.RELIABLE,
        durability=QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
        deadline=never,
        lifespan=never,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=never,
        avoid_ros_namespace_conventions=False,
    )
    stream = StringIO()
    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    yaml.dump(dump_qos_v9([qos]), stream)
    return stream.getvalue().strip()


class RosMissing(ImportError):
    """mcap or rosbags is not installed (the message says how to install them)."""


def require_ros() -> Any:
    """The ROS 2 Jazzy typestore of ``rosbags`` (``mcap`` checked too).

    Raises:
        RosMissing: either package is not installed.
    """
    try:
        import mcap.writer  # noqa: F401
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise RosMissing(INSTALL_HINT) from None
    return get_typestore(Stores.ROS2_JAZZY)


def topics(engines: list[Engine], car: bool) -> dict[str, str]:
    """Every topic of a run's file and its message type."""
    out = {}
    for topic, kind in {**TOPICS, **(CAR_TOPICS if car else {})}.items():
        if "ENGINE" in topic:
            out.update({topic.replace("ENGINE", str(e)): kind for e in engines})
        else:
            out[topic] = kind
    return out


def nanoseconds(t: np.ndarray) -> np.ndarray:
    """Times [s] as integer nanoseconds (rounded: the rows' times are multiples of the control period)."""
    return np.rint(np.asarray(t, dtype=float) * 1e9).astype(np.int64)


class _Messages:
    """Builds the messages of one file from the typestore's classes."""

    def __init__(self, store: Any) -> None:
        self.store = store
        self.T = T = store.types
        self._time, self._header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
        self._vector, self._quaternion = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
        self._transform, self._stamped = (
            T["geometry_msgs/msg/Transform"],
            T["geometry_msgs/msg/TransformStamped"],
        )
        self._stamp: tuple[int, Any] = (-1, None)  # the last time made: a row's messages share it

    def time(self, ns: int) -> Any:
        if self._stamp[0] != ns:
            self._stamp = (ns, self._time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000)))
        return self._stamp[1]

    def header(self, ns: int, frame: str) -> Any:
        return self._header(stamp=self.time(ns), frame_id=frame)

    def vector(self, x: float, y: float, z: float) -> Any:
        return self._vector(x=float(x), y=float(y), z=float(z))

    def yaw(self, yaw: float) -> Any:
        return self._quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))

    def pose(self, x: float, y: float, z: float, yaw: float) -> Any:
        point = self.T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z))
        return self.T["geometry_msgs/msg/Pose"](position=point, orientation=self.yaw(yaw))

    def transform(self, ns: int, parent: str, child: str, xyz, yaw: float) -> Any:
        return self._stamped(
            header=self.header(ns, parent),
            child_frame_id=child,
            transform=self._transform(translation=self.vector(*xyz), rotation=self.yaw(yaw)),
        )

    def joints(self, ns: int, names: list[str], position: np.ndarray) -> Any:
        empty = np.zeros(0)
        return self.T["sensor_msgs/msg/JointState"](
            header=self.header(ns, ""),
            name=names,
            position=np.ascontiguousarray(position, dtype=np.float64),
            velocity=empty,
            effort=empty,
        )

    def twist(self, vx: float, wz: float) -> Any:
        return self.T["geometry_msgs/msg/Twist"](
            linear=self.vector(vx, 0.0, 0.0), angular=self.vector(0.0, 0.0, wz)
        )

    def color(self, rgba) -> Any:
        return self.T["std_msgs/msg/ColorRGBA"](r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])

    def serialize(self, msg: Any) -> memoryview:
        return self.store.serialize_cdr(msg, msg.__msgtype__)


def _markers(m: _Messages, sc: Scenario) -> Any:
    """The world's solids as markers in ``map``: ``obstacles`` (walls, boxes, cylinders) and ``elevation``
    (ramps, sills, bumps)."""
    T = m.T
    Marker = T["visualization_msgs/msg/Marker"]
    markers = []
    groups = (
        ("obstacles", [e.solid() for _, e in sc.world.obstacles], OBSTACLE_RGBA),
        ("elevation", [e.solid() for e in sc.world.ground], ELEVATION_RGBA),
    )
    for ns_name, solids, rgba in groups:
        for k, s in enumerate(solids):
            cube = s.kind == "box"
            markers.append(
                Marker(
                    header=m.header(0, MAP),
                    ns=ns_name,
                    id=k,
                    type=Marker.CUBE if cube else Marker.CYLINDER,
                    action=Marker.ADD,
                    pose=m.pose(*s.center, s.yaw_rad),
                    scale=m.vector(*(2.0 * h for h in s.half_size)),
                    color=m.color(rgba),
                    lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
                    frame_locked=False,
                    points=[],
                    colors=[],
                    texture_resource="",
                    texture=T["sensor_msgs/msg/CompressedImage"](
                        header=m.header(0, ""), format="", data=np.zeros(0, dtype=np.uint8)
                    ),
                    uv_coordinates=[],
                    text="",
                    mesh_resource="",
                    mesh_file=T["visualization_msgs/msg/MeshFile"](
                        filename="", data=np.zeros(0, dtype=np.uint8)
                    ),
                    mesh_use_embedded_materials=False,
                )
            )
    return T["visualization_msgs/msg/MarkerArray"](markers=markers)


def _path(m: _Messages, sc: Scenario) -> Any:
    s = np.linspace(0.0, sc.path.length, PATH_SAMPLES + 1)
    samples = sc.path.sample(s)
    stamped = m.T["geometry_msgs/msg/PoseStamped"]
    poses = [stamped(header=m.header(0, MAP), pose=m.pose(x, y, 0.0, psi)) for x, y, psi, _ in samples]
    return m.T["nav_msgs/msg/Path"](header=m.header(0, MAP), poses=poses)


def _odometry_twist(trace: Trace, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The pose estimate's rate: forward speed in its own frame [m/s] and yaw rate [rad/s], per row."""
    x, y = trace.column("est_x0"), trace.column("est_y0")
    th = np.unwrap(trace.column("est_theta0"))
    if len(th) < 2:
        return np.zeros(len(th)), np.zeros(len(th))
    dx, dy, dth = (np.gradient(c, dt) for c in (x, y, th))
    return np.cos(th) * dx + np.sin(th) * dy, dth


class _File:
    """The MCAP writer with one schema per message type and one channel per topic."""

    def __init__(self, stream: Any, m: _Messages, kinds: dict[str, str]) -> None:
        from mcap.writer import CompressionType, Writer

        self.m = m
        self.writer = Writer(stream, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD)
        self.writer.start(profile="ros2", library="trailersim")
        schemas: dict[str, int] = {}
        self.channels: dict[str, int] = {}
        self.sequence: dict[str, int] = {}
        for topic, kind in kinds.items():
            if kind not in schemas:
                text, _ = m.store.generate_msgdef(kind, ros_version=2)
                schemas[kind] = self.writer.register_schema(name=kind, encoding="ros2msg", data=text.encode())
            self.channels[topic] = self.writer.register_channel(
                topic=topic,
                message_encoding="cdr",
                schema_id=schemas[kind],
                metadata={"offered_qos_profiles": qos_profiles(topic)},
            )
            self.sequence[topic] = 0

    def write(self, topic: str, ns: int, msg: Any) -> None:
        seq = self.sequence[topic]
        self.writer.add_message(
            self.channels[topic],
            log_time=int(ns),
            data=self.m.serialize(msg),
            publish_time=int(ns),
            sequence=seq,
        )
        self.sequence[topic] = seq + 1

    def finish(self) -> None:
        self.writer.finish()


class _EngineRows:
    """One engine's messages, row by row (the writer interleaves the engines in time order)."""

    def __init__(self, f: _File, chain: Chain, engine: Engine, trace: Trace, dt: float, car: bool) -> None:
        self.f, self.chain, self.car = f, chain, car
        self.prefix = f"{engine}/"
        self.topic = {  # the engine's topics by their last part: "tf" → "/physics/tf"
            t.rsplit("/", 1)[1]: t.replace("ENGINE", str(engine))
            for t in {**TOPICS, **CAR_TOPICS}
            if "ENGINE" in t
        }
        self.ns = nanoseconds(trace.column("t"))
        self.rows = len(self.ns)
        self.pose = np.column_stack([trace.column(c) for c in ("x0", "y0", "theta0")])
        self.phi = trace.columns_like("phi_")
        self.meas, self.est = trace.columns_like("phi_meas_"), trace.columns_like("phi_est_")
        self.est_pose = np.column_stack([trace.column(c) for c in ("est_x0", "est_y0", "est_theta0")])
        self.cmd = np.column_stack([trace.column("v0_cmd"), trace.column("w0_cmd")])
        self.rate = np.column_stack(_odometry_twist(trace, dt))
        if car:  # the true steering: the physics' measured hinges, the kinematic plant's applied angle
            self.steer_cmd = trace.column("steer_cmd")
            self.steer = trace.column("steer_actual") if "steer_actual" in trace.columns else self.steer_cmd
        self.hitch_names = [j.name for j in chain.hitches]
        self.names = self.hitch_names + [j.name for j in chain.steering]
        self.robot = self.prefix + chain.root

    def write_static(self) -> None:
        """The fixed frames, once, at the first row's time."""
        m, p, t = self.f.m, self.prefix, int(self.ns[0])
        statics = [m.transform(t, p + j.parent, p + j.child, j.xyz, j.yaw) for j in self.chain.fixed]
        self.f.write(self.topic["tf_static"], t, m.T["tf2_msgs/msg/TFMessage"](transforms=statics))

    def write_row(self, r: int) -> None:
        f, m, p, chain, T = self.f, self.f.m, self.prefix, self.chain, self.f.m.T
        t = int(self.ns[r])
        x0, y0, th0 = self.pose[r]
        transforms = [m.transform(t, MAP, self.robot, (x0, y0, chain.height_m), th0)]
        angles = [float(a) for a in self.phi[r]]
        transforms += [
            m.transform(t, p + j.parent, p + j.child, j.xyz, -a)
            for j, a in zip(chain.hitches, angles, strict=True)
        ]
        if self.car:
            wheels = chain.ackermann(float(self.steer[r]))
            transforms += [
                m.transform(t, p + j.parent, p + j.child, j.xyz, a)
                for j, a in zip(chain.steering, wheels, strict=True)
            ]
            angles += list(wheels)
        f.write(self.topic["tf"], t, T["tf2_msgs/msg/TFMessage"](transforms=transforms))
        f.write(self.topic["joint_states"], t, m.joints(t, self.names, np.array(angles)))
        f.write(self.topic["hitch_measured"], t, m.joints(t, self.hitch_names, self.meas[r]))
        f.write(self.topic["hitch_estimated"], t, m.joints(t, self.hitch_names, self.est[r]))
        ex, ey, eth = self.est_pose[r]
        f.write(
            self.topic["odom"],
            t,
            T["nav_msgs/msg/Odometry"](
                header=m.header(t, MAP),
                child_frame_id=self.robot,
                pose=T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=m.pose(ex, ey, chain.height_m, eth), covariance=NO_COVARIANCE
                ),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=m.twist(*self.rate[r]), covariance=NO_COVARIANCE
                ),
            ),
        )
        f.write(self.topic["cmd_vel"], t, m.twist(*self.cmd[r]))
        if self.car:
            f.write(self.topic["cmd_steer"], t, T["std_msgs/msg/Float64"](data=float(self.steer_cmd[r])))


def write_mcap(path: str | Path, sc: Scenario, traces: Mapping[Engine, Trace]) -> None:
    """Write the run's traces as ROS 2 messages in the MCAP file ``path`` (renamed into place when
    complete; see the module's text for the topics).

    Raises:
        RosMissing: mcap or rosbags is not installed.
        OutputError: the file cannot be written.
    """
    m = _Messages(require_ros())
    engines = [Engine(e) for e in traces]
    car = sc.physics.car is not None
    chain = chain_of(sc.physics)
    dt = sc.controller.period_s

    def write(tmp: str) -> None:
        with open(tmp, "wb") as stream:
            f = _File(stream, m, topics(engines, car))
            f.write("/path", 0, _path(m, sc))
            f.write("/world", 0, _markers(m, sc))
            each = [_EngineRows(f, chain, e, traces[e], dt, car) for e in engines]
            each = [e for e in each if e.rows]
            for e in each:
                e.write_static()
            Clock = m.T["rosgraph_msgs/msg/Clock"]
            for r in range(max((e.rows for e in each), default=0)):  # time order, both engines
                t = int(max(e.ns[r] for e in each if r < e.rows))
                f.write("/clock", t, Clock(clock=m.time(t)))
                for e in each:
                    if r < e.rows:
                        e.write_row(r)
            f.finish()

    write_whole(Path(path), write)
