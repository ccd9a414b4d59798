"""A trained PPO policy (``benchmarks/train_ppo.py``) as a trailersim controller, for runs and leagues.

The policy was trained on ``TrailerTracking-v2`` (or v1: ``observation_scales = "limits"``); here it sees
the same observation (:func:`trailersim.envs.v1.observation_of`, from the controller's view of each
step, scaled as the environment scales it) and its action is held for ``action_repeat`` control periods,
as in the environment. Needs the ``rl`` extra.

    [controller]
    kind = "ppo_controller.py:make"
    policy = "out/ppo_1/ppo.zip"      # relative to the working folder (the default)
    duration_s = 60.0                 # the episode the policy was trained on: its time_left (the default,
                                      # or "planned" where the policy's result.json names a suite)
    observation_scales = "spread"     # v2's (the default); "limits" for a policy trained on v1

``policy`` may hold ``{trailers}``, filled in with the vehicle's trailers, so one setting serves a benchmark
whose vehicles differ (the PSR2 with three trailers, the car with two)::

    TRAILERSIM_PPO_POLICY='out/ppo_tracks_{trailers}/ppo.zip' trailersim bench tracks \
        --controllers vltm,examples/ppo_controller.py:make

``duration_s = "planned"`` is a benchmark task's time (``trailersim.bench.suites``: 1.25 × the reference's
planned drive + 15 s), which a policy trained on a suite's tasks (``benchmarks/train_ppo.py --suite``) saw
as its episode; it is the default for a policy whose ``result.json`` beside it names a suite.

``trailersim compare examples/ppo_line.toml --controllers vltm,ppo_controller.py:make`` puts it in a
league (the file's path is relative to the scenario's folder). There the scenario's ``[controller]``
keys must suit every controller of the league, so leave ``policy`` and ``duration_s`` at their
defaults (or set ``TRAILERSIM_PPO_POLICY``).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from trailersim.control.protocol import Context, Observation
from trailersim.envs.kernels import observation_sizes
from trailersim.envs.layout import parts
from trailersim.envs.scales import squash_for
from trailersim.envs.v1 import DEFAULT_REPEAT, observation_of

LOOKAHEAD_M = (0.25, 0.5, 1.0, 2.0)  # the environment's default
LOST_TRACK_M = 1.0  # the scenarios' default metrics.lost_track_m


class PolicyController:
    """Acts as the policy would in the environment: the same observation, the same action repeat."""

    def __init__(
        self, context: Context, policy: str, duration_s: float, action_repeat: int, observation_scales: str
    ) -> None:
        from stable_baselines3 import PPO

        _one_thread()
        self.model = PPO.load(policy, device="cpu")
        lim = context.limits
        self.limits = lim
        self.geometry = SimpleNamespace(
            rear=context.vehicle.rear,
            front=context.vehicle.front,
            link_m=context.point_link_m,
            backward=context.backward,
        )
        self.path = context.path
        self.scales = (
            lim.hitch_max_rad,
            LOST_TRACK_M,
            max(LOOKAHEAD_M) + LOST_TRACK_M,
            lim.v_max_mps,
            lim.w_max_radps,
        )
        structure, _ = parts(observation_sizes(context.vehicle.trailers, len(LOOKAHEAD_M)))
        self.squash = squash_for(observation_scales, structure, self.scales, LOOKAHEAD_M)
        self.duration_s, self.repeat = duration_s, action_repeat
        self.steps = 0
        self.action = np.zeros(2)
        self.last = (0.0, 0.0)

    def step(self, obs: Observation) -> tuple[float, float]:
        if self.steps % self.repeat == 0:
            seen = observation_of(
                self.geometry,
                self.path,
                obs.pose,
                obs.hitch,
                obs.ref,
                obs.ref_s,
                obs.ref_speed_bounds[1],
                self.last,
                max(0.0, 1.0 - obs.t / self.duration_s),
                LOOKAHEAD_M,
                self.scales,
            )
            self.action, _ = self.model.predict(self.squash(seen).astype(np.float32), deterministic=True)
        self.steps += 1
        a = np.clip(self.action, -1.0, 1.0)
        v, w = float(a[0]) * self.limits.v_max_mps, float(a[1]) * self.limits.w_max_radps
        self.last = (
            v,
            w,
        )  # what the safety layer passes (the policy's commands are within the rates it learnt)
        return v, w


def _one_thread() -> None:
    """torch on one thread: a policy this small gains nothing from threads, and a league's or a
    benchmark's workers, each with torch's default thread per core, would spin against one another."""
    try:
        import torch
    except ImportError:  # a stand-in policy (the tests'), without torch
        return
    torch.set_num_threads(1)


def episode_s(context: Context, policy: str, setting) -> float:
    """The episode's time the policy expects: ``setting`` [s], or ``"planned"`` (a benchmark task's time);
    None: "planned" for a policy trained on a suite (its ``result.json`` says), else 60 s."""
    if setting is None:
        record = Path(policy).with_name("result.json")
        trained = json.loads(record.read_text()) if record.is_file() else {}
        setting = "planned" if trained.get("suite") else 60.0
    if setting == "planned":
        from trailersim.bench.suites import SPARE_S, TIME_FACTOR

        return TIME_FACTOR * context.profile.planned_duration_s + SPARE_S
    return float(setting)


def make(context: Context) -> PolicyController:
    params = context.params
    policy = str(params.get("policy", os.environ.get("TRAILERSIM_PPO_POLICY", "out/ppo_1/ppo.zip")))
    policy = policy.replace("{trailers}", str(context.vehicle.trailers))
    return PolicyController(
        context,
        policy=policy,
        duration_s=episode_s(context, policy, params.get("duration_s")),
        action_repeat=int(params.get("action_repeat", DEFAULT_REPEAT)),
        observation_scales=str(params.get("observation_scales", "spread")),
    )
