"""The generated MJCF: structure, names, measured geometry, warning-free stepping, physics vs kinematics."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from dm_control import mjcf

from trailersim.engines.kinematic import KinematicPlant
from trailersim.kinematics.chain import Vehicle, axle_positions, headings_from_hitch
from trailersim.kinematics.drive import wheel_speeds
from trailersim.mjcf.links import trailer_prefix
from trailersim.mjcf.params import ModelParams
from trailersim.mjcf.pose import HITCH_SIGN
from trailersim.mjcf.scene import build_model, scene_xml
from trailersim.mjcf.vehicle import to_xml

from .conftest import defaults

ROOT = Path(__file__).resolve().parents[1]
MODEL_FILES = sorted((ROOT / "models").glob("*.xml"))
UNEQUAL = Vehicle(hitch_rear_m=(0.4, 0.6, 0.3, 0.5), hitch_front_m=(0.7, 0.35, 0.5))
NAMED_TYPES = [
    mujoco.mjtObj.mjOBJ_BODY,
    mujoco.mjtObj.mjOBJ_JOINT,
    mujoco.mjtObj.mjOBJ_GEOM,
    mujoco.mjtObj.mjOBJ_SITE,
    mujoco.mjtObj.mjOBJ_ACTUATOR,
    mujoco.mjtObj.mjOBJ_SENSOR,
    mujoco.mjtObj.mjOBJ_CAMERA,
    mujoco.mjtObj.mjOBJ_LIGHT,
]
COUNT = {
    mujoco.mjtObj.mjOBJ_BODY: "nbody",
    mujoco.mjtObj.mjOBJ_JOINT: "njnt",
    mujoco.mjtObj.mjOBJ_GEOM: "ngeom",
    mujoco.mjtObj.mjOBJ_SITE: "nsite",
    mujoco.mjtObj.mjOBJ_ACTUATOR: "nu",
    mujoco.mjtObj.mjOBJ_SENSOR: "nsensor",
    mujoco.mjtObj.mjOBJ_CAMERA: "ncam",
    mujoco.mjtObj.mjOBJ_LIGHT: "nlight",
}


def psr2(n: int, **physics) -> ModelParams:
    """The generator's parameters of the default scenario with ``n`` trailers (and ``[physics]`` keys)."""
    return defaults(**{"vehicle.trailers": n, **{f"physics.{k}": v for k, v in physics.items()}}).physics


def links(vehicle: Vehicle, **physics) -> ModelParams:
    """The default scenario's generator parameters with other links."""
    sc = defaults(
        **{
            "vehicle.trailers": vehicle.trailers,
            "vehicle.hitch_rear_m": list(vehicle.hitch_rear_m),
            "vehicle.hitch_front_m": list(vehicle.hitch_front_m),
            **{f"physics.{k}": v for k, v in physics.items()},
        }
    )
    return sc.physics


def compiled(params: ModelParams) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(to_xml(build_model(params).root))


@pytest.mark.parametrize("n", range(11))
@pytest.mark.parametrize("caster", ["ball", "swivel"])
def test_model_compiles_with_counts_as_a_function_of_n(n, caster):
    m = compiled(psr2(n, caster=caster))
    swivel = caster == "swivel"
    # world, robot, 2 wheels; per trailer an attachment frame, a chassis, 2 wheels; a swivel caster adds 2 bodies
    assert m.nbody == 4 + 4 * n + (2 * 2 * (n + 1) if swivel else 0)
    # free joint, 2 wheel hinges; per trailer a hitch and 2 wheel hinges; a swivel caster adds 2 hinges
    assert m.njnt == 3 + 3 * n + (2 * 2 * (n + 1) if swivel else 0)
    assert m.nu == 2
    # pose pos/quat, 2 wheel speeds, 2 wheel-centre velocimeters, robot axle, 2 wheel encoders, the gyro,
    # 2 servo torques, and the chassis' and 2 wheels' contacts; per trailer a pot, an axle velocimeter and
    # quaternion, and its 3 contacts
    assert m.nsensor == 15 + 6 * n
    assert [m.sensor(i).type for i in range(m.nsensor)].count(mujoco.mjtSensor.mjSENS_CONTACT) == 3 * (n + 1)
    assert [m.sensor(i).type for i in range(m.nsensor)].count(mujoco.mjtSensor.mjSENS_JOINTPOS) == n + 2


