"""The native vector environment of ``TrailerTracking-v1``: N worlds stepped in one call.

    envs = gymnasium.make_vec("trailersim/TrailerTracking-v1", num_envs=64,
                              vectorization_mode="vector_entry_point")

Each world is a :class:`~trailersim.envs.v1.TrailerTrackingV1Env` (its scenario, start draws, seeds and
episode), so world ``i`` after ``reset(seed=s)`` is the single environment after ``reset(seed=s + i)``,
step for step. With the kinematic engine the worlds' agent steps and observations run in one compiled
call (:func:`~trailersim.envs.kernels.vector_kernel`) and the rewards as array operations; with the
physics engine each world steps its own MuJoCo model in turn (its cost is MuJoCo's). Episodes reset
themselves (``autoreset_mode``, a keyword of ``make_vec``): the step after they end (Gymnasium's
``AutoresetMode.NEXT_STEP``, the default: that step returns the new episode's first observation with
reward 0, its action ignored) or in the step they end (``AutoresetMode.SAME_STEP``: that step returns
the new episode's first observation, the ended one's in ``info["final_obs"]`` and its info in
``info["final_info"]``, as Gymnasium's own vector environments do).

The episode contract is the single environment's under ``gymnasium.make``: an episode is truncated
after ``max_episode_steps`` agent steps (``make_vec``'s keyword, else the registration's
:data:`~trailersim.envs.v1.MAX_EPISODE_STEPS`; None: no limit), as Gymnasium's ``TimeLimit`` does,
or at its scenario's end, whichever comes first.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from trailersim.engines import Engine, Status
from trailersim.engines.loop import CONTINUE
from trailersim.envs.kernels import (
    CMD_V0,
    CMD_W0,
    ERROR,
    PERIODS,
    RESULT_WIDTH,
    SATURATED,
    STEP,
    WHAT,
    episodes_list,
    put_episode,
    vector_kernel,
)
from trailersim.envs.reward import reward, reward_terms
from trailersim.envs.v1 import TrailerTrackingV1Env

INFO_KEYS = ("t", "err_m", "periods", "status", "reason")  # a step's info, a value per world
MEMORY_SHARE = 0.8  # of the memory available, what the worlds' episode logs may take
WORLD_OVERHEAD_BYTES = 200_000  # a world's own objects besides its log (measured: about 45 kB)


def _settings(sc) -> tuple:
    """What the compiled vector step reads of a world's scenario as world 0's: the limits, the lost-track
    bound (the observation's scales, the actions' gains, the reward) and the control period."""
    return (sc.limits, sc.metrics.lost_track_m, sc.controller.period_s)


def _episode_bytes(sc) -> int:
    """An episode's memory: its preallocated log (rows × columns × 8 bytes) and a world's overhead."""
    from trailersim.engines.trace import trace_columns

    columns = len(
        trace_columns(sc.vehicle.trailers, car=sc.physics.car is not None, camera=sc.sensors.camera)
    )
    return (sc.control_steps + 1) * columns * 8 + WORLD_OVERHEAD_BYTES


def _available_bytes() -> int | None:
    """The memory available now (Linux's MemAvailable), or None where it cannot be read."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


class TrailerTrackingVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` worlds of ``TrailerTracking-v1``; the other arguments are the single environment's."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int,
        scenario: Any = None,
        engine: str = "kinematic",
        *,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **kwargs: Any,
    ) -> None:
        if not (isinstance(num_envs, int) and 1 <= num_envs <= 100_000):
            raise ValueError(f"num_envs: expected an integer from 1 to 100000, got {num_envs!r}")
        if max_episode_steps is not None and not (
            isinstance(max_episode_steps, int | np.integer)
            and not isinstance(max_episode_steps, bool)
            and max_episode_steps >= 1
        ):
            raise ValueError(
                f"max_episode_steps: expected a positive integer or None, got {max_episode_steps!r}"
            )
        try:
            autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            modes = [AutoresetMode.NEXT_STEP.value, AutoresetMode.SAME_STEP.value]
            raise ValueError(f"autoreset_mode: expected one of {modes}, got {autoreset_mode!r}") from None
        if autoreset_mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(
                f"autoreset_mode: {autoreset_mode.value} is not supported: the worlds reset themselves"
            )
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.autoreset_mode = autoreset_mode
        self.metadata = {**type(self).metadata, "autoreset_mode": autoreset_mode}
        kwargs.pop("render_mode", None)
        first = TrailerTrackingV1Env(scenario, engine, **kwargs)
        self._check_scenarios(first, num_envs)
        self.envs = [first] + [TrailerTrackingV1Env(scenario, engine, **kwargs) for _ in range(num_envs - 1)]
        self.num_envs = num_envs
        self.engine = Engine(engine)
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._ended = np.zeros(num_envs, dtype=bool)
        self._elapsed = np.zeros(num_envs, dtype=np.int64)  # each world's agent steps in its episode
        self._obs = np.zeros((num_envs, *self.single_observation_space.shape))
        self._result = np.zeros((num_envs, RESULT_WIDTH))
        self._last_cmd = np.zeros((num_envs, 2))
        self._episodes = None

    # -- helpers ------------------------------------------------------------------------------------

    @staticmethod
    def _check_scenarios(first: TrailerTrackingV1Env, num_envs: int) -> None:
        """Before the worlds are made: the scenarios the worlds draw from have one train and one set of
        limits (the compiled step runs every world with world 0's), and the worlds fit in memory."""
        scenarios = [first._load(source, {}) for source in first._sources]
        ref = scenarios[0]
        for i, sc in enumerate(scenarios[1:], start=1):
            if sc.vehicle.trailers != ref.vehicle.trailers:
                raise ValueError(
                    f"scenarios[{i}]: has {sc.vehicle.trailers} trailers, scenarios[0] "
                    f"{ref.vehicle.trailers}: every scenario of a vector environment needs the same trailers "
                    "(one observation shape)"
                )
            if _settings(sc) != _settings(ref):
                raise ValueError(
                    f"scenarios[{i}]: its limits, lost-track bound or control period differ from "
                    "scenarios[0]'s: a vector environment steps every world with one set of gains, scales "
                    "and limits (give its worlds scenarios that differ in the path, the world or the start)"
                )
        need = num_envs * max(_episode_bytes(sc) for sc in scenarios)
        free = _available_bytes()
        if free is not None and need > MEMORY_SHARE * free:
            most = max(1, int(MEMORY_SHARE * free // max(_episode_bytes(sc) for sc in scenarios)))
            raise ValueError(
                f"num_envs: {num_envs} worlds need about {need / 2**30:.1f} GiB for their episodes' logs, "
                f"{MEMORY_SHARE:.0%} of the {free / 2**30:.1f} GiB available here allows {most}"
            )

    def _check_worlds(self, worlds) -> None:
        """After resets: every world's train and settings are world 0's (a curriculum may change them)."""
        self._check_shape()
        if not self._compiled():
            return  # each world steps with its own settings
        ref = _settings(self.envs[0].scenario)
        for i in worlds:
            if _settings(self.envs[i].scenario) != ref:
                raise ValueError(
                    f"world {i}: its scenario's limits, lost-track bound or control period differ from world "
                    "0's: the compiled step runs every world with world 0's gains, scales and limits"
                )

    def _compiled(self) -> bool:
        return self.engine is Engine.KINEMATIC and all(e.current.kinematic for e in self.envs)

    def _pack(self) -> None:
        """The typed list of the worlds' kernel arguments (one unboxing per world and episode), made and
        filled by cached kernels (:func:`~trailersim.envs.kernels.episodes_list`)."""
        self._episodes = None
        if self._compiled():
            episodes = episodes_list(self.envs[0].current.kernel_args())
            for i, env in enumerate(self.envs[1:], start=1):
                put_episode(episodes, i, env.current.kernel_args())
            self._episodes = episodes

    def _check_shape(self) -> None:
        shape = self.single_observation_space.shape
        for i, env in enumerate(self.envs):
            if env.observation_space.shape != shape:
                raise ValueError(
                    f"world {i}: its scenario's observation has shape {env.observation_space.shape}, the "
                    f"vector's {shape}: every scenario of a vector environment needs the same trailers"
                )

    @staticmethod
    def _stack_infos(infos: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key in INFO_KEYS:
            values = [i[key] for i in infos]
            out[key] = np.array(values, dtype=object if key in ("status", "reason") else float)
            out[f"_{key}"] = np.ones(len(infos), dtype=bool)
        return out

    # -- the vector API -----------------------------------------------------------------------------

    def reset(
        self, *, seed: int | Sequence[int | None] | None = None, options: Mapping[str, Any] | None = None
    ):
        if seed is None or isinstance(seed, int | np.integer):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: expected {self.num_envs} seeds, got {len(seeds)}")
        obs, infos = [], []
        for env, s in zip(self.envs, seeds, strict=True):
            o, info = env.reset(seed=s, options=options)
            obs.append(o)
            infos.append(info)
        self._check_worlds(range(self.num_envs))
        self._ended[:] = False
        self._elapsed[:] = 0
        self._last_cmd[:] = 0.0
        self._pack()
        return np.stack(obs), self._stack_infos(infos)

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != (self.num_envs, 2) or not np.all(np.isfinite(actions)):
            raise ValueError(
                f"actions: expected {self.num_envs} × 2 finite numbers, got shape {actions.shape}"
            )
        actions = np.clip(actions, -1.0, 1.0)
        if self._episodes is not None:
            obs, rewards, terminated, truncated, infos = self._step_compiled(actions)
        else:
            obs, rewards, terminated, truncated, infos = self._step_worlds(actions)
        return self._ends(obs, rewards, terminated, truncated, infos)

    def _step_worlds(self, actions):
        """Each world's step in turn (the physics engine, or worlds outside the compiled step)."""
        n = self.num_envs
        obs = np.empty((n, *self.single_observation_space.shape), dtype=np.float32)
        rewards, terminated, truncated = np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(n)]
        for i, env in enumerate(self.envs):
            if self._ended[i]:  # the step after an episode ended: the next one begins
                obs[i], infos[i] = self._restart(i)
            else:
                obs[i], rewards[i], terminated[i], truncated[i], infos[i] = env.step(actions[i])
        return obs, rewards, terminated, truncated, self._stack_infos(infos)

    def _restart(self, i: int) -> tuple[np.ndarray, dict[str, Any]]:
        """World ``i``'s next episode: its first observation and info."""
        env = self.envs[i]
        obs, info = env.reset()
        self._elapsed[i] = 0
        self._last_cmd[i] = 0.0
        if self._episodes is not None:
            self._check_worlds([i])
            put_episode(self._episodes, i, env.current.kernel_args())
            self._obs[i] = env._obs
        return obs, info

    def _ends(self, obs, rewards, terminated, truncated, infos):
        """The episode contract (the time limit, as ``TimeLimit`` does) and the autoreset of the worlds
        whose episode ended."""
        stepped = ~self._ended  # the worlds that took a step (not the ones that began an episode)
        self._elapsed[stepped] += 1
        if self.max_episode_steps is not None:
            truncated = truncated | (stepped & (self._elapsed >= self.max_episode_steps))
        ended = stepped & (terminated | truncated)
        if self.autoreset_mode is AutoresetMode.SAME_STEP and ended.any():
            for i in np.flatnonzero(ended):
                final = {key: infos[key][i] for key in INFO_KEYS}
                if "reward_terms" in infos:
                    final["reward_terms"] = {k: v[i] for k, v in infos["reward_terms"].items()}
                infos = self._add_info(infos, {"final_obs": obs[i].copy(), "final_info": final}, i)
                obs[i], info = self._restart(i)
                for key in INFO_KEYS:
                    infos[key][i] = info[key]
            self._ended[:] = False
        else:
            self._ended = ended
        return obs, rewards, terminated, truncated, infos

    def _step_compiled(self, actions):
        """Every world's agent step in one compiled call; the rewards as :meth:`TrailerTrackingV1Env._outcome`
        computes them, over arrays."""
        first, n, result = self.envs[0], self.num_envs, self._result
        sc = first.scenario
        restart = np.flatnonzero(self._ended)
        for i in restart:  # the step after an episode ended: the next one begins
            _, info = self._restart(i)
            result[i] = 0.0  # what the reset says: nothing run yet, its error
            result[i, WHAT], result[i, ERROR] = CONTINUE, info["err_m"]
        active = ~self._ended
        vector_kernel(
            self._episodes,
            actions,
            active,
            first.command_mode,
            first.gain[0],
            first.gain[1],
            first.action_repeat,
            first.lookahead_m,
            first.scales,
            first.observation_layout,
            self._obs,
            result,
        )
        obs = first.present(self._obs)
        what = result[:, WHAT]
        done = active & (what != CONTINUE)
        status = np.full(n, Status.OK.value, dtype=object)
        reason = np.full(n, "", dtype=object)
        for i in np.flatnonzero(done):
            loop = self.envs[i].current.loop
            self.envs[i].current.conclude(int(what[i]))
            status[i], reason[i] = loop.status.value, loop.reason
        terminated = done & (status != Status.OK.value)
        truncated = done & ~terminated
        # the reward: the single environment's function, over every world at once
        periods, err = result[:, PERIODS], result[:, ERROR]
        terms = reward_terms(
            err,
            result[:, [CMD_V0, CMD_W0]],
            self._last_cmd,
            result[:, SATURATED],
            periods,
            limits=sc.limits,
            period_s=sc.controller.period_s,
            weights=first.weights,
            error_scale_m=first.error_scale_m,
            error_floor_m=first.error_floor_m,
            linear_share=first.linear_share,
        )
        rewards = reward(terms, terminated)
        rewards[~active] = 0.0
        self._last_cmd[active] = result[active][:, [CMD_V0, CMD_W0]]
        t = result[:, STEP] * sc.controller.period_s
        infos = {"t": t, "err_m": err, "periods": periods.copy(), "status": status, "reason": reason}
        infos["reward_terms"] = terms
        infos.update({f"_{k}": np.ones(n, dtype=bool) for k in ("t", "err_m", "periods", "status", "reason")})
        return obs, rewards, terminated, truncated, infos
