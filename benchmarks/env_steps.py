"""Steps per second of the Gymnasium environments, measured side by side in one run.

- v0 (``TrailerTracking-v0`` on the 3-trailer circle), one control period per step, per engine;
- v1 (``TrailerTracking-v1``, its default scenario, ``action_repeat`` 10 and 1), one environment
  against the native vector environment of ``--num-envs`` worlds, per engine;
- the cost of a ``reset`` of v1 per engine, and of a world's autoreset in the vector environment.

A random policy acts (uniform in the action box; episodes that end are reset). Steps are agent
steps; "world-steps/s" of a vector environment counts each world's step.

    python benchmarks/env_steps.py [--steps 2000] [--num-envs 64]
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np

import trailersim.envs


def single_rate(env_id: str, steps: int, **kwargs) -> float:
    env = gymnasium.make(env_id, **kwargs)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    env.step(env.action_space.sample())  # warm
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1.0, 1.0, 2).astype(np.float32))
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def vector_rate(steps: int, num_envs: int, **kwargs) -> float:
    envs = gymnasium.make_vec(
        trailersim.envs.ENV_ID_V1, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs
    )
    rng = np.random.default_rng(0)
    envs.reset(seed=0)
    envs.step(envs.action_space.sample())
    start = time.perf_counter()
    for _ in range(steps):
        envs.step(rng.uniform(-1.0, 1.0, (num_envs, 2)))
    return steps * num_envs / (time.perf_counter() - start)


def autoreset_cost(steps: int, num_envs: int) -> tuple[float, float, int]:
    """The vector env's extra seconds per world reset (kinematic): ``steps`` steps of full reverse and full
    turn (the trains jackknife within a few steps, and reset) against VLTM (residual mode, the zero
    action: they stay alive), each after a warm-up; and the resets counted."""
    seconds, resets = [], 0
    for residual, value in ((True, 0.0), (False, 1.0)):
        envs = gymnasium.make_vec(
            trailersim.envs.ENV_ID_V1,
            num_envs=num_envs,
            vectorization_mode="vector_entry_point",
            residual=residual,
        )
        action = np.tile([-value, value], (num_envs, 1))
        envs.reset(seed=0)
        for _ in range(20):
            envs.step(action)  # warm: compiled, and the first autoresets done
        envs.reset(seed=0)
        start, ended = time.perf_counter(), 0
        for _ in range(steps):
            _, _, terminated, truncated, _ = envs.step(action)
            ended += int((terminated | truncated).sum())
        seconds.append(time.perf_counter() - start)
        resets = ended
        envs.close()
    return (seconds[1] - seconds[0]) / max(resets, 1), seconds[1] / steps, resets


def reset_time(engine: str, resets: int = 20) -> float:
    env = gymnasium.make(trailersim.envs.ENV_ID_V1, engine=engine)
    env.reset(seed=0)
    start = time.perf_counter()
    for i in range(resets):
        env.reset(seed=i + 1)
    return (time.perf_counter() - start) / resets


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=2000, help="agent steps per measurement")
    ap.add_argument("--num-envs", type=int, default=64)
    args = ap.parse_args()
    n = args.num_envs
    print(f"{'environment':<44} {'engine':>9} {'steps/s':>10} {'world-steps/s':>14}")
    for engine in ("kinematic", "physics"):
        rate = single_rate(
            trailersim.envs.ENV_ID, args.steps, scenario="scenarios/circle_r2.toml", engine=engine
        )
        print(f"{'v0, one env (1 period per step)':<44} {engine:>9} {rate:>10.0f} {rate:>14.0f}")
    for repeat in (10, 1):
        for engine in ("kinematic", "physics"):
            phys = engine == "physics"
            steps = args.steps // (4 if phys else 1)
            one = single_rate(trailersim.envs.ENV_ID_V1, steps, engine=engine, action_repeat=repeat)
            vec_steps = max(20, steps // n)
            many = vector_rate(vec_steps, n, engine=engine, action_repeat=repeat)
            print(f"{f'v1, one env, action_repeat {repeat}':<44} {engine:>9} {one:>10.0f} {one:>14.0f}")
            print(
                f"{f'v1, vector env of {n}, action_repeat {repeat}':<44} {engine:>9} {many / n:>10.0f} "
                f"{many:>14.0f}   {many / one:.1f}× one env"
            )
    kin, phys = reset_time("kinematic"), reset_time("physics")
    print(
        f"v1 reset: kinematic {1e3 * kin:.2f} ms, physics {1e3 * phys:.2f} ms ({phys / kin:.2f}× kinematic)"
    )
    extra, _, resets = autoreset_cost(max(50, args.steps // 10), n)
    print(
        f"v1 vector env of {n}, a world's autoreset (kinematic, {resets} of them): about "
        f"{1e3 * extra:.2f} ms each ({extra / kin:.2f}× a single env's reset)"
    )


if __name__ == "__main__":
    main()
