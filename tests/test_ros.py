"""ROS 2 interop: ``run --mcap`` read back by an independent decoder (mcap-ros2-support), and the URDF of
``model --urdf`` read by MuJoCo's own URDF parser against the MJCF of the same parameters."""

from __future__ import annotations

import builtins
import csv
import math
import shutil
import subprocess
from pathlib import Path

import mujoco
import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy.spatial.transform import Rotation

from trailersim.cli import main
from trailersim.mjcf.vehicle import build_vehicle, portable_xml
from trailersim.scenario import load_scenario

pytest.importorskip("mcap_ros2")
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

ROOT = Path(__file__).resolve().parents[1]
CORRIDOR = ROOT / "scenarios" / "corridor.toml"
CAR = ROOT / "scenarios" / "car_circle.toml"
# The top-level fields of the standard ROS 2 messages (common_interfaces, rcl_interfaces), in order
STANDARD_FIELDS = {
    "rosgraph_msgs/msg/Clock": ["clock"],
    "nav_msgs/msg/Path": ["header", "poses"],
    "visualization_msgs/msg/MarkerArray": ["markers"],
    "tf2_msgs/msg/TFMessage": ["transforms"],
    "sensor_msgs/msg/JointState": ["header", "name", "position", "velocity", "effort"],
    "nav_msgs/msg/Odometry": ["header", "child_frame_id", "pose", "twist"],
    "geometry_msgs/msg/Twist": ["linear", "angular"],
    "std_msgs/msg/Float64": ["data"],
}
PER_ENGINE = {
    "tf": "tf2_msgs/msg/TFMessage",
    "tf_static": "tf2_msgs/msg/TFMessage",
    "joint_states": "sensor_msgs/msg/JointState",
    "hitch_measured": "sensor_msgs/msg/JointState",
    "hitch_estimated": "sensor_msgs/msg/JointState",
    "odom": "nav_msgs/msg/Odometry",
    "cmd_vel": "geometry_msgs/msg/Twist",
}
ENGINES = ("kinematic", "physics")


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    data = np.array(rows[1:], dtype=float)
    return {name: data[:, i] for i, name in enumerate(rows[0])}


def read_mcap(path: Path) -> tuple[dict, dict[str, list]]:
    """``({topic: (schema name, encoding, schema text)}, {topic: [(log_time, message), ...]})``."""
    schemas, messages = {}, {}
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            assert channel.message_encoding == "cdr"
            schemas[channel.topic] = (schema.name, schema.encoding, schema.data.decode())
            messages.setdefault(channel.topic, []).append((message.log_time, decoded))
    return schemas, messages


def top_fields(text: str) -> list[str]:
    """The field names of a ``ros2msg`` schema's own message (before its first dependency)."""
    own = text.split("=" * 80)[0]
    fields = []
    for line in own.splitlines():
        line = line.split("#")[0].strip()
        if line and "=" not in line.split()[-1] and len(line.split()) >= 2:
            fields.append(line.split()[1])
    return fields


def stamp_ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def ns_of(t: np.ndarray) -> np.ndarray:
    return np.rint(t * 1e9).astype(np.int64)


