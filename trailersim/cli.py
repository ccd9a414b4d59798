"""Command line: ``trailersim run | batch | compare | bench | report | check | model | controllers``.

Exit status: 0 on success (a run that ends in a jackknife is a result), 2 on
bad input (one line on stderr naming the file and the problem), 1 on an
internal error.
"""

from __future__ import annotations

import argparse
import logging
import os
import re
import signal
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from trailersim.engines import Engine

EXIT_OK, EXIT_INTERNAL, EXIT_BAD_INPUT = 0, 1, 2

DESCRIPTION = """\
Drive a differential-drive robot with n passive trailers backward along a
reference path with the Virtual Link Tracking Method, in an exact kinematic
simulation and/or a MuJoCo physics simulation, and write a summary and time
series. Scenario files (TOML) define the experiments: see scenarios/.
"""

EPILOG = """\
examples:
  trailersim check scenarios/circle_r2.toml
  trailersim run scenarios/circle_r2.toml --out out/circle_r2 --video --plots
  trailersim run scenarios/rectangle.toml --video --camera top --speedup 20
  trailersim run scenarios/line_offset.toml --engine kinematic --duration 60
  trailersim run scenarios/corridor.toml --rerun --out out/corridor && rerun out/corridor/run.rrd
  trailersim run scenarios/corridor.toml --mcap --out out/corridor   (open run.mcap in Foxglove)
  trailersim batch scenarios/ --workers 2 --out out/all
  trailersim batch sweeps/noise_vs_trailers.toml --out out/noise
  trailersim compare scenarios/ --controllers vltm,lq_path,pursuit_lq --out out/league
  trailersim report out/league
  trailersim model --trailers 3 --out psr2_3.xml
  trailersim model --scenario scenarios/corridor.toml --out corridor.xml --scene
  trailersim model --scenario scenarios/corridor.toml --urdf --out corridor.urdf
"""


class BadInput(Exception):
    """Bad user input detected by the command line itself."""


ENGINE_CHOICES = (*(e.value for e in Engine), "both")
DEFAULT_FAILURE_VIDEOS = 10  # failure videos of a batch (each is a run again and a render)
MAX_TIMEOUT_S = 1e6  # [s] a per-run limit (11 days): the OS's interval timer takes no more


VERIFY_HELP = (
    "run each physics run that failed (or, with 'all', every one) again with the timestep and the ground "
    "contact's time constant divided by 4, and say whether its verdict holds (summary: "
    "engines.physics.verification; tables: verification.verdict_holds)"
)
VERIFY_MODES = ("failures", "all")  # as trailersim.runs.verify.MODES (not imported here: --help stays fast)


