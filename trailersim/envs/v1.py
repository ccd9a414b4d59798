"""``trailersim/TrailerTracking-v1`` and ``-v2``: reversing a train as an RL task that an agent can learn.

It keeps v0's loop (the sensors, estimators and safety layer of ``trailersim run``) and changes what an
agent sees, what it is paid and how long it acts for. v0 stays as it was, for reproducibility. v2 is this
class with two settings of its own (``trailersim.envs.V2_KWARGS``): a tracking term that tells a
millimetre from a centimetre, and the observation's parts scaled by their spread; v1 has the defaults.

=======================  ==========================  =================================================
argument                 default                     meaning
=======================  ==========================  =================================================
``scenario``             :data:`DEFAULT_SCENARIO`    a scenario file's path, or its contents as a dict
``engine``               ``"kinematic"``             ``"kinematic"`` or ``"physics"``
``action_repeat``        10                          control periods per agent step (0.1 s at 100 Hz)
``residual``             False                       the action corrects the scenario's controller
``residual_scale``       0.25                        the residual's full scale, a share of the limits
``reference_speed``      ``"planned"``               without residual mode, how fast the reference moves:
                                                     at its planned speed, or ``"controller"``: at the
                                                     speed the scenario's controller gives it
``lookahead_m``          ``(0.25, 0.5, 1, 2)``       path points ahead of the reference [m]
``error_scale_m``        0.5                         [m] an error this large earns nothing
``error_floor_m``        None (v2: 0.001)            [m] None: tracking linear in the error; a floor:
                                                     logarithmic, about linear under it (v2)
``linear_share``         0                           with a floor: the share of the tracking term that
                                                     is v1's linear one (what a large error still pays)
``observation_scales``   ``"limits"`` (v2:           ``"limits"``: each part over a limit; ``"spread"``:
                         ``"spread"``)               the tracking parts through a signed logarithm of
                                                     their spread (:mod:`trailersim.envs.scales`)
``smoothness_weight``    0.1                         share of the reward a full-rate command change costs
``saturation_weight``    0.1                         share of the reward a saturated step costs
``start``                :data:`DEFAULT_START`       ranges the start is drawn from at every reset
``actuator_error``       None                        ranges an actuator error is drawn from at every
                                                     reset (kinematic engine; see below)
``scenarios``            None                        a list of scenarios, one drawn at every reset
``curriculum``           None                        ``f(episode, np_random) -> options``, at every reset
``render_mode``          None                        None or ``"rgb_array"``
=======================  ==========================  =================================================

**Action** ``(a_v, a_ω) ∈ [−1, 1]²``: ``(v0, ω0) = (a_v v_max, a_ω ω_max)``, held for ``action_repeat``
control periods, each limited by the safety layer. In residual mode the built-in controller of the
scenario (``[controller] kind``) proposes ``(v0, ω0)`` every period and the action adds
``(a_v, a_ω) · residual_scale · (v_max, ω_max)``; the reference then moves at the controller's speed
(VLTM slows it when the train lags), and the zero action is the controller itself. Without residual
mode the reference moves at its planned speed, whatever the train does; with ``reference_speed=
"controller"`` it moves at the speed the controller would give it (it waits for a lagging train as it
does under VLTM) while the action alone is the command.

**Observation** (float32, :attr:`~TrailerTrackingV1Env.observation_structure`); everything a controller
sees (the estimates, not the truth), no angle that wraps, each part scaled to about ``[−1, 1]``:

===================  =======  ========================================================  ==========
part                 size     value                                                     bound
===================  =======  ========================================================  ==========
``hitch``            n        ``φ̂_i / hitch_max_rad``                                   ±1.5
``error``            2        the tracked point from the reference point, along and     ±1.5
                              across the path, ``/ lost_track_m``
``heading``          2        sin and cos of the leading body's heading of travel       ±1
                              less the path's tangent
``ahead``            2·m      the path ``lookahead_m`` ahead of the reference point,    ±1.5
                              in the frame of the tracked point and the leading body,
                              ``/ (max lookahead + lost_track_m)``
``speed``            1        the reference speed's cap now ``/ v_max``                 [0, 2]
``command``          2        the last command ``/ (v_max, ω_max)``                     ±1
``time_left``        1        the share of the episode still to run                     [0, 1]
===================  =======  ========================================================  ==========

Each part moves by at most :attr:`~TrailerTrackingV1Env.jump_bounds` per agent step, a bound from the
limits and the chain's geometry: ``|v_i| ≤ V_i``, ``|ω_i| ≤ W_i`` by the chain's forward recursion
(``V_0 = v_max``, ``W_0 = ω_max``, ``V_i = V_{i−1} + R_{i−1} W_{i−1}``, ``W_i = V_i / F_i``), times the
step's duration. (The estimates can move more where a reading jumps, under sensor error.) The
``speed`` part rises by at most its bound (the reference's acceleration) but may fall at once: the
reference's admissible speed follows the speed it was last given, and a controller that waits for a
lagging train (VLTM, from a start off the path) cuts that in one period, e.g. from 0.8 to 0.016.

**Reward**, per agent step, in ``[0, 1]``::

    reward = tracking · (1 − smoothness − saturation)
    tracking   = 1 − min(e / error_scale_m, 1)          e: the true hinge error at the step's end [m]
                 (v2: 1 − min(log(1 + e / error_floor_m) / log(1 + error_scale_m / error_floor_m), 1);
                 with a linear_share w: 1 − min((1 − w) · v2's cost + w · e / error_scale_m, 1))
    smoothness = smoothness_weight · ½((Δv0 / Δv_max)² + (Δω0 / Δω_max)²)
    saturation = saturation_weight · (periods the safety layer changed / periods)

(``Δ·_max``: the most the rate limits allow over the step, so ``smoothness ≤ smoothness_weight``;
the two weights are shares of the reward, summing to at most 1). The step that ends the run
physically (jackknife, lost track, collision, divergence) earns 0.

Why this reward: v0 paid ``1 − 10 e − …`` and charged 100 for failing, so with the start 0.2 m off the
path every step cost more than it paid and ending early was the best policy. Here every step pays
something in ``[0, 1]`` and failing pays nothing and ends the episode: no policy gains by failing, and
a policy that stays alive and on the path collects up to one per step. The tracking term is bounded,
so one large error cannot dominate a return; the costs scale the pay rather than being subtracted, so
they can never make a step negative (which would again make ending early pay).

Why v2's tracking term: v1's pays 0.984 at 8 mm and 1.000 at 0.015 mm, so a policy 500 times worse than
VLTM on the ideal line loses 1.6 % of its pay, and PPO stopped improving at about 8 mm. v2's logarithm
charges the same share of the pay for every doubling of an error above the floor: 0.998 at 0.015 mm,
0.889 at 1 mm, 0.823 at 2 mm, 0.647 at 8 mm, 0.147 at the default start's 0.2 m, 0 from 0.5 m on. The
floor, 1 mm, sits under the 2 mm a learnt policy should reach on the ideal line: above it each doubling
of the error costs 11 % of the pay, below it the term flattens (0.985 at 0.1 mm), so it pays little for
chasing sensor noise. A failing step still earns 0, and every other step at least 0.

**Episodes** end (``terminated``) on a physical failure and are truncated at the scenario's
``duration_s`` (the default scenario: 60 s, ``max_episode_steps = 600`` in the spec); a scenario that
would stop at its goal (``metrics.stop_at_goal_m``) is refused. The last agent
step moves time like every other; ``info`` has ``t``, ``status``, ``reason``, ``err_m`` (the true error
now, from ``reset`` on), ``reward_terms`` and ``periods``.

**Actuator error** (``actuator_error``, the kinematic engine's alone): the plant realises another motion
than the command the loop applies and logs, as a servo that tracks its command imperfectly does, drawn
uniformly per episode from ranges (:data:`ACTUATOR_KEYS`; a key left out has no error):
``speed_scale`` and ``yaw_rate_scale``, the realised speed and yaw rate over the commanded ones;
``yaw_rate_bias_radps``, a yaw rate added (a drift, at rest too); ``lag_s``, the time constant of a
discrete first-order lag from the command to the realised motion (0: none;
:func:`~trailersim.envs.kernels.actuated`). The wheels, and so the encoders, turn with the realised
motion: it is a tracking error of the drive, not a slip. It is domain randomisation for a policy trained
on paper that must hold on a body: the controller's view and the reward are unchanged, the true motion
differs. The single environment's reset has the draw in ``info["actuator"]``.

``reset(seed=..., options=...)``: ``options`` may hold ``start`` (ranges, as the argument),
``scenario`` (one to use, or an index into ``scenarios``), ``overrides`` (dotted scenario keys, for
example sensor noise levels) and ``curriculum`` (a level passed to the curriculum function). The
curriculum function returns options merged under the reset's own.
"""

