"""The compiled hot path against MuJoCo's own speed, measured side by side in one run.

For one scenario (default: the 3-trailer circle, its full 300 s) it prints:

1. the closed physics loop (sensors, estimators, controller, safety layer,
   logging, ``mj_step``) against a raw ``mj_step`` loop of the same model,
   state and wheel commands (target <= 1.05);
2. a whole ``trailersim run --engine physics`` in a fresh process (start-up,
   imports, model build, settling, the loop, summary and CSV) against the same
   raw loop (target <= 1.15);
3. the kinematic engine against physics on the same scenario, from the
   ``summary.json`` of ``trailersim run --engine both`` (target >= 50x), and the
   microseconds per control step of each;
4. writing the CSV: pyarrow (what ``trailersim run`` does) against
   ``numpy.savetxt`` (what it did).

    python benchmarks/physics_overhead.py [--scenario scenarios/circle_r2.toml] [--duration S] [--repeat 3]
"""

from __future__ import annotations

import argparse
import io
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from trailersim.build import initial_configuration, make_loop
from trailersim.engines.loop import run_closed_loop
from trailersim.engines.physics import PhysicsPlant
from trailersim.outputs.files import write_trace_csv
from trailersim.scenario import load_scenario


def raw_loop_s(sc, v: np.ndarray, w: np.ndarray) -> float:
    """Seconds of a bare ``mj_step`` loop of the scenario's model replaying the wheel commands."""
    plant = PhysicsPlant(sc.physics, initial_configuration(sc), sc.controller.period_s)
    m, d = plant.model, plant.data
    ctrl = np.column_stack(plant.wheel_speeds(v, w))  # elementwise: works on arrays
    act, nstep = list(plant.actuators), plant.nstep
    start = time.perf_counter()
    for k in range(len(v)):
        d.ctrl[act] = ctrl[k]
        mujoco.mj_step(m, d, nstep=nstep)
    return time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="scenarios/circle_r2.toml")
    ap.add_argument(
        "--duration", type=float, default=None, help="simulated seconds (default: the scenario's)"
    )
    ap.add_argument("--repeat", type=int, default=3, help="alternating repetitions; the best of each is kept")
    args = ap.parse_args()
    overrides = {} if args.duration is None else {"duration_s": args.duration}
    sc = load_scenario(args.scenario, overrides)

    closed, raw, whole, trace = [], [], [], None
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "trailersim", "run", args.scenario, "--quiet"]
        if args.duration is not None:
            cmd += ["--duration", str(args.duration)]
        for _ in range(args.repeat):
            loop = make_loop(sc, "physics")  # model build and settling: not part of the loop
            start = time.perf_counter()
            trace = run_closed_loop(loop)
            closed.append(time.perf_counter() - start)
            steps = trace.control_steps
            raw.append(raw_loop_s(sc, trace.column("v0_cmd")[:steps], trace.column("w0_cmd")[:steps]))
            start = time.perf_counter()
            out = ["--engine", "physics", "--out", str(Path(tmp) / "run")]
            subprocess.run([*cmd, *out], check=True, capture_output=True)
            whole.append(time.perf_counter() - start)
        subprocess.run(
            [*cmd, "--engine", "both", "--out", str(Path(tmp) / "both")], check=True, capture_output=True
        )
        engines = json.loads((Path(tmp) / "both" / "summary.json").read_text())["engines"]

    best_raw = min(raw)
    nstep = round(sc.controller.period_s / sc.physics.timestep_s)
    print(
        f"scenario: {sc.name}, {sc.vehicle.trailers} trailers, {sc.duration_s:g} s simulated, "
        f"{steps} control steps of {nstep} physics steps"
    )
    per_step = best_raw / (steps * nstep) * 1e6
    print(f"raw mj_step loop:                  {best_raw:8.3f} s  ({per_step:.2f} us per mj_step)")
    print(f"closed loop (compiled):            {min(closed):8.3f} s")
    print(f"ratio closed loop / raw:           {min(closed) / best_raw:8.3f}   (target <= 1.05)")
    print(f"whole `trailersim run` (physics):  {min(whole):8.3f} s")
    print(f"ratio whole run / raw:             {min(whole) / best_raw:8.3f}   (target <= 1.15)")
    kin, phys = engines["kinematic"], engines["physics"]
    for name, s in (("kinematic", kin), ("physics", phys)):
        per_step = s["wall_time_s"] / s["control_steps"] * 1e6
        print(f"{name + ' wall_time_s:':35s}{s['wall_time_s']:8.3f} s  ({per_step:.2f} us per control step)")
    print(
        f"physics / kinematic wall time:     {phys['wall_time_s'] / kin['wall_time_s']:8.1f}x  (target >= 50)"
    )

    csv_new, csv_old = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
            start = time.perf_counter()
            write_trace_csv(Path(tmp) / "physics.csv", trace)
            csv_new.append(time.perf_counter() - start)
            start = time.perf_counter()
            buf = io.StringIO()
            np.savetxt(
                buf, trace.data, fmt="%.12g", delimiter=",", header=",".join(trace.columns), comments=""
            )
            (Path(tmp) / "old.csv").write_text(buf.getvalue())
            csv_old.append(time.perf_counter() - start)
    rows, cols = trace.data.shape
    print(
        f"CSV of {rows} x {cols}: pyarrow {min(csv_new):.3f} s, numpy.savetxt {min(csv_old):.3f} s "
        f"({min(csv_old) / min(csv_new):.1f}x faster)"
    )


if __name__ == "__main__":
    main()
