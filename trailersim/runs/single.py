"""One scenario, one or both engines: from a validated scenario to traces, summaries and files.

Both engines get identical controller settings, the same initial
configuration and the same sensor noise streams (common random numbers, so
their difference is the body's, not the dice's).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from trailersim.control.estimators.hitch import HitchKalman, HitchObserver, RawHitch
from trailersim.control.estimators.pose import DeadReckoning, PoseEKF, RawPose
from trailersim.control.protocol import Context
from trailersim.control.registry import resolve_controller
from trailersim.control.safety import SafetyLayer
from trailersim.control.stack import ControllerError, ControlStack
from trailersim.engines import ENGINES, Engine, Status, primary_engine
from trailersim.engines.kinematic import KinematicPlant
from trailersim.engines.loop import ClosedLoop, Plant, PlantError, Trace, run_closed_loop, trace_columns
from trailersim.kinematics.chain import train_from_point
from trailersim.kinematics.reference import Reference, SpeedProfile, plan_speed_profile
from trailersim.outputs import files, summary
from trailersim.scenario import Scenario
from trailersim.sensors.encoders import Encoders
from trailersim.sensors.localisation import Localisation
from trailersim.sensors.potentiometers import Potentiometers


@dataclass(frozen=True, kw_only=True)
class EngineRun:
    """One engine's trace and summary."""

    engine: Engine
    trace: Trace
    summary: dict[str, Any]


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
    ini, c = sc.initial, sc.controller
    x, y, psi, _ = sc.path.evaluate(0.0)
    point = (x - ini.lateral_offset_m * math.sin(psi), y + ini.lateral_offset_m * math.cos(psi))
    heading = psi + (math.pi if c.backward else 0.0) + ini.heading_offset_rad
    return train_from_point(sc.vehicle, point, heading, ini.hitch_rad, c.virtual_link_m, c.backward)


def sensor_models(sc: Scenario) -> tuple[Potentiometers, Localisation, Encoders]:
    """Sensor models seeded from the scenario seed (one independent stream each)."""
    pot_seq, loc_seq, enc_seq = np.random.SeedSequence(sc.seed).spawn(3)
    robot = sc.physics.robot
    return (
        Potentiometers(
            sc.sensors, sc.vehicle.trailers, np.random.default_rng(pot_seq), sc.controller.period_s
        ),
        Localisation(sc.sensors, np.random.default_rng(loc_seq)),
        Encoders(sc.sensors, robot.wheel_radius_m, robot.track_m, np.random.default_rng(enc_seq)),
    )


def make_stack(sc: Scenario, profile: SpeedProfile) -> ControlStack:
    """The scenario's estimators, controller (its factory called now) and safety layer.

    Raises:
        ControllerError: the controller's factory raised.
    """
    c, e = sc.controller, sc.estimator
    if e.hitch == "raw":
        hitch = RawHitch(sc.vehicle)
    elif e.hitch == "observer":
        hitch = HitchObserver(sc.vehicle, c.period_s, e.hitch_filter_s)
    else:
        hitch = HitchKalman(
            sc.vehicle,
            meas_std=e.hitch_noise_rad,
            process_std=e.hitch_process_radps,
            bias_prior_std=e.bias_prior_rad,
            bias_walk_std=e.bias_walk_radps,
            compliance_s=e.hitch_compliance_s,
            backlash=e.hitch_backlash_rad,
            period_s=c.period_s,
        )
    if e.pose == "raw":
        pose = RawPose()
    elif e.pose == "dead_reckoning":
        pose = DeadReckoning()
    else:
        pose = PoseEKF(
            fix_std=e.fix_noise_m,
            fix_heading_std=e.fix_heading_noise_rad,
            odometry_v_std=e.odometry_v_mps,
            odometry_w_std=e.odometry_w_radps,
            scale_std=e.odometry_scale_std,
            scale_walk_std=e.odometry_scale_walk,
        )
    context = Context(
        vehicle=sc.vehicle,
        limits=sc.limits,
        path=sc.path,
        profile=profile,
        period_s=c.period_s,
        backward=c.backward,
        point_link_m=c.virtual_link_m,
        params=dict(c.params),
    )
    factory = resolve_controller(c.kind, c.folder)
    try:
        controller = factory(context)
    except Exception as err:
        raise ControllerError(
            f"controller {c.kind!r}: its factory failed: {type(err).__name__}: {err}"
        ) from err
    return ControlStack(
        hitch=hitch,
        pose=pose,
        controller=controller,
        safety=SafetyLayer(sc.limits, c.period_s),
        reference=Reference(sc.path, profile),
        period_s=c.period_s,
        kind=c.kind,
    )


def make_plant(sc: Scenario, engine: Engine, q0: Sequence[float]) -> Plant:
    """The plant of ``engine`` placed at ``q0``."""
    if engine is Engine.KINEMATIC:
        robot = sc.physics.robot
        return KinematicPlant(sc.vehicle, q0, robot.wheel_radius_m, robot.track_m)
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
        lost_track_m=sc.metrics.lost_track_m,
    )