from __future__ import annotations

import functools
import json
import logging
import math
from collections.abc import Callable, Mapping, Sequence
from numbers import Real
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from gymnasium import spaces

from trailersim import jit_cache
from trailersim.build import make_loop, plan
from trailersim.engines import Engine, Status
from trailersim.engines.kinematic import KinematicPlant
from trailersim.engines.loop import CONTINUE, ClosedLoop
from trailersim.envs.base import TrailerEnvBase, episode_scenario
from trailersim.envs.kernels import (
    ACT_ALPHA,
    ACT_BIAS,
    ACT_SPEED,
    ACT_YAW,
    ACTUATOR_WIDTH,
    NO_ACTUATOR_ERROR,
    PACED,
    PLANNED,
    RESIDUAL,
    kinematic_agent_step,
    observation_kernel,
    observation_layout,
    observation_sizes,
)
from trailersim.envs.layout import parts
from trailersim.envs.reward import reward, reward_terms
from trailersim.envs.scales import SCALINGS, squash_for
from trailersim.scenario import Scenario, read_toml_file, scenario_from_dict

DEFAULT_SCENARIO: dict[str, Any] = {  # one trailer reversing along a 10 m line at the paper's speed
    "name": "line_one_trailer",
    "duration_s": 60.0,
    "vehicle": {"trailers": 1},
    "path": {"kind": "line", "start": [0.0, 0.0], "heading_rad": 0.0, "length_m": 10.0, "speed_mps": 0.1},
}
DEFAULT_START: dict[str, tuple[float, float]] = {  # drawn uniformly at every reset
    "lateral_offset_m": (-0.2, 0.2),
    "heading_offset_rad": (-0.1, 0.1),
    "hitch_rad": (-0.1, 0.1),
}
START_KEYS = {"lateral_offset_m", "heading_offset_rad", "hitch_rad"}


