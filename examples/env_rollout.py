"""The Gymnasium environment, two ways: the built-in VLTM stack through it, and a random policy on video.

    python examples/env_rollout.py [--out out/env]

The VLTM rollout drives the environment with the scenario's own controller
(SI actions), so its episode is exactly what ``trailersim run`` logs; the
random policy shows what an untrained agent does, rendered off-screen to
``OUT/random_policy.mp4``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium
import mediapy
import numpy as np

import trailersim.envs


def vltm_rollout(scenario: str) -> None:
    env = gymnasium.make(trailersim.envs.ENV_ID, scenario=scenario, action_units="si").unwrapped
    env.reset(seed=0)
    total, done = 0.0, False
    while not done:
        v, w, _ = env.loop.stack.decide(env.controller_observation)  # the scenario's controller
        _, reward, terminated, truncated, info = env.step([v, w])
        total += reward
        done = terminated or truncated
    print(
        f"VLTM through the env: {info['status']} at t = {info['t']:.1f} s, return {total:.1f}, "
        f"final hinge error {1e3 * info['err_m']:.2f} mm"
    )


def random_rollout(scenario: str, out: Path, steps: int) -> None:
    env = gymnasium.make(trailersim.envs.ENV_ID, scenario=scenario, render_mode="rgb_array")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    frames, total = [env.render()], 0.0
    for k in range(steps):
        _, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        total += reward
        if k % 20 == 0:  # a frame every 0.2 s of simulated time, played at 30 fps
            frames.append(env.render())
        if terminated or truncated:
            break
    env.close()
    out.mkdir(parents=True, exist_ok=True)
    mediapy.write_video(out / "random_policy.mp4", frames, fps=30, codec="h264")
    print(
        f"random policy: {info['status']} at t = {info['t']:.1f} s ({info['reason'] or 'no failure'}), "
        f"return {total:.1f}; wrote {out / 'random_policy.mp4'}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="scenarios/circle_r2.toml")
    ap.add_argument("--out", type=Path, default=Path("out/env"))
    ap.add_argument("--steps", type=int, default=3000, help="random-policy steps (100 per simulated second)")
    args = ap.parse_args()
    vltm_rollout(args.scenario)
    random_rollout(args.scenario, args.out, args.steps)


if __name__ == "__main__":
    main()
