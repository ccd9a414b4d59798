"""A baseline that learns: PPO (stable-baselines3, default hyperparameters) on TrailerTracking-v2.

Trains ``MlpPolicy`` with SB3's defaults on the environment (``--env``, v2 by default; its default
options: the line, random starts, ``action_repeat`` 10) on the kinematic engine, then runs the trained
policy (deterministic) and VLTM through the same environment (residual mode, zero action) from the same
20 random starts, in both engines, on the ideal sensors and under the paper's sensor error
(potentiometer noise, bias and backlash, a 16-bit converter, localisation noise at 10 Hz), and writes
into ``--out``:

- ``ppo.zip``: the policy (``examples/ppo_controller.py`` runs it as a controller in a league);
- ``curve.csv`` and ``curve.png``: the learning curve (each episode's return and status against the
  environment steps);
- ``result.json``: per controller, engine and sensing, the share of episodes ending ``ok``, the mean
  return and the settled hinge error (each episode's RMS of the true error from half its time on; the
  median over the starts with its quartiles), the steps, the wall time and the versions.

Needs the ``rl`` extra (``pip install "trailersim[rl]"``; the CPU build of torch is enough).

    python benchmarks/train_ppo.py --out out/ppo_1 [--trailers 1] [--steps 2000000] [--residual] [--env v2]

With ``--suite tracks --vehicle psr2`` it trains instead on a benchmark suite's kind of task (the
generator's, drawn from seeds the suite's own tasks do not use: :data:`TRAIN_SEED_OFFSET`), the suite's
vehicle, each episode one task (its goal stop left out: the environment runs to the task's time), starts
drawn within :data:`SUITE_START` of the path; the evaluation is then the benchmark itself (``trailersim
bench tracks --controllers vltm,examples/ppo_controller.py:make``), and ``result.json`` holds the
success of PPO and VLTM on :data:`SUITE_EVAL_TASKS` further tasks of the same kind, kinematic, ideal.

    python benchmarks/train_ppo.py --out out/ppo_tracks_3 --suite tracks --vehicle psr2 [--steps 1000000]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from pathlib import Path

import gymnasium
import numpy as np

import trailersim.envs
from trailersim.bench.suites import PAPER_SENSORS
from trailersim.envs.v1 import DEFAULT_REPEAT, DEFAULT_SCENARIO

EVAL_STARTS = 20
EVAL_SEED = 10_000  # the evaluation's starts are drawn from seeds EVAL_SEED..EVAL_SEED + 19
PAPER_BIAS_DEG = (1.0, -1.0, 0.5)  # scenarios/circle_pot_error.toml's, one per hitch (repeated past three)
ENV_IDS = {"v1": trailersim.envs.ENV_ID_V1, "v2": trailersim.envs.ENV_ID_V2}
TRAIN_SEED_OFFSET = 100_000  # a suite's training tasks come from seed + this (its own tasks: seed)
TRAIN_TASKS, SUITE_EVAL_TASKS = 200, 10
SUITE_START = {
    "lateral_offset_m": (-0.05, 0.05),
    "heading_offset_rad": (-0.05, 0.05),
    "hitch_rad": (-0.05, 0.05),
}


def suite_scenarios(suite_name: str, vehicle: str, count: int, offset: int) -> list[dict]:
    """``count`` tasks of the suite's kind for ``vehicle``, from the suite's seed + ``offset``, as
    environment scenarios (the goal stop left out)."""
    import dataclasses

    from trailersim.bench.suites import find_suite, generate, read_suite

    suite = read_suite(find_suite(suite_name))
    if vehicle not in suite.vehicles:
        raise SystemExit(
            f"--vehicle: expected one of {', '.join(suite.vehicles)} for {suite_name}, got {vehicle}"
        )
    suite = dataclasses.replace(suite, seed=suite.seed + offset, tasks=count, vehicles=(vehicle,))
    out = []
    for task in generate(suite):
        metrics = {k: v for k, v in task.scenario.get("metrics", {}).items() if k != "stop_at_goal_m"}
        out.append({**task.scenario, "metrics": metrics})
    return out


def episode_steps(scenarios: list[dict]) -> int:
    """The agent steps of the longest scenario's episode at the environment's default action repeat (the
    spec's truncation must not cut it)."""
    from trailersim.scenario import scenario_from_dict

    return max(
        math.ceil(sc.duration_s / (DEFAULT_REPEAT * sc.controller.period_s)) + 1
        for sc in map(scenario_from_dict, scenarios)
    )


def scenario_of(trailers: int) -> dict:
    return {**DEFAULT_SCENARIO, "name": f"line_{trailers}_trailers", "vehicle": {"trailers": trailers}}


def paper_sensors(trailers: int) -> dict:
    """The paper's sensor error as a reset's overrides."""
    bias = [PAPER_BIAS_DEG[i % len(PAPER_BIAS_DEG)] for i in range(trailers)]
    return {**{f"sensors.{k}": v for k, v in PAPER_SENSORS.items()}, "sensors.pot_bias_deg": bias}


TRAIN_BIAS_DEG = (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5)  # --train-sensors: a bias per hitch from these


# --actuator-error body: a drive a little off its command (domain randomisation on the kinematic engine: each
# training episode draws its error; the evaluation has none on paper); body_lag: the same, with a lag always
ACTUATOR_PRESETS: dict[str, dict] = {
    "body": {
        "speed_scale": (0.97, 1.03),
        "yaw_rate_scale": (0.9, 1.1),
        "yaw_rate_bias_radps": (-0.001, 0.001),
        "lag_s": (0.0, 0.2),
    },
}
ACTUATOR_PRESETS["body_lag"] = {**ACTUATOR_PRESETS["body"], "lag_s": (0.05, 0.3)}


def actuator_error_of(text: str) -> dict:
    """``--actuator-error``'s value: a preset's name (:data:`ACTUATOR_PRESETS`) or a JSON mapping of
    ranges."""
    if text in ACTUATOR_PRESETS:
        return ACTUATOR_PRESETS[text]
    try:
        value = json.loads(text)
    except json.JSONDecodeError:
        value = None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(
            f"expected {' or '.join(ACTUATOR_PRESETS)} or a JSON mapping of ranges, got {text!r}"
        )
    return value  # the environment checks the ranges


def sensor_curriculum(trailers: int, share: float):
    """A curriculum (the environment's ``curriculum``) that gives a share of the training episodes the
    paper's sensor error, each hitch's bias drawn from :data:`TRAIN_BIAS_DEG` (among them the
    evaluation's own, 1, -1 and 0.5 degrees); the rest keep the ideal sensors. The biases are few, so the
    environment's cache of scenarios holds at most 7^n of them."""
    paper = {k: v for k, v in paper_sensors(trailers).items() if k != "sensors.pot_bias_deg"}

    def curriculum(episode: int, rng: np.random.Generator) -> dict:
        if rng.random() >= share:
            return {}
        bias = [float(rng.choice(TRAIN_BIAS_DEG)) for _ in range(trailers)]
        return {"overrides": {**paper, "sensors.pot_bias_deg": bias}}

    return curriculum


def evaluate(env, act, overrides=None) -> dict:
    """``act(obs) -> action`` from the evaluation's starts: the share ending ``ok``, the mean return, and
    the settled hinge error (each episode's RMS of the true error from half its time on) [mm]: the median
    over the starts and its quartiles."""
    statuses, returns, settled = [], [], []
    options = {"overrides": overrides} if overrides else None
    for i in range(EVAL_STARTS):
        obs, _ = env.reset(seed=EVAL_SEED + i, options=options)
        total, errs = 0.0, []
        while True:
            obs, reward, terminated, truncated, info = env.step(act(obs))
            total += reward
            errs.append(info["err_m"])
            if terminated or truncated:
                break
        statuses.append(info["status"])
        returns.append(total)
        tail = np.array(errs[len(errs) // 2 :])
        settled.append(1e3 * float(np.sqrt(np.mean(tail**2))) if info["status"] == "ok" else float("nan"))
    ok = np.array(settled)[np.isfinite(settled)]
    quartiles = np.percentile(ok, [25, 50, 75]).tolist() if ok.size else [float("nan")] * 3
    return {
        "success": statuses.count("ok") / EVAL_STARTS,
        "mean_return": float(np.mean(returns)),
        "settled_rms_mm": {"median": quartiles[1], "q25": quartiles[0], "q75": quartiles[2]},
        "statuses": statuses,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--trailers", type=int, default=1)
    ap.add_argument("--steps", type=int, default=2_000_000)
    ap.add_argument("--residual", action="store_true", help="the action corrects VLTM (residual mode)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--env", choices=sorted(ENV_IDS), default="v2", help="the environment's version")
    ap.add_argument("--suite", help="train on this benchmark suite's kind of task (with --vehicle)")
    ap.add_argument("--vehicle", default="psr2", help="the suite's vehicle (psr2 or car)")
    ap.add_argument(
        "--linear-share",
        type=float,
        default=None,
        help="the environment's linear_share (its version's if left out)",
    )
    ap.add_argument(
        "--reference-speed",
        choices=("planned", "controller"),
        default=None,
        help="the environment's reference_speed without --residual (its default if left out)",
    )
    ap.add_argument(
        "--smoothness-weight",
        type=float,
        default=None,
        help="the environment's smoothness_weight (its default if left out)",
    )
    ap.add_argument(
        "--train-sensors",
        type=float,
        default=0.0,
        metavar="SHARE",
        help="the share of training episodes under the paper's sensor error, with biases drawn per episode "
        "(0: all ideal)",
    )
    ap.add_argument(
        "--actuator-error",
        type=actuator_error_of,
        default=None,
        metavar="PRESET|JSON",
        help="train with the environment's actuator_error (the kinematic plant's drive off its command, "
        f"drawn per episode): {', '.join(ACTUATOR_PRESETS)} or a JSON mapping of ranges",
    )
    ap.add_argument(
        "--threads", type=int, default=1, help="torch's threads (1: one core, as the targets are stated)"
    )
    args = ap.parse_args()
    if not 0.0 <= args.train_sensors <= 1.0:
        ap.error(f"--train-sensors: expected a share from 0 to 1, got {args.train_sensors:g}")
    import torch
    from stable_baselines3 import PPO

    # torch's default (a thread per core) spins its workers against the environment's and any other
    # training's: three trainings on two cores ran 11 times slower than with one thread each
    torch.set_num_threads(args.threads)
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.monitor import Monitor

    args.out.mkdir(parents=True, exist_ok=True)
    kwargs = {"scenario": scenario_of(args.trailers), "residual": args.residual}
    for option in ("linear_share", "reference_speed", "smoothness_weight"):
        if getattr(args, option) is not None:
            kwargs[option] = getattr(args, option)
    if args.suite:
        # one draw: a suite's first tasks are the same however many are drawn, so the held-out ones follow
        drawn = suite_scenarios(args.suite, args.vehicle, TRAIN_TASKS + SUITE_EVAL_TASKS, TRAIN_SEED_OFFSET)
        train, held = drawn[:TRAIN_TASKS], drawn[TRAIN_TASKS:]
        args.trailers = train[0]["vehicle"]["trailers"]
        del kwargs["scenario"]
        kwargs.update(scenarios=train, start=SUITE_START, max_episode_steps=episode_steps(train + held))
    rows: list[tuple[int, float, str]] = []

    class Curve(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    rows.append((self.num_timesteps, float(info["episode"]["r"]), info["status"]))
            return True

    env_id = ENV_IDS[args.env]
    train_kwargs = dict(kwargs)
    if args.actuator_error:
        train_kwargs["actuator_error"] = args.actuator_error
    if args.train_sensors:
        train_kwargs["curriculum"] = sensor_curriculum(args.trailers, args.train_sensors)
    env = Monitor(gymnasium.make(env_id, **train_kwargs), info_keywords=("status",))
    model = PPO("MlpPolicy", env, seed=args.seed, verbose=0)
    start = time.perf_counter()
    model.learn(total_timesteps=args.steps, callback=Curve(), progress_bar=_has_rich())
    wall = time.perf_counter() - start
    model.save(args.out / "ppo.zip")
    with open(args.out / "curve.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["steps", "return", "status"])
        writer.writerows(rows)
    if args.suite:
        suite_result(args, env_id, kwargs, held, model, wall, rows)
        return

    policies = {
        "ppo": (kwargs, lambda o: model.predict(o, deterministic=True)[0]),
        "vltm": ({**kwargs, "residual": True}, lambda o: np.zeros(2, np.float32)),
    }
    sensing = {"ideal": None, "paper": paper_sensors(args.trailers)}
    figures: dict = {}
    for name, (kw, act) in policies.items():
        for engine in ("kinematic", "physics"):
            test = gymnasium.make(env_id, engine=engine, **kw)
            for label, overrides in sensing.items():
                figures.setdefault(name, {}).setdefault(engine, {})[label] = evaluate(test, act, overrides)
            test.close()
    write_result(args, env_id, figures, wall, rows, figures["vltm"]["kinematic"]["ideal"]["mean_return"])
    print(
        f"{env_id}, {args.trailers} trailer(s){' (residual)' if args.residual else ''}, {args.steps} steps "
        f"in {wall / 60:.1f} min; {EVAL_STARTS} random starts (trained on the kinematic engine):"
    )
    print("controller  engine     sensors  ok    mean return  settled RMS mm, median [quartiles]")
    for name, engines in figures.items():
        for engine, by in engines.items():
            for label, f in by.items():
                q = f["settled_rms_mm"]
                print(
                    f"{name:10s}  {engine:9s}  {label:7s}  {f['success']:4.0%}  {f['mean_return']:11.1f}  "
                    f"{q['median']:.3f} [{q['q25']:.3f}, {q['q75']:.3f}]"
                )


def write_result(args, env_id: str, figures: dict, wall: float, rows, vltm_return: float) -> None:
    """``result.json`` (the training's settings, its figures, the versions) and the learning curve."""
    suite = {"suite": args.suite, "vehicle": args.vehicle} if args.suite else {}
    result = {
        "env": env_id,
        **suite,
        "trailers": args.trailers,
        "residual": args.residual,
        "linear_share": args.linear_share,
        "reference_speed": args.reference_speed,
        "smoothness_weight": args.smoothness_weight,
        "train_sensors": args.train_sensors,
        "actuator_error": args.actuator_error,
        "steps": args.steps,
        "wall_time_s": wall,
        "episodes": len(rows),
        **figures,
        "versions": _versions(),
    }
    (args.out / "result.json").write_text(json.dumps(result, indent=2) + "\n")
    plot_curve(rows, args.out / "curve.png", args, vltm_return)


def suite_result(args, env_id: str, kwargs: dict, held: list[dict], model, wall: float, rows) -> None:
    """The held-out tasks' outcomes for PPO and VLTM (kinematic, ideal sensors, on the path at the start)."""
    on_path = {k: (0.0, 0.0) for k in SUITE_START}
    figures = {}
    for name, residual, act in (
        ("ppo", args.residual, lambda o: model.predict(o, deterministic=True)[0]),
        ("vltm", True, lambda o: np.zeros(2, np.float32)),
    ):
        test = gymnasium.make(env_id, **{**kwargs, "scenarios": held, "residual": residual, "start": on_path})
        statuses = []
        for i in range(len(held)):
            obs, _ = test.reset(seed=EVAL_SEED + i, options={"scenario": i})
            while True:
                obs, _, terminated, truncated, info = test.step(act(obs))
                if terminated or truncated:
                    break
            statuses.append(info["status"])
        figures[name] = {"success": statuses.count("ok") / len(held), "statuses": statuses}
        test.close()
    write_result(args, env_id, figures, wall, rows, float("nan"))
    print(
        f"{env_id} on {args.suite} ({args.vehicle}), {args.steps} steps in {wall / 60:.1f} min; "
        "held-out tasks:"
    )
    for name, f in figures.items():
        print(f"{name:6s} {f['success']:4.0%}  {' '.join(f['statuses'])}")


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
    if np.isfinite(vltm_return):
        ax.axhline(vltm_return, color="tab:green", ls="--", label="VLTM through the env")
    ax.set(xlabel="environment steps", ylabel="episode return")
    task = f" on {args.suite} tasks ({args.vehicle})" if args.suite else ""
    options = [
        *(["residual"] if args.residual else []),
        *(["paced reference"] if getattr(args, "reference_speed", None) == "controller" else []),
        *([f"linear share {args.linear_share:g}"] if getattr(args, "linear_share", None) else []),
        *(["actuator error"] if getattr(args, "actuator_error", None) else []),
        *(
            [f"sensor error in {args.train_sensors:.0%} of training"]
            if getattr(args, "train_sensors", 0)
            else []
        ),
    ]
    ax.set_title(
        f"PPO on {ENV_IDS[args.env].split('/')[1]}{task}, {args.trailers} trailer(s)"
        f"{' (' + ', '.join(options) + ')' if options else ''}"
    )
    ax.legend(fontsize=8, loc="lower right")
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