class ActuatorKey(NamedTuple):
    """An ``actuator_error`` key: its value with no error, and the interval its range must lie in."""

    none: float
    least: float
    most: float
    least_excluded: bool


ACTUATOR_KEYS = {
    "speed_scale": ActuatorKey(1.0, 0.0, 10.0, least_excluded=True),
    "yaw_rate_scale": ActuatorKey(1.0, 0.0, 10.0, least_excluded=True),
    "yaw_rate_bias_radps": ActuatorKey(0.0, -10.0, 10.0, least_excluded=False),
    "lag_s": ActuatorKey(0.0, 0.0, 10.0, least_excluded=False),
}
DEFAULT_REPEAT = 10
RESET_OPTIONS = {"scenario", "overrides", "start"}  # what reset(options=...) reads
MAX_LOOKAHEADS = 32  # points of the path ahead in the observation, at most
MAX_LOOKAHEAD_M = 100.0  # [m] the farthest
MAX_RESIDUAL_SCALE = 10.0  # the residual action's share of the limits, at most
# ``reference_speed``: the kernels' mode of each (residual mode overrides both)
REFERENCE_SPEEDS = {"planned": PLANNED, "controller": PACED}
MAX_EPISODE_STEPS = 600  # the default scenario's 60 s at 10 periods of 10 ms per agent step
BOUNDS = {"hitch": 1.5, "error": 1.5, "heading": 1.0, "ahead": 1.5, "command": 1.0}


def _range_of(span: Any) -> tuple[float, float]:
    """A range's ``(low, high)`` as floats, or NaNs where ``span`` is not two real numbers (a string, a
    mapping, booleans, an integer beyond a float), so that the caller's check refuses it."""
    if isinstance(span, np.ndarray) and span.ndim == 1:
        span = span.tolist()
    pair = (
        isinstance(span, Sequence)
        and not isinstance(span, str | bytes)
        and len(span) == 2
        and all(isinstance(x, Real) and not isinstance(x, bool) for x in span)
    )
    try:
        return (float(span[0]), float(span[1])) if pair else (math.nan, math.nan)
    except OverflowError:
        return math.nan, math.nan


def _scenario_source(scenario: str | Path | Mapping[str, Any] | None) -> tuple[dict, str, Path, str]:
    if scenario is None:
        return dict(DEFAULT_SCENARIO), "<default scenario>", Path("."), "line_one_trailer"
    if isinstance(scenario, Mapping):
        return dict(scenario), "<scenario>", Path("."), "scenario"
    path = Path(scenario)
    return read_toml_file(path), str(path), path.parent, path.stem


def chain_speed_bounds(rear: np.ndarray, front: np.ndarray, v_max: float, w_max: float):
    """Bounds on every body's speed and yaw rate [m/s, rad/s] under ``|v0| ≤ v_max``, ``|ω0| ≤ w_max``,
    whatever the hitch angles (the forward recursion with ``|cos|, |sin| ≤ 1``)."""
    n = len(front)
    v, w = np.empty(n + 1), np.empty(n + 1)
    v[0], w[0] = v_max, w_max
    for i in range(1, n + 1):
        v[i] = v[i - 1] + rear[i - 1] * w[i - 1]
        w[i] = v[i] / front[i - 1]
    return v, w


