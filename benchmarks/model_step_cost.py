"""Cost of one mj_step of the 3-trailer PSR2 model with each caster type, and contacts per step.

Replays the wheel commands of a closed-loop physics run of the circle (so the
model does what it does in a scenario) on a fresh model and times mj_step.

    python benchmarks/model_step_cost.py [--duration 30]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from trailersim.build import initial_configuration
from trailersim.engines.physics import PhysicsPlant
from trailersim.runs.single import run_engine
from trailersim.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=30.0)
    args = ap.parse_args()
    for caster in ("ball", "swivel"):
        sc = load_scenario(
            "scenarios/circle_r2.toml", {"duration_s": args.duration, "physics.caster": caster}
        )
        trace = run_engine(sc, "physics").trace
        plant = PhysicsPlant(sc.physics, initial_configuration(sc), sc.controller.period_s)
        m, d = plant.model, plant.data
        v, w = trace.column("v0_cmd"), trace.column("w0_cmd")
        ctrl = np.column_stack(plant.wheel_speeds(v, w))  # elementwise: works on arrays
        steps, contacts, elapsed = 0, 0, 0.0
        for k in range(trace.control_steps):
            d.ctrl[list(plant.actuators)] = ctrl[k]
            start = time.perf_counter()
            mujoco.mj_step(m, d, nstep=plant.nstep)
            elapsed += time.perf_counter() - start
            steps += plant.nstep
            contacts += d.ncon
        print(
            f"{caster:>6} casters: {elapsed / steps * 1e6:6.1f} us per mj_step, "
            f"{contacts / trace.control_steps:5.1f} contacts per step, nv = {m.nv}, nbody = {m.nbody}"
        )


if __name__ == "__main__":
    main()
