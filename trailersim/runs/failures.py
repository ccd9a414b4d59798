"""The failures of a batch on video and in MCAP: each failed run is run again in this process and written.

Runs are deterministic (the same scenario, seed and machine give the same numbers), so the run made
again is the run of the table: the video (or the MCAP file) shows the jackknife or the collision that its
row reports.
Only physical failures are rendered (``jackknife``, ``collision``, ``diverged``, ``lost_track``); a run
that ended in ``error`` has nothing to show, an ``unsupported`` cell was never run.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from trailersim.engines import Status
from trailersim.runs.sweep import RunSpec

FAILURES = frozenset({Status.JACKKNIFE, Status.COLLISION, Status.DIVERGED, Status.LOST_TRACK, Status.STALLED})


def failed_runs(specs: Sequence[RunSpec], rows: Sequence[Mapping[str, Any]]) -> list[RunSpec]:
    """The specs of the runs with a row (any engine) that ended in a physical failure, in run order."""
    failed = {r["run_id"] for r in rows if r.get("status") in FAILURES}
    return [s for s in specs if s.run_id in failed]


def write_failure_outputs(
    specs: Sequence[RunSpec],
    rows: Sequence[Mapping[str, Any]],
    out: Path,
    *,
    video: bool,
    mcap: bool,
    limit: int,
    progress: bool = False,
) -> list[str]:
    """For the first ``limit`` failed runs, ``out/videos/RUN.mp4`` (``video``) and ``out/mcap/RUN.mcap``
    (``mcap``, :mod:`trailersim.outputs.ros`); returns the run ids written.

    The video's speed-up is its default, raised where a run is too long for :data:`MAX_FRAMES` frames.
    """
    from tqdm import tqdm

    from trailersim.engines import primary_engine
    from trailersim.outputs.files import writable_folder
    from trailersim.runs.single import run_engine
    from trailersim.scenario import load_scenario

    todo = failed_runs(specs, rows)[:limit]
    if not todo:
        return []
    videos = writable_folder(out / "videos") if video else None
    files = writable_folder(out / "mcap") if mcap else None
    written = []
    for spec in tqdm(todo, desc="failed runs again", unit="run", disable=None if progress else True):
        sc = load_scenario(spec.scenario, spec.overrides)
        traces = {e: run_engine(sc, e).trace for e in spec.engines}
        if not len(traces[primary_engine(traces)].data):
            continue  # the plant could not be built: nothing to show
        if videos is not None:
            from trailersim.outputs.video import MAX_FRAMES, VideoOptions, write_video

            options = VideoOptions()
            least = sc.duration_s * options.fps / (MAX_FRAMES - 1)
            if options.speedup < least:
                options = VideoOptions(speedup=least)
            write_video(videos / f"{spec.run_id}.mp4", sc, traces, options)
        if files is not None:
            from trailersim.outputs.ros import write_mcap

            write_mcap(files / f"{spec.run_id}.mcap", sc, traces)
        written.append(spec.run_id)
    return written
