"""One scenario, one or both engines: from a validated scenario to traces, summaries and files.

Both engines get identical controller settings, the same initial
configuration and the same sensor noise streams (common random numbers, so
their difference is the body's, not the dice's): :mod:`trailersim.build`
assembles each engine's loop.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from trailersim.build import make_loop, plan
from trailersim.engines import ENGINES, Engine, Status, primary_engine
from trailersim.engines.loop import GOAL_REASON, PlantError, run_closed_loop
from trailersim.engines.trace import Trace, trace_columns
from trailersim.kinematics.chain import axle_positions, headings_from_hitch
from trailersim.kinematics.reference import END_REACHED_M, SpeedProfile
from trailersim.outputs import files, summary
from trailersim.runs.verify import finer_scenario, verification, wanted
from trailersim.scenario import Scenario
from trailersim.sensors.camera import frame_timing


@dataclass(frozen=True, kw_only=True)
class EngineRun:
    """One engine's trace and summary."""

    engine: Engine
    trace: Trace
    summary: dict[str, Any]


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
        columns = trace_columns(sc.vehicle.trailers, camera=sc.sensors.camera)
        trace = Trace.empty(columns, Status.DIVERGED, str(err))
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
    figures.update(world_summary(sc, engine, trace))
    if engine is Engine.PHYSICS:
        figures["physics_step"] = sc.step.figures()
    figures["final"] = final_figures(sc, trace)
    figures["estimation"] = estimation_figures(sc, trace)
    return EngineRun(engine=engine, trace=trace, summary=figures)


def observable(sc: Scenario, trace: Trace | None = None) -> list[bool]:
    """Which hitch angles the declared sensing makes observable: a trailer's motion never reaches the
    bodies ahead of it, so φ_i is informed only by a sensor on hitch i or on one behind it; an angle behind
    the last sensed hitch is the chain model run open loop (unstable reversing), never measured. A rear
    camera's reading of trailer j (``ψ_j = φ_1 + … + φ_j``) informs φ_1..φ_j: with ``trace``, a trailer
    the camera saw in some frame of the run counts as sensed."""
    informed = list(_sensed(sc))
    if trace is not None and sc.sensors.camera and len(trace.data):
        seen = ~np.isnan(trace.columns_like("psi_cam_"))
        informed = [on or bool(seen[:, i].any()) for i, on in enumerate(informed)]
    return [any(informed[i:]) for i in range(len(informed))]


def camera_seen(sc: Scenario, trace: Trace) -> list[float] | None:
    """The share of the camera's frames (those given during the run) in which it saw each trailer (None:
    no camera, or no frame given)."""
    s = sc.sensors
    if not s.camera or not len(trace.data):
        return None
    every, delay = frame_timing(s.camera_rate_hz, s.camera_latency_s, sc.controller.period_s)
    k = np.arange(len(trace.data))
    frames = (k >= delay) & ((k - delay) % every == 0)
    seen = ~np.isnan(trace.columns_like("psi_cam_")[frames])
    return seen.mean(axis=0).tolist() if seen.shape[0] else None  # no frame given yet: nothing to say


def _sensed(sc: Scenario) -> tuple[bool, ...]:
    return sc.sensors.hitch_sensed or (True,) * sc.vehicle.trailers


