"""A baseline that learns: PPO (stable-baselines3, default hyperparameters) on TrailerTracking-v1.

Trains ``MlpPolicy`` with SB3's defaults on the v1 environment (its default options: the one-trailer
line, random starts, ``action_repeat`` 10), then runs the trained policy (deterministic) and VLTM
through the same environment (residual mode, zero action) from the same 20 random starts, and
writes into ``--out``:

- ``ppo.zip``: the policy (``examples/ppo_controller.py`` runs it as a controller in a league);
- ``curve.csv`` and ``curve.png``: the learning curve (each episode's return and status against the
  environment steps);
- ``result.json``: the success rates (episodes ending ``ok``) and the mean returns of the policy and of
  VLTM, the steps, the wall time and the versions.

Needs the ``rl`` extra (``pip install "trailersim[rl]"``; the CPU build of torch is enough).

    python benchmarks/train_ppo.py --out out/ppo_1 [--trailers 1] [--steps 2000000] [--residual]
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import gymnasium
import numpy as np

import trailersim.envs
from trailersim.envs.v1 import DEFAULT_SCENARIO

EVAL_STARTS = 20
EVAL_SEED = 10_000  # the evaluation's starts are drawn from seeds EVAL_SEED..EVAL_SEED + 19


def scenario_of(trailers: int) -> dict:
    return {**DEFAULT_SCENARIO, "name": f"line_{trailers}_trailers", "vehicle": {"trailers": trailers}}


def evaluate(env, act) -> tuple[float, float, list[str]]:
    """Success rate and mean return of ``act(obs) -> action`` from the evaluation's starts."""
    statuses, returns = [], []
    for i in range(EVAL_STARTS):
        obs, _ = env.reset(seed=EVAL_SEED + i)
        total = 0.0
        while True:
            obs, reward, terminated, truncated, info = env.step(act(obs))
            total += reward
            if terminated or truncated:
                break
        statuses.append(info["status"])
        returns.append(total)
    return statuses.count("ok") / EVAL_STARTS, float(np.mean(returns)), statuses


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--trailers", type=int, default=1)
    ap.add_argument("--steps", type=int, default=2_000_000)
    ap.add_argument("--residual", action="store_true", help="the action corrects VLTM (residual mode)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.monitor import Monitor

    args.out.mkdir(parents=True, exist_ok=True)
    kwargs = {"scenario": scenario_of(args.trailers), "residual": args.residual}
    rows: list[tuple[int, float, str]] = []

    class Curve(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    rows.append((self.num_timesteps, float(info["episode"]["r"]), info["status"]))
            return True

    env = Monitor(gymnasium.make(trailersim.envs.ENV_ID_V1, **kwargs), info_keywords=("status",))
    model = PPO("MlpPolicy", env, seed=args.seed, verbose=0)
    start = time.perf_counter()
    model.learn(total_timesteps=args.steps, callback=Curve(), progress_bar=_has_rich())
    wall = time.perf_counter() - start
    model.save(args.out / "ppo.zip")
    with open(args.out / "curve.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["steps", "return", "status"])
        writer.writerows(rows)

    test = gymnasium.make(trailersim.envs.ENV_ID_V1, **kwargs)
    ppo_ok, ppo_return, ppo_statuses = evaluate(test, lambda o: model.predict(o, deterministic=True)[0])
    vltm = gymnasium.make(trailersim.envs.ENV_ID_V1, **{**kwargs, "residual": True})
    vltm_ok, vltm_return, vltm_statuses = evaluate(vltm, lambda o: np.zeros(2, np.float32))
    result = {
        "trailers": args.trailers,
        "residual": args.residual,
        "steps": args.steps,
        "wall_time_s": wall,
        "episodes": len(rows),
        "ppo": {"success": ppo_ok, "mean_return": ppo_return, "statuses": ppo_statuses},
        "vltm": {"success": vltm_ok, "mean_return": vltm_return, "statuses": vltm_statuses},
        "versions": _versions(),
    }
    (args.out / "result.json").write_text(json.dumps(result, indent=2) + "\n")
    plot_curve(rows, args.out / "curve.png", args, vltm_return)
    print(
        f"{args.trailers} trailer(s){' (residual)' if args.residual else ''}, {args.steps} steps in "
        f"{wall / 60:.1f} min: PPO {ppo_ok:.0%} ok (mean return {ppo_return:.1f}), "
        f"VLTM {vltm_ok:.0%} ok ({vltm_return:.1f}) from {EVAL_STARTS} random starts"
    )


def _versions() -> dict[str, str]:
    """trailersim's, MuJoCo's and numpy's versions (a run's summary's), and the learning stack's."""
    from importlib import metadata

    from trailersim.outputs.summary import versions

    out = dict(versions())
    for package in ("stable-baselines3", "torch", "gymnasium"):
        try:
            out[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            out[package] = "missing"
    return out


def _has_rich() -> bool:
    """SB3's progress bar needs tqdm and rich (its ``extra``)."""
    try:
        import rich  # noqa: F401
    except ImportError:
        return False
    return True


def plot_curve(rows, path: Path, args, vltm_return: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.6), layout="constrained")
    if rows:
        steps = np.array([r[0] for r in rows])
        returns = np.array([r[1] for r in rows])
        ok = np.array([r[2] == "ok" for r in rows])
        ax.scatter(steps[~ok], returns[~ok], s=3, color="tab:red", alpha=0.3, label="episode (failed)")
        ax.scatter(steps[ok], returns[ok], s=3, color="tab:blue", alpha=0.3, label="episode (ok)")
        window = max(1, len(returns) // 50)
        smooth = np.convolve(returns, np.ones(window) / window, mode="valid")
        ax.plot(steps[window - 1 :], smooth, color="black", label=f"mean of {window}")
    ax.axhline(vltm_return, color="tab:green", ls="--", label="VLTM through the env")
    ax.set(xlabel="environment steps", ylabel="episode return")
    ax.set_title(
        f"PPO on TrailerTracking-v1, {args.trailers} trailer(s){' (residual)' if args.residual else ''}"
    )
    ax.legend(fontsize=8, loc="lower right")
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
