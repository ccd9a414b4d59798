"""One episode contract for ``gymnasium.make`` and ``make_vec``, and both of Gymnasium's autoreset modes.

The single environment under ``make`` is the reference: Gymnasium's own ``TimeLimit`` truncates it after
``max_episode_steps``. The native vector environment must truncate at the same step with the same
observations and rewards, and, asked for ``AutoresetMode.SAME_STEP``, hand back what Gymnasium's own
vector environments do (``final_obs``, ``final_info``), which its ``RecordEpisodeStatistics`` reads
(as CleanRL's PPO loop does).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from gymnasium.wrappers.vector import RecordEpisodeStatistics

from trailersim.envs import ENV_ID_V1
from trailersim.envs.v1 import MAX_EPISODE_STEPS
from trailersim.envs.vector import TrailerTrackingVectorEnv


def _vec(num_envs=1, **kwargs):
    return gym.make_vec(ENV_ID_V1, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)


ACTIONS = np.array([[-0.4, 0.1], [-0.6, -0.2], [-0.5, 0.3], [-0.3, 0.0], [-0.7, 0.2]])


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
def test_the_vector_env_truncates_where_make_does(engine):
    single = gym.make(ENV_ID_V1, engine=engine, max_episode_steps=4)
    vec = _vec(engine=engine, max_episode_steps=4)
    o1, _ = single.reset(seed=7)
    o2, _ = vec.reset(seed=7)
    assert np.array_equal(o1, o2[0])
    for k, action in enumerate(ACTIONS[:4]):
        o1, r1, te1, tr1, _ = single.step(action)
        o2, r2, te2, tr2, _ = vec.step(action[None])
        assert np.array_equal(o1, o2[0]) and r1 == r2[0], k
        assert (te1, tr1) == (bool(te2[0]), bool(tr2[0])), k
    assert tr1 and not te1  # truncated at the fourth step, by both
    single.close()
    vec.close()


def test_the_limit_comes_from_make_vec_else_the_registration():
    assert _vec().unwrapped.max_episode_steps == MAX_EPISODE_STEPS
    assert _vec(max_episode_steps=50).unwrapped.max_episode_steps == 50
    assert TrailerTrackingVectorEnv(1).max_episode_steps is None  # direct: the scenario's end only


def test_same_step_autoreset_returns_the_next_episodes_first_observation():
    """SAME_STEP's ending step is NEXT_STEP's ending step (its obs in final_obs) and its next (the reset)."""
    same = _vec(2, max_episode_steps=3, autoreset_mode=AutoresetMode.SAME_STEP)
    nxt = _vec(2, max_episode_steps=3)
    assert same.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert nxt.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    same.reset(seed=1)
    nxt.reset(seed=1)
    actions = np.repeat(ACTIONS[:3, None, :], 2, axis=1)
    for a in actions:
        o_same, r_same, _, tr_same, info = same.step(a)
        o_next, r_next, _, tr_next, _ = nxt.step(a)
        assert np.array_equal(r_same, r_next)
    assert tr_same.all() and tr_next.all()
    assert info["_final_obs"].all() and info["_final_info"].all()
    for i in range(2):
        assert np.array_equal(info["final_obs"][i], o_next[i])  # the ended episode's last observation
    assert info["final_info"]["t"] == pytest.approx([0.3, 0.3])  # 3 agent steps of 0.1 s
    o_begin, r_begin, _, _, _ = nxt.step(actions[0])  # NEXT_STEP: the new episode begins now
    assert np.array_equal(o_same, o_begin) and not r_begin.any()
    assert not np.array_equal(o_same, o_next)
    _, _, _, tr_on, _ = same.step(actions[0])  # SAME_STEP: it is already under way
    assert not tr_on.any()


def test_a_cleanrl_style_loop_logs_its_episodes():
    """Rollout, episode statistics from the wrapper, final_info: what CleanRL's loop reads."""
    envs = RecordEpisodeStatistics(_vec(3, max_episode_steps=5, autoreset_mode=AutoresetMode.SAME_STEP))
    obs, _ = envs.reset(seed=0)
    rng = np.random.default_rng(0)
    lengths, returns = [], []
    for _ in range(12):
        actions = rng.uniform(-1.0, 0.0, size=(3, 2))
        obs, _, terminations, truncations, infos = envs.step(actions)
        assert obs.shape == (3, *envs.single_observation_space.shape)
        if "episode" in infos:
            done = infos["_episode"]
            lengths += list(infos["episode"]["l"][done])
            returns += list(infos["episode"]["r"][done])
            assert np.array_equal(done, terminations | truncations)
            assert infos["_final_info"][done].all()
    assert len(lengths) >= 6  # two episodes of each world at least (12 steps, 5 at most each)
    assert all(1 <= n <= 5 for n in lengths)
    assert all(0.0 <= r <= n for r, n in zip(returns, lengths, strict=True))  # a step pays at most 1


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"max_episode_steps": 0}, "max_episode_steps"),
        ({"max_episode_steps": 2.5}, "max_episode_steps"),
        ({"autoreset_mode": "sometime"}, "autoreset_mode"),
        ({"autoreset_mode": AutoresetMode.DISABLED}, "not supported"),
    ],
)
def test_bad_contract_arguments_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        TrailerTrackingVectorEnv(1, **kwargs)


def test_the_first_environment_says_once_that_its_kernels_compile(monkeypatch, caplog):
    from trailersim.envs import v1

    monkeypatch.setattr(v1.jit_cache, "cold", lambda package, part="engines": part == "envs")  # a cold cache
    v1._announce_compile.cache_clear()
    try:
        with caplog.at_level("WARNING", logger="trailersim.envs"):
            gym.make(ENV_ID_V1).close()
            gym.make(ENV_ID_V1).close()
        said = [r for r in caplog.records if "compiling the environment's kernels" in r.getMessage()]
        assert len(said) == 1 and "trailersim warmup --env" in said[0].getMessage()
    finally:
        v1._announce_compile.cache_clear()