def observation_of(
    geometry: Any,
    path: Any,
    pose: Sequence[float],
    phi: Sequence[float],
    reference: tuple[float, float, float, float],
    ref_s: float,
    speed_cap: float,
    last_cmd: tuple[float, float],
    time_left: float,
    lookahead_m: Sequence[float],
    scales: Sequence[float],
) -> np.ndarray:
    """The observation from a controller's view of a step, in plain Python (the compiled environment's
    :func:`~trailersim.envs.kernels.observation_kernel` computes the same, unclipped).

    Args:
        geometry: ``rear``, ``front``, ``link_m``, ``backward`` (as a loop Geometry).
        path: the reference path (``evaluate(s)``).
        pose, phi: the estimated robot pose and hitch angles; ``reference``: ``(x, y, ψ, κ)`` of the
            reference point; ``ref_s``: its arc length; ``speed_cap``: its speed cap now [m/s].
        last_cmd: the last command applied; ``time_left``: the share of the episode left.
        scales: ``(hitch_max_rad, lost_track_m, ahead scale [m], v_max, ω_max)``.

    Lets a trained policy run where the environment does not (a user controller in a league:
    ``examples/ppo_controller.py``).
    """
    from trailersim.kinematics.chain import point_kernel

    x0, y0, th0 = pose
    thetas = np.empty(len(phi) + 1)
    thetas[0] = th0
    for i, p in enumerate(phi):
        thetas[i + 1] = thetas[i] - p
    hx, hy = point_kernel(geometry.rear, geometry.front, x0, y0, thetas, geometry.link_m, geometry.backward)
    lead = thetas[-1] + math.pi if geometry.backward else thetas[0]
    rx, ry, psi, _ = reference
    cp, sp = math.cos(psi), math.sin(psi)
    dx, dy = hx - rx, hy - ry
    out = [p / scales[0] for p in phi]
    out += [(cp * dx + sp * dy) / scales[1], (-sp * dx + cp * dy) / scales[1]]
    out += [math.sin(lead - psi), math.cos(lead - psi)]
    cl, sl = math.cos(lead), math.sin(lead)
    for d in lookahead_m:
        px, py, _, _ = path.evaluate(ref_s + d)
        ex, ey = px - hx, py - hy
        out += [(cl * ex + sl * ey) / scales[2], (-sl * ex + cl * ey) / scales[2]]
    out += [speed_cap / scales[3], last_cmd[0] / scales[3], last_cmd[1] / scales[4], time_left]
    return np.array(out)


class Episode:
    """One episode: its scenario, the loop, the kinematic plant (when the engine is kinematic), the step."""

    def __init__(self, sc: Scenario, loop: ClosedLoop, actuator: np.ndarray = NO_ACTUATOR_ERROR) -> None:
        self.sc, self.loop = sc, loop
        self.kinematic = isinstance(loop.plant, KinematicPlant) and loop.compiled()
        if actuator.dtype != np.float64 or actuator.shape not in ((0,), (ACTUATOR_WIDTH,)):
            raise ValueError(f"an actuator error is {ACTUATOR_WIDTH} or no float64 values, got {actuator!r}")
        self.actuator = actuator  # the kernels' actuator error (empty: none)

    def kernel_args(self) -> tuple:
        loop = self.loop
        plant = loop.plant
        return (
            loop.kernel_args(),
            loop.kernel_entries(),
            plant.wheel,
            plant.q,
            plant.angles,
            plant.face,
            self.actuator,
        )

    def step(self, a_v: float, a_w: float, mode: int, gain: tuple[float, float], repeat: int):
        """Hold the action for up to ``repeat`` periods; returns ``(periods applied, of them saturated)``."""
        loop = self.loop
        before = loop.applied
        if self.kinematic:
            what, periods, saturated = kinematic_agent_step(
                *self.kernel_args(), a_v, a_w, mode, gain[0], gain[1], repeat
            )
            self.conclude(int(what))
            return int(periods), int(saturated)
        for _ in range(repeat):
            if loop.apply(*self._command(a_v, a_w, mode, gain)):
                break
            loop.observe()
            if loop.k == loop.steps:  # the end: its row is logged now, no time passes in it
                loop.apply(*self._command(a_v, a_w, mode, gain))
                break
        periods = loop.applied - before
        saturated = loop.data[before : before + periods, loop.layout.saturated].sum()
        return periods, int(saturated)

    def conclude(self, what: int) -> None:
        """The loop's status from what the compiled step found."""
        if what != CONTINUE:
            self.loop.conclude(what, self.loop.plant.reason_for(what))

    def _command(self, a_v, a_w, mode, gain):
        if mode == PLANNED:
            return a_v * gain[0], a_w * gain[1], None
        v, w, ref_speed = self.loop.stack.decide(self.loop.last_observation)
        if mode == PACED:
            return a_v * gain[0], a_w * gain[1], ref_speed
        return v + a_v * gain[0], w + a_w * gain[1], ref_speed