def run_engine(
    sc: Scenario,
    engine: Engine | str,
    *,
    profile: SpeedProfile | None = None,
    progress: Callable[[int], None] | None = None,
) -> EngineRun:
    """Run one engine on a scenario and summarise it."""
    engine = Engine(engine)
    profile = profile or plan(sc)
    c = sc.controller
    start = time.perf_counter()
    try:
        loop = make_loop(sc, engine, profile=profile)
    except PlantError as err:  # the physics plant could not be set up: a result, the other engine still runs
        trace = Trace.empty(trace_columns(sc.vehicle.trailers), Status.DIVERGED, str(err))
        figures = summary.engine_summary(
            trace, engine, settle_after_s=sc.metrics.settle_after_s, period_s=c.period_s, reference={}
        )
        return EngineRun(engine=engine, trace=trace, summary=figures)
    trace = run_closed_loop(loop, progress=progress, started=start)
    stack = loop.stack
    reference = summary.reference_figures(
        profile, path_kind=sc.path_kind, path_length_m=sc.path.length, distance_m=stack.reference.s
    )
    figures = summary.engine_summary(
        trace, engine, settle_after_s=sc.metrics.settle_after_s, period_s=c.period_s, reference=reference
    )
    return EngineRun(engine=engine, trace=trace, summary=figures)


@dataclass(frozen=True, kw_only=True)
class ScenarioResult:
    """Every engine's run of one scenario, and the ``summary.json`` contents."""

    scenario: Scenario
    runs: dict[Engine, EngineRun]
    summary: dict[str, Any]


def run_scenario(
    sc: Scenario,
    engines: Sequence[Engine | str] = ENGINES,
    *,
    out_dir: str | Path | None = None,
    progress: bool = False,
    video: Any = None,
    plots: bool = False,
) -> ScenarioResult:
    """Run ``engines`` on one scenario; compare them when both ran; write the outputs.

    Args:
        out_dir: where to write ``summary.json`` and ``ENGINE.csv`` (nothing
            is written when None).
        progress: show a progress bar per engine (on a terminal).
        video: :class:`trailersim.outputs.video.VideoOptions` to write ``video.mp4``
            into ``out_dir`` (None: no video).
        plots: write the paper-style figures into ``out_dir/plots``.
    """
    from tqdm import tqdm

    profile = plan(sc)
    runs: dict[Engine, EngineRun] = {}
    for engine in map(Engine, engines):
        with tqdm(
            total=sc.control_steps,
            desc=f"{sc.name} [{engine}]",
            unit="step",
            disable=None if progress else True,
            leave=False,
        ) as bar:
            runs[engine] = run_engine(sc, engine, profile=profile, progress=lambda k: bar.update(k - bar.n))
    traces = {e: r.trace for e, r in runs.items()}
    result = summary.run_summary(
        scenario=sc.name,
        scenario_file=sc.source,
        seed=sc.seed,
        engines={e: r.summary for e, r in runs.items()},
        traces=traces,
    )
    if out_dir is not None:
        files.write_run(out_dir, result, traces)
        if plots:
            from trailersim.outputs.plots import write_plots

            write_plots(Path(out_dir) / "plots", sc, traces)
        if video is not None:
            from trailersim.outputs.video import frame_rows, write_video

            total = len(frame_rows(traces[primary_engine(traces)], sc.controller.rate_hz, video))
            with tqdm(
                total=total, desc=f"{sc.name} [video]", unit="frame", disable=None if progress else True
            ) as bar:
                write_video(
                    Path(out_dir) / "video.mp4", sc, traces, video, progress=lambda k: bar.update(k - bar.n)
                )
    return ScenarioResult(scenario=sc, runs=runs, summary=result)


def format_table(result: ScenarioResult) -> str:
    """A short human-readable table of a scenario's engine summaries."""
    lines = [f"{'engine':<10} {'status':<11} {'rms [mm]':>9} {'settled rms [mm]':>17} {'max|phi| [rad]':>15}"]
    for engine, r in result.runs.items():
        s = r.summary
        worst = max(s["hitch"]["max_abs_rad"], default=0.0)
        lines.append(
            f"{engine:<10} {s['status']:<11} {1e3 * s['tracking']['rms_m']:>9.2f} "
            f"{1e3 * s['tracking']['settled_rms_m']:>17.2f} {worst:>15.3f}"
        )
        if s["reason"]:
            lines.append(f"  {s['reason']}")
    comp = result.summary.get("comparison")
    if comp:
        lines.append(
            f"physics vs kinematic: hinge RMS diff {1e3 * comp['hinge_rms_diff_m']:.2f} mm, "
            f"hitch RMS diff {comp['hitch_rms_diff_rad']:.4f} rad"
        )
    return "\n".join(lines)
