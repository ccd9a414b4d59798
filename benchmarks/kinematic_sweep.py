"""A kinematic sweep of many runs of a 300 s scenario with ``trailersim batch``, start-up included.

Writes a sweep file of ``--runs`` runs of the base scenario on the kinematic
engine and times ``trailersim batch SWEEP --workers 2`` in a fresh process:
imports, loading the compiled kernels, every run, the results table. Prints
the wall time, runs per second and microseconds per simulated control step
(target: 1000 runs of a 300 s scenario in <= 60 s on 2 cores). Two sweeps:

- ``--stack noisy`` (default): seeds under 1° potentiometer noise, so the
  default stack is the Kalman filter and the pose EKF;
- ``--stack ideal``: the scenario's exact sensors (observer, dead reckoning),
  a grid of starting lateral offsets 0-0.1 m.

    python benchmarks/kinematic_sweep.py [--runs 1000] [--stack noisy|ideal] [--scenario ...] [--workers 2]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--scenario", default="scenarios/circle_r2.toml")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--stack", choices=("noisy", "ideal"), default="noisy")
    args = ap.parse_args()
    base = f'base = "{Path(args.scenario).resolve()}"\nengines = ["kinematic"]\n'
    if args.stack == "noisy":
        body = f'seeds = {args.runs}\n\n[set]\n"sensors.pot_noise_deg" = 1.0\n'  # so the seeds differ
    else:
        offsets = ", ".join(f"{0.1 * i / max(args.runs - 1, 1):.6f}" for i in range(args.runs))
        body = f'seeds = 1\n\n[grid]\n"initial.lateral_offset_m" = [{offsets}]\n'

    with tempfile.TemporaryDirectory() as tmp:
        sweep = Path(tmp) / "sweep.toml"
        sweep.write_text(base + body)
        cmd = [sys.executable, "-m", "trailersim", "batch", str(sweep), "--workers", str(args.workers)]
        start = time.perf_counter()
        subprocess.run([*cmd, "--out", str(Path(tmp) / "out"), "--quiet"], check=True)
        elapsed = time.perf_counter() - start
        rows = pq.read_table(Path(tmp) / "out" / "results.parquet").to_pylist()
    ok = sum(r["status"] == "ok" for r in rows)
    steps = sum(r["control_steps"] for r in rows)
    loops = sum(r["wall_time_s"] for r in rows)
    print(
        f"{len(rows)} kinematic runs ({ok} ok) of {Path(args.scenario).stem}, {args.stack} stack, "
        f"{args.workers} workers"
    )
    print(f"wall time, start-up included:   {elapsed:8.1f} s   (target <= 60 s for 1000 runs of 300 s)")
    print(f"runs per second:                {len(rows) / elapsed:8.1f}")
    print(f"per control step, all in:       {elapsed * args.workers / steps * 1e6:8.2f} us of a core")
    print(f"per control step, in the runs:  {loops / steps * 1e6:8.2f} us (summary wall_time_s)")


if __name__ == "__main__":
    main()