def _add_verify(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--verify",
        nargs="?",
        const="failures",
        choices=VERIFY_MODES,
        metavar="failures|all",
        help=VERIFY_HELP,
    )


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="trailersim",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from trailersim import __version__

    parser.add_argument("--version", action="version", version=f"trailersim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser(
        "run",
        help="run one scenario and write summary.json and ENGINE.csv",
        description="Run one scenario; write DIR/summary.json and DIR/ENGINE.csv (a row per control step).",
    )
    run.add_argument("scenario", metavar="SCENARIO.toml", help="the scenario file")
    run.add_argument(
        "--engine",
        choices=ENGINE_CHOICES,
        default="both",
        help="which simulation to run; 'both' also compares them (default: both)",
    )
    run.add_argument("--out", metavar="DIR", help="output folder (default: out/NAME, NAME from the scenario)")
    run.add_argument("--seed", type=int, metavar="N", help="override the scenario's seed")
    run.add_argument("--duration", type=float, metavar="S", help="override duration_s [s]")
    run.add_argument("--quiet", action="store_true", help="no progress bar and no table")
    _add_verify(run)
    media = run.add_argument_group("pictures")
    media.add_argument(
        "--video", action="store_true", help="write DIR/video.mp4 (H.264, rendered off-screen)"
    )
    media.add_argument("--plots", action="store_true", help="write paper-style figures to DIR/plots/*.png")
    media.add_argument(
        "--camera", choices=("track", "top"), default="track", help="video camera (default: track)"
    )
    media.add_argument(
        "--size", default="640x480", metavar="WxH", help="video size, even, <= 1280x720 (default: 640x480)"
    )
    media.add_argument("--fps", type=int, default=30, help="video frames per second (default: 30)")
    media.add_argument(
        "--speedup", type=float, default=20.0, help="simulated seconds per video second (default: 20)"
    )
    media.add_argument(
        "--quality",
        choices=("fast", "best"),
        default="fast",
        help="video render quality: fast (no shadows, floor reflection, multisampling or sky; the default) "
        "or best (shadows, reflection, 4x multisampling: about a quarter of the frames per second)",
    )
    media.add_argument(
        "--no-overlay",
        action="store_true",
        help="no band of text (time, engine, hinge error, status) on the video's frames",
    )
    media.add_argument(
        "--rerun",
        action="store_true",
        help="write DIR/run.rrd, a rerun recording of both engines (open it with `rerun DIR/run.rrd`; "
        'needs pip install "trailersim[view]")',
    )
    media.add_argument(
        "--mcap",
        action="store_true",
        help="write DIR/run.mcap: ROS 2 messages (tf, joint states, odometry, commands, path, world) of "
        "each engine run, on the simulation clock, for Foxglove, rerun or rosbag2 "
        '(needs pip install "trailersim[ros]")',
    )
    media.add_argument(
        "--report", action="store_true", help="write DIR/report.html at the end (see `report`)"
    )

    batch = sub.add_parser(
        "batch",
        help="run many scenarios or sweeps; write one table (Parquet and CSV)",
        description=(
            "Run scenario files, folders of them and sweep files (a base scenario, a grid over scenario "
            "keys, a number of seeds) on a local process pool or a Ray cluster. Writes DIR/results.parquet "
            "and DIR/results.csv, one row per run and engine; DIR/runs/ keeps each finished run, so running "
            "again with the same --out skips what is done."
        ),
    )
    _add_batch_arguments(batch, "out/batch")
    batch.add_argument("--per-run", action="store_true", help="also write each run's summary and CSVs")
    batch.add_argument(
        "--plot",
        metavar="METRIC:KEY",
        help="plot a metric column against a swept key (default: tracking.settled_rms_m against the first)",
    )
    batch.add_argument(
        "--map",
        metavar="KEY_X,KEY_Y",
        help=(
            "draw survival maps (status and settled RMS) over two swept keys, one per controller "
            "(default: when a sweep has exactly two swept keys besides controller.kind)"
        ),
    )
    batch.add_argument("--quiet", action="store_true", help="no progress bar and no table")

    compare = sub.add_parser(
        "compare",
        help="run a league: every scenario with every controller; write the table and a picture",
        description=(
            "Run every scenario (files, folders, sweep files) with every controller of --controllers, "
            "the same seeds for all, through the batch machinery. Writes DIR/league.parquet, "
            "DIR/league.csv and DIR/league.png (one row per scenario, engine and controller), and "
            "DIR/results.* with every run. A scenario outside a controller's coverage is a cell "
            "marked unsupported, not run."
        ),
    )
    _add_batch_arguments(compare, "out/league")
    compare.add_argument(
        "--controllers",
        required=True,
        metavar="A,B,...",
        help="controller kinds, comma-separated (`trailersim controllers` lists the built-ins)",
    )
    compare.add_argument(
        "--seeds",
        type=int,
        default=12,
        metavar="N",
        help="seeds of each scenario file that declares sensor error (its cells are medians over them; "
        "each costs a run per controller and engine); ideal scenarios and sweeps keep their own (default 12)",
    )
    compare.add_argument("--quiet", action="store_true", help="no progress bar and no table")

    bench = sub.add_parser(
        "bench",
        help="run benchmark suites with every controller and write a scorecard",
        description=(
            "Draw the tasks of each suite (the repository's suites/NAME.toml, or a suite file), write each "
            "as a scenario file under DIR/tasks/SUITE/, run every task with every controller of "
            "--controllers in the chosen engines on the batch machinery (a second run with the same --out "
            "skips what is done), and score them: DIR/scorecard.json, scorecard.md and scorecard.parquet "
            "(success rate with its 95 %% Wilson interval, outcome shares, tracking figures, the "
            "physics - kinematic gap and the tasks that fail only on the body), and DIR/results.*. "
            "Suites here: tracks, dock, recover, sensing."
        ),
    )
    bench.add_argument("suites", nargs="+", metavar="SUITE", help="a suite's name (suites/NAME.toml) or file")
    _add_pool_arguments(bench, "out/bench")
    bench.add_argument(
        "--controllers",
        default="vltm,lq_path,pursuit_lq",
        metavar="A,B,...",
        help="controller kinds, comma-separated (default: the three built-ins)",
    )
    bench.add_argument(
        "--tasks",
        type=int,
        metavar="N",
        help="only the first N tasks of each suite per vehicle (its id says which were drawn)",
    )
    bench.add_argument("--quiet", action="store_true", help="no progress bar and no table")

    sub.add_parser(
        "controllers",
        help="list the built-in controllers and estimators",
        description="List the built-in controllers ([controller] kind), then the estimators ([estimator]).",
    )

    warmup = sub.add_parser(
        "warmup",
        help="compile the simulation kernels ahead of time (once per install)",
        description=(
            "Compile the numba kernels the engines (and, with --env, the Gymnasium environment) run, into "
            "the on-disk cache beside the package, so that no later run waits for them. The control "
            "step's parts compile side by side in processes of their own, then the loops that call them "
            "(each engine's, the environment's). With the cache warm it only loads them."
        ),
    )
    warmup.add_argument(
        "--engine", choices=ENGINE_CHOICES, default="both", help="which engines' kernels (default: both)"
    )
    warmup.add_argument("--env", action="store_true", help="also the environment's agent step (v1)")
    warmup.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="processes (default: one per task of a stage, at most the cores)",
    )
    warmup.add_argument("--quiet", action="store_true", help="no progress bar")

    report = sub.add_parser(
        "report",
        help="write DIR/report.html for a run, batch, league or bench folder",
        description=(
            "Write DIR/report.html: one page that a browser opens from the disk (no server) with the "
            "summary table (sortable), the plots and maps, the league picture, the videos, the scenario "
            "texts and the versions. Images are embedded; videos stay beside it, linked."
        ),
    )
    report.add_argument("folder", metavar="DIR", help="a folder written by run, batch or compare")

    check = sub.add_parser("check", help="validate a scenario file without running it")
    check.add_argument("scenario", metavar="SCENARIO.toml")

    model = sub.add_parser(
        "model",
        help="write the generated MJCF model (or a URDF): the standard PSR2 with n trailers, or a scenario's",
        description=(
            "Write the vehicle's MJCF (the robot and its trailers, no floor): the standard PSR2 with "
            "--trailers N, or the vehicle a run of --scenario FILE builds. With --out FILE and --scene, also "
            "write scene_FILE beside it: floor, light, cameras (and the scenario's world) around an "
            "<include> of FILE, for `python -m mujoco.viewer --mjcf scene_FILE`. The files are read back by "
            "dm_control.mjcf.from_path (no '/' in names) and carry a home keyframe. With --urdf, a URDF of "
            "the same vehicle instead (the MJCF's names and frames), for ROS tools."
        ),
    )
    which = model.add_mutually_exclusive_group(required=True)
    which.add_argument("--trailers", type=int, metavar="N", help="the standard PSR2 with N trailers")
    which.add_argument("--scenario", metavar="FILE.toml", help="the vehicle (and world) of a scenario file")
    model.add_argument(
        "--caster",
        choices=("ball", "swivel"),
        default="ball",
        help="with --trailers: caster type (default: ball)",
    )
    model.add_argument("--out", metavar="FILE", help="output file (default: standard output)")
    model.add_argument("--scene", action="store_true", help="also write scene_FILE beside --out FILE")
    model.add_argument(
        "--urdf",
        action="store_true",
        help="write a URDF of the chain instead (the same parameters, frames and joint names; the hitch "
        "joints' positions are the hitch angles phi_i), for robot_state_publisher, RViz and Foxglove",
    )
    model.add_argument(
        "--frame-prefix",
        metavar="PREFIX",
        default="",
        help="with --urdf: prefix every link's name (physics/ makes the links the frames of a run's "
        "/physics/tf in its MCAP file, for Foxglove's URDF layer)",
    )
    return parser


