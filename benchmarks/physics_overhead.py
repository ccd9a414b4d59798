"""Closed-loop overhead on top of MuJoCo, measured side by side in one process.

For the 3-trailer circle scenario it prints: raw ``mj_step`` time per physics
step on the same model (replaying the closed loop's own wheel commands, so
MuJoCo does the same work), the closed loop's time per physics step, their
ratio (target ≤ 1.10: controller, sensors and logging cost at most 10 % on top
of MuJoCo), and simulated seconds per wall second.

    python benchmarks/physics_overhead.py [--duration 60] [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from trailersim.engines.physics import PhysicsPlant
from trailersim.runs.single import initial_configuration, run_engine
from trailersim.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="scenarios/circle_r2.toml")
    ap.add_argument("--duration", type=float, default=60.0, help="simulated seconds per measurement")
    ap.add_argument("--repeat", type=int, default=3, help="alternating repetitions; the best of each is kept")
    args = ap.parse_args()
    sc = load_scenario(args.scenario, {"duration_s": args.duration})

    closed, raw = [], []
    for _ in range(args.repeat):
        run = run_engine(sc, "physics")
        steps = run.trace.control_steps
        nstep = round(sc.controller.period_s / sc.physics.timestep_s)
        closed.append(run.trace.wall_time_s / (steps * nstep))

        # Raw MuJoCo: the same model, the same initial state, the same wheel commands, no Python loop work.
        plant = PhysicsPlant(sc.physics, initial_configuration(sc), sc.controller.period_s)
        m, d = plant.model, plant.data
        v, w = run.trace.column("v0_cmd")[:steps], run.trace.column("w0_cmd")[:steps]
        ctrl = np.column_stack(plant.wheel_speeds(v, w))  # elementwise: works on arrays
        act = list(plant.actuators)
        start = time.perf_counter()
        for k in range(steps):
            d.ctrl[act] = ctrl[k]
            mujoco.mj_step(m, d, nstep=nstep)
        raw.append((time.perf_counter() - start) / (steps * nstep))

    best_closed, best_raw = min(closed), min(raw)
    print(
        f"scenario: {sc.name}, {sc.vehicle.trailers} trailers, {args.duration:g} s simulated, "
        f"{nstep} physics steps per control step"
    )
    print(f"raw mj_step per physics step:      {best_raw * 1e6:8.2f} us")
    print(f"closed loop per physics step:      {best_closed * 1e6:8.2f} us")
    print(f"ratio closed / raw:                {best_closed / best_raw:8.3f}   (target <= 1.10)")
    print(f"simulated seconds per wall second: {1.0 / (best_closed * nstep * sc.controller.rate_hz):8.1f}")


if __name__ == "__main__":
    main()
