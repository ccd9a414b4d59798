"""TrailerTracking-v2: v1's task with a reward that sees millimetres and observations scaled by their spread.

The references are written out here from the documented formulas (``trailersim/envs/reward.py``,
``trailersim/envs/scales.py``), not taken from the code under test.
"""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import trailersim.envs
from trailersim.envs.reward import reward_terms
from trailersim.envs.v1 import DEFAULT_SCENARIO, TrailerTrackingV1Env
from trailersim.kinematics.limits import Limits

ID = trailersim.envs.ENV_ID_V2
SHORT = {**DEFAULT_SCENARIO, "duration_s": 8.0}
FLOOR, SCALE = 0.001, 0.5  # v2's error floor and the error that earns nothing [m]


def v2(**kwargs) -> TrailerTrackingV1Env:
    return gymnasium.make(ID, **kwargs).unwrapped


def _vltm_episode(env: TrailerTrackingV1Env, seed: int) -> np.ndarray:
    """The observations of one episode of VLTM (residual mode, zero action), from the reset's on; it
    must not fail."""
    obs, _ = env.reset(seed=seed)
    seen = [obs]
    while True:
        obs, _, terminated, truncated, _ = env.step(np.zeros(2, np.float32))
        seen.append(obs)
        if terminated or truncated:
            assert not terminated
            return np.array(seen, dtype=np.float64)


def _tracking(err: float) -> float:
    """v2's tracking term, from its documented formula."""
    return max(0.0, 1.0 - math.log(1.0 + err / FLOOR) / math.log(1.0 + SCALE / FLOOR))


def test_the_api_checker_passes_and_the_spec_holds_v2s_settings():
    env = gymnasium.make(ID, scenario=SHORT)
    check_env(env.unwrapped)
    assert env.spec.max_episode_steps == 600
    assert env.unwrapped.error_floor_m == FLOOR and env.unwrapped.observation_scales == "spread"
    v1 = gymnasium.make(trailersim.envs.ENV_ID_V1).unwrapped
    assert v1.error_floor_m is None and v1.observation_scales == "limits"  # v1 is kept as it was


def test_the_tracking_term_tells_millimetres_from_centimetres():
    """At known errors the term is the formula's; a millimetre against 8 mm moves it by a quarter of the
    pay (v1's linear term: by 1.4 %), and an error of the scale or more, or not finite, pays nothing."""
    lim = Limits(v_max_mps=0.1, w_max_radps=0.1, dv_max_mps2=0.1, dw_max_radps2=0.1, hitch_max_rad=1.2)
    errs = np.array([0.0, 1.5e-5, 0.001, 0.002, 0.008, 0.2, 0.5, 0.9, np.nan, np.inf])
    n = errs.size
    kw = dict(limits=lim, period_s=0.01, weights={"smoothness": 0.1, "saturation": 0.1}, error_scale_m=SCALE)
    zeros = np.zeros((n, 2))
    got = reward_terms(errs, zeros, zeros, np.zeros(n), np.full(n, 10), error_floor_m=FLOOR, **kw)
    want = [_tracking(e) if math.isfinite(e) else 0.0 for e in errs]
    np.testing.assert_allclose(got["tracking"], want, rtol=1e-12, atol=1e-15)
    assert got["tracking"][2] == pytest.approx(1 - math.log(2) / math.log(501), rel=1e-12)
    assert got["tracking"][2] - got["tracking"][4] > 0.2
    linear = reward_terms(errs, zeros, zeros, np.zeros(n), np.full(n, 10), **kw)["tracking"]
    assert linear[2] - linear[4] < 0.015
    assert np.all(np.diff(got["tracking"][:7]) < 0)  # strictly less pay for more error, up to the scale