def _add_batch_arguments(parser: argparse.ArgumentParser, default_out: str) -> None:
    """The inputs, output folder, engines and pool options that ``batch`` and ``compare`` share."""
    parser.add_argument("inputs", nargs="+", metavar="SCENARIO_OR_DIR_OR_SWEEP")
    _add_pool_arguments(parser, default_out)


def _add_pool_arguments(parser: argparse.ArgumentParser, default_out: str) -> None:
    """The output folder, engines and pool options of ``batch``, ``compare`` and ``bench``."""
    parser.add_argument(
        "--out", metavar="DIR", default=default_out, help=f"output folder (default: {default_out})"
    )
    parser.add_argument(
        "--workers", type=int, metavar="N", help="local worker processes (default: all cores)"
    )
    parser.add_argument("--backend", choices=("process", "ray"), default="process", help="default: process")
    parser.add_argument("--address", help="Ray cluster address (default: start a local Ray instance)")
    parser.add_argument("--engine", choices=ENGINE_CHOICES, help="override the engines")
    parser.add_argument("--timeout", type=float, metavar="S", help="per-run wall-clock limit [s]")
    _add_verify(parser)
    parser.add_argument(
        "--report", action="store_true", help="write DIR/report.html at the end (see `trailersim report`)"
    )
    parser.add_argument(
        "--video",
        action="store_true",
        help="write DIR/videos/RUN.mp4 for the runs that failed (jackknife, collision, diverged, lost "
        "track), run again to render them: the same run, as runs are deterministic",
    )
    parser.add_argument(
        "--videos",
        type=int,
        default=DEFAULT_FAILURE_VIDEOS,
        metavar="N",
        help="with --video or --mcap: the first N failures in run order get them "
        f"(default {DEFAULT_FAILURE_VIDEOS})",
    )
    parser.add_argument(
        "--mcap",
        action="store_true",
        help="write DIR/mcap/RUN.mcap (ROS 2 messages, see `run --mcap`) for the runs that failed, run "
        "again as for --video (the same first N failures with --videos N)",
    )


