"""The Gymnasium environment: the API checker, seeded episodes, VLTM through it equals `trailersim run`."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import trailersim.envs
from trailersim.build import initial_configuration
from trailersim.runs.single import run_engine
from trailersim.scenario import load_scenario, read_toml_file

SHORT = {"duration_s": 20.0}  # [s] keeps the physics episodes short


def _make(scenario="scenarios/circle_r2.toml", **kw):
    return gymnasium.make(trailersim.envs.ENV_ID, scenario=scenario, **kw)


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
def test_gymnasium_env_checker_passes(engine):
    env = _make(
        scenario=read_toml_file("scenarios/circle_r2.toml") | SHORT, engine=engine, render_mode="rgb_array"
    )
    check_env(env.unwrapped)
    env.reset(seed=1)
    frame = env.render()
    assert (
        frame.shape == (480, 640, 3) and frame.dtype == np.uint8 and frame.std() > 10
    )  # a picture, not blank
    env.close()


def _rollout(env, seed, steps, rng_seed=0):
    rng = np.random.default_rng(rng_seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 2))
        out.append(np.append(obs, reward))
        if terminated or truncated:
            break
    return out


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
def test_seeded_episodes_are_bit_identical(engine):
    raw = read_toml_file("scenarios/circle_pot_error.toml") | {"duration_s": 3.0}
    a = _rollout(_make(scenario=raw, engine=engine), seed=7, steps=300)
    b = _rollout(_make(scenario=raw, engine=engine), seed=7, steps=300)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    c = _rollout(_make(scenario=raw, engine=engine), seed=8, steps=300)
    assert not all(
        np.array_equal(x, y) for x, y in zip(a, c, strict=True)
    )  # the seed drives the sensor noise


@pytest.mark.parametrize("name", ["circle_r2", "rectangle"])
def test_the_vltm_stack_through_the_env_reproduces_trailersim_run(name):
    """Kinematic, 60 s, SI actions: the env's log equals the run's to 1e-9 (VLTM never slows the reference here).

    (With scaled actions ``a = v / v_max`` the product ``a · v_max`` may differ from ``v`` in the last bit,
    and the safety layer's and VLTM's switches then take the two runs apart by up to 0.3 mm.)
    """
    path = f"scenarios/{name}.toml"
    env = _make(scenario=read_toml_file(path) | {"duration_s": 60.0}, action_units="si").unwrapped
    env.reset(seed=0)
    stack = env.loop.stack
    terminated = truncated = False
    while not (terminated or truncated):
        v, w, ref_speed = stack.decide(env.controller_observation)
        assert ref_speed == env.controller_observation.ref_speed_bounds[1]
        _, _, terminated, truncated, info = env.step([v, w])
    assert truncated and not terminated and info["status"] == "ok"
    direct = run_engine(load_scenario(path, {"duration_s": 60.0, "seed": 0}), "kinematic").trace
    through = env.trace()
    assert through.columns == direct.columns and through.data.shape == direct.data.shape
    assert np.max(np.abs(through.data - direct.data)) < 1e-9


def test_reward_is_the_sum_of_its_terms_and_failure_terminates():
    raw = read_toml_file("scenarios/circle_r2.toml") | {"duration_s": 60.0, "limits": {"hitch_max_rad": 0.3}}
    env = _make(scenario=raw)
    env.reset(seed=0)
    while True:
        _, reward, terminated, truncated, info = env.step([-1.0, 1.0])  # full reverse, full turn: jackknife
        assert reward == pytest.approx(sum(info["reward_terms"].values()), abs=1e-12)
        assert set(info["reward_terms"]) == {"healthy", "tracking", "smoothness", "saturation", "failure"}
        if terminated or truncated:
            break
    assert terminated and info["status"] == "jackknife" and "hitch_max_rad" in info["reason"]
    assert info["reward_terms"]["failure"] == -100.0 and info["reward_terms"]["healthy"] == 0.0
    with pytest.raises(RuntimeError, match="reset"):
        env.step([0.0, 0.0])


def test_the_observation_is_in_the_trackers_frame_and_documented():
    env = _make().unwrapped
    obs, _ = env.reset(seed=0)
    s = env.observation_structure
    assert sum(part.stop - part.start for part in s.values()) == obs.size == env.observation_space.shape[0]
    ref = obs[s["reference_ahead"]].reshape(-1, 2)
    assert ref[0] == pytest.approx([0.0, 0.0], abs=1e-9)  # starts on the path: the reference is at the hinge
    assert np.all(np.diff(ref[:, 0]) > 0)  # the points ahead lie ahead along the direction of travel
    assert obs[s["hitch_est"]] == pytest.approx([0.0] * 3)


def test_random_start_is_an_option_drawn_from_the_reset_seed():
    env = _make(random_start=True).unwrapped
    a, _ = env.reset(seed=4)
    b, _ = env.reset(seed=4)
    c, _ = env.reset(seed=5)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert env.reset(seed=4, options={"random_start": False})[0][
        env.observation_structure["reference_ahead"]
    ][:2] == (pytest.approx([0.0, 0.0], abs=1e-9))


def test_a_physics_reset_restores_the_state_of_a_new_model_without_building_one():
    """Gymnasium v5's convention: the model is built once; a reset at the same start gives the episode of a
    fresh environment bit for bit, and a reset at another start puts the train there at rest."""
    raw = read_toml_file("scenarios/circle_pot_error.toml") | {"duration_s": 2.0}
    env = _make(scenario=raw, engine="physics").unwrapped
    first = _rollout(env, seed=3, steps=150)
    plant = env.loop.plant
    _rollout(env, seed=4, steps=30)  # another episode between
    again = _rollout(env, seed=3, steps=150)
    assert env.loop.plant is plant  # not rebuilt
    fresh = _rollout(_make(scenario=raw, engine="physics").unwrapped, seed=3, steps=150)
    for episode in (again, fresh):
        assert len(episode) == len(first) and all(
            np.array_equal(x, y) for x, y in zip(episode, first, strict=True)
        )
    start = {"initial.lateral_offset_m": 0.15, "initial.hitch_rad": [0.1, -0.1, 0.05]}
    sc = load_scenario("scenarios/circle_pot_error.toml", start)
    q1 = initial_configuration(sc)
    plant.reset(q1)
    # where asked, at rest: the settled train moved rigidly (settling had moved the robot by < 0.2 mm)
    np.testing.assert_allclose(plant.pose(), q1[:3], atol=2e-4)
    np.testing.assert_allclose(plant.hitch(), sc.initial.hitch_rad, atol=1e-9)
    assert not plant.data.qvel.any()