@pytest.mark.parametrize(
    "params",
    [psr2(4, caster="swivel"), links(UNEQUAL, payload_kg=[5.0, 0.0, 20.0])],
    ids=["swivel4", "unequal"],
)
def test_every_element_is_named_once(params):
    m = compiled(params)
    for obj in NAMED_TYPES:
        names = [mujoco.mj_id2name(m, obj, i) for i in range(getattr(m, COUNT[obj]))]
        if obj == mujoco.mjtObj.mjOBJ_BODY:
            names = names[1:]  # the world body
        assert all(names), (obj, names)
        assert len(set(names)) == len(names)


@pytest.mark.parametrize("vehicle", [Vehicle.uniform(3), UNEQUAL], ids=["psr2", "unequal"])
def test_measured_distances_are_the_link_lengths(vehicle):
    m = compiled(links(vehicle))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)

    def site(name):
        return d.site(name).xpos

    n = vehicle.trailers
    assert np.linalg.norm(site("axle") - site("rear_hitch")) == pytest.approx(
        vehicle.hitch_rear_m[0], abs=1e-9
    )
    for i in range(1, n + 1):
        parent_rear = site(f"{trailer_prefix(i - 1)}rear_hitch")
        axle = site(f"{trailer_prefix(i)}axle")
        rear = site(f"{trailer_prefix(i)}rear_hitch")
        anchor = d.joint(f"{trailer_prefix(i)}hitch").xanchor
        assert np.linalg.norm(anchor - parent_rear) == pytest.approx(
            0.0, abs=1e-9
        )  # the hinge is at the hitch
        assert np.linalg.norm(axle - parent_rear) == pytest.approx(vehicle.hitch_front_m[i - 1], abs=1e-9)
        assert np.linalg.norm(rear - axle) == pytest.approx(vehicle.hitch_rear_m[i], abs=1e-9)
        wheels = [d.body(f"{trailer_prefix(i)}wheel_{s}").xpos for s in ("left", "right")]
        assert np.linalg.norm(0.5 * (wheels[0] + wheels[1])[:2] - axle[:2]) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_models_folder_is_what_the_generator_writes(n, tmp_path):
    from trailersim.cli import main

    vehicle, scene = ROOT / "models" / f"psr2_{n}.xml", ROOT / "models" / f"scene_psr2_{n}.xml"
    hint = f"regenerate with: trailersim model --trailers {n} --out {vehicle.relative_to(ROOT)} --scene"
    assert main(["model", "--trailers", str(n), "--out", str(tmp_path / vehicle.name), "--scene"]) == 0
    assert vehicle.read_text() == (tmp_path / vehicle.name).read_text(), hint
    assert scene.read_text() == (tmp_path / scene.name).read_text() == scene_xml(vehicle.name, psr2(n)), hint
    default = (ROOT / "models" / "scene.xml").read_text()
    assert default == scene_xml("psr2_3.xml", psr2(3)), "models/scene.xml: the 3-trailer scene"


LEGACY = ("forcelimited", "ctrllimited", "actlimited")  # MuJoCo infers them from the ranges ("auto")


@pytest.mark.parametrize("path", MODEL_FILES, ids=[p.name for p in MODEL_FILES])
def test_model_files_follow_menagerie_and_pymjcf_reads_them_back(path):
    """PyMJCF parses every file (no '/' in an identifier) and compiles it; visual geoms in group 2,
    collision geoms in 3; every actuator has a ctrlrange; a home keyframe; no legacy attributes."""
    from lxml import etree

    model = mjcf.from_path(str(path))
    physics = mjcf.Physics.from_mjcf_model(model)
    assert physics.model.nkey == 1 and physics.model.key(0).name == "home"
    text = path.read_text()
    assert not any(f'{attr}="' in text for attr in LEGACY)
    vehicle = path if not path.name.startswith("scene") else path.with_name(path.name.removeprefix("scene_"))
    if path.name == "scene.xml":
        vehicle = path.with_name("psr2_3.xml")
    tree = etree.parse(str(vehicle))
    for servo in tree.find("actuator"):
        low, high = map(float, servo.get("ctrlrange").split())
        assert low < 0 < high
    m = physics.model
    for g in range(m.ngeom):
        touches = m.geom_contype[g] or m.geom_conaffinity[g]
        if m.geom_bodyid[g] and not touches and m.geom_group[g] not in (2,):  # seen only: group 2
            assert m.geom_rgba[g][3] == 0 or m.geom(g).name.endswith(("tongue", "payload")), m.geom(g).name
    assert {int(m.geom_group[g]) for g in range(m.ngeom) if m.geom_bodyid[g]} <= {0, 2, 3}