def _overrides(args: argparse.Namespace) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if getattr(args, "seed", None) is not None:
        out["seed"] = args.seed
    if getattr(args, "duration", None) is not None:
        out["duration_s"] = args.duration
    return out


def _load_single(path: str, overrides: dict[str, Any] | None = None):
    """A scenario file for ``run``/``check``; a sweep file is pointed to ``batch``."""
    from trailersim.runs.sweep import is_sweep
    from trailersim.scenario import load_scenario, read_toml_file

    raw = read_toml_file(path)
    if is_sweep(raw):
        raise BadInput(f"{path}: is a sweep file (it has base/grid): run it with `trailersim batch {path}`")
    return load_scenario(path, overrides, raw=raw)


def _cmd_check(args: argparse.Namespace) -> int:
    from trailersim.build import plan
    from trailersim.mjcf.step import warning

    sc = _load_single(args.scenario)
    profile = plan(sc)
    direction = "backward" if sc.controller.backward else "forward"
    note = "feasible" if profile.feasible else f"INFEASIBLE: {profile.reason}"
    step = sc.step
    print(
        f"{args.scenario}: ok — {sc.name}: {sc.vehicle.trailers} trailers, {direction}, "
        f"{sc.path_kind} path {sc.path.length:.2f} m, {sc.duration_s:g} s; {note}; physics step "
        f"{1e3 * step.timestep_s:g} ms, ground contact {1e3 * step.ground_time_constant_s:g} ms "
        f"({step.rule}, {step.integrator})"
    )
    over = warning(step, sc.controller.period_s)
    if over:
        print(f"{args.scenario}: warning: {over}", file=sys.stderr)
    return EXIT_OK


def _announce_compiling(args: argparse.Namespace) -> None:
    """Say so when the first run will compile the kernels (after the inputs were found good)."""
    from trailersim.jit_cache import cold

    if not args.quiet and cold(Path(__file__).parent):
        print(
            "trailersim: compiling the simulation kernels (once per install, about 35 s to a minute on two "
            "cores: the control step's parts and the engines' loops side by side; later runs load them; "
            "`trailersim warmup` does it ahead)"
        )


def _check_verify(args: argparse.Namespace, engines: Sequence[Any] | None) -> None:
    """``--verify`` checks physics runs: refused when the engines chosen leave physics out."""
    if args.verify and engines is not None and all(e.value != "physics" for e in engines):
        raise BadInput(f"--verify: checks physics runs, and --engine {args.engine} runs none")


def _verified(args: argparse.Namespace, specs: list) -> list:
    """A batch's runs under ``--verify`` (refused when none of them runs physics)."""
    if not args.verify:
        return specs
    import dataclasses

    from trailersim.engines import Engine

    if not any(Engine.PHYSICS in s.engines for s in specs):
        raise BadInput("--verify: checks physics runs, and none of these runs physics")
    return [dataclasses.replace(s, verify=args.verify) for s in specs]


