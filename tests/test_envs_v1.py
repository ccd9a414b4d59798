"""TrailerTracking-v1: the API checkers, the vector env against single envs, a reward under which failing
never pays, observations without jumps, no phantom step, the reset options, residual mode."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import trailersim.envs
from trailersim.envs.v1 import DEFAULT_SCENARIO, TrailerTrackingV1Env, chain_speed_bounds
from trailersim.runs.single import run_engine
from trailersim.scenario import scenario_from_dict

ID = trailersim.envs.ENV_ID_V1
SHORT = {**DEFAULT_SCENARIO, "duration_s": 8.0}


def episode(env, policy, seed=0, options=None):
    """Observations, rewards and infos of one episode under ``policy(obs) -> action``."""
    obs, info = env.reset(seed=seed, options=options)
    observations, rewards, infos = [obs], [], [info]
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            return np.array(observations), np.array(rewards), infos, terminated


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
def test_the_api_checkers_pass(engine):
    env = gymnasium.make(ID, scenario=SHORT, engine=engine)
    check_env(env.unwrapped)


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
def test_stable_baselines3s_checker_passes(engine):
    sb3 = pytest.importorskip(
        "stable_baselines3.common.env_checker", reason="stable-baselines3 is the rl extra"
    )
    sb3.check_env(TrailerTrackingV1Env(scenario=SHORT, engine=engine))


def test_make_without_a_scenario_has_the_default_and_its_episode_length_in_the_spec():
    env = gymnasium.make(ID)
    assert env.spec.max_episode_steps == 600
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape and info["err_m"] > 0
    assert env.unwrapped.scenario.vehicle.trailers == 1


ACTUATOR = {"speed_scale": (0.9, 1.1), "yaw_rate_bias_radps": (-0.01, 0.01), "lag_s": (0.0, 0.2)}


@pytest.mark.parametrize(
    ("env_id", "options"),
    [(ID, {}), (trailersim.envs.ENV_ID_V2, {}), (trailersim.envs.ENV_ID_V2, {"actuator_error": ACTUATOR})],
    ids=["v1", "v2", "v2-actuator-error"],
)
def test_the_vector_env_equals_n_single_envs_step_for_step(env_id, options):
    """Random actions (episodes fail and reset on the way): the native vector env against Gymnasium's
    SyncVectorEnv of single envs, with the same seeds (v1, and v2 with its own reward and scales, and
    with an actuator error drawn at every reset)."""
    n = 3
    kw = {"scenario": SHORT, **options}
    native = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    sync = gymnasium.make_vec(env_id, num_envs=n, vectorization_mode="sync", **kw)
    assert type(native).__name__ == "TrailerTrackingVectorEnv"
    assert native.envs[0].observation_scales == sync.envs[0].unwrapped.observation_scales
    a, _ = native.reset(seed=11)
    b, _ = sync.reset(seed=11)
    np.testing.assert_array_equal(a, b)
    rng = np.random.default_rng(1)
    ended = 0
    for _ in range(250):
        act = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        ra, rb = native.step(act), sync.step(act)
        for x, y in zip(ra[:4], rb[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(ra[4]["err_m"], rb[4]["err_m"])
        ended += int(ra[2].sum() + ra[3].sum())
    assert ended >= n  # the comparison went through resets


def test_failing_never_pays_better_than_the_zero_action():
    """Full reverse and full turn jackknifes; standing still loses the track slowly: over the same
    horizon (the zero action's episode) the failing policy's return is below the zero action's, and
    both below the controller's (residual mode, zero action)."""
    env = TrailerTrackingV1Env()
    _, fail, _, failed = episode(env, lambda o: np.array([-1.0, 1.0], np.float32))
    _, still, still_infos, _ = episode(env, lambda o: np.zeros(2, np.float32))
    assert failed and env.current.loop.status.value in ("lost_track",)
    horizon = len(still)
    assert len(fail) < horizon and fail.sum() < still[:horizon].sum()
    assert fail[-1] == 0.0  # the failing step earns nothing
    vltm = TrailerTrackingV1Env(residual=True)
    _, good, _, good_failed = episode(vltm, lambda o: np.zeros(2, np.float32))
    assert not good_failed and good[:horizon].sum() > still.sum()
    assert still_infos[-1]["status"] == "lost_track"


def test_every_reward_is_in_zero_one_and_its_terms_are_documented():
    env = TrailerTrackingV1Env(scenario=SHORT)
    rng = np.random.default_rng(0)
    for seed in range(3):
        _, rewards, infos, _ = episode(env, lambda o: rng.uniform(-1, 1, 2).astype(np.float32), seed=seed)
        assert np.all((rewards >= 0) & (rewards <= 1))
        for r, info in zip(rewards, infos[1:], strict=True):
            t = info["reward_terms"]
            if info["status"] == "ok":
                assert r == pytest.approx(t["tracking"] * (1 - t["smoothness"] - t["saturation"]), abs=1e-15)


def test_the_observation_has_no_jump_beyond_its_documented_bound_along_a_vltm_episode():
    """VLTM (residual mode, zero action) on a circle that reverses the train round a bend: every component
    moves by at most its jump bound per agent step (angles as sin/cos: v0's robot heading jumped by 2π)."""
    circle = {
        "duration_s": 40.0,
        "vehicle": {"trailers": 3},
        "path": {"kind": "circle", "center": [0.0, 0.0], "radius_m": 2.0, "speed_mps": 0.1},
    }
    env = TrailerTrackingV1Env(scenario=circle, residual=True, start={})
    obs, _, infos, failed = episode(env, lambda o: np.zeros(2, np.float32))
    assert not failed, infos[-1]["reason"]
    jumps = np.abs(np.diff(obs.astype(np.float64), axis=0)).max(axis=0)
    bounds = env.jump_bounds
    assert np.all(jumps <= bounds + 1e-6), {
        name: (jumps[part].max(), bounds[part].max()) for name, part in env.observation_structure.items()
    }
    assert np.all(np.abs(obs) <= env.observation_space.high + 1e-9)
    assert (jumps[env.observation_structure["heading"]] > 0).all()  # the bend turns the train


def test_the_speed_part_rises_within_its_bound_and_falls_at_once_when_vltm_waits():
    """From a start off the path VLTM waits for the lagging train: the reference's admissible speed (the
    ``speed`` part) then falls by more than its jump bound in one step, as documented, and it never
    rises by more than the bound (the reference's acceleration)."""
    env = TrailerTrackingV1Env(residual=True)
    obs, _, infos, failed = episode(env, lambda o: np.zeros(2, np.float32), seed=19)
    assert not failed, infos[-1]["reason"]
    part = env.observation_structure["speed"]
    moves = np.diff(obs[:, part].astype(np.float64), axis=0)
    bound = env.jump_bounds[part]
    assert moves.max() <= bound.max() + 1e-6
    assert moves.min() < -2 * bound.max()


def test_chain_speed_bounds_hold_on_random_configurations():
    """The jump bounds' speeds against the chain's own velocities at random hitch angles and commands."""
    from trailersim.kinematics.chain import Vehicle, chain_velocities

    vehicle = Vehicle(hitch_rear_m=(0.1, 0.2, 0.05, 0.1), hitch_front_m=(0.5, 0.3, 0.4))
    vb, wb = chain_speed_bounds(vehicle.rear, vehicle.front, 0.3, 0.8)
    rng = np.random.default_rng(0)
    for _ in range(500):
        v, w = chain_velocities(
            vehicle, rng.uniform(-0.3, 0.3), rng.uniform(-0.8, 0.8), rng.uniform(-1.5, 1.5, 3)
        )
        assert np.all(np.abs(v) <= vb + 1e-12) and np.all(np.abs(w) <= wb + 1e-12)


def test_no_phantom_step_and_info_from_reset():
    """Every agent step moves time by action_repeat periods, the last one included; the error in the reset's
    info is the trace's first row."""
    env = TrailerTrackingV1Env(scenario=SHORT, residual=True)
    _, _, infos, failed = episode(env, lambda o: np.zeros(2, np.float32))
    assert not failed
    times = np.array([i["t"] for i in infos])
    np.testing.assert_allclose(np.diff(times), 0.1, atol=1e-12)
    assert times[-1] == pytest.approx(SHORT["duration_s"])
    trace = env.trace()
    assert trace.data[-1, trace.columns.index("t")] == pytest.approx(SHORT["duration_s"])
    assert infos[0]["err_m"] == trace.data[0, trace.columns.index("err_m")]
    assert all(i["periods"] == 10 for i in infos[1:])


def test_the_zero_residual_is_the_scenarios_controller_as_trailersim_runs_it():
    env = TrailerTrackingV1Env(scenario=SHORT, residual=True, start={})
    episode(env, lambda o: np.zeros(2, np.float32))
    ours = env.trace()
    sc = scenario_from_dict(SHORT, overrides={"seed": env.scenario.seed})
    theirs = run_engine(sc, "kinematic").trace
    np.testing.assert_array_equal(ours.data, theirs.data)


def test_reset_options_start_ranges_scenarios_overrides_and_curriculum():
    levels = []

    def curriculum(episode_index, rng):
        levels.append(episode_index)
        return {"start": {"lateral_offset_m": (0.3, 0.3), "hitch_rad": (-0.05, 0.05)}}

    two = {**SHORT, "vehicle": {"trailers": 2}}
    env = TrailerTrackingV1Env(scenarios=[SHORT, two], curriculum=curriculum)
    env.reset(seed=0, options={"scenario": 1})
    assert env.scenario.vehicle.trailers == 2 and env.observation_space.shape == (2 + 4 + 8 + 4,)
    ini = env.scenario.initial
    assert ini.lateral_offset_m == 0.3 and all(abs(p) <= 0.05 for p in ini.hitch_rad)
    env.reset(options={"scenario": 0, "overrides": {"sensors.pot_noise_deg": 2.0}, "start": {}})
    assert env.scenario.sensors.pot_noise_rad == pytest.approx(math.radians(2.0))
    assert env.scenario.initial.lateral_offset_m == 0.0
    env.step(np.zeros(2, np.float32))
    trace = env.trace()
    assert trace.column("phi_meas_1")[0] != trace.column("phi_1")[0]  # the noise level reached the sensors
    assert levels == [0, 1]
    with pytest.raises(ValueError, match="start"):
        env.reset(options={"start": {"speed": (0, 1)}})


def test_a_physics_reset_reuses_the_plant_it_built():
    """The physics plant is built once; a later reset restores its state (what keeps a reset cheap)."""
    env = TrailerTrackingV1Env(scenario=SHORT, engine="physics")
    env.reset(seed=0)
    plant = env._plant
    env.reset(seed=1)
    assert env._plant is plant and math.isfinite(env.current.loop.plant.pose()[0])


def test_the_compiled_observation_equals_the_plain_python_one():
    from trailersim.engines.loop import REF_KAPPA, REF_PSI, REF_S, REF_X, REF_Y, SPEED_HI
    from trailersim.envs.v1 import observation_of

    env = TrailerTrackingV1Env(scenario={**SHORT, "vehicle": {"trailers": 3}})
    rng = np.random.default_rng(2)
    env.reset(seed=4)
    for _ in range(30):
        env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        loop = env.current.loop
        if loop.done:
            break
        args = loop.kernel_args()  # what the compiled step left: the estimates and the reference now
        ref = args.obs
        expected = observation_of(
            args.geometry,
            env.scenario.path,
            args.pose.state.pose.tolist(),
            args.hitch.state.phi.tolist(),
            (ref[REF_X], ref[REF_Y], ref[REF_PSI], ref[REF_KAPPA]),
            ref[REF_S],
            ref[SPEED_HI],
            loop.last_cmd,
            1.0 - loop.k / loop.steps,
            env.lookahead_m,
            env.scales,
        )
        np.testing.assert_allclose(env._obs, expected, rtol=1e-12, atol=1e-12)


def test_overrides_that_move_the_path_or_the_limits_are_planned_and_scaled_for():
    """A reset's overrides may change the reference speed or the limits: that episode's plan and scales are
    its own, not the last episode's (the speed part is the reference's cap over v_max)."""
    env = TrailerTrackingV1Env(scenario=SHORT, start={})
    st = env.observation_structure["speed"]

    def cap_after_5_s(options=None):
        env.reset(seed=0, options=options)
        for _ in range(50):
            obs, *_ = env.step(np.zeros(2, np.float32))
        return env.current.loop.kernel_args().obs[7], obs  # the reference speed's cap now

    default_cap, _ = cap_after_5_s()
    cap, obs = cap_after_5_s({"overrides": {"path.speed_mps": 0.05, "limits.v_max_mps": 0.2}})
    assert cap == pytest.approx(0.05) and default_cap > 0.06  # its own plan, not the last episode's
    assert env.scales[3] == 0.2 and obs[st][0] == pytest.approx(0.05 / 0.2, rel=1e-6)  # its own scale
    cap_after_5_s()
    assert env.scales[3] == 0.1  # and back
