"""Steps per second of the Gymnasium environment, per engine, measured side by side in one run.

A random policy drives ``trailersim/TrailerTracking-v0`` on the 3-trailer circle
(resets included when an episode ends); each engine is timed over the same
number of steps.

    python benchmarks/env_steps.py [--steps 3000]
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np

import trailersim.envs


def steps_per_second(engine: str, steps: int) -> float:
    env = gymnasium.make(trailersim.envs.ENV_ID, scenario="scenarios/circle_r2.toml", engine=engine)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1.0, 1.0, 2).astype(np.float32))
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=3000)
    args = ap.parse_args()
    rates = {engine: steps_per_second(engine, args.steps) for engine in ("kinematic", "physics")}
    for engine, rate in rates.items():
        print(f"{engine:>9}: {rate:8.0f} steps/s  ({rate / 100:.1f}× real time at 100 Hz)")
    print(f"kinematic / physics: {rates['kinematic'] / rates['physics']:.2f}")


if __name__ == "__main__":
    main()