@pytest.fixture(scope="module")
def corridor_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ros") / "corridor"
    assert main(["run", str(CORRIDOR), "--duration", "6", "--mcap", "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def corridor_mcap(corridor_run):
    return read_mcap(corridor_run / "run.mcap")


TURNING = """
[initial]
hitch_rad = [0.25, -0.2, 0.15]

[world]
cylinders = [{ center = [9.0, 9.0], radius_m = 0.3 }]
ramps = [{ center = [-9.0, 9.0], size = [2.0, 1.0], rise_m = 0.2, yaw_rad = 0.5 }]
"""


@pytest.fixture(scope="module")
def turning_run(tmp_path_factory) -> Path:
    """The 3-trailer circle started with bent hitches (every angle far from zero, both signs), with a
    cylinder and a ramp far off the path: a wrong sign or frame anywhere moves the train by centimetres."""
    folder = tmp_path_factory.mktemp("turning")
    scenario = folder / "turning.toml"
    scenario.write_text((ROOT / "scenarios" / "circle_r2.toml").read_text() + TURNING)
    out = folder / "out"
    assert main(["run", str(scenario), "--duration", "6", "--mcap", "--out", str(out), "--quiet"]) == 0
    for engine in ENGINES:  # the fixture is what it says
        phi = np.column_stack([read_csv(out / f"{engine}.csv")[f"phi_{i}"] for i in (1, 2, 3)])
        assert np.abs(phi).max(axis=1).min() > 0.05 and np.abs(phi).max(axis=0).min() > 0.1  # bent throughout
    return out


@pytest.fixture(scope="module")
def turning_mcap(turning_run):
    return read_mcap(turning_run / "run.mcap")


def test_every_topic_is_there_under_its_standard_schema(corridor_mcap):
    schemas, messages = corridor_mcap
    wanted = {"/clock": "rosgraph_msgs/msg/Clock", "/path": "nav_msgs/msg/Path"}
    wanted["/world"] = "visualization_msgs/msg/MarkerArray"
    wanted |= {f"/{e}/{name}": kind for e in ENGINES for name, kind in PER_ENGINE.items()}
    assert {topic: s[0] for topic, s in schemas.items()} == wanted
    for topic, (name, encoding, text) in schemas.items():
        assert encoding == "ros2msg"
        assert top_fields(text) == STANDARD_FIELDS[name], topic
    header = schemas["/physics/joint_states"][2]
    assert "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id" in header
    assert all(messages[t] for t in wanted)


def test_the_times_are_the_csvs_and_the_values_its_columns(turning_run, turning_mcap):
    _, messages = turning_mcap
    for engine in ENGINES:
        csv_ = read_csv(turning_run / f"{engine}.csv")
        t = ns_of(csv_["t"])
        n = sum(1 for c in csv_ if c.startswith("phi_") and c[4:].isdigit())

        def topic(name, engine=engine, t=t):
            got = messages[f"/{engine}/{name}"]
            assert [lt for lt, _ in got] == list(t), name
            return [m for _, m in got]

        joints = topic("joint_states")
        assert [stamp_ns(m.header.stamp) for m in joints] == list(t)
        assert joints[0].name == [
            "-".join([*(f"trailer_{k}" for k in range(1, i + 1)), "hitch"]) for i in range(1, n + 1)
        ]
        for prefix, name in (
            ("phi_", "joint_states"),
            ("phi_meas_", "hitch_measured"),
            ("phi_est_", "hitch_estimated"),
        ):
            got = np.array([m.position for m in topic(name)])
            want = np.column_stack([csv_[f"{prefix}{i}"] for i in range(1, n + 1)])
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12, err_msg=name)
        odom = topic("odom")
        pose = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for m in odom])
        np.testing.assert_allclose(pose, np.column_stack([csv_["est_x0"], csv_["est_y0"]]), atol=1e-12)
        yaw = np.array([2 * math.atan2(m.pose.pose.orientation.z, m.pose.pose.orientation.w) for m in odom])
        np.testing.assert_allclose(np.angle(np.exp(1j * (yaw - csv_["est_theta0"]))), 0.0, atol=1e-12)
        assert {m.header.frame_id for m in odom} == {"map"} and {m.child_frame_id for m in odom} == {
            f"{engine}/robot"
        }
        cmd = np.array([[m.linear.x, m.angular.z] for m in topic("cmd_vel")])
        np.testing.assert_allclose(cmd, np.column_stack([csv_["v0_cmd"], csv_["w0_cmd"]]), atol=1e-12)
        # the odometry's twist is the estimate's rate in the robot's frame: with exact sensors, the command
        # the robot was moving under (that of the row before), up to the differences' error
        twist = np.array([[m.twist.twist.linear.x, m.twist.twist.angular.z] for m in odom])
        moving = np.column_stack([csv_["v0_cmd"], csv_["w0_cmd"]])[:-1]
        inner = slice(5, -5)
        assert np.median(np.abs(twist[1:][inner] - moving[inner]), axis=0).max() < 0.05 * np.abs(moving).max()
    clock = messages["/clock"]
    t = ns_of(read_csv(turning_run / "physics.csv")["t"])
    assert [stamp_ns(m.clock) for _, m in clock] == [lt for lt, _ in clock] == list(t)