def test_a_linear_share_pays_the_blend_of_v1s_and_v2s_terms():
    """``linear_share`` w: the tracking term is ``1 − ((1 − w) min(log-cost, 1) + w · e / scale)`` (clipped at
    0), so a step at the start's 0.2 m still pays about half v1's, and 1 mm against 8 mm still moves it
    by more than a tenth of the pay."""
    lim = Limits(v_max_mps=0.1, w_max_radps=0.1, dv_max_mps2=0.1, dw_max_radps2=0.1, hitch_max_rad=1.2)
    errs = np.array([0.0, 0.001, 0.008, 0.2, 0.5, 0.9, np.nan])
    n, w = errs.size, 0.5
    kw = dict(limits=lim, period_s=0.01, weights={"smoothness": 0.1, "saturation": 0.1}, error_scale_m=SCALE)
    zeros = np.zeros((n, 2))
    got = reward_terms(
        errs, zeros, zeros, np.zeros(n), np.full(n, 10), error_floor_m=FLOOR, linear_share=w, **kw
    )
    want = [
        max(0.0, 1 - ((1 - w) * (1 - _tracking(e)) + w * e / SCALE)) if math.isfinite(e) else 0.0
        for e in errs
    ]
    np.testing.assert_allclose(got["tracking"], want, rtol=1e-12, atol=1e-15)
    assert got["tracking"][3] == pytest.approx(0.5 * (1 - 0.2 / SCALE) + 0.5 * _tracking(0.2), rel=1e-12)
    assert got["tracking"][1] - got["tracking"][2] > 0.1 and got["tracking"][4] == 0.0


def test_every_step_pays_the_documented_reward_of_its_true_error():
    """Random actions, then full reverse and full turn (which loses the track): each step's tracking term
    is the formula's of its true error (info's ``err_m``), the reward its product with the costs, 0 on the
    failing step."""
    env = v2()
    rng = np.random.default_rng(3)
    policies = [lambda: rng.uniform(-1, 1, 2).astype(np.float32), lambda: np.array([-1.0, 1.0], np.float32)]
    failed = 0
    for seed, policy in enumerate(policies):
        env.reset(seed=seed)
        while True:
            _, r, terminated, truncated, info = env.step(policy())
            t = info["reward_terms"]
            assert t["tracking"] == pytest.approx(_tracking(info["err_m"]), rel=1e-12, abs=1e-15)
            paid = 0.0 if terminated else t["tracking"] * (1 - t["smoothness"] - t["saturation"])
            assert r == pytest.approx(paid, abs=1e-15) and 0.0 <= r <= 1.0
            if terminated or truncated:
                failed += terminated
                break
    assert failed >= 1 and r == 0.0  # the last episode, which failed


def _expected_v2(raw: np.ndarray, env: TrailerTrackingV1Env) -> np.ndarray:
    """v2's observation from v1's values, part by part as ``trailersim/envs/scales.py`` documents it."""
    st, (hitch_max, lost, ahead, _, _) = env.observation_structure, env.scales
    out = raw.copy()
    for i in range(st["hitch"].start, st["hitch"].stop):
        out[i] = math.asinh(raw[i] * hitch_max / 0.05)
    for i in range(st["error"].start, st["error"].stop):
        out[i] = math.asinh(raw[i] * lost / 0.01)
    h = st["heading"].start
    out[h] = math.asinh(raw[h] / 0.05)
    out[h + 1] = math.asinh((raw[h + 1] - 1.0) / (0.05**2 / 2))
    for j, d in enumerate(env.lookahead_m):
        a = st["ahead"].start + 2 * j
        out[a] = math.asinh((raw[a] * ahead - d) / 0.01)  # along: the point ahead less (d, 0) [m]
        out[a + 1] = math.asinh(raw[a + 1] * ahead / (0.05 * d))
    space = env.observation_space
    return np.clip(out, space.low, space.high).astype(np.float32)


def test_the_observation_is_v1s_through_the_documented_scales():
    """The same seed and actions in v1 and v2: the kernels' values are v1's in both (the same bits), and
    v2's observation is each part's signed logarithm written out in the test; bounds and jumps scale."""
    one = gymnasium.make(trailersim.envs.ENV_ID_V1, scenario={**SHORT, "vehicle": {"trailers": 2}}).unwrapped
    two = v2(scenario={**SHORT, "vehicle": {"trailers": 2}})
    one.reset(seed=5)
    b, _ = two.reset(seed=5)
    rng = np.random.default_rng(5)
    for step in range(40):
        np.testing.assert_array_equal(one._obs, two._obs)
        np.testing.assert_allclose(b, _expected_v2(one._obs, two), rtol=2e-6, atol=2e-6)
        if step == 0:
            np.testing.assert_allclose(
                two.observation_space.high, _expected_v2(one.observation_space.high.astype(float), two)
            )
        act = rng.uniform(-1, 1, 2).astype(np.float32)
        _, _, ta, _, _ = one.step(act)
        b, _, tb, _, _ = two.step(act)
        assert ta == tb
        if ta:
            break