def _longest_run(mask: np.ndarray) -> int:
    """The longest run of True in a 1-D boolean array."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return int((edges[1::2] - edges[::2]).max(initial=0))


def estimation_figures(sc: Scenario, trace: Trace) -> dict[str, Any]:
    """How the hitch estimate did against the true angles (``hitch_rms_rad``, ``hitch_max_rad``, per
    hitch), how the readings came (``reading_gap_max_s``: the longest run of periods without a reading on
    a sensed hitch; ``missing_fraction``: the share of a sensed hitch's periods without one),
    ``observable``, and with a rear camera ``camera_seen_fraction`` (per trailer, the share of frames that
    saw it)."""
    n = sc.vehicle.trailers
    figures: dict[str, Any] = {"observable": observable(sc, trace)}
    if sc.sensors.camera:
        figures["camera_seen_fraction"] = camera_seen(sc, trace) if n else []
    if not len(trace.data) or n == 0:
        return {
            **figures,
            "hitch_rms_rad": [],
            "hitch_max_rad": [],
            "reading_gap_max_s": None,
            "missing_fraction": None,
        }
    error = trace.columns_like("phi_est_") - trace.columns_like("phi_")[:, :n]
    figures["hitch_rms_rad"] = np.sqrt(np.mean(error**2, axis=0)).tolist()
    figures["hitch_max_rad"] = np.max(np.abs(error), axis=0).tolist()
    readings = trace.columns_like("phi_meas_")
    sensed = [i for i, on in enumerate(_sensed(sc)) if on]
    missing = np.isnan(readings[:, sensed])
    longest = max((_longest_run(column) for column in missing.T), default=0)
    figures["reading_gap_max_s"] = longest * sc.controller.period_s
    figures["missing_fraction"] = float(missing.mean()) if missing.size else None
    return figures


def final_figures(sc: Scenario, trace: Trace) -> dict[str, Any]:
    """Where the run ended: the last trailer's axle (the robot's without trailers) as ``x_m``, ``y_m``,
    ``heading_rad`` (its true pose at the last row), ``path_end_s``, when the reference reached the end
    of an open path (None: it never did, or the path is closed), and ``stopped_at_goal``, whether the run
    ended there at its goal (``metrics.stop_at_goal_m``).

    The reference stays at an open path's end once there, so it reached it at the first row of the last
    stretch of rows within :data:`END_REACHED_M` of the end: a path that ends where it starts (a
    figure-eight) is at its end at the first row too."""
    at_goal = trace.reason.startswith(GOAL_REASON)
    if not len(trace.data):
        return {"x_m": None, "y_m": None, "heading_rad": None, "path_end_s": None, "stopped_at_goal": at_goal}
    phi = trace.columns_like("phi_")[-1]
    thetas = headings_from_hitch(float(trace.column("theta0")[-1]), phi)
    x, y = axle_positions(sc.vehicle, trace.column("x0")[-1], trace.column("y0")[-1], thetas)[-1]
    end = None
    if not sc.path.closed:
        ex, ey = sc.path.evaluate(sc.path.length)[:2]
        near = np.hypot(trace.column("ref_x") - ex, trace.column("ref_y") - ey) < END_REACHED_M
        if near[-1]:
            away = np.flatnonzero(~near)
            end = float(trace.column("t")[away[-1] + 1 if away.size else 0])
    return {
        "x_m": float(x),
        "y_m": float(y),
        "heading_rad": float(thetas[-1]),
        "path_end_s": end,
        "stopped_at_goal": at_goal,
    }


def world_summary(sc: Scenario, engine: Engine, trace: Trace) -> dict[str, Any]:
    """The world's figures of a run: ``clearance``, ``swept``, ``offtracking_m`` and ``terrain``
    (the kinematic engine says that it ignores elevation)."""
    from trailersim.world.geometry import world_figures

    dt = sc.controller.period_s
    speed = trace.column("ref_speed") if len(trace.data) else np.zeros(0)
    ref_s = np.concatenate([[0.0], np.cumsum(speed[:-1] * dt)])[: len(speed)]  # the reference's arc length
    if not sc.path.closed:
        ref_s = np.minimum(ref_s, sc.path.length)
    out = world_figures(
        trace.configurations(),
        trace.column("t"),
        rear=sc.vehicle.rear,
        front=sc.vehicle.front,
        footprints=sc.footprints,
        world=sc.world,
        path=sc.path,
        ref_s=ref_s,
        settle_after_s=sc.metrics.settle_after_s,
        backward=sc.controller.backward,
    )
    if engine is Engine.PHYSICS:
        out["terrain"] = summary.terrain(trace, dt)
    elif sc.world.has_elevation:
        out["terrain"] = {
            "ignored": "the kinematic engine is flat: it ignores ramps, bumps and height fields"
        }
    return out


@dataclass(frozen=True, kw_only=True)
class ScenarioResult:
    """Every engine's run of one scenario, and the ``summary.json`` contents."""

    scenario: Scenario
    runs: dict[Engine, EngineRun]
    summary: dict[str, Any]


