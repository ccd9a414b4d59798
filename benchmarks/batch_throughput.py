"""Batch throughput on this machine: the same 8 physics runs with 1 and with 2 workers.

Prints runs per second for each and their ratio (target >= 1.9x on 2 cores).

    python benchmarks/batch_throughput.py [--runs 8] [--duration 30]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from trailersim.runs.batch import run_batch
from trailersim.runs.sweep import RunSpec

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per run")
    args = ap.parse_args()
    specs = [
        RunSpec(
            run_id=f"circle_seed{k}",
            scenario=str(ROOT / "scenarios" / "circle_pot_error.toml"),
            overrides={"duration_s": args.duration, "seed": k},
            engines=("physics",),
        )
        for k in range(args.runs)
    ]
    rates = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            rows = run_batch(specs, Path(tmp), workers=workers).rows
            elapsed = time.perf_counter() - start
        assert all(r["status"] == "ok" for r in rows)
        rates[workers] = args.runs / elapsed
        print(f"{workers} worker(s): {args.runs} runs in {elapsed:6.1f} s = {rates[workers]:.3f} runs/s")
    print(f"speed-up 2 vs 1 workers: {rates[2] / rates[1]:.2f}x   (target >= 1.9x)")


if __name__ == "__main__":
    main()