def test_the_models_folder_carries_what_menagerie_asks_for():
    folder = ROOT / "models"
    for name in ("LICENSE", "CHANGELOG.md", "README.md", "scene.xml"):
        assert (folder / name).is_file(), name
    assert (folder / "LICENSE").read_text() == (ROOT / "LICENSE").read_text()


def test_model_of_a_scenario_is_the_model_its_run_builds_with_its_world(tmp_path):
    """`trailersim model --scenario`: the vehicle and a scene with the world, read back by PyMJCF, compile to
    the counts of the model a run of the scenario generates."""
    from trailersim.cli import main
    from trailersim.scenario import load_scenario

    out = tmp_path / "corridor.xml"
    assert main(["model", "--scenario", "scenarios/corridor.toml", "--out", str(out), "--scene"]) == 0
    from_files = mjcf.Physics.from_mjcf_model(mjcf.from_path(str(tmp_path / "scene_corridor.xml"))).model
    generated = compiled(load_scenario("scenarios/corridor.toml").physics)
    for count in ("nbody", "njnt", "ngeom", "nsite", "nu", "nsensor", "ncam", "nlight"):
        assert getattr(from_files, count) == getattr(generated, count), count
    walls = [from_files.geom(g).name for g in range(from_files.ngeom) if "wall" in from_files.geom(g).name]
    assert walls  # the world is in the scene


@pytest.mark.parametrize("n", [1, 3])
def test_a_scene_file_compiles_to_the_model_a_run_generates(n):
    """scene_psr2_N.xml includes psr2_N.xml: together they are the model of a default scenario's run."""
    from_files = mujoco.MjModel.from_xml_path(str(ROOT / "models" / f"scene_psr2_{n}.xml"))
    generated = compiled(psr2(n))
    for count in ("nbody", "njnt", "ngeom", "nsite", "nu", "nsensor", "ncam", "nlight", "nmat", "ntex"):
        assert getattr(from_files, count) == getattr(generated, count), count
    # same bodies, masses and contact properties, in the run's own order or not
    for attr in ("body_mass", "geom_friction", "geom_priority", "geom_solref"):
        assert sorted(map(tuple, np.atleast_2d(getattr(from_files, attr).T).T.tolist())) == sorted(
            map(tuple, np.atleast_2d(getattr(generated, attr).T).T.tolist())
        ), attr
    vehicle_alone = mujoco.MjModel.from_xml_path(str(ROOT / "models" / f"psr2_{n}.xml"))
    assert vehicle_alone.ngeom == generated.ngeom - 1  # the scene adds only the floor ...
    assert vehicle_alone.nlight == 0 and vehicle_alone.ncam == generated.ncam - 1  # ... light, top camera


@pytest.mark.parametrize("path", MODEL_FILES, ids=[p.name for p in MODEL_FILES])
def test_model_file_loads_and_steps_without_warnings(path):
    """What `python -m mujoco.viewer --mjcf FILE` loads, stepped 2 s under pseudo-random wheel speeds."""
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    for _ in range(20):  # new commands every 0.1 s
        d.ctrl[:] = rng.uniform(-1.5, 1.5, m.nu)  # [rad/s] up to 0.15 m/s rim speed
        mujoco.mj_step(m, d, nstep=round(0.1 / m.opt.timestep))
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    assert np.isfinite(d.qpos).all()