def test_the_messages_are_in_time_order_and_the_static_ones_once(turning_run):
    with open(turning_run / "run.mcap", "rb") as fh:
        times = [m.log_time for _, _, m in make_reader(fh).iter_messages(log_time_order=False)]
    assert times == sorted(times)  # as written: a player reads it front to back
    _, messages = read_mcap(turning_run / "run.mcap")
    for topic in ("/path", "/world", "/kinematic/tf_static", "/physics/tf_static"):
        assert len(messages[topic]) == 1


def test_the_channels_offer_rosbag2s_qos_the_static_ones_transient_local(turning_run):
    from rosbags.interfaces import QosDurability
    from rosbags.rosbag2.metadata import parse_qos

    with open(turning_run / "run.mcap", "rb") as fh:
        channels = make_reader(fh).get_summary().channels.values()
    for channel in channels:
        (qos,) = parse_qos(channel.metadata["offered_qos_profiles"])
        latched = channel.topic in ("/path", "/world") or channel.topic.endswith("/tf_static")
        assert qos.durability == (QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE)


def _frames(messages, engine: str, row: int) -> dict[str, tuple[str, np.ndarray, Rotation]]:
    """child → (parent, translation, rotation) of the tf tree at one row (the dynamic and static frames)."""
    out = {}
    for topic, index in ((f"/{engine}/tf_static", 0), (f"/{engine}/tf", row)):
        for tr in messages[topic][index][1].transforms:
            assert tr.child_frame_id not in out, "a frame with two parents"
            q = tr.transform.rotation
            xyz = tr.transform.translation
            out[tr.child_frame_id] = (
                tr.header.frame_id,
                np.array([xyz.x, xyz.y, xyz.z]),
                Rotation.from_quat([q.x, q.y, q.z, q.w]),
            )
    return out


def _in_map(frames, frame: str) -> np.ndarray:
    """The origin of ``frame`` in ``map``, composing the transforms up the tree."""
    point = np.zeros(3)
    seen = set()
    while frame != "map":
        assert frame not in seen, "a cycle in the tf tree"
        seen.add(frame)
        parent, xyz, rot = frames[frame]
        point = rot.apply(point) + xyz
        frame = parent
    return point