def test_vltm_sees_each_scaled_part_at_a_spread_of_order_one():
    """The issue v2 answers: under v1's scales VLTM's along-path error spread 0.003 and the heading's cosine
    0.006; under v2's every scaled part's spread (over VLTM's episodes from random starts) is 0.1 to 2."""
    env = v2(residual=True)
    spread = np.concatenate([_vltm_episode(env, seed)[1:] for seed in range(4)]).std(axis=0)
    st = env.observation_structure
    for name in ("hitch", "error", "heading", "ahead"):
        assert np.all((spread[st[name]] > 0.1) & (spread[st[name]] < 2.0)), (name, spread[st[name]])


def test_the_observation_has_no_jump_beyond_its_bound_along_a_vltm_episode():
    """v1's test on v2: round a bend, each component moves by at most its jump bound per agent step."""
    circle = {
        "duration_s": 40.0,
        "vehicle": {"trailers": 3},
        "path": {"kind": "circle", "center": [0.0, 0.0], "radius_m": 2.0, "speed_mps": 0.1},
    }
    env = v2(scenario=circle, residual=True, start={})
    seen = _vltm_episode(env, 0)
    jumps = np.abs(np.diff(seen, axis=0)).max(axis=0)
    assert np.all(jumps <= env.jump_bounds + 1e-5), {
        name: (jumps[p].max(), env.jump_bounds[p].max()) for name, p in env.observation_structure.items()
    }
    assert np.all((seen >= env.observation_space.low) & (seen <= env.observation_space.high))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"error_floor_m": 0.0}, "error_floor_m"),
        ({"error_floor_m": 0.6}, "error_floor_m"),
        ({"error_floor_m": math.nan}, "error_floor_m"),
        ({"observation_scales": "unit"}, "observation_scales"),
        ({"linear_share": 0.5, "error_floor_m": None}, "linear_share"),
        ({"linear_share": 1.5, "error_floor_m": FLOOR}, "linear_share"),
        ({"linear_share": math.nan, "error_floor_m": FLOOR}, "linear_share"),
        ({"reference_speed": "waiting"}, "reference_speed"),
    ],
)
def test_bad_settings_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        TrailerTrackingV1Env(scenario=SHORT, **kwargs)


def test_the_ppo_example_controller_sees_what_the_environment_shows(monkeypatch, tmp_path):
    """``examples/ppo_controller.py`` runs a policy outside the environment, rebuilding its observation from
    a controller's view: with a stand-in policy that records what it is shown and holds one action, its
    observations along a run equal v2's along the same episode (the last-command part aside: the example
    keeps the command it asked for, the environment the one the safety layer passed)."""
    import sys
    import types
    from pathlib import Path

    from trailersim.runs.single import run_engine
    from trailersim.scenario import scenario_from_dict

    action = np.array([-0.6, 0.05], np.float32)
    shown: list[np.ndarray] = []

    class Policy:
        @staticmethod
        def load(path, device):
            return Policy()

        def predict(self, obs, deterministic):
            shown.append(obs.copy())
            return action, None

    monkeypatch.setitem(sys.modules, "stable_baselines3", types.SimpleNamespace(PPO=Policy))
    repo = Path(__file__).resolve().parent.parent
    raw = {
        **SHORT,
        "vehicle": {"trailers": 2},
        "initial": {"lateral_offset_m": 0.1},
        "controller": {"kind": "examples/ppo_controller.py:make", "duration_s": SHORT["duration_s"]},
    }
    sc = scenario_from_dict(raw, source="test", stem="ppo", folder=repo)
    assert run_engine(sc, "kinematic").summary["status"] == "ok"

    env = v2(scenario={k: v for k, v in raw.items() if k != "controller"}, start={})
    obs, _ = env.reset(seed=0)
    seen = [obs]
    while True:
        obs, _, terminated, truncated, _ = env.step(action)
        seen.append(obs)
        if terminated or truncated:
            break
    keep = np.ones(obs.size, dtype=bool)
    keep[env.observation_structure["command"]] = False
    assert len(shown) >= len(seen) - 1 > 50
    np.testing.assert_allclose(np.array(shown)[: len(seen) - 1, keep], np.array(seen)[:-1, keep], atol=2e-5)