def _cmd_run(args: argparse.Namespace) -> int:
    from trailersim.engines import engines_of
    from trailersim.runs.single import format_table, run_scenario

    sc = _load_single(args.scenario, _overrides(args))
    engines = engines_of(args.engine)
    _check_verify(args, engines)
    from trailersim.outputs.files import prepare_run_folder

    out = Path(args.out) if args.out else Path("out") / sc.name
    video = _video_options(args) if args.video else None
    if video is not None:
        from trailersim.outputs.video import MAX_FRAMES

        if video.frames(sc.duration_s) > MAX_FRAMES:
            least = sc.duration_s * video.fps / (MAX_FRAMES - 1)
            raise BadInput(
                f"--speedup: expected at least {least:.3g} for a video of at most {MAX_FRAMES} frames of "
                f"{sc.duration_s:g} s at {video.fps} fps, got {video.speedup:g}"
            )
    if args.rerun:
        from trailersim.outputs.recording import RerunMissing, require_rerun

        try:
            require_rerun()
        except RerunMissing as err:
            raise BadInput(f"--rerun: {err}") from None
    _check_mcap(args)
    prepare_run_folder(out, keep=args.scenario, plots=args.plots)  # checked, and cleared, before the run
    _announce_compiling(args)
    from trailersim.runs.warmup import uncompiled, warm_up

    missing = uncompiled([e.value for e in engines])
    if missing:  # the step's parts side by side, then the engines' loops (in processes of their own)
        warm_up(missing)
    outputs = {
        "out_dir": out,
        "progress": not args.quiet,
        "video": video,
        "plots": args.plots,
        "recording": args.rerun,
        "mcap": args.mcap,
        "verify": args.verify,
    }
    from trailersim.runs.single import choices_of, user_code

    user = user_code(choices_of(sc))
    if user:  # user code may end its process: the run goes on in a process of its own
        from trailersim.runs.single import run_isolated

        table = run_isolated(args.scenario, _overrides(args), engines, " and ".join(user), **outputs)
    else:
        table = format_table(run_scenario(sc, engines, **outputs))
    if args.report:
        from trailersim.outputs.report import write_report

        write_report(out)
    if not args.quiet:
        print(table)
        print(f"wrote {out}/")
    return EXIT_OK


def _check_mcap(args: argparse.Namespace) -> None:
    """``--mcap`` needs the ``ros`` extra: refused before any run when it is missing."""
    if args.mcap:
        from trailersim.outputs.ros import RosMissing, require_ros

        try:
            require_ros()
        except RosMissing as err:
            raise BadInput(f"--mcap: {err}") from None


def _video_options(args: argparse.Namespace):
    from trailersim.outputs.video import VideoOptions

    try:
        width, height = (int(x) for x in args.size.lower().split("x"))
        return VideoOptions(
            width=width,
            height=height,
            fps=args.fps,
            speedup=args.speedup,
            camera=args.camera,
            overlay=not args.no_overlay,
            quality=args.quality,
        )
    except ValueError as err:
        raise BadInput(f"--size/--fps/--speedup: {err}") from None


def _cmd_batch(args: argparse.Namespace) -> int:
    from trailersim.engines import engines_of
    from trailersim.outputs.plots import plot_metric
    from trailersim.outputs.tables import format_batch_table
    from trailersim.runs.batch import run_batch
    from trailersim.runs.sweep import collect_runs

    _check_pool_arguments(args)
    engines = None if args.engine is None else engines_of(args.engine)
    from trailersim.outputs.files import check_outputs, writable_folder

    specs = _verified(args, collect_runs(args.inputs, engines))
    map_keys = _map_keys(args.map, specs)
    plot = None
    if args.plot:
        metric, sep, key = args.plot.partition(":")
        if not sep or not metric or not key:
            raise BadInput(
                f"--plot: expected METRIC:KEY (e.g. tracking.rms_m:vehicle.trailers), got {args.plot!r}"
            )
        if not any(key in s.swept for s in specs):
            raise BadInput(f"--plot: {key!r} is not a swept key of this batch")
        plot = (metric, key)
    elif any(s.swept for s in specs):
        plot = ("tracking.settled_rms_m", next(iter(next(s for s in specs if s.swept).swept)))
    out = writable_folder(args.out)  # checked before any run
    plot_file = (f"plot_{plot[0].replace('.', '_')}_vs_{plot[1].replace('.', '_')}.png",) if plot else ()
    check_outputs(
        out, ("results.parquet", "results.csv", *plot_file, *_extra_files(args)), _extra_folders(args)
    )
    _clear_failure_files(args, out)
    _announce_compiling(args)
    result = run_batch(
        specs,
        out,
        workers=args.workers,
        backend=args.backend,
        address=args.address,
        timeout_s=args.timeout,
        per_run=args.per_run,
        progress=not args.quiet,
    )
    if plot:
        plot_metric(out, result.rows, *plot)
    if map_keys:
        from trailersim.outputs.plots import plot_survival_maps

        plot_survival_maps(out, result.rows, *map_keys)
    _batch_extras(args, out, specs, result.rows)
    if not args.quiet:
        print(format_batch_table(result.rows))
        done = f" ({result.skipped} reused, {result.recomputed} recomputed: their inputs changed)"
        done = done if result.skipped or result.recomputed else ""
        print(f"{len(specs)} runs{done}; wrote {out}/results.parquet and {out}/results.csv")
    return EXIT_OK


def _extra_files(args: argparse.Namespace) -> tuple[str, ...]:
    return ("report.html",) if args.report else ()


