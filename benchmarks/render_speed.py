"""Off-screen render speed: frames per second of the video pipeline at a given size, per quality.

Renders the first minute of the 3-trailer circle (physics solid, kinematic ghost, path and trace
overlays, the text band) with each render quality side by side in one run (``fast``: no shadows, no
floor reflection, multisampling or sky; ``best``: the model's own shadows, reflection and 4x multisampling),
and prints frames per second for rendering alone and with H.264 encoding, and one still of each.

    python benchmarks/render_speed.py [--size 640x480] [--frames 120] [--stills DIR]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from trailersim.outputs.video import QUALITIES, VideoOptions, frame_rows, render_frames, write_video
from trailersim.runs.single import run_scenario
from trailersim.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--stills", metavar="DIR", help="write a still of each quality (PNG) into DIR")
    args = ap.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    sc = load_scenario("scenarios/circle_r2.toml", {"duration_s": 60.0})
    traces = {e: r.trace for e, r in run_scenario(sc, ["kinematic", "physics"]).runs.items()}
    speedup = 60.0 * 30 / args.frames  # spread the frames over the whole minute
    print(f"{args.size}, the first minute of circle_r2 (physics solid, kinematic ghost)")
    for quality in QUALITIES:
        options = VideoOptions(width=width, height=height, fps=30, speedup=speedup, quality=quality)
        frames = len(frame_rows(traces["physics"], sc.controller.rate_hz, options))
        start = time.perf_counter()
        for _ in render_frames(sc, traces, options):
            pass
        render_s = time.perf_counter() - start
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            write_video(Path(tmp) / "v.mp4", sc, traces, options)
            video_s = time.perf_counter() - start
        print(
            f"{quality:5s} {QUALITIES[quality]}: {frames} frames, render only {frames / render_s:6.1f} "
            f"frames/s, render + H.264 file {frames / video_s:6.1f} frames/s"
        )
        if args.stills:
            from trailersim.outputs.video import write_still

            write_still(Path(args.stills) / f"still_{quality}.png", sc, traces, options, t_s=45.0)


if __name__ == "__main__":
    main()