@contextlib.contextmanager
def _bar(total: int, desc: str, unit: str, shown: bool):
    """A progress bar (shown on a terminal when ``shown``): yields the ``progress(k)`` callback that a run
    or the video reports how far it is to."""
    from tqdm import tqdm

    with tqdm(total=total, desc=desc, unit=unit, disable=None if shown else True, leave=False) as bar:
        yield lambda k: bar.update(k - bar.n)


def run_scenario(
    sc: Scenario,
    engines: Sequence[Engine | str] = ENGINES,
    *,
    out_dir: str | Path | None = None,
    progress: bool = False,
    video: Any = None,
    plots: bool = False,
    recording: bool = False,
    mcap: bool = False,
    verify: str | None = None,
) -> ScenarioResult:
    """Run ``engines`` on one scenario; compare them when both ran; write the outputs.

    Args:
        out_dir: where to write ``summary.json`` and ``ENGINE.csv`` (nothing
            is written when None).
        progress: show a progress bar per engine (on a terminal).
        video: :class:`trailersim.outputs.video.VideoOptions` to write ``video.mp4``
            into ``out_dir`` (None: no video).
        plots: write the paper-style figures into ``out_dir/plots``.
        recording: write the rerun recording ``out_dir/run.rrd``
            (:mod:`trailersim.outputs.recording`).
        mcap: write the ROS 2 messages ``out_dir/run.mcap`` (:mod:`trailersim.outputs.ros`).
        verify: ``"failures"`` or ``"all"``: check the physics run (when it failed, or always) against
            the same run at a finer step (:mod:`trailersim.runs.verify`); None: not.
    """
    profile = plan(sc)
    runs: dict[Engine, EngineRun] = {}
    for engine in map(Engine, engines):
        with _bar(sc.control_steps, f"{sc.name} [{engine}]", "step", progress) as step:
            runs[engine] = run_engine(sc, engine, profile=profile, progress=step)
    physics = runs.get(Engine.PHYSICS)
    if physics is not None and wanted(verify, physics.summary):
        with _bar(sc.control_steps, f"{sc.name} [physics at a finer step]", "step", progress) as step:
            fine = run_engine(finer_scenario(sc), Engine.PHYSICS, profile=profile, progress=step)
        physics.summary["verification"] = verification(sc, physics, fine)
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
        if recording:
            from trailersim.outputs.recording import write_recording

            write_recording(Path(out_dir) / "run.rrd", sc, traces)
        if mcap:
            from trailersim.outputs.ros import write_mcap

            write_mcap(Path(out_dir) / "run.mcap", sc, traces)
        if video is not None:
            from trailersim.outputs.video import frame_rows, write_video

            total = len(frame_rows(traces[primary_engine(traces)], sc.controller.rate_hz, video))
            with _bar(total, f"{sc.name} [video]", "frame", progress) as frame:
                write_video(Path(out_dir) / "video.mp4", sc, traces, video, progress=frame)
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
        step = s.get("physics_step")
        if step:
            predicted = step["predicted_distance_m"]
            why = (
                f"predicted {1e3 * predicted:.2g} mm from converged"
                if predicted is not None
                else "no law measured for this integrator and contact"
            )
            lines.append(
                f"  step {1e3 * step['timestep_s']:g} ms, "
                f"ground contact {1e3 * step['ground_time_constant_s']:g} ms, {step['integrator']} "
                f"({step['rule']}; {why})"
            )
        check = s.get("verification")
        if check:
            verdict = "holds" if check["verdict_holds"] else f"does not hold ({check['disagrees']})"
            lines.append(
                f"  at a {1e3 * check['timestep_s']:g} ms step: {check['status']}; the verdict {verdict}; "
                f"hinge RMS diff {1e3 * (check['hinge_rms_diff_m'] or 0.0):.2f} mm"
            )
    comp = result.summary.get("comparison")
    if comp:
        lines.append(
            f"physics vs kinematic: hinge RMS diff {1e3 * comp['hinge_rms_diff_m']:.2f} mm, "
            f"hitch RMS diff {comp['hitch_rms_diff_rad']:.4f} rad"
        )
    return "\n".join(lines)


