"""From a validated scenario to results: builds the controller, sensors and plant of each engine.

Both engines get identical controller settings, the same initial
configuration and the same sensor noise streams (common random numbers, so
their difference is the body's, not the dice's).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from trailersim import metrics, output
from trailersim.controller import Controller
from trailersim.kinematic import KinematicPlant
from trailersim.reference import SpeedProfile, plan_speed_profile
from trailersim.scenario import Scenario
from trailersim.sensors import Localisation, Potentiometers
from trailersim.simulation import Plant, Trace, run_closed_loop

ENGINES = ("kinematic", "physics")


@dataclass(frozen=True, kw_only=True)
class EngineRun:
    """One engine's trace and summary."""

    engine: str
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
    v, c, ini = sc.vehicle, sc.controller, sc.initial
    x, y, psi, _ = sc.path.evaluate(0.0)
    hx = x - ini.lateral_offset_m * math.sin(psi)
    hy = y + ini.lateral_offset_m * math.cos(psi)
    n = v.trailers
    phi = ini.hitch_rad
    if c.backward:
        thetas = [0.0] * (n + 1)
        thetas[n] = psi + math.pi + ini.heading_offset_rad
        for i in range(n, 0, -1):
            thetas[i - 1] = thetas[i] + phi[i - 1]
        px = hx + c.virtual_link_m * math.cos(thetas[n])
        py = hy + c.virtual_link_m * math.sin(thetas[n])
        for i in range(n, 0, -1):
            px += v.hitch_front_m[i - 1] * math.cos(thetas[i]) + v.hitch_rear_m[i - 1] * math.cos(
                thetas[i - 1]
            )
            py += v.hitch_front_m[i - 1] * math.sin(thetas[i]) + v.hitch_rear_m[i - 1] * math.sin(
                thetas[i - 1]
            )
    else:
        thetas = [psi + ini.heading_offset_rad]
        for p in phi:
            thetas.append(thetas[-1] - p)
        px = hx - c.virtual_link_m * math.cos(thetas[0])
        py = hy - c.virtual_link_m * math.sin(thetas[0])
    return [px, py, *thetas]


def sensor_models(sc: Scenario) -> tuple[Potentiometers, Localisation]:
    """Sensor models seeded from the scenario seed (one independent stream each)."""
    pot_seq, loc_seq = np.random.SeedSequence(sc.seed).spawn(2)
    return (
        Potentiometers(sc.sensors, sc.vehicle.trailers, np.random.default_rng(pot_seq)),
        Localisation(sc.sensors, np.random.default_rng(loc_seq)),
    )


def make_plant(sc: Scenario, engine: str, q0: Sequence[float]) -> Plant:
    """The plant of ``engine`` placed at ``q0``."""
    if engine == "kinematic":
        return KinematicPlant(sc.vehicle, q0)
    if engine == "physics":
        from trailersim.physics import PhysicsPlant  # imports mujoco only when needed

        return PhysicsPlant(sc, q0)
    raise ValueError(f"unknown engine {engine!r}; expected one of {', '.join(ENGINES)}")


def run_engine(
    sc: Scenario,
    engine: str,
    *,
    profile: SpeedProfile | None = None,
    progress: Callable[[int], None] | None = None,
) -> EngineRun:
    """Run one engine on a scenario and summarise it."""
    profile = profile or plan(sc)
    controller = Controller(sc.vehicle, sc.controller, sc.limits, sc.path, profile)
    pots, loc = sensor_models(sc)
    plant = make_plant(sc, engine, initial_configuration(sc))
    trace = run_closed_loop(
        plant,
        controller,
        pots,
        loc,
        vehicle=sc.vehicle,
        duration_s=sc.duration_s,
        hitch_max_rad=sc.limits.hitch_max_rad,
        lost_track_m=sc.metrics.lost_track_m,
        progress=progress,
    )
    summary = metrics.summarize(
        trace, settle_after_s=sc.metrics.settle_after_s, period_s=sc.controller.period_s
    )
    summary["reference"] = {
        "path_kind": sc.path_kind,
        "path_length_m": sc.path.length,
        "distance_m": float(controller.reference.s),
        "planned_lap_s": profile.planned_duration_s,
        "max_nominal_hitch_rad": profile.max_nominal_hitch_rad,
        "feasible": profile.feasible,
        "infeasible_reason": profile.reason,
    }
    if hasattr(plant, "summary"):
        summary.update(plant.summary(trace))
    return EngineRun(engine=engine, trace=trace, summary=summary)


@dataclass(frozen=True, kw_only=True)
class ScenarioResult:
    """Every engine's run of one scenario, and the ``summary.json`` contents."""

    scenario: Scenario
    runs: dict[str, EngineRun]
    summary: dict[str, Any]


def run_scenario(
    sc: Scenario,
    engines: Sequence[str] = ENGINES,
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
        video: :class:`trailersim.render.VideoOptions` to write ``video.mp4``
            into ``out_dir`` (None: no video).
        plots: write the paper-style figures into ``out_dir/plots``.
    """
    from tqdm import tqdm

    profile = plan(sc)
    runs = {}
    steps = round(sc.duration_s * sc.controller.rate_hz)
    for engine in engines:
        with tqdm(
            total=steps,
            desc=f"{sc.name} [{engine}]",
            unit="step",
            disable=None if progress else True,
            leave=False,
        ) as bar:
            runs[engine] = run_engine(sc, engine, profile=profile, progress=lambda k: bar.update(k - bar.n))
    summary: dict[str, Any] = {
        "scenario": sc.name,
        "scenario_file": sc.source,
        "seed": sc.seed,
        "versions": output.versions(),
        "engines": {e: r.summary for e, r in runs.items()},
    }
    if "kinematic" in runs and "physics" in runs:
        summary["comparison"] = metrics.compare(runs["kinematic"].trace, runs["physics"].trace)
    if out_dir is not None:
        traces = {e: r.trace for e, r in runs.items()}
        output.write_run(out_dir, summary, traces)
        if plots:
            from trailersim.plots import write_plots

            write_plots(Path(out_dir) / "plots", sc, traces)
        if video is not None:
            from trailersim.render import frame_rows, write_video

            main = traces["physics"] if "physics" in traces else next(iter(traces.values()))
            total = len(frame_rows(main, sc.controller.rate_hz, video))
            with tqdm(
                total=total, desc=f"{sc.name} [video]", unit="frame", disable=None if progress else True
            ) as bar:
                write_video(
                    Path(out_dir) / "video.mp4", sc, traces, video, progress=lambda k: bar.update(k - bar.n)
                )
    return ScenarioResult(scenario=sc, runs=runs, summary=summary)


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
