"""The size and write time of a run's MCAP file (``run --mcap``), beside its other outputs.

Runs a scenario (the rectangle by default: 480 s at 100 Hz, both engines), then writes, side by side in
one process: the CSVs and summary (``files.write_run``), the MCAP file, and (with rerun installed) the
rerun recording; prints each one's size and write time, and the MCAP's messages and cost per message.

    python benchmarks/mcap_size.py [--scenario scenarios/rectangle.toml] [--duration S]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from trailersim.outputs import files
from trailersim.outputs.ros import write_mcap
from trailersim.runs.single import run_scenario
from trailersim.scenario import load_scenario


def _size(path: Path) -> int:
    return sum(p.stat().st_size for p in ([path] if path.is_file() else path.rglob("*")) if p.is_file())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="scenarios/rectangle.toml")
    ap.add_argument("--duration", type=float, help="override duration_s [s]")
    args = ap.parse_args()
    sc = load_scenario(args.scenario, {"duration_s": args.duration} if args.duration else None)
    result = run_scenario(sc, ["kinematic", "physics"])
    traces = {e: r.trace for e, r in result.runs.items()}
    rows = {str(e): len(t.data) for e, t in traces.items()}
    print(f"{sc.name}: {sc.duration_s:g} s at {sc.controller.rate_hz:g} Hz, rows {rows}")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        writers = [("CSVs + summary", out / "csv", lambda p: files.write_run(p, result.summary, traces))]
        writers.append(("MCAP (run.mcap)", out / "run.mcap", lambda p: write_mcap(p, sc, traces)))
        try:
            from trailersim.outputs.recording import write_recording

            writers.append(("rerun (run.rrd)", out / "run.rrd", lambda p: write_recording(p, sc, traces)))
        except ImportError:
            pass
        for name, path, write in writers:
            start = time.perf_counter()
            write(path)
            took = time.perf_counter() - start
            print(f"  {name:<16} {_size(path) / 2**20:8.2f} MiB  {took:7.2f} s")
            if path.suffix == ".mcap":
                from mcap.reader import make_reader

                with open(path, "rb") as fh:
                    stats = make_reader(fh).get_summary().statistics
                count = stats.message_count
                print(
                    f"  {'':<16} {count} messages on {stats.channel_count} topics: "
                    f"{1e6 * took / count:.1f} µs and {_size(path) / count:.1f} bytes each"
                )


if __name__ == "__main__":
    main()
