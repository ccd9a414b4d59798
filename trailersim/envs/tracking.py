"""``trailersim/TrailerTracking-v0``: the loop of ``trailersim run`` with an agent in the controller's seat.

One :meth:`~TrailerTrackingEnv.step` is one control period of the same loop,
sensors and estimators as ``trailersim run`` (:class:`trailersim.engines.loop.ClosedLoop`);
the action passes the same safety layer before the plant.

=====================  ==========================  ===================================================
argument               default                     meaning
=====================  ==========================  ===================================================
``scenario``           (required)                  a scenario file's path, or its contents as a dict
``engine``             ``"kinematic"``             ``"kinematic"`` (cheap twin) or ``"physics"``
``render_mode``        None                        None or ``"rgb_array"`` (off-screen MuJoCo)
``random_start``       False                       draw the start offset at every reset
``action_units``       ``"scaled"``                ``"scaled"`` (``[−1, 1]²``) or ``"si"`` (m/s, rad/s)
``lookahead_m``        ``(0, 0.5, 1, 1.5, 2)``     path points ahead in the observation [m]
``tracking_weight``    10.0                        [1/m] cost per metre of true hinge error
``smoothness_weight``  0.01                        cost of a command change the size of one rate-limit step
``saturation_weight``  0.1                         cost of a step the safety layer changed
``healthy_reward``     1.0                         reward of a step that did not end the run
``failure_cost``       100.0                       cost of ending in a jackknife, lost track or divergence
``width``, ``height``  640, 480                    rendered frame size [px]
=====================  ==========================  ===================================================

**Action** ``(a_v, a_ω) ∈ [−1, 1]²``: the robot's ``(v0, ω0) = (a_v v_max, a_ω ω_max)``
(with ``action_units="si"``: ``(v0, ω0)`` itself, within ``±v_max, ±ω_max``, which
lets a built-in controller drive the environment bit for bit).

**Observation** (float64, see :attr:`observation_structure`), everything in the
frame of the estimated tracked point (backward: the rear hinge), its x-axis
along the leading body's direction of travel, so a policy can generalise over
paths: ``hitch_est`` (``φ̂_1..φ̂_n`` [rad]), ``hitch_meas`` (raw readings
[rad]), ``robot_pose`` (the estimated robot position [m] and heading [rad] in
that frame), ``reference_ahead`` (the path points ``lookahead_m`` ahead of the
reference point, ``x, y`` each [m]; the first is the reference point itself),
``reference_speed`` (the planned reference speed now [m/s]) and
``last_command`` (the last applied command, scaled like the action).

**Reward** = ``healthy − tracking − smoothness − saturation − failure``, each
term in ``info["reward_terms"]``: ``tracking = tracking_weight · |p_d − h|`` at
the new time (true hinge); ``smoothness = smoothness_weight · ((Δv0/Δv_max)² +
(Δω0/Δω_max)²) / 2`` over the applied command's change (``Δ·_max``: one
rate-limit step); ``saturation = saturation_weight`` when the safety layer
changed the action; ``failure = failure_cost`` on the step that ends the run
physically.

**Termination** on ``jackknife``, ``lost_track`` and ``diverged``
(``info["status"]``, ``info["reason"]``); **truncation** at ``duration_s`` (a scenario that would stop at
its goal, ``metrics.stop_at_goal_m``, is refused).
``reset(seed=...)`` seeds the sensor noise (the scenario's seed is replaced by the
seed modulo 2**63) and the random start. An action that is not two finite numbers
is refused (``ValueError``): a NaN never reaches the plant or the reward. The
physics engine's MuJoCo model is built and settled once, at
the first reset; later resets only restore its state at rest, moved to the new
start (Gymnasium v5's convention), and the reference's plan is made once. The
reference point moves at the planned speed: the agent cannot slow it as VLTM's
governor does.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from trailersim.build import initial_configuration, make_loop, plan
from trailersim.engines import Engine, Status
from trailersim.engines.loop import ClosedLoop
from trailersim.envs.base import TrailerEnvBase, episode_scenario
from trailersim.envs.layout import parts
from trailersim.kinematics.chain import headings_from_hitch
from trailersim.scenario import Scenario, read_toml_file, scenario_from_dict

RANDOM_START = {"initial.lateral_offset_m": 0.2, "initial.heading_offset_rad": 0.1}  # ± half-widths


class TrailerTrackingEnv(TrailerEnvBase):
    """Reverse a robot with n trailers along a scenario's path (see the module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}  # noqa: RUF012 - Gymnasium's convention

    def __init__(
        self,
        scenario: str | Path | Mapping[str, Any],
        engine: str = "kinematic",
        render_mode: str | None = None,
        *,
        random_start: bool = False,
        action_units: str = "scaled",
        lookahead_m: Sequence[float] = (0.0, 0.5, 1.0, 1.5, 2.0),
        tracking_weight: float = 10.0,
        smoothness_weight: float = 0.01,
        saturation_weight: float = 0.1,
        healthy_reward: float = 1.0,
        failure_cost: float = 100.0,
        width: int = 640,
        height: int = 480,
    ) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.engine = Engine(engine)
        self.render_mode = render_mode
        if isinstance(scenario, Mapping):
            self._raw, self._source, self._folder = dict(scenario), "<scenario>", Path(".")
        else:
            path = Path(scenario)
            self._raw, self._source, self._folder = read_toml_file(path), str(path), path.parent
        self._stem = "scenario" if isinstance(scenario, Mapping) else Path(scenario).stem
        self.scenario = self._load({})
        self.random_start = random_start
        self.lookahead_m = tuple(float(s) for s in lookahead_m)
        self.weights = {
            "tracking": tracking_weight,
            "smoothness": smoothness_weight,
            "saturation": saturation_weight,
            "healthy": healthy_reward,
            "failure": failure_cost,
        }
        self._size = (width, height)
        n = self.scenario.vehicle.trailers
        sizes = {
            "hitch_est": n,
            "hitch_meas": n,
            "robot_pose": 3,
            "reference_ahead": 2 * len(self.lookahead_m),
            "reference_speed": 1,
            "last_command": 2,
        }
        self.observation_structure, start = parts(sizes)
        reach = self._reach()  # [m] no distance in the observation is larger
        high = np.empty(start)
        for name, bound in {
            "hitch_est": math.pi,
            "hitch_meas": math.pi,
            "robot_pose": (reach, reach, math.pi),
            "reference_ahead": reach,
            "reference_speed": self.scenario.limits.v_max_mps
            * 10.0,  # [m/s] the reference may lead the robot
            "last_command": 1.0,
        }.items():
            high[self.observation_structure[name]] = bound
        low = -high
        low[self.observation_structure["reference_speed"]] = 0.0
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        if action_units not in ("scaled", "si"):
            raise ValueError(f'action_units must be "scaled" or "si", got {action_units!r}')
        self.action_units = action_units
        lim = self.scenario.limits
        if action_units == "scaled":
            self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        else:
            bound = np.array([lim.v_max_mps, lim.w_max_radps])
            self.action_space = spaces.Box(-bound, bound, dtype=np.float64)
        self.loop: ClosedLoop | None = None
        self.controller_observation = None  # the Observation a built-in controller would get
        self._renderer = None
        self._profile = None  # the reference's plan, made at the first reset
        self._plant = None  # the physics plant, built at the first reset and reset after

    def _plant_at(self, sc: Scenario):
        """The physics plant at the scenario's start: built once, then only its state is reset (the
        kinematic plant is built anew: it costs nothing)."""
        if self.engine is not Engine.PHYSICS:
            return None
        q0 = initial_configuration(sc)
        plant = self._plant
        if plant is not None and plant.params == sc.physics:
            plant.reset(q0)
            return plant
        from trailersim.engines.physics import PhysicsPlant  # imports mujoco only when needed

        self._plant = PhysicsPlant(sc.physics, q0, sc.controller.period_s)
        return self._plant

    def _load(self, overrides: Mapping[str, Any]) -> Scenario:
        return episode_scenario(
            scenario_from_dict(
                self._raw, source=self._source, stem=self._stem, folder=self._folder, overrides=overrides
            )
        )

    # -- the Gymnasium API -------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        super().reset(seed=seed)
        overrides: dict[str, Any] = {}
        if seed is not None:  # Gymnasium's seeds reach 2**64 - 1, a scenario's 2**63 - 1
            overrides["seed"] = int(seed) % 2**63
        if (options or {}).get("random_start", self.random_start):
            for key, half in RANDOM_START.items():
                overrides[key] = float(self.np_random.uniform(-half, half))
        self.scenario = sc = self._load(overrides)
        if self._profile is None:  # the overrides (seed, start) leave the path and the limits: planned once
            self._profile = plan(sc)
        self.loop = make_loop(sc, self.engine, profile=self._profile, plant=self._plant_at(sc))
        self.controller_observation = self.loop.observe()
        return self._vector(), self._info({})

    def step(self, action):
        if self.loop is None or self.loop.done:
            raise RuntimeError("call reset() before step() (the episode is over)")
        lim = self.scenario.limits
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            a = np.full(0, np.nan)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise ValueError(f"action: expected 2 finite numbers (v0, w0), got {action!r}")
        a = np.clip(a, self.action_space.low, self.action_space.high)
        if self.action_units == "si":
            v, w = float(a[0]), float(a[1])  # SI: exactly the command given
        else:
            v, w = float(a[0]) * lim.v_max_mps, float(a[1]) * lim.w_max_radps
        before = self.loop.last_cmd
        done = self.loop.apply(v, w)
        record = self.loop.last_record
        if not done:
            self.controller_observation = self.loop.observe()
        status = self.loop.status
        terminated = status is not Status.OK
        truncated = done and not terminated
        period = self.scenario.controller.period_s
        dv = (record.v0 - before[0]) / (lim.dv_max_mps2 * period)
        dw = (record.w0 - before[1]) / (lim.dw_max_radps2 * period)
        w = self.weights
        terms = {
            "healthy": 0.0 if terminated else w["healthy"],
            "tracking": -w["tracking"] * (self._error_now() if not done else self.loop.last_err),
            "smoothness": -w["smoothness"] * 0.5 * (dv * dv + dw * dw),
            "saturation": -w["saturation"] * float(record.saturated),
            "failure": -w["failure"] if terminated else 0.0,
        }
        reward = float(sum(terms.values()))
        return self._vector(), reward, terminated, truncated, self._info(terms)

    def _live_loop(self):
        return self.loop

    # -- helpers -----------------------------------------------------------------------------------

    def trace(self):
        """The episode so far as a :class:`trailersim.engines.loop.Trace`: the rows of ``trailersim run``."""
        return self.loop.trace()

    def _reach(self) -> float:
        """A bound on any distance in the observation [m]: the train, the lost-track bound, the lookahead."""
        sc = self.scenario
        train = sc.vehicle.length_m + sc.controller.virtual_link_m
        return train + sc.metrics.lost_track_m + max(self.lookahead_m, default=0.0) + 1.0

    def _error_now(self) -> float:
        """True hinge error at the current time: the new state against the moved reference."""
        plant = self.loop.plant
        hx, hy = self.loop.tracked_point(*plant.pose(), plant.hitch())
        rx, ry, _, _ = self.loop.stack.reference.point()
        return math.hypot(rx - hx, ry - hy)

    def _vector(self) -> np.ndarray:
        """The observation vector of :attr:`controller_observation` (see :attr:`observation_structure`)."""
        obs, sc = self.controller_observation, self.scenario
        c, lim = sc.controller, sc.limits
        x0, y0, th0 = obs.pose
        thetas = headings_from_hitch(th0, obs.hitch)
        hx, hy = self.loop.tracked_point(x0, y0, th0, obs.hitch)
        heading = thetas[-1] + math.pi if c.backward else thetas[0]
        co, si = math.cos(heading), math.sin(heading)

        def local(x: float, y: float) -> tuple[float, float]:
            dx, dy = x - hx, y - hy
            return co * dx + si * dy, -si * dx + co * dy

        ahead = []
        for s in self.lookahead_m:
            px, py, _, _ = sc.path.evaluate(obs.ref_s + s)
            ahead.extend(local(px, py))
        last = self.loop.last_cmd
        parts = {
            "hitch_est": obs.hitch,
            "hitch_meas": obs.hitch_meas,
            "robot_pose": [*local(x0, y0), math.remainder(th0 - heading, 2 * math.pi)],
            "reference_ahead": ahead,
            "reference_speed": [obs.ref_speed_bounds[1]],
            "last_command": [last[0] / lim.v_max_mps, last[1] / lim.w_max_radps],  # scaled, either way
        }
        out = np.empty(self.observation_space.shape, dtype=np.float64)
        for name, part in parts.items():
            out[self.observation_structure[name]] = part
        return np.clip(
            out, self.observation_space.low, self.observation_space.high
        )  # within the documented box

    def _info(self, terms: dict[str, float]) -> dict[str, Any]:
        loop = self.loop
        return {
            "t": loop.k * self.scenario.controller.period_s,
            "status": loop.status.value,
            "reason": loop.reason,
            "err_m": loop.last_err,
            "reward_terms": terms,
        }
