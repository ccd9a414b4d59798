"""Regenerate the pictures of the README and of models/README.md.

    python docs/make_figures.py

Runs the rectangle scenario in both engines and writes docs/still_track.png
(a frame of its video: physics train solid, kinematic ghost), docs/still_top.png,
docs/xy.png and docs/hitch.png (two of its paper-style plots), and
models/psr2_3.png (the standard 3-trailer model at rest).
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from trailersim.outputs.plots import write_plots
from trailersim.outputs.video import VideoOptions, write_still
from trailersim.runs.single import run_scenario
from trailersim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    docs = ROOT / "docs"
    sc = load_scenario(ROOT / "scenarios" / "rectangle.toml")
    traces = {e: r.trace for e, r in run_scenario(sc, ["kinematic", "physics"]).runs.items()}
    write_still(docs / "still_track.png", sc, traces, VideoOptions(width=800, height=480), t_s=150.0)
    write_still(
        docs / "still_top.png", sc, traces, VideoOptions(width=640, height=480, camera="top"), t_s=150.0
    )
    with tempfile.TemporaryDirectory() as tmp:
        for p in write_plots(tmp, sc, traces):
            if p.name in ("xy.png", "hitch.png"):
                shutil.copy(p, docs / p.name)
    still = load_scenario(ROOT / "scenarios" / "circle_r2.toml", {"duration_s": 0.5})
    traces = {e: r.trace for e, r in run_scenario(still, ["kinematic"]).runs.items()}
    write_still(ROOT / "models" / "psr2_3.png", still, traces, VideoOptions(width=640, height=400), t_s=0.0)
    print("wrote docs/still_track.png, docs/still_top.png, docs/xy.png, docs/hitch.png, models/psr2_3.png")


if __name__ == "__main__":
    main()