def test_the_ppo_example_takes_a_suite_policys_vehicle_and_episode_from_the_task(monkeypatch, tmp_path):
    """A policy trained on a suite's tasks (``benchmarks/train_ppo.py --suite``): ``{trailers}`` in its path
    picks the vehicle's policy, and the example's episode time is the task's own ``duration_s`` (the
    suite's rule, from the reference's plan), which is what the environment's ``time_left`` counted down
    from in training; a policy without such a record keeps 60 s."""
    import importlib.util
    import json
    import sys
    import types
    from pathlib import Path

    from trailersim.bench.suites import find_suite, generate, read_suite
    from trailersim.build import context_of, plan
    from trailersim.scenario import scenario_from_dict

    loaded: list[str] = []

    class Policy:
        @staticmethod
        def load(path, device):
            loaded.append(path)
            return Policy()

    monkeypatch.setitem(sys.modules, "stable_baselines3", types.SimpleNamespace(PPO=Policy))
    repo = Path(__file__).resolve().parent.parent
    spec = importlib.util.spec_from_file_location("ppo_example", repo / "examples" / "ppo_controller.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    for n in (2, 3):
        (tmp_path / f"ppo_{n}").mkdir()
        (tmp_path / f"ppo_{n}" / "result.json").write_text(json.dumps({"suite": "tracks"}))
    pattern = str(tmp_path / "ppo_{trailers}" / "ppo.zip")
    kind = "examples/ppo_controller.py:make"

    def made(task):
        raw = {**task.scenario, "controller": {"kind": kind, "policy": pattern}}
        sc = scenario_from_dict(raw, source="test", stem=task.name, folder=repo)
        return example.make(context_of(sc, plan(sc)))

    tasks = generate(read_suite(find_suite("tracks")), count=2)
    assert {t.scenario["vehicle"]["trailers"] for t in tasks} == {2, 3}  # the PSR2's and the car's
    for task in tasks:
        controller = made(task)
        assert loaded[-1] == pattern.replace("{trailers}", str(task.scenario["vehicle"]["trailers"]))
        assert controller.duration_s == pytest.approx(task.scenario["duration_s"], abs=0.051)
    (tmp_path / "ppo_3" / "result.json").unlink()  # the PSR2's policy without its training record
    assert made(next(t for t in tasks if t.scenario["vehicle"]["trailers"] == 3)).duration_s == 60.0


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
def test_a_paced_reference_waits_for_the_train_while_the_action_alone_commands(engine):
    """``reference_speed="controller"``: the reference moves at the speed VLTM gives it, which waits for
    a train that lags (here one held almost still on the path), while the planned reference runs on; the
    train is the action's alone, so it moves exactly as under the planned one."""
    start = {"lateral_offset_m": (0.0, 0.0), "heading_offset_rad": (0.0, 0.0), "hitch_rad": (0.0, 0.0)}
    common = {"scenario": SHORT, "engine": engine, "start": start, "action_repeat": 10}
    rows = {}
    for name in ("controller", "planned"):
        env = v2(**common, reference_speed=name)
        env.reset(seed=0)
        for _ in range(40):
            _, _, terminated, truncated, _ = env.step(np.array([-0.02, 0.0], np.float32))
            if terminated or truncated:
                break
        loop = env.current.loop
        rows[name], lay = loop.data[: loop.rows], loop.layout
    paced, planned = rows["controller"], rows["planned"]
    assert len(paced) == len(planned) > 100
    train = [*range(lay.true, lay.true + 4), lay.v0_cmd, lay.w0_cmd]  # the train's state, the commands
    np.testing.assert_array_equal(paced[:, train], planned[:, train])
    assert np.all(paced[:, lay.ref_speed] <= planned[:, lay.ref_speed])
    assert paced[-1, lay.ref_speed] < 0.5 * planned[-1, lay.ref_speed]  # it waits
    assert np.sum(paced[:, lay.ref_speed]) < np.sum(planned[:, lay.ref_speed])


def test_the_vector_env_paces_its_reference_as_the_single_env_does():
    kwargs = {"scenario": SHORT, "reference_speed": "controller", "action_repeat": 5}
    vec = gymnasium.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    single = [gymnasium.make(ID, **kwargs) for _ in range(2)]
    obs, _ = vec.reset(seed=7)
    for i, env in enumerate(single):
        o, _ = env.reset(seed=7 + i)
        np.testing.assert_array_equal(o, obs[i])
    rng = np.random.default_rng(0)
    for _ in range(20):
        actions = rng.uniform(-1, 1, (2, 2)).astype(np.float32)
        obs, rewards, *_ = vec.step(actions)
        for i, env in enumerate(single):
            o, r, *_ = env.step(actions[i])
            np.testing.assert_array_equal(o, obs[i])
            assert r == rewards[i]


ACTUATOR = {"speed_scale": (0.9, 0.9), "yaw_rate_scale": (1.2, 1.2), "yaw_rate_bias_radps": (0.004, 0.004)}


def _one_trailer_ode(r0: float, f1: float, v: float, w: float):
    """The off-hooked one-trailer chain, written out here: the hitch ``r0`` behind the robot's axle, the
    trailer's axle ``f1`` behind the hitch; state ``(x0, y0, θ0, θ1)``."""

    def rhs(_t, s):
        phi = s[2] - s[3]
        return [v * math.cos(s[2]), v * math.sin(s[2]), w, (v * math.sin(phi) - r0 * w * math.cos(phi)) / f1]

    return rhs


@pytest.mark.parametrize("lag_s", [0.0, 0.05])
def test_an_actuator_error_moves_the_train_by_the_realised_not_the_logged_command(lag_s):
    """``actuator_error``: the loop logs the command it applied, and the plant moves by that command
    scaled, biased and lagged (a first-order lag, period by period). Re-integrating the chain's own
    equations from the logged commands through the documented error gives the logged true states."""
    from scipy.integrate import solve_ivp

    error = {**ACTUATOR, "lag_s": (lag_s, lag_s)}
    env = v2(scenario=SHORT, actuator_error=error)
    _, info = env.reset(seed=4)
    assert info["actuator"] == {
        "speed_scale": 0.9,
        "yaw_rate_scale": 1.2,
        "yaw_rate_bias_radps": 0.004,
        "lag_s": lag_s,
    }
    rng = np.random.default_rng(1)
    for _ in range(15):
        env.step(rng.uniform(-1, 1, 2).astype(np.float32))
    loop, veh = env.current.loop, env.scenario.vehicle
    data, lay, dt = loop.data[: loop.rows], loop.layout, env.scenario.controller.period_s
    true = data[:, lay.true : lay.true + 4]
    assert np.ptp(data[:, lay.w0_cmd]) > 0.05  # the commands turn both ways
    state = [*true[0, :3], true[0, 2] - true[0, 3]]
    realised = np.zeros(2)
    alpha = 1.0 if lag_s == 0 else 1.0 - math.exp(-dt / lag_s)
    for k in range(len(data) - 1):
        target = np.array([0.9 * data[k, lay.v0_cmd], 1.2 * data[k, lay.w0_cmd] + 0.004])
        realised += alpha * (target - realised)
        rhs = _one_trailer_ode(veh.rear[0], veh.front[0], *realised)
        state = solve_ivp(rhs, (0.0, dt), state, rtol=1e-12, atol=1e-13).y[:, -1]
        np.testing.assert_allclose([*state[:3], state[2] - state[3]], true[k + 1], atol=1e-9)
    ideal = v2(scenario=SHORT)
    ideal.reset(seed=4)
    rng = np.random.default_rng(1)
    for _ in range(15):
        ideal.step(rng.uniform(-1, 1, 2).astype(np.float32))
    moved = ideal.current.loop.data[: loop.rows, lay.true : lay.true + 4]
    assert np.max(np.abs(moved - true)) > 1e-3  # the error is not lost in the noise of the check


def test_an_actuator_error_changes_no_other_draw_and_none_is_no_error():
    """The error is drawn after the reset's seed and start, so a reset's start is the same with it or
    without; an error drawn as none (scales 1, no bias, no lag) moves the train exactly as no error."""
    none = {
        "speed_scale": (1.0, 1.0),
        "yaw_rate_scale": (1.0, 1.0),
        "yaw_rate_bias_radps": (0, 0),
        "lag_s": (0, 0),
    }
    runs = {}
    for name, error in (("without", None), ("none", none), ("drawn", {"speed_scale": (0.8, 1.2)})):
        env = v2(scenario=SHORT, actuator_error=error)
        obs, info = env.reset(seed=11)
        assert ("actuator" in info) is (error is not None)
        for _ in range(30):
            env.step(np.array([-0.8, 0.3], np.float32))
        loop = env.current.loop
        runs[name] = (obs, loop.data[: loop.rows], info)
    np.testing.assert_array_equal(runs["without"][0], runs["drawn"][0])
    np.testing.assert_array_equal(runs["without"][1], runs["none"][1])
    assert 0.8 <= runs["drawn"][2]["actuator"]["speed_scale"] <= 1.2
    env = v2(scenario=SHORT, actuator_error={**ACTUATOR, "lag_s": (0.1, 0.1)})
    logs = []
    for _ in range(2):  # the same seed and actions twice: the lag starts at rest in every episode
        env.reset(seed=5)
        for _ in range(10):
            env.step(np.array([-1.0, 1.0], np.float32))
        logs.append(env.current.loop.data[: env.current.loop.rows].copy())
    np.testing.assert_array_equal(*logs)
    draws = set()
    env = v2(scenario=SHORT, actuator_error={"lag_s": (0.0, 0.3)})
    for seed in range(5):
        draws.add(env.reset(seed=seed)[1]["actuator"]["lag_s"])
    assert len(draws) == 5 and all(0.0 <= d <= 0.3 for d in draws)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"engine": "physics", "actuator_error": {"lag_s": (0.0, 0.1)}}, "kinematic engine's alone"),
        ({"actuator_error": {"slip": (0.0, 0.1)}}, "unknown key 'slip'"),
        ({"actuator_error": {"speed_scale": (1.1, 0.9)}}, r"actuator_error.speed_scale: .*low <= high"),
        ({"actuator_error": {"speed_scale": (0.0, 1.0)}}, r"within \(0, 10\]"),
        ({"actuator_error": {"lag_s": (-0.1, 0.1)}}, r"within \[0, 10\]"),
        ({"actuator_error": {"yaw_rate_bias_radps": (0.0, math.inf)}}, "within"),
        ({"actuator_error": {"yaw_rate_bias_radps": (math.nan, 0.0)}}, "within"),
        ({"actuator_error": {"lag_s": 0.1}}, "actuator_error.lag_s"),
        ({"actuator_error": [("lag_s", (0, 1))]}, "a mapping"),
        ({"actuator_error": {"lag_s": "02"}}, "two numbers"),
        ({"actuator_error": {"lag_s": {0: 1, 1: 2}}}, "two numbers"),
        ({"actuator_error": {"lag_s": (False, True)}}, "two numbers"),
        ({"actuator_error": {"lag_s": (0, 0.1, 0.2)}}, "two numbers"),
        ({"actuator_error": {"lag_s": (0, 10**400)}}, r"within \[0, 10\]"),
        ({"actuator_error": {"yaw_rate_bias_radps": (-1.7e308, 1.7e308)}}, "within"),
        ({"actuator_error": {"speed_scale": (1.0, 1e300)}}, r"within \(0, 10\]"),
    ],
)
def test_bad_actuator_errors_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        TrailerTrackingV1Env(scenario=SHORT, **kwargs)


@pytest.mark.parametrize(
    "span", ["02", (0.0, 0.1, 0.2), (0.1, -0.1), (math.nan, 0.0), (True, True), (0, 10**400)]
)
def test_bad_start_ranges_are_refused(span):
    with pytest.raises(ValueError, match=r"start\.lateral_offset_m: expected a range"):
        TrailerTrackingV1Env(scenario=SHORT, start={"lateral_offset_m": span})