def _drive(params: ModelParams, v0: float, w0: float, seconds: float):
    """Open loop from a straight train at rest: physics vs kinematic (same commands)."""
    vm = build_model(params)
    physics = mjcf.Physics.from_mjcf_model(vm.root)
    m, d = physics.model.ptr, physics.data.ptr
    mujoco.mj_step(m, d, nstep=250)  # settle on the floor
    hinge = [physics.bind(j) for j in vm.hitch_joints]

    def state():
        x, y = d.qpos[0], d.qpos[1]
        w, _, _, z = d.qpos[3:7]
        th0 = 2 * np.arctan2(z, w)
        return x, y, headings_from_hitch(th0, [HITCH_SIGN * float(h.qpos[0]) for h in hinge])

    x, y, th = state()
    robot = params.robot
    kin = KinematicPlant(params.vehicle, [x, y, *th], robot.wheel_radius_m, robot.track_m)
    lat = []
    axle_vel = [physics.bind(s) for s in vm.axle_sensors]
    for _ in range(round(seconds / 0.01)):
        d.ctrl[:] = wheel_speeds(v0, w0, robot.wheel_radius_m, robot.track_m)
        mujoco.mj_step(m, d, nstep=5)
        kin.advance(v0, w0, 0.01)
        lat.append([float(s.sensordata[1]) for s in axle_vel])
    x, y, th = state()
    phys_axles = axle_positions(params.vehicle, x, y, th)
    kin_axles = axle_positions(params.vehicle, kin.q[0], kin.q[1], kin.q[2:])
    axle_gap = max(np.hypot(a[0] - k[0], a[1] - k[1]) for a, k in zip(phys_axles, kin_axles, strict=True))
    phi_gap = (
        np.abs(np.diff(-np.array(th)) - np.diff(-np.array(kin.q[2:]))).max()
        if params.vehicle.trailers
        else 0.0
    )
    return axle_gap, phi_gap, float(np.sqrt(np.mean(np.square(lat))))


@pytest.mark.parametrize(
    "v0,w0", [(0.1, 0.0), (0.1, 0.1), (0.05, -0.05)], ids=["straight", "left_turn", "right_turn"]
)
def test_open_loop_driving_at_high_friction_matches_the_kinematic_model(v0, w0):
    axle_gap, phi_gap, _ = _drive(psr2(3), v0, w0, 20.0)
    # 20 s, up to 2 m driven: contacts creep a little; 3 cm (1.5 % of the distance) and 0.01 rad bound it
    assert axle_gap < 0.03
    assert phi_gap < 0.01


def test_lower_friction_means_more_axle_sideslip():
    slip = [_drive(psr2(3, floor_friction=mu), 0.1, 0.1, 10.0)[2] for mu in (1.0, 0.3, 0.1)]
    assert slip[0] < slip[1] < slip[2], slip


def test_a_declared_body_is_the_compiled_model():
    """examples/lab_robot.toml declares every body key: the compiled model carries its masses, its drive,
    and wheels of the declared radius (the rolling distance per revolution, driven on the floor)."""
    import dataclasses

    from trailersim.build import initial_configuration
    from trailersim.engines.physics import PhysicsPlant
    from trailersim.scenario import load_scenario

    lab = load_scenario(ROOT / "examples" / "lab_robot.toml")
    psr2 = load_scenario(ROOT / "scenarios" / "single_trailer.toml")
    assert lab.physics.robot.mass_kg == 8.0 and lab.physics.trailer_body(1).wheel_radius_m == 0.04

    def declared(p):
        r, t = p.robot, p.trailer_body(1)
        return r.mass_kg + 2 * r.wheel_mass_kg + t.mass_kg + 2 * t.wheel_mass_kg + sum(p.payload_kg)

    def total(p):
        return float(compiled(p).body_subtreemass[0])

    # what the generator adds besides the declared masses (casters, tongue) is the same for both bodies
    assert total(lab.physics) - declared(lab.physics) == pytest.approx(
        total(psr2.physics) - declared(psr2.physics)
    )
    m = compiled(lab.physics)
    np.testing.assert_allclose(m.actuator_gainprm[:, 0], 1.0)
    np.testing.assert_allclose(m.actuator_forcerange, [[-0.5, 0.5], [-0.5, 0.5]])
    # the wheel radius, from rolling: the robot's travel over the driven wheels' turn
    sc = dataclasses.replace(lab, physics=dataclasses.replace(lab.physics, floor_friction=2.0))
    plant = PhysicsPlant(sc.physics, initial_configuration(sc), 0.01)
    root = plant._poser.root_qpos
    start = plant.data.qpos[root : root + 2].copy()
    wheel = plant.model.actuator_trnid[plant.actuators[0], 0]
    angle0 = plant.data.qpos[plant.model.jnt_qposadr[wheel]]
    for _ in range(200):  # 2 s straight ahead at 0.05 m/s
        assert plant.advance(0.05, 0.0, 0.01) is None
    turned = plant.data.qpos[plant.model.jnt_qposadr[wheel]] - angle0
    travel = float(np.hypot(*(plant.data.qpos[root : root + 2] - start)))
    assert travel / abs(turned) == pytest.approx(0.035, rel=0.01)