def _extra_folders(args: argparse.Namespace) -> tuple[str, ...]:
    return ("runs", *(("videos",) if args.video else ()), *(("mcap",) if args.mcap else ()))


def _clear_failure_files(args: argparse.Namespace, out: Path) -> None:
    """Before the runs: an earlier batch's failure videos and MCAP files would sit beside this batch's table
    as if its own (the failures are written again after the runs)."""
    from trailersim.outputs.files import OutputError

    for wanted, folder, pattern in ((args.video, "videos", "*.mp4"), (args.mcap, "mcap", "*.mcap")):
        if not wanted or not (out / folder).is_dir():
            continue
        for old in (out / folder).glob(pattern):
            if not old.is_file() or old.is_symlink():
                raise OutputError(f"{old}: is not a regular file (where a failure's file goes)")
            old.unlink()


def _batch_extras(args: argparse.Namespace, out: Path, specs, rows: list[dict]) -> None:
    """The failures' videos (``--video``) and MCAP files (``--mcap``), then the report (``--report``)."""
    if args.video or args.mcap:
        from trailersim.runs.failures import write_failure_outputs

        written = write_failure_outputs(
            specs,
            rows,
            out,
            video=args.video,
            mcap=args.mcap,
            limit=args.videos,
            progress=not args.quiet,
        )
        if not args.quiet and written:
            kinds = " and ".join(k for k, on in (("video(s)", args.video), ("MCAP file(s)", args.mcap)) if on)
            print(f"wrote the {kinds} of {len(written)} failed run(s) to {out}/")
    if args.report:
        from trailersim.outputs.report import write_report

        write_report(out)


def _cmd_report(args: argparse.Namespace) -> int:
    from trailersim.outputs.report import write_report

    path = write_report(Path(args.folder))
    print(f"wrote {path}")
    return EXIT_OK


def _check_pool_arguments(args: argparse.Namespace) -> None:
    if (args.video or args.mcap) and not 1 <= args.videos <= 1000:
        raise BadInput(f"--videos: expected an integer from 1 to 1000, got {args.videos}")
    _check_mcap(args)
    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers: expected an integer >= 1, got {args.workers}")
    cores = os.cpu_count() or 1
    if args.workers is not None and args.workers > cores and getattr(args, "backend", "process") == "process":
        print(
            f"trailersim: --workers {args.workers}: capped at {cores}, the machine's cores", file=sys.stderr
        )
        args.workers = cores
    if args.timeout is not None and not 0 < args.timeout <= MAX_TIMEOUT_S:  # NaN and infinity fail too
        raise BadInput(
            f"--timeout: expected a number of seconds > 0 and <= {MAX_TIMEOUT_S:g}, got {args.timeout}"
        )


def _map_keys(option: str | None, specs) -> tuple[str, str] | None:
    """The survival maps' keys: ``--map X,Y``, or the only two swept keys besides the controller."""
    swept = list(dict.fromkeys(k for s in specs for k in s.swept if k != "controller.kind"))
    if option is None:
        return (swept[0], swept[1]) if len(swept) == 2 else None
    keys = [k.strip() for k in option.split(",")]
    if len(keys) != 2 or not all(keys) or keys[0] == keys[1]:
        raise BadInput(f"--map: expected two different swept keys KEY_X,KEY_Y, got {option!r}")
    for key in keys:
        if key not in swept:
            raise BadInput(
                f"--map: {key!r} is not a swept key of this batch (swept: {', '.join(swept) or 'none'})"
            )
    return keys[0], keys[1]