LOG = logging.getLogger("trailersim.envs")


@functools.cache
def _announce_compile() -> None:
    """Say once per process, when the first environment is made, that its kernels will compile (a first
    reset and step after an install take that long)."""
    import trailersim

    if jit_cache.cold(Path(trailersim.__file__).parent, "envs"):
        LOG.warning(
            "trailersim: compiling the environment's kernels (once per install, about two minutes on two "
            "cores; later processes load them; `trailersim warmup --env` does it ahead)"
        )


class TrailerTrackingV1Env(TrailerEnvBase):
    """Reverse a robot with n trailers along a path (see the module's text)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012 - Gymnasium's convention

    def __init__(
        self,
        scenario: str | Path | Mapping[str, Any] | None = None,
        engine: str = "kinematic",
        render_mode: str | None = None,
        *,
        action_repeat: int = DEFAULT_REPEAT,
        residual: bool = False,
        residual_scale: float = 0.25,
        reference_speed: str = "planned",
        lookahead_m: Sequence[float] = (0.25, 0.5, 1.0, 2.0),
        error_scale_m: float = 0.5,
        error_floor_m: float | None = None,
        linear_share: float = 0.0,
        observation_scales: str = "limits",
        smoothness_weight: float = 0.1,
        saturation_weight: float = 0.1,
        start: Mapping[str, tuple[float, float]] | None = None,
        scenarios: Sequence[str | Path | Mapping[str, Any]] | None = None,
        curriculum: Callable[[int, np.random.Generator], Mapping[str, Any]] | None = None,
        actuator_error: Mapping[str, tuple[float, float]] | None = None,
        width: int = 640,
        height: int = 480,
    ) -> None:
        _announce_compile()
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if not (isinstance(action_repeat, int) and 1 <= action_repeat <= 1000):
            raise ValueError(f"action_repeat: expected an integer from 1 to 1000, got {action_repeat!r}")
        if not (
            0 <= smoothness_weight and 0 <= saturation_weight and smoothness_weight + saturation_weight <= 1
        ):
            raise ValueError("smoothness_weight and saturation_weight: expected shares >= 0 summing to <= 1")
        if not (0 < error_scale_m < math.inf and 0 < residual_scale <= MAX_RESIDUAL_SCALE):
            raise ValueError(
                f"error_scale_m and residual_scale: expected finite numbers > 0 (residual_scale <= "
                f"{MAX_RESIDUAL_SCALE:g}), got {error_scale_m!r} and {residual_scale!r}"
            )
        if error_floor_m is not None and not (0 < error_floor_m < error_scale_m):
            raise ValueError(
                f"error_floor_m: expected None or a number > 0 and < error_scale_m ({error_scale_m!r}), got "
                f"{error_floor_m!r}"
            )
        if not (0 <= linear_share <= 1) or (linear_share and error_floor_m is None):
            raise ValueError(
                f"linear_share: expected a share from 0 to 1 with an error_floor_m, got {linear_share!r}"
            )
        if reference_speed not in REFERENCE_SPEEDS:
            raise ValueError(
                f"reference_speed: expected one of {', '.join(REFERENCE_SPEEDS)}, got {reference_speed!r}"
            )
        if observation_scales not in SCALINGS:
            raise ValueError(
                f"observation_scales: expected one of {', '.join(SCALINGS)}, got {observation_scales!r}"
            )
        ahead = list(lookahead_m)
        if not (1 <= len(ahead) <= MAX_LOOKAHEADS and all(0 < float(d) <= MAX_LOOKAHEAD_M for d in ahead)):
            raise ValueError(
                f"lookahead_m: expected 1 to {MAX_LOOKAHEADS} distances > 0 and <= {MAX_LOOKAHEAD_M:g} m, "
                f"got {lookahead_m!r}"
            )
        self.engine = Engine(engine)
        self.actuator_error = self._checked_actuator_error(actuator_error)
        self.render_mode = render_mode
        self.action_repeat = action_repeat
        self.residual, self.residual_scale = bool(residual), float(residual_scale)
        self.reference_speed = reference_speed
        # how the agent step makes a command of an action (the kernels' mode)
        self.command_mode = RESIDUAL if self.residual else REFERENCE_SPEEDS[reference_speed]
        self.lookahead_m = np.array([float(d) for d in lookahead_m], dtype=float)
        self.error_scale_m = float(error_scale_m)
        self.error_floor_m = None if error_floor_m is None else float(error_floor_m)
        self.linear_share = float(linear_share)
        self.observation_scales = observation_scales
        self.weights = {"smoothness": float(smoothness_weight), "saturation": float(saturation_weight)}
        self.start = dict(DEFAULT_START if start is None else start)
        self._check_start(self.start)
        self.curriculum = curriculum
        self._sources = [_scenario_source(s) for s in (scenarios or [scenario])]
        self._source = self._sources[0]
        self.scenario = self._load(self._source, {})
        self._size = (width, height)
        self._bases: dict[tuple[int, str], tuple[Scenario, Any]] = {}
        _, profile, self._shaped_for = self._base_for(0, self._source, {})
        self._shape_of(self.scenario, profile)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.current: Episode | None = None  # the episode now
        self.episode = 0
        self._plant = None
        self._renderer = None

    # -- the spaces ---------------------------------------------------------------------------------

    def _base_for(self, index: int, source, overrides: Mapping[str, Any]) -> tuple[Scenario, Any, Any]:
        """Scenario ``index`` under a reset's ``overrides`` (which may change the train, the path or the
        limits), before its seed and start are drawn, with the reference's plan of it and a key to cache
        both by (None for a scenario given to this reset alone). Made once per scenario and overrides."""
        key = None if index < 0 else (index, json.dumps(overrides, sort_keys=True, default=str))
        if key not in self._bases:
            base = self._load(source, overrides)
            found = base, plan(base)
            if key is None:
                return (*found, None)
            self._bases[key] = found
        return (*self._bases[key], key)

    def _shape_of(self, sc: Scenario, profile: Any) -> None:
        """The observation's parts, bounds, scales and jump bounds for the scenario's train."""
        if sc.control_steps < 1:
            raise ValueError(
                f"{sc.source or 'scenario'}: duration_s: expected at least one control period "
                f"({sc.controller.period_s:g} s) for an episode, got {sc.duration_s:g} s"
            )
        n, m = sc.vehicle.trailers, len(self.lookahead_m)
        self.observation_structure, at = parts(observation_sizes(n, m))
        self.observation_layout = observation_layout(n, m)
        low, high = np.empty(at), np.empty(at)
        for name, part in self.observation_structure.items():
            bound = BOUNDS.get(name)
            low[part], high[part] = (
                (-bound, bound) if bound is not None else (0.0, 2.0 if name == "speed" else 1.0)
            )
        self._obs = np.zeros(at)  # the kernel's output: v1's scales
        lim = sc.limits
        ahead = float(self.lookahead_m.max(initial=0.0)) + sc.metrics.lost_track_m
        self.scales = np.array(
            [lim.hitch_max_rad, sc.metrics.lost_track_m, ahead, lim.v_max_mps, lim.w_max_radps]
        )
        self.squash = squash_for(
            self.observation_scales, self.observation_structure, self.scales, self.lookahead_m
        )
        low, high = self.squash(low), self.squash(high)
        self.observation_space = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        self.gain = (
            (self.residual_scale * lim.v_max_mps, self.residual_scale * lim.w_max_radps)
            if self.residual
            else (lim.v_max_mps, lim.w_max_radps)
        )
        self.jump_bounds = self.squash.jump(self._jump_bounds(sc, ahead, profile))

    def _jump_bounds(self, sc: Scenario, ahead: float, profile: Any) -> np.ndarray:
        """The most each observation component can move in one agent step (see the module's text)."""
        lim, c, veh = sc.limits, sc.controller, sc.vehicle
        tau = self.action_repeat * c.period_s
        speeds, rates = chain_speed_bounds(veh.rear, veh.front, lim.v_max_mps, lim.w_max_radps)
        lead = veh.trailers if c.backward else 0
        v_point = speeds[lead] + c.virtual_link_m * rates[lead]  # the tracked point's speed
        s_max = float(np.max(profile.speed_mps))
        kappa = max((abs(p.curvature) for p in sc.path.pieces), default=0.0)
        lost = sc.metrics.lost_track_m
        out = np.empty(self._obs.shape)
        st = self.observation_structure
        out[st["hitch"]] = (rates[:-1] + rates[1:]) * tau / lim.hitch_max_rad
        out[st["error"]] = (v_point + s_max * (1.0 + kappa * lost)) * tau / lost
        out[st["heading"]] = (rates[lead] + kappa * s_max) * tau
        out[st["ahead"]] = (v_point + s_max * (1.0 + kappa * ahead) + rates[lead] * ahead) * tau / ahead
        out[st["speed"]] = profile.accel_mps2 * tau / lim.v_max_mps
        out[st["command"]] = (
            np.array([lim.dv_max_mps2 / lim.v_max_mps, lim.dw_max_radps2 / lim.w_max_radps]) * tau
        )
        out[st["time_left"]] = self.action_repeat / sc.control_steps
        return out

    # -- scenarios ----------------------------------------------------------------------------------

    def _load(self, source, overrides: Mapping[str, Any]) -> Scenario:
        raw, name, folder, stem = source
        sc = scenario_from_dict(raw, source=name, stem=stem, folder=folder, overrides=overrides)
        return episode_scenario(sc)

    @staticmethod
    def _check_start(start: Mapping[str, Any]) -> None:
        for key, span in start.items():
            if key not in START_KEYS:
                raise ValueError(f"start: unknown key {key!r} (expected {', '.join(sorted(START_KEYS))})")
            lo, hi = _range_of(span)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise ValueError(
                    f"start.{key}: expected a range (low, high) of two finite numbers with low <= high, got "
                    f"{span!r}"
                )

    def _checked_actuator_error(self, ranges: Mapping[str, Any] | None) -> dict[str, tuple[float, float]]:
        if ranges is None:
            return {}
        if not isinstance(ranges, Mapping):
            raise ValueError(f"actuator_error: expected a mapping of ranges, got {ranges!r}")
        if ranges and self.engine is not Engine.KINEMATIC:
            raise ValueError(
                "actuator_error: the kinematic engine's alone (the physics engine's body has its own drive)"
            )
        out = {}
        for key, span in ranges.items():
            if key not in ACTUATOR_KEYS:
                raise ValueError(
                    f"actuator_error: unknown key {key!r} (expected {', '.join(sorted(ACTUATOR_KEYS))})"
                )
            b = ACTUATOR_KEYS[key]
            lo, hi = _range_of(span)
            inside = (lo > b.least if b.least_excluded else lo >= b.least) and hi <= b.most
            if not (lo <= hi and inside):  # NaN fails every comparison
                raise ValueError(
                    f"actuator_error.{key}: expected a range (low, high) of two numbers with low <= high, "
                    f"within {'(' if b.least_excluded else '['}{b.least:g}, {b.most:g}], got {span!r}"
                )
            out[key] = (lo, hi)
        return out

    def _draw_actuator(self, period_s: float) -> tuple[np.ndarray, dict[str, float]]:
        """An episode's actuator error (the kernels' array) and its draw; none without ``actuator_error``.
        Drawn after the seed and the start, so that a seeded reset's start is the same with or without it
        (later resets follow the generator on, and differ)."""
        if not self.actuator_error:
            return NO_ACTUATOR_ERROR, {}
        ranges = self.actuator_error
        drawn = {
            key: float(self.np_random.uniform(*ranges[key])) if key in ranges else b.none
            for key, b in ACTUATOR_KEYS.items()
        }
        out = np.zeros(ACTUATOR_WIDTH)
        out[ACT_SPEED], out[ACT_YAW] = drawn["speed_scale"], drawn["yaw_rate_scale"]
        out[ACT_BIAS] = drawn["yaw_rate_bias_radps"]
        lag = drawn["lag_s"]
        out[ACT_ALPHA] = 1.0 if lag == 0.0 else -math.expm1(-period_s / lag)
        return out, drawn  # the lag's state starts at rest (ACT_V, ACT_W = 0), as the train does

    def _draw_start(self, start: Mapping[str, tuple[float, float]], n: int) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, (lo, hi) in start.items():
            if key == "hitch_rad":
                out[f"initial.{key}"] = [float(x) for x in self.np_random.uniform(lo, hi, n)] if n else []
            else:
                out[f"initial.{key}"] = float(self.np_random.uniform(lo, hi))
        return out

    # -- the Gymnasium API --------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        if self.curriculum is not None:
            options = {**dict(self.curriculum(self.episode, self.np_random) or {}), **options}
        for key in ("overrides", "start"):
            if key in options and not isinstance(options[key], Mapping):
                raise ValueError(f"reset options: {key}: expected a mapping, got {options[key]!r}")
        unknown = sorted(set(options) - RESET_OPTIONS)
        if unknown:
            raise ValueError(
                f"reset options: unknown {', '.join(map(repr, unknown))} "
                f"(expected {', '.join(sorted(RESET_OPTIONS))})"
            )
        start = dict(options.get("start", self.start))
        self._check_start(start)
        choice = options.get("scenario")
        if choice is None:
            index = int(self.np_random.integers(len(self._sources))) if len(self._sources) > 1 else 0
            source = self._sources[index]
        elif isinstance(choice, int | np.integer) and not isinstance(choice, bool):
            if not 0 <= int(choice) < len(self._sources):
                raise ValueError(
                    f"reset options: scenario: expected an index from 0 to {len(self._sources) - 1} of the "
                    f"scenarios, got {choice!r}"
                )
            index, source = int(choice), self._sources[int(choice)]
        else:
            index, source = -1, _scenario_source(choice)
        given = dict(options.get("overrides", {}))
        base, profile, key = self._base_for(index, source, given)
        overrides = {
            **given,
            "seed": int(self.np_random.integers(2**63)),
            **self._draw_start(start, base.vehicle.trailers),
        }
        sc = self._load(source, overrides)
        loop = make_loop(sc, self.engine, profile=profile, plant=self._physics_plant(sc))
        actuator, drawn = self._draw_actuator(sc.controller.period_s)
        episode = Episode(sc, loop, actuator)
        if self.actuator_error and not episode.kinematic:  # refused before the environment changes
            raise ValueError(
                "actuator_error: needs the compiled kinematic loop (this scenario's controller or "
                "estimators run in Python)"
            )
        if key is None or key != self._shaped_for:  # another train, path or limits than the last episode's
            self._shape_of(sc, profile)
            self._shaped_for = key
        self.scenario = sc
        loop.observe()
        self.current = episode
        self.episode += 1
        self._last_cmd = (0.0, 0.0)
        err = observation_kernel(
            loop.kernel_args(), self.lookahead_m, self.scales, self.observation_layout, self._obs
        )
        info = self._info(err, {}, 0)
        if drawn:
            info["actuator"] = drawn
        return self._observation(), info

    def _physics_plant(self, sc: Scenario):
        if self.engine is not Engine.PHYSICS:
            return None
        from trailersim.build import initial_configuration
        from trailersim.engines.physics import PhysicsPlant

        q0 = initial_configuration(sc)
        if self._plant is not None and self._plant.params == sc.physics:
            self._plant.reset(q0)
        else:
            self._plant = PhysicsPlant(sc.physics, q0, sc.controller.period_s)
        return self._plant

    def step(self, action):
        episode = self.current
        if episode is None or episode.loop.done:
            raise RuntimeError("call reset() before step() (the episode is over)")
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            a = np.full(0, np.nan)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise ValueError(f"action: expected 2 finite numbers (a_v, a_w), got {action!r}")
        a = np.clip(a, -1.0, 1.0)
        periods, saturated = episode.step(
            float(a[0]), float(a[1]), self.command_mode, self.gain, self.action_repeat
        )
        err = observation_kernel(
            episode.loop.kernel_args(), self.lookahead_m, self.scales, self.observation_layout, self._obs
        )
        paid, terms, terminated, truncated = self._outcome(episode.loop, err, periods, saturated)
        return self._observation(), paid, terminated, truncated, self._info(err, terms, periods)

    def _outcome(self, loop: ClosedLoop, err: float, periods: int, saturated: int):
        """The reward and its terms, and whether the episode terminated or was truncated."""
        sc = self.scenario
        terms = reward_terms(
            err,
            loop.last_cmd,
            self._last_cmd,
            saturated,
            periods,
            limits=sc.limits,
            period_s=sc.controller.period_s,
            weights=self.weights,
            error_scale_m=self.error_scale_m,
            error_floor_m=self.error_floor_m,
            linear_share=self.linear_share,
        )
        self._last_cmd = loop.last_cmd
        terminated = loop.done and loop.status is not Status.OK
        truncated = loop.done and not terminated
        return (
            float(reward(terms, terminated)),
            {k: float(v) for k, v in terms.items()},
            terminated,
            truncated,
        )

    def _observation(self) -> np.ndarray:
        return self.present(self._obs)

    def present(self, raw: np.ndarray) -> np.ndarray:
        """The kernel's observation (v1's scales; one world's or ``(N, d)``) as the agent sees it: scaled
        (:mod:`trailersim.envs.scales`), within the space's bounds, float32."""
        space = self.observation_space
        return np.clip(self.squash(raw), space.low, space.high).astype(np.float32)

    def _info(self, err: float, terms: dict[str, float], periods: int) -> dict[str, Any]:
        loop = self.current.loop
        return {
            "t": loop.k * self.scenario.controller.period_s,
            "status": loop.status.value,
            "reason": loop.reason,
            "err_m": float(err),
            "reward_terms": terms,
            "periods": periods,
        }

    def _live_loop(self):
        return None if self.current is None else self.current.loop

    def trace(self):
        """The episode so far as a :class:`~trailersim.engines.trace.Trace` (``trailersim run``'s rows)."""
        return self.current.loop.trace()
