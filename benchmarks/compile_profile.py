"""Where a cold compile spends its time: seconds per kernel, for one engine, from an empty cache.

Copies the package (without its ``__pycache__``) into a temporary folder, compiles one engine's
kernels there in a fresh process (the warm-up's tasks in turn: the control step's parts, the engine's
loop, a tiny run) and prints the total and each kernel's own compile time (numba's ``numba:compile``
events, a kernel's time less the kernels it compiled inside it), the longest first. The package's own
cache is not touched.

    python benchmarks/compile_profile.py [--engine kinematic|physics] [--top 20]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PROFILE = r"""
import collections, sys, time
from numba.core import event

recorder = event.RecordingListener()
event.register("numba:compile", recorder)
from trailersim.runs.warmup import STEP_PARTS, compile_engine, compile_runs, compile_step_part

start = time.perf_counter()
for part in STEP_PARTS:  # what a warm-up does in several processes, here in one, in its order
    compile_step_part(part)
compile_engine(sys.argv[1])
compile_runs((sys.argv[1],))
total = time.perf_counter() - start
own, stack = collections.defaultdict(float), []
for ts, ev in recorder.buffer:
    fn = ev.data["dispatcher"].py_func
    name = f"{fn.__module__.removeprefix('trailersim.')}.{fn.__qualname__}"
    if ev.is_start:
        stack.append([name, ts, 0.0])
    else:
        name, t0, inner = stack.pop()
        own[name] += ts - t0 - inner
        if stack:
            stack[-1][2] += ts - t0
print(f"{sys.argv[1]}: {total:.1f} s in all, {sum(own.values()):.1f} s compiling")
for name, s in sorted(own.items(), key=lambda x: -x[1])[: int(sys.argv[2])]:
    print(f"{s:8.2f} s  {name}")
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--engine", choices=("kinematic", "physics"), default="kinematic")
    ap.add_argument("--top", type=int, default=20)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copytree(
            ROOT / "trailersim", Path(tmp) / "trailersim", ignore=shutil.ignore_patterns("__pycache__")
        )
        env = {**os.environ, "PYTHONPATH": tmp, "PYTHONWARNINGS": "ignore"}
        subprocess.run(
            [sys.executable, "-c", PROFILE, args.engine, str(args.top)], cwd=tmp, env=env, check=True
        )


if __name__ == "__main__":
    main()