def _cmd_compare(args: argparse.Namespace) -> int:
    from trailersim.engines import engines_of
    from trailersim.outputs.files import check_outputs, writable_folder
    from trailersim.outputs.plots import plot_league
    from trailersim.outputs.tables import write_tables
    from trailersim.runs.batch import run_batch
    from trailersim.runs.league import format_league, league_runs, league_table

    _check_pool_arguments(args)
    engines = None if args.engine is None else engines_of(args.engine)
    if not 1 <= args.seeds <= 1000:
        raise BadInput(f"--seeds: expected an integer from 1 to 1000, got {args.seeds}")
    league = league_runs(args.inputs, [k.strip() for k in args.controllers.split(",")], engines, args.seeds)
    specs = _verified(args, league.specs)
    out = writable_folder(args.out)  # checked before any run
    league_files = ("league.parquet", "league.csv", "league.png", "results.parquet", "results.csv")
    check_outputs(out, (*league_files, *_extra_files(args)), _extra_folders(args))
    _clear_failure_files(args, out)
    _announce_compiling(args)
    result = run_batch(
        specs,
        out,
        workers=args.workers,
        backend=args.backend,
        address=args.address,
        timeout_s=args.timeout,
        progress=not args.quiet,
    )
    table = league_table([*result.rows, *league.unsupported], league.controllers)
    write_tables(out, table, stem="league")
    plot_league(out, table, league.controllers)
    _batch_extras(args, out, specs, result.rows)
    if not args.quiet:
        print(format_league(table, league.controllers))
        print(f"{len(specs)} runs; wrote {out}/league.parquet, league.csv, league.png and results.*")
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from trailersim.bench.run import FILES, TASKS_DIR, prepare, run_bench
    from trailersim.engines import engines_of
    from trailersim.outputs.files import check_outputs, writable_folder

    _check_pool_arguments(args)
    if args.tasks is not None and not 1 <= args.tasks <= 10_000:
        raise BadInput(f"--tasks: expected an integer from 1 to 10000, got {args.tasks}")
    engines = None if args.engine is None else engines_of(args.engine)
    _check_verify(args, engines)
    out = writable_folder(args.out)  # checked before any task is drawn
    check_outputs(out, (*FILES, *_extra_files(args)), (*_extra_folders(args), TASKS_DIR))
    controllers = [k.strip() for k in args.controllers.split(",")]

    def drawn(name: str, count: int) -> None:
        if not args.quiet:
            print(f"trailersim: suite {name}: {count} tasks drawn")

    bench = prepare(
        args.suites, controllers, engines, out, count=args.tasks, on_suite=drawn, progress=not args.quiet
    )
    bench.specs = _verified(args, bench.specs)
    _clear_failure_files(args, out)
    _announce_compiling(args)
    card, rows = run_bench(
        bench,
        out,
        workers=args.workers,
        backend=args.backend,
        address=args.address,
        timeout_s=args.timeout,
        progress=not args.quiet,
    )
    _batch_extras(args, out, bench.specs, rows)
    if not args.quiet:
        from trailersim.bench.scorecard import markdown

        print(markdown(card))
        print(f"{len(bench.specs)} runs; wrote {out}/scorecard.json, scorecard.md, scorecard.* and results.*")
    return EXIT_OK


def _cmd_controllers(args: argparse.Namespace) -> int:
    from trailersim.control.catalogue import CONTROLLERS, HITCH_ESTIMATORS, POSE_ESTIMATORS

    width = max(map(len, [*CONTROLLERS, *HITCH_ESTIMATORS, *POSE_ESTIMATORS]))
    for name, entry in CONTROLLERS.items():
        covers = " (reversing only)" if entry.backward_only else ""
        covers += " (reversing: off-axle hitches only)" if entry.input_map else ""
        print(f"{name:<{width}}  {entry.description}{covers}")
    print('\nor [controller] kind = "package.module:factory" (see docs/controllers.md)')
    print(
        'Every controller drives a car-like tractor too (vehicle.robot.kind = "car"): its (v0, ω0) becomes'
        "\nthe steering angle atan(L ω0 / v0), projected onto the steering's bounds by the safety layer."
        "\nAn on-axle hitch (some R_0..R_{n-1} = 0, a truck's dolly) has no backward input map: the LQ"
        "\ncontrollers drive it, VLTM does not. Each may keep its own settings in [controller.KIND]."
    )
    for table, entries in (("hitch", HITCH_ESTIMATORS), ("pose", POSE_ESTIMATORS)):
        print(f"\n[estimator] {table}:")
        for name, entry in entries.items():
            print(f"  {name:<{width}}  {entry.description}")
        print(f'  or [estimator] {table} = "package.module:factory"')
    return EXIT_OK


def _cmd_warmup(args: argparse.Namespace) -> int:
    from trailersim.engines import engines_of
    from trailersim.runs.warmup import engine_tasks, staged, uncompiled, warm_up

    if args.workers is not None and not 1 <= args.workers <= 64:
        raise BadInput(f"--workers: expected an integer from 1 to 64, got {args.workers}")
    tasks = engine_tasks([e.value for e in engines_of(args.engine)])
    if args.env:
        from trailersim.envs.warmup import compile_env

        tasks["env"] = compile_env
    cold = bool(uncompiled(list(tasks)))
    start = time.perf_counter()
    if args.quiet:
        warm_up(tasks, workers=args.workers)
        return EXIT_OK
    from tqdm import tqdm

    what = "compiling" if cold else "loading"
    with tqdm(total=len(staged(tasks)[0]), desc=f"trailersim: {what} the kernels", unit="part") as bar:

        def done(name: str, seconds: float) -> None:
            bar.set_postfix_str(f"{name} {seconds:.0f} s")
            bar.update()

        seconds = warm_up(tasks, workers=args.workers, on_done=done)
    parts = ", ".join(f"{name} {s:.1f} s" for name, s in seconds.items())
    took = time.perf_counter() - start
    print(f"trailersim: kernels {'compiled' if cold else 'loaded'} in {took:.1f} s ({parts})")
    return EXIT_OK