def test_the_tf_tree_is_one_tree_from_map_and_puts_the_hinge_where_the_csv_does(turning_run, turning_mcap):
    _, messages = turning_mcap
    for engine in ENGINES:
        csv_ = read_csv(turning_run / f"{engine}.csv")
        rows = len(csv_["t"])
        for row in range(0, rows, max(1, rows // 12)):
            frames = _frames(messages, engine, row)
            for child in frames:  # every frame reaches map: one tree (each child has one parent, above)
                _in_map(frames, child)
            assert all(c.startswith(f"{engine}/") for c in frames)
            hinge = [c for c in frames if c.endswith("-rear_hitch")]
            assert len(hinge) == 1
            got = _in_map(frames, hinge[0])
            np.testing.assert_allclose(got[:2], [csv_["hinge_x"][row], csv_["hinge_y"][row]], atol=1e-9)
            robot = _in_map(frames, f"{engine}/robot")
            np.testing.assert_allclose(robot[:2], [csv_["x0"][row], csv_["y0"][row]], atol=1e-12)


def test_the_world_and_the_path_are_the_scenarios(corridor_mcap):
    _, messages = corridor_mcap
    sc = load_scenario(CORRIDOR)
    markers = messages["/world"][0][1].markers
    walls = [e for _, e in sc.world.obstacles]
    assert len(markers) == len(walls) == 28
    for marker, wall in zip(markers, walls, strict=True):
        solid = wall.solid()
        assert marker.type == 1 and marker.header.frame_id == "map"  # CUBE
        np.testing.assert_allclose([marker.pose.position.x, marker.pose.position.y], solid.center[:2])
        np.testing.assert_allclose(
            [marker.scale.x, marker.scale.y, marker.scale.z], 2 * np.array(solid.half_size)
        )
    poses = messages["/path"][0][1].poses
    xy = np.array([[p.pose.position.x, p.pose.position.y] for p in poses])
    np.testing.assert_allclose(xy[0], sc.path.sample(np.array([0.0]))[0, :2], atol=1e-12)
    np.testing.assert_allclose(xy[-1], sc.path.sample(np.array([sc.path.length]))[0, :2], atol=1e-12)


def test_cylinders_and_ramps_are_markers_too(turning_mcap):
    _, messages = turning_mcap
    markers = {(m.ns, m.type): m for m in messages["/world"][0][1].markers}
    cylinder, ramp = markers[("obstacles", 3)], markers[("elevation", 1)]  # CYLINDER, CUBE
    assert [cylinder.pose.position.x, cylinder.pose.position.y] == [9.0, 9.0]
    np.testing.assert_allclose([cylinder.scale.x, cylinder.scale.y], [0.6, 0.6])
    assert ramp.pose.position.x == -9.0 and ramp.pose.position.y == 9.0
    np.testing.assert_allclose(2 * math.atan2(ramp.pose.orientation.z, ramp.pose.orientation.w), 0.5)
    assert [ramp.scale.x, ramp.scale.y] == [2.0, 1.0]


def test_a_car_run_logs_its_steering(tmp_path):
    out = tmp_path / "car"
    assert main(["run", str(CAR), "--duration", "3", "--mcap", "--out", str(out), "--quiet"]) == 0
    schemas, messages = read_mcap(out / "run.mcap")
    for engine in ENGINES:
        csv_ = read_csv(out / f"{engine}.csv")
        assert schemas[f"/{engine}/cmd_steer"][0] == "std_msgs/msg/Float64"
        steer = np.array([m.data for _, m in messages[f"/{engine}/cmd_steer"]])
        np.testing.assert_allclose(steer, csv_["steer_cmd"], atol=1e-12)
        joints = messages[f"/{engine}/joint_states"][-1][1]
        assert joints.name[-2:] == ["steer_left", "steer_right"]
        truth = csv_["steer_actual" if engine == "physics" else "steer_cmd"][-1]
        left, right = joints.position[-2:]  # Ackermann: the inner wheel turns more, one centre of turn
        wheelbase = load_scenario(CAR).physics.car.wheelbase_m
        track = load_scenario(CAR).physics.robot.track_m
        centre = wheelbase / math.tan(truth)  # from the rear axle's midpoint, left positive
        np.testing.assert_allclose(
            [wheelbase / math.tan(left), wheelbase / math.tan(right)],
            [centre - track / 2, centre + track / 2],
            rtol=1e-9,
        )
        assert abs(left) > abs(right) if truth > 0 else abs(left) < abs(right)
        frames = _frames(messages, engine, len(messages[f"/{engine}/tf"]) - 1)
        for side, angle in (("left", left), ("right", right)):  # the knuckles' frames turned by those angles
            parent, _, rot = frames[f"{engine}/knuckle_{side}"]
            assert parent == f"{engine}/robot"
            np.testing.assert_allclose(rot.as_euler("xyz")[2], angle, atol=1e-12)


def test_mcap_without_the_ros_extra_is_refused_before_any_run(tmp_path, monkeypatch, capsys):
    real_import = builtins.__import__

    def no_rosbags(name, *args, **kwargs):
        if name.startswith("rosbags"):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_rosbags)
    out = tmp_path / "run"
    assert main(["run", str(CORRIDOR), "--mcap", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--mcap" in err and 'pip install "trailersim[ros]"' in err and "Traceback" not in err
    assert not out.exists()


def test_a_batch_writes_the_mcap_of_its_failures(tmp_path):
    """A two-run sweep (one radius too tight: a jackknife), kinematic: one MCAP file, the failed run's."""
    sweep = tmp_path / "radii.toml"
    sweep.write_text(
        f'base = "{ROOT / "scenarios" / "circle_r2.toml"}"\nengines = ["kinematic"]\n[set]\nduration_s = 80.0\n'
        '[grid]\n"path.radius_m" = [2.0, 0.9]\n'
    )
    out = tmp_path / "batch"
    assert main(["batch", str(sweep), "--out", str(out), "--workers", "1", "--mcap", "--quiet"]) == 0
    rows = pq.read_table(out / "results.parquet").to_pylist()
    failed = [r["run_id"] for r in rows if r["status"] == "jackknife"]
    files = sorted((out / "mcap").glob("*.mcap"))
    assert [f.stem for f in files] == failed and len(failed) == 1
    _, messages = read_mcap(files[0])
    last = messages["/kinematic/joint_states"][-1][1]
    assert max(abs(p) for p in last.position) > 1.0  # the jackknife is in the file


# --- the URDF ------------------------------------------------------------------------------------------


def _urdf_model(text: str) -> mujoco.MjModel:
    """MuJoCo's URDF parser, keeping the fixed links as bodies (its ``fusestatic`` off)."""
    head = text.index(">", text.index("<robot")) + 1
    text = text[:head] + '<mujoco><compiler fusestatic="false" discardvisual="false"/></mujoco>' + text[head:]
    return mujoco.MjModel.from_xml_string(text)


@pytest.mark.parametrize("scenario", [CORRIDOR, CAR], ids=["corridor", "car"])
def test_the_urdf_matches_the_mjcf_joints_limits_and_frames(tmp_path, scenario):
    out = tmp_path / "vehicle.urdf"
    assert main(["model", "--scenario", str(scenario), "--urdf", "--out", str(out)]) == 0
    sc = load_scenario(scenario)
    urdf = _urdf_model(out.read_text())
    lim = sc.limits
    wheel_max = (
        lim.v_max_mps + 0.5 * sc.physics.robot.track_m * lim.w_max_radps
    ) / sc.physics.robot.wheel_radius_m
    mjcf = mujoco.MjModel.from_xml_string(portable_xml(build_vehicle(sc.physics).root, wheel_max))
    moving = [urdf.joint(i).name for i in range(urdf.njnt)]
    n = sc.vehicle.trailers
    hitches = [j for j in moving if j.endswith("hitch")]
    assert len(hitches) == n and set(moving) - set(hitches) == (
        {"steer_left", "steer_right"} if sc.physics.car else set()
    )
    for name in moving:  # same name, place, range; the hitches turn the other way (position = φ_i)
        u, m = urdf.joint(name), mjcf.joint(name)
        assert u.type[0] == m.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_allclose(u.range, m.range)
        sign = -1 if name in hitches else 1
        np.testing.assert_allclose(urdf.jnt_axis[u.id], sign * mjcf.jnt_axis[m.id])
    # forward kinematics at a configuration: the robot at the origin, the hitches at φ (URDF) and −φ (MJCF)
    rng = np.random.default_rng(4)
    phi = rng.uniform(-1.0, 1.0, n)
    steer = 0.3
    du, dm = mujoco.MjData(urdf), mujoco.MjData(mjcf)
    dm.qpos[:7] = [0, 0, 0, 1, 0, 0, 0]
    for i, name in enumerate(hitches):
        du.qpos[urdf.jnt_qposadr[urdf.joint(name).id]] = phi[i]
        dm.qpos[mjcf.jnt_qposadr[mjcf.joint(name).id]] = -phi[i]
    for name in ("steer_left", "steer_right") if sc.physics.car else ():
        du.qpos[urdf.jnt_qposadr[urdf.joint(name).id]] = steer
        dm.qpos[mjcf.jnt_qposadr[mjcf.joint(name).id]] = steer
    mujoco.mj_kinematics(urdf, du)
    mujoco.mj_kinematics(mjcf, dm)
    sites = {mjcf.site(i).name for i in range(mjcf.nsite)}
    bodies = {mjcf.body(i).name for i in range(mjcf.nbody)}
    compared = set()
    for i in range(1, urdf.nbody):  # every link: the MJCF's body or site of that name, at the same place
        name = urdf.body(i).name
        want = dm.xpos[mjcf.body(name).id] if name in bodies else dm.site_xpos[mjcf.site(name).id]
        np.testing.assert_allclose(du.xpos[i], want, atol=1e-9, err_msg=name)
        compared.add(name)
    last = "".join(f"trailer_{k}-" for k in range(1, n + 1)) + "rear_hitch"
    axles = {"".join(f"trailer_{k}-" for k in range(1, i + 1)) + "axle" for i in range(1, n + 1)}
    assert {last, *axles} <= compared & sites
    steered = {"knuckle_left", "knuckle_right", "front_left", "front_right"} if sc.physics.car else set()
    assert len(compared) == 1 + n + 1 + 2 + 3 * n + len(steered)  # robot, chassis, axles, hinge, wheels


def test_the_urdf_puts_the_hinge_where_a_run_logged_it(turning_run, tmp_path):
    """The URDF at logged hitch angles, placed at the logged robot pose: its last rear hitch on the CSV's
    hinge point (the kinematic engine's, exact)."""
    out = tmp_path / "circle.urdf"
    assert (
        main(["model", "--scenario", str(ROOT / "scenarios" / "circle_r2.toml"), "--urdf", "--out", str(out)])
        == 0
    )
    model = _urdf_model(out.read_text())
    data = mujoco.MjData(model)
    csv_ = read_csv(turning_run / "kinematic.csv")
    hinge = next(model.body(i).name for i in range(model.nbody) if model.body(i).name.endswith("-rear_hitch"))
    hitches = [model.joint(i).name for i in range(model.njnt)]
    for row in range(0, len(csv_["t"]), 97):
        for i, name in enumerate(hitches, start=1):
            data.qpos[model.jnt_qposadr[model.joint(name).id]] = csv_[f"phi_{i}"][row]
        mujoco.mj_kinematics(model, data)
        local = data.xpos[model.body(hinge).id][:2]
        th = csv_["theta0"][row]
        world = [
            csv_["x0"][row] + math.cos(th) * local[0] - math.sin(th) * local[1],
            csv_["y0"][row] + math.sin(th) * local[0] + math.cos(th) * local[1],
        ]
        np.testing.assert_allclose(world, [csv_["hinge_x"][row], csv_["hinge_y"][row]], atol=1e-9)


def test_urdf_with_scene_is_refused(tmp_path, capsys):
    assert main(["model", "--trailers", "2", "--urdf", "--scene", "--out", str(tmp_path / "x.urdf")]) == 2
    assert "--scene" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_rerun_reads_the_file_too(turning_run, tmp_path):
    """A third reader: rerun's own MCAP importer turns the joint states into the CSV's hitch angles."""
    rerun = shutil.which("rerun")
    if rerun is None:
        pytest.skip("the rerun viewer is not installed (the view extra)")
    from rerun.chunk import RrdReader

    rrd = tmp_path / "run.rrd"
    done = subprocess.run(
        [rerun, "mcap", "convert", str(turning_run / "run.mcap"), "-o", str(rrd)],
        capture_output=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr.decode()[-2000:]
    csv_ = read_csv(turning_run / "physics.csv")
    want = np.column_stack([csv_[f"phi_{i}"] for i in range(1, 4)])
    rows = {}
    for chunk in RrdReader(str(rrd)).stream():
        if str(chunk.entity_path) == "/physics/joint_states/position":
            batch = chunk.to_record_batch()
            times = batch.column("message_log_time").cast("int64").to_numpy()
            for t, values in zip(times, batch.column("Scalars:scalars").to_pylist(), strict=True):
                rows[int(t)] = values
    assert sorted(rows) == list(ns_of(csv_["t"]))
    np.testing.assert_allclose([rows[t] for t in sorted(rows)], want, atol=1e-12)


def test_the_prefixed_urdfs_links_are_the_frames_of_the_runs_transforms(
    corridor_run, corridor_mcap, tmp_path
):
    """With --frame-prefix ENGINE/ the URDF's links are exactly the frames of /ENGINE/tf and tf_static."""
    import xml.etree.ElementTree as ET

    _, messages = corridor_mcap
    for engine in ENGINES:
        out = tmp_path / f"{engine}.urdf"
        args = [
            "model",
            "--scenario",
            str(CORRIDOR),
            "--urdf",
            "--frame-prefix",
            f"{engine}/",
            "--out",
            str(out),
        ]
        assert main(args) == 0
        links = {link.get("name") for link in ET.parse(out).getroot().iter("link")}
        frames = set(_frames(messages, engine, 0))
        assert links == frames


def test_frame_prefix_needs_a_urdf(capsys):
    assert main(["model", "--trailers", "1", "--frame-prefix", "physics/"]) == 2
    assert "--frame-prefix" in capsys.readouterr().err


@pytest.mark.parametrize("prefix", ["/physics/", "physics", "a//b/", ".", "-", "a b/"])
def test_a_frame_prefix_that_makes_no_tf_frame_is_refused(prefix, capsys):
    assert main(["model", "--trailers", "1", "--urdf", f"--frame-prefix={prefix}"]) == 2
    assert "--frame-prefix: expected names" in capsys.readouterr().err


def test_the_steering_hinges_reach_full_lock():
    """At the bicycle's bound the inner wheel turns further: the hinges' range (URDF and MJCF) is its angle."""
    from trailersim.kinematics.drive import ackermann
    from trailersim.mjcf.urdf import urdf_xml

    sc = load_scenario(CAR)
    car = sc.physics.car
    inner, outer = ackermann(car.steer_max_rad, car.wheelbase_m, sc.physics.robot.track_m)
    assert inner > car.steer_max_rad > outer
    urdf = _urdf_model(urdf_xml(sc.physics))
    mjcf = mujoco.MjModel.from_xml_string(portable_xml(build_vehicle(sc.physics).root, 10.0))
    for model in (urdf, mjcf):
        np.testing.assert_allclose(model.joint("steer_left").range, [-inner, inner])


def test_the_report_page_links_the_mcap_file(corridor_run):
    assert main(["report", str(corridor_run)]) == 0
    page = (corridor_run / "report.html").read_text()
    assert 'href="run.mcap"' in page


def test_a_batch_keeps_no_mcap_of_an_earlier_batchs_failure(tmp_path):
    sweep = tmp_path / "radii.toml"
    base = f'base = "{ROOT / "scenarios" / "circle_r2.toml"}"\nengines = ["kinematic"]\n[set]\nduration_s = 80.0\n'
    out = tmp_path / "batch"
    for radii in ("[2.0, 0.9]", "[2.0]"):
        sweep.write_text(base + f'[grid]\n"path.radius_m" = {radii}\n')
        assert main(["batch", str(sweep), "--out", str(out), "--workers", "1", "--mcap", "--quiet"]) == 0
        failed = [
            r["run_id"] for r in pq.read_table(out / "results.parquet").to_pylist() if r["status"] != "ok"
        ]
        assert sorted(f.stem for f in (out / "mcap").glob("*.mcap")) == failed


def test_an_interrupted_write_leaves_no_temporary_file(tmp_path):
    from trailersim.outputs.files import write_whole

    def write(tmp):
        Path(tmp).write_bytes(b"half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_whole(tmp_path / "run.mcap", write)
    assert list(tmp_path.iterdir()) == []