def test_each_trailer_has_its_declared_body():
    """Per-trailer lists: trailer 2 is 15 kg heavier than trailer 1 (the rest of its body alike) and each
    trailer's tyres have its own radius."""
    from trailersim.scenario import scenario_from_dict

    sc = scenario_from_dict(
        {"vehicle": {"trailers": 2, "trailer": {"mass_kg": [5.0, 20.0], "wheel_radius_m": [0.05, 0.09]}}}
    )
    m = compiled(sc.physics)
    first, second = m.body("trailer_1/chassis"), m.body("trailer_1/trailer_2/chassis")
    assert second.mass[0] - first.mass[0] == pytest.approx(15.0)
    assert m.geom("trailer_1/wheel_left_tyre").size[0] == pytest.approx(0.05)
    assert m.geom("trailer_1/trailer_2/wheel_left_tyre").size[0] == pytest.approx(0.09)


def test_every_physics_column_names_sensors_the_model_has_of_the_kind_it_says():
    """``PHYSICS_COLUMNS`` says which VehicleModel sensors each column is read from and their MuJoCo kind:
    the generated model has them, of that kind, and the columns' names are those of ``physics_columns``."""
    from trailersim.engines.trace import CAR_ONLY, PHYSICS_COLUMNS, physics_columns, physics_layout
    from trailersim.mjcf.scene import build_model
    from trailersim.scenario import scenario_from_dict

    car = {"kind": "car"}
    for n, robot in ((0, {}), (3, {}), (2, car)):
        vm = build_model(scenario_from_dict({"vehicle": {"trailers": n, "robot": robot}}).physics)
        for column in PHYSICS_COLUMNS:
            if column.slot in CAR_ONLY and not robot:
                assert not getattr(vm, column.sensors[0][0])  # a differential drive has none
                continue
            for field, kind in column.sensors:
                sensors = getattr(vm, field)
                sensors = sensors if isinstance(sensors, list | tuple) else [sensors]
                assert sensors, (column.slot, field)
                assert {s.tag for s in sensors} == {kind}, (column.slot, field)
        names, layout = physics_layout(n, bool(robot))
        assert names == physics_columns(n, bool(robot)) and layout.width == len(names)
        assert (layout.steer_actual >= 0) == bool(robot)
        assert names[layout.lat_vel : layout.wheel_slip] == tuple(f"lat_vel_{i}" for i in range(n + 1))
        assert names[layout.torque_saturated] == "torque_saturated"


def test_the_models_folder_has_the_car_like_tractor_the_generator_writes(tmp_path):
    """``models/car_2.xml`` is ``scenarios/car_circle.toml``'s model: the car with its steered front axle
    (two steering hinges with position servos, within the inner wheel's Ackermann angle at the steering
    bound, so that full lock is reachable) and two trailers."""
    from trailersim.cli import main

    hint = "regenerate with: trailersim model --scenario scenarios/car_circle.toml --out models/car_2.xml --scene"
    out = tmp_path / "car_2.xml"
    assert (
        main(
            ["model", "--scenario", str(ROOT / "scenarios" / "car_circle.toml"), "--out", str(out), "--scene"]
        )
        == 0
    )
    for name in ("car_2.xml", "scene_car_2.xml"):
        assert (ROOT / "models" / name).read_text() == (tmp_path / name).read_text(), hint
    m = mjcf.Physics.from_mjcf_model(mjcf.from_path(str(ROOT / "models" / "car_2.xml"))).model
    for side in ("left", "right"):
        j = m.joint(f"steer_{side}")
        inner = math.atan2(
            2 * 0.45 * math.sin(0.5), 2 * 0.45 * math.cos(0.5) - 0.5 * math.sin(0.5)
        )  # L, δ, t
        assert list(j.range) == pytest.approx([-inner, inner]) and list(m.jnt_axis[j.id]) == [0, 0, 1]
        assert m.actuator(f"steer_{side}_servo").trnid[0] == j.id
