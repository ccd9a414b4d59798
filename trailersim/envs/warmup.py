"""Compiling the environment's kernels ahead of time (``trailersim warmup --env``): a reset and a step of
``TrailerTracking-v1`` and of its native vector environment."""

from __future__ import annotations

import time


def compile_env() -> float:
    """Compile (or load) the agent step, the observation and the vector step; the seconds it took."""
    import gymnasium as gym

    from trailersim.envs import ENV_ID_V1
    from trailersim.envs.vector import TrailerTrackingVectorEnv

    start = time.perf_counter()
    env = gym.make(ENV_ID_V1)
    env.reset(seed=0)
    env.step(env.action_space.sample() * 0.0)
    env.close()
    vector = TrailerTrackingVectorEnv(2)
    vector.reset(seed=0)
    vector.step(vector.action_space.sample() * 0.0)
    vector.close()
    return time.perf_counter() - start
