"""Assembling a run: from a validated scenario to the closed loop of one engine.

One place builds what a run is made of, for ``trailersim run`` and batches
(:mod:`trailersim.runs`), the Gymnasium environment (:mod:`trailersim.envs`)
and the benchmarks: the reference's speed plan, the initial configuration,
the sensor models (seeded from the scenario seed, one stream each), the
control stack (the estimators and the controller from
:mod:`trailersim.control.catalogue`, or user code), and the engine's plant.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from trailersim.control import catalogue, user_code
from trailersim.control.protocol import Context
from trailersim.control.safety import SafetyLayer
from trailersim.control.stack import ControllerError, ControlStack
from trailersim.engines import Engine
from trailersim.engines.kinematic import KinematicPlant
from trailersim.engines.loop import ClosedLoop, Plant
from trailersim.kinematics.reference import Reference, SpeedProfile, plan_speed_profile
from trailersim.scenario import Scenario
from trailersim.scenario.loader import scenario_start
from trailersim.sensors.camera import Camera
from trailersim.sensors.encoders import Encoders
from trailersim.sensors.localisation import Localisation
from trailersim.sensors.potentiometers import Potentiometers
from trailersim.world.geometry import world_face
from trailersim.world.records import footprint_array


def plan(sc: Scenario) -> SpeedProfile:
    """The reference speed profile of a scenario."""
    return plan_speed_profile(
        sc.path,
        sc.vehicle,
        sc.limits,
        nominal_speed_mps=sc.speed_mps,
        link_m=sc.controller.virtual_link_m,
        backward=sc.controller.backward,
    )


def initial_configuration(sc: Scenario) -> list[float]:
    """``q0 = (x0, y0, θ0..θn)``: the controlled point at the path start (plus the offset).

    The leading body (backward: the last trailer, whose rear faces the travel
    direction; forward: the robot) is aligned with the path tangent plus
    ``heading_offset_rad``; the others follow through ``hitch_rad``.
    """
    return scenario_start(sc)


def sensor_models(sc: Scenario) -> tuple[Potentiometers, Localisation, Encoders]:
    """Sensor models seeded from the scenario seed (one independent stream each)."""
    pot_seq, loc_seq, enc_seq, drop_seq = np.random.SeedSequence(sc.seed).spawn(4)  # the first three as ever
    robot = sc.physics.robot
    return (
        Potentiometers(
            sc.sensors,
            sc.vehicle.trailers,
            np.random.default_rng(pot_seq),
            sc.controller.period_s,
            np.random.default_rng(drop_seq),
        ),
        Localisation(sc.sensors, np.random.default_rng(loc_seq)),
        Encoders(sc.sensors, robot.wheel_radius_m, robot.track_m, np.random.default_rng(enc_seq)),
    )


def camera_model(sc: Scenario) -> Camera:
    """The rear camera (reading nothing unless ``sensors.hitch_sensor = "camera"``), on the fifth child of
    the scenario seed (the other sensors' streams stay as they were)."""
    s = sc.sensors
    return Camera(
        footprint_array(sc.footprints),
        np.random.default_rng(np.random.SeedSequence(sc.seed).spawn(5)[4]),
        sc.controller.period_s,
        on=s.camera,
        fov_deg=s.camera_fov_deg,
        range_m=s.camera_range_m,
        noise_deg_per_m=s.camera_noise_deg_per_m,
        rate_hz=s.camera_rate_hz,
        latency_s=s.camera_latency_s,
    )


def context_of(sc: Scenario, profile: SpeedProfile) -> Context:
    """What a controller's (or a user estimator's) factory is given."""
    c = sc.controller
    return Context(
        vehicle=sc.vehicle,
        limits=sc.limits,
        path=sc.path,
        profile=profile,
        period_s=c.period_s,
        backward=c.backward,
        point_link_m=c.virtual_link_m,
        params=dict(c.params),
        footprints=sc.footprints,
    )


def make_component(choice: str, name: str, folder: str, context: Context, params: dict) -> object:
    """The component ``name`` of ``choice`` (``"controller.kind"``, ``"estimator.hitch"``,
    ``"estimator.pose"``): a built-in from its catalogue entry, else user code's factory called now.

    Raises:
        ControllerError: the factory raised.
        user_code.PluginImportError: user code that cannot be imported (the schema checks this first).
    """
    entry = catalogue.entry_of(choice, name)
    factory = user_code.import_factory(name, folder, choice) if entry is None else None
    try:
        return entry.factory(context, params) if entry is not None else factory(context)
    except BaseException as err:  # user code must not end the program, whatever it raises
        if not user_code.users_error(err):
            raise
        raise ControllerError(
            f"{catalogue.WHAT[choice]} {name!r}: its factory failed: {type(err).__name__}: {err}"
        ) from err


def make_stack(sc: Scenario, profile: SpeedProfile) -> ControlStack:
    """The scenario's estimators, controller (their factories called now) and safety layer.

    Raises:
        ControllerError: a factory raised.
    """
    c, e = sc.controller, sc.estimator
    context = context_of(sc, profile)
    return ControlStack(
        hitch=make_component("estimator.hitch", e.hitch, e.folder, context, dict(e.params)),
        pose=make_component("estimator.pose", e.pose, e.folder, context, dict(e.params)),
        controller=make_component("controller.kind", c.kind, c.folder, context, dict(c.params)),
        safety=SafetyLayer(sc.limits, c.period_s),
        reference=Reference(sc.path, profile),
        period_s=c.period_s,
        kind=c.kind,
        hitch_kind=e.hitch,
        pose_kind=e.pose,
    )


def make_plant(sc: Scenario, engine: Engine, q0: Sequence[float]) -> Plant:
    """The plant of ``engine`` placed at ``q0``."""
    if engine is Engine.KINEMATIC:
        robot = sc.physics.robot
        face = world_face(sc.world, sc.footprints)
        return KinematicPlant(sc.vehicle, q0, robot.wheel_radius_m, robot.track_m, sc.world, face)
    from trailersim.engines.physics import PhysicsPlant  # imports mujoco only when needed

    return PhysicsPlant(sc.physics, q0, sc.controller.period_s)


def make_loop(
    sc: Scenario,
    engine: Engine | str,
    *,
    profile: SpeedProfile | None = None,
    plant: Plant | None = None,
) -> ClosedLoop:
    """The closed loop of one engine run: stack, sensors and plant (``plant`` replaces the engine's)."""
    c = sc.controller
    profile = profile or plan(sc)
    return ClosedLoop(
        plant or make_plant(sc, Engine(engine), initial_configuration(sc)),
        make_stack(sc, profile),
        *sensor_models(sc),
        vehicle=sc.vehicle,
        steps=sc.control_steps,
        point_link_m=c.virtual_link_m,
        backward=c.backward,
        hitch_max_rad=sc.limits.hitch_max_rad,
        hitch_stop_rad=sc.physics.hitch_stop_rad,
        lost_track_m=sc.metrics.lost_track_m,
        stall_s=sc.metrics.stall_s,
        goal_m=sc.metrics.stop_at_goal_m,
        camera=camera_model(sc),
    )