def _cmd_model(args: argparse.Namespace) -> int:
    if args.trailers is not None and not 0 <= args.trailers <= 20:
        raise BadInput(f"--trailers: expected an integer from 0 to 20, got {args.trailers}")
    if args.scene and not args.out:
        raise BadInput("--scene: needs --out FILE (the scene includes that file)")
    if args.frame_prefix and not args.urdf:
        raise BadInput("--frame-prefix: names a URDF's links: it needs --urdf")
    if not re.fullmatch(r"([A-Za-z0-9_][A-Za-z0-9_.-]*/)*", args.frame_prefix):
        raise BadInput(
            "--frame-prefix: expected names of letters, digits and _ . - each ending in / (physics/: the "
            f"frames of a run's /physics/tf), got {args.frame_prefix!r}"
        )
    if args.scene and args.urdf:
        raise BadInput(
            "--scene: is MuJoCo's scene around the MJCF; a URDF has none (leave out --urdf or --scene)"
        )
    from trailersim.mjcf.scene import scene_xml
    from trailersim.mjcf.vehicle import build_vehicle, portable_xml
    from trailersim.scenario import scenario_from_dict

    if args.scenario:
        sc = _load_single(args.scenario)
    else:  # the standard vehicle: the scenario defaults (PSR2 links, floor, timestep) with n trailers
        sc = scenario_from_dict({"vehicle": {"trailers": args.trailers}, "physics": {"caster": args.caster}})
    params, lim = sc.physics, sc.limits
    wheel_max = (lim.v_max_mps + 0.5 * params.robot.track_m * lim.w_max_radps) / params.robot.wheel_radius_m
    if args.urdf:
        from trailersim.mjcf.urdf import urdf_xml

        name = sc.name if args.scenario else f"psr2_{args.trailers}"
        xml = urdf_xml(params, name=name, frame_prefix=args.frame_prefix)
    else:
        xml = portable_xml(build_vehicle(params).root, wheel_max)
    if not args.out:
        sys.stdout.write(xml)
        return EXIT_OK
    from trailersim.outputs.files import OutputError, write_text_atomic

    out = Path(args.out)
    if out.is_dir():
        raise OutputError(
            f"{out}: is a folder: --out names the model's file (for example "
            f"{out / ('psr2.urdf' if args.urdf else 'psr2.xml')})"
        )
    if not out.parent.is_dir():
        raise OutputError(f"{out}: no such folder {out.parent}")
    scene = out.with_name(f"scene_{out.name}")
    for path in (out, scene) if args.scene else (out,):  # every output checked before any is written
        if path.exists() and not path.is_file():
            raise OutputError(
                f"{path}: is not a regular file (the model's {'scene' if path == scene else 'file'})"
            )
    write_text_atomic(out, xml)
    if args.scene:
        write_text_atomic(scene, scene_xml(out.name, params))
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    from trailersim.control.stack import ControllerError
    from trailersim.outputs.files import OutputError
    from trailersim.runs.backends import BackendError
    from trailersim.runs.single import UserCodeEnded
    from trailersim.scenario import ScenarioError

    args = _parser().parse_args(argv)
    from trailersim.control.user_code import watch_sigint

    previous_sigint = watch_sigint()  # a Ctrl-C interrupts; a KeyboardInterrupt user code raises is its error
    mujoco_log = logging.getLogger("trailersim.mujoco")  # MuJoCo's own warnings (trailersim.engines.physics)
    level = mujoco_log.level
    if getattr(args, "quiet", False):
        mujoco_log.setLevel(logging.ERROR)
    handler = {
        "run": _cmd_run,
        "batch": _cmd_batch,
        "check": _cmd_check,
        "model": _cmd_model,
        "controllers": _cmd_controllers,
        "compare": _cmd_compare,
        "report": _cmd_report,
        "bench": _cmd_bench,
        "warmup": _cmd_warmup,
    }[args.command]
    try:
        return handler(args)
    except (ScenarioError, BadInput, BackendError, ControllerError, OutputError, UserCodeEnded) as err:
        print(f"trailersim: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("trailersim: interrupted", file=sys.stderr)
        return 130
    except Exception:
        traceback.print_exc()
        print("trailersim: internal error (the traceback above is a bug report)", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        mujoco_log.setLevel(level)
        if previous_sigint is not None:
            signal.signal(signal.SIGINT, previous_sigint)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