USER_CHOICES = ("controller.kind", "estimator.hitch", "estimator.pose")  # the choices user code may fill


def choices_of(sc: Scenario) -> dict[str, str]:
    """A scenario's controller and estimators, by their keys."""
    return dict(zip(USER_CHOICES, (sc.controller.kind, sc.estimator.hitch, sc.estimator.pose), strict=True))


def user_code(chosen: Mapping[str, object]) -> list[str]:
    """The user code among a run's choices (:func:`choices_of`, or a sweep's overrides of them), in words
    (``["controller 'ctl.py:make'"]``); a value that is no string (a bad override) counts as user code."""
    from trailersim.control import catalogue

    return [
        f"{catalogue.WHAT[choice]} {kind!r}"
        for choice, kind in chosen.items()
        if not (isinstance(kind, str) and catalogue.is_builtin(kind, choice))
    ]


class UserCodeEnded(RuntimeError):
    """User code ended the process of the run it was in (``os._exit``, a signal): nothing was written."""


def _isolated_child(
    conn, path: str, overrides: dict, engines: tuple, kwargs: dict
) -> None:  # pragma: no cover
    """The run in its own process (:func:`run_isolated`): sends back the table, or the error."""
    import traceback

    from trailersim.control.stack import ControllerError
    from trailersim.outputs.files import OutputError
    from trailersim.scenario import ScenarioError, load_scenario

    try:
        result = run_scenario(load_scenario(path, overrides), engines, **kwargs)
        conn.send(("ok", format_table(result)))
    except (ScenarioError, ControllerError, OutputError) as err:
        conn.send(("bad", str(err)))
    except BaseException:
        conn.send(("internal", traceback.format_exc()))
    finally:
        conn.close()


def run_isolated(
    path: str | Path, overrides: dict, engines: Sequence[Engine | str], what: str, **kwargs
) -> str:
    """:func:`run_scenario` of the scenario file ``path`` in a process of its own, for runs of user code:
    user code may end its process (``os._exit``), and that must end only the run. Returns the run's
    :func:`format_table`; the outputs are written as :func:`run_scenario` writes them.

    Args:
        what: the user code, in words (for the message when it ended the process).

    Raises:
        ControllerError: the run was bad input there (the user code raised, a scenario or output error).
        UserCodeEnded: the process ended without a result (the files it may have begun are removed).
    """
    import multiprocessing

    from trailersim.control.stack import ControllerError

    ctx = multiprocessing.get_context("spawn")
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(
        target=_isolated_child, args=(send, str(path), dict(overrides), tuple(map(str, engines)), kwargs)
    )
    child.start()
    send.close()
    try:
        try:
            message = receive.recv()
        except EOFError:
            message = None
        child.join()
    except BaseException:  # Ctrl-C: the run's process goes too
        child.kill()
        child.join()
        raise
    if message is None:
        out = kwargs.get("out_dir")
        if out is not None:
            files.clear_run_files(Path(out))
        raise UserCodeEnded(
            f"{path}: {what} ended the run's process (exit status {child.exitcode}): no result, nothing "
            "written"
        )
    kind, text = message
    if kind == "bad":
        raise ControllerError(text)
    if kind == "internal":
        raise RuntimeError(f"the run's process failed:\n{text}")
    return text
