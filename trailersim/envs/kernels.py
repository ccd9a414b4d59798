"""The compiled agent step of ``TrailerTracking-v1``: control periods under the agent's command, the
observation, and the same for N kinematic worlds in one call.

One world is a :class:`~trailersim.engines.loop.Packed` (the loop's faces), the kinematic plant's
arrays, its world face and its actuator error (:func:`actuated`). An agent step holds the agent's
command for ``repeat`` control periods (the safety layer limits each), observing after every period
exactly as ``trailersim run`` does; when the last period reaches the scenario's end, the final row is
logged in the same call, so no step of the agent is a step in which time does not pass.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, typed

from trailersim.engines import linked
from trailersim.engines.kinematic import kinematic_advance, kinematic_read, touched
from trailersim.engines.loop import (
    CONTINUE,
    LAST_V0,
    LAST_W0,
    PLANT_DIVERGED,
    REF_PSI,
    REF_S,
    REF_X,
    REF_Y,
    SPEED_HI,
    K,
    apply_linked,
    control_linked,
    observe_linked,
    stepped,
)
from trailersim.kinematics.angles import hypot
from trailersim.kinematics.chain import headings_into, point_kernel
from trailersim.kinematics.paths import evaluate_kernel

# the observation's scales ``(hitch_max_rad, lost_track_m, ahead_scale_m, v_max, w_max)``, by index
HITCH_SCALE, ERROR_SCALE, AHEAD_SCALE, V_SCALE, W_SCALE = range(5)
# the columns of :func:`vector_kernel`'s result rows: the loop's outcome, the periods run, the periods the
# safety layer changed, the true hinge error [m], the last command applied (v0 [m/s], ω0 [rad/s]), the step
WHAT, PERIODS, SATURATED, ERROR, CMD_V0, CMD_W0, STEP = range(7)
RESULT_WIDTH = 7
# an actuator error (the environment's ``actuator_error``, drawn per episode), by index: the realised speed
# and yaw rate over the commanded ones, a yaw-rate bias [rad/s], the first-order lag's share of a period
# (1: none), and the realised speed and yaw rate now (the lag's state); an empty array: no error
ACT_SPEED, ACT_YAW, ACT_BIAS, ACT_ALPHA, ACT_V, ACT_W = range(6)
ACTUATOR_WIDTH = 6
NO_ACTUATOR_ERROR = np.zeros(0)


def observation_sizes(trailers: int, lookahead: int) -> dict[str, int]:
    """The observation's parts in order, each with its length: the one source of its layout.

    ``hitch`` the estimated angles, ``error`` the tracked point's along- and cross-path error, ``heading``
    the leading body's heading from the path's (sin, cos), ``ahead`` the path ahead at each of the
    ``lookahead`` distances (x, y in the tracked point's frame), ``speed`` the reference's admissible speed,
    ``command`` the last command (v0, ω0), ``time_left`` the share of the episode left.
    """
    return {
        "hitch": trailers,
        "error": 2,
        "heading": 2,
        "ahead": 2 * lookahead,
        "speed": 1,
        "command": 2,
        "time_left": 1,
    }


class ObservationLayout(NamedTuple):
    """Where each part of :func:`observation_sizes` starts in the observation vector; ``width`` its length."""

    hitch: int
    error: int
    heading: int
    ahead: int
    speed: int
    command: int
    time_left: int
    width: int


def observation_layout(trailers: int, lookahead: int) -> ObservationLayout:
    """The :class:`ObservationLayout` of a train of ``trailers`` with ``lookahead`` points ahead."""
    starts, at = {}, 0
    for name, size in observation_sizes(trailers, lookahead).items():
        starts[name] = at
        at += size
    return ObservationLayout(**starts, width=at)


# how an action becomes a command (the agent step's ``mode``): the action alone at the planned reference
# speed; the built-in controller's proposal plus the action (residual), at the controller's reference speed;
# the action alone at the controller's reference speed (paced: the reference waits as it does for the
# controller)
PLANNED, RESIDUAL, PACED = 0, 1, 2  # compiled into the kernels


@njit(cache=True, inline="always")
def command_of(ref, entries, a_v, a_w, mode, gain_v, gain_w):
    """The proposal of an action under ``mode`` (:data:`PLANNED`, :data:`RESIDUAL` or :data:`PACED`):
    ``(v0, ω0, reference speed)``, the speed NaN for the planned one."""
    if mode == PLANNED:
        return a_v * gain_v, a_w * gain_w, math.nan
    v, w, ref_speed = control_linked(entries, ref)
    if mode == PACED:
        return a_v * gain_v, a_w * gain_w, ref_speed
    return v + a_v * gain_v, w + a_w * gain_w, ref_speed


@njit(cache=True, inline="always")
def actuated(actuator, v0, w0):
    """The speed and yaw rate the plant realises for the command ``(v0, ω0)`` of a period under
    ``actuator`` (:data:`ACT_SPEED` .. :data:`ACT_W`; empty: exactly the command), held over the period:
    the command scaled, the drift added (at rest too), then a discrete first-order lag,
    ``r_k = r_{k−1} + α (u_k − r_{k−1})`` with ``α = 1 − exp(−period / lag)``. The lag's state moves to the
    realised values."""
    if actuator.shape[0] == 0:
        return v0, w0
    v = v0 * actuator[ACT_SPEED]
    w = w0 * actuator[ACT_YAW] + actuator[ACT_BIAS]
    alpha = actuator[ACT_ALPHA]
    if alpha < 1.0:
        v = actuator[ACT_V] + alpha * (v - actuator[ACT_V])
        w = actuator[ACT_W] + alpha * (w - actuator[ACT_W])
    actuator[ACT_V], actuator[ACT_W] = v, w
    return v, w


@njit(cache=True)
def kinematic_agent_step(
    args, entries, wheel, q, angles, world_face, actuator, a_v, a_w, mode, gain_v, gain_w, repeat
):
    """Hold the agent's action over up to ``repeat`` periods of the kinematic plant, observing after each
    (``entries``: the step's parts, :func:`~trailersim.engines.loop.entries_for`). ``actuator`` is the
    episode's actuator error (:func:`actuated`; empty: none): the plant realises another motion than the
    command the loop applied and logged, as a body's drive does.

    Step k must have been observed (its readings and estimates made) before the call; on return the step
    now is observed too, unless the run ended. Returns ``(what, periods, saturated)``: ``what`` is
    :data:`~trailersim.engines.loop.CONTINUE` or how the run ended (``DONE`` at the scenario's end),
    ``periods`` the commands applied (a period that diverged counts), ``saturated`` how many of them the
    safety layer changed.
    """
    lay, lstate, geo = args.layout, args.lstate, args.geometry
    ref = linked.ref_of(args)
    saturated = 0
    start = np.empty_like(q)  # the period's start (the swept check's)
    for p in range(repeat):
        v, w, ref_speed = command_of(ref, entries, a_v, a_w, mode, gain_v, gain_w)
        k = int(lstate[K])
        what, v0, w0 = apply_linked(entries, ref, v, w, ref_speed)
        if what != CONTINUE:
            return what, p, saturated
        saturated += int(args.trace[k, lay.saturated])  # an applied period's row
        start[:] = q
        v0, w0 = actuated(actuator, v0, w0)
        if not kinematic_advance(geo.rear, geo.front, wheel, q, angles, v0, w0, geo.period_s):
            return PLANT_DIVERGED, p + 1, saturated
        what = touched(world_face, geo.rear, geo.front, q, start, v0, w0, geo.period_s)
        if what != CONTINUE:
            return what, p + 1, saturated
        stepped(lstate)
        kinematic_read(q, angles, args.buffers)
        observe_linked(entries, ref)
        if lstate[K] == args.checks.steps:  # the end: its row is logged now, no time passes in it
            v, w, ref_speed = command_of(ref, entries, a_v, a_w, mode, gain_v, gain_w)
            what, v0, w0 = apply_linked(entries, ref, v, w, ref_speed)
            return what, p + 1, saturated
    return CONTINUE, repeat, saturated


@njit(cache=True)
def observation_kernel(args, lookahead, scales, lay, out):
    """The agent's observation of the step now into ``out`` (see ``TrailerTrackingV1Env``), and the true
    hinge error [m], which the reward pays for. ``lay`` is :class:`ObservationLayout`.

    Everything is from the estimates (what a controller sees): the hitch angles, and the tracked point
    and the leading body's heading of the estimated pose; the path is the reference's.
    """
    geo, obs, true = args.geometry, args.obs, args.buffers.true
    n = geo.front.shape[0]
    if out.shape[0] != lay.width or lay.error - lay.hitch != n or lay.speed - lay.ahead != 2 * lookahead.size:
        raise ValueError("the observation buffer does not fit the train")
    pose, phi = args.pose.state.pose, args.hitch.state.phi
    thetas = np.empty(n + 1)
    headings_into(pose[2], phi, thetas)
    hx, hy = point_kernel(geo.rear, geo.front, pose[0], pose[1], thetas, geo.link_m, geo.backward)
    lead = thetas[n] + math.pi if geo.backward else thetas[0]
    for i in range(n):
        out[lay.hitch + i] = phi[i] / scales[HITCH_SCALE]
    psi = obs[REF_PSI]
    cp, sp = math.cos(psi), math.sin(psi)
    dx, dy = hx - obs[REF_X], hy - obs[REF_Y]  # the tracked point from the reference, in the path's frame
    e = lay.error
    out[e], out[e + 1] = (cp * dx + sp * dy) / scales[ERROR_SCALE], (-sp * dx + cp * dy) / scales[ERROR_SCALE]
    rel = lead - psi
    out[lay.heading], out[lay.heading + 1] = math.sin(rel), math.cos(rel)
    j = lay.ahead
    cl, sl = math.cos(lead), math.sin(lead)
    for d in lookahead:  # the path ahead of the reference point, in the tracked point's frame
        px, py, _, _ = evaluate_kernel(args.ref.path, obs[REF_S] + d)
        ex, ey = px - hx, py - hy
        out[j], out[j + 1] = (
            (cl * ex + sl * ey) / scales[AHEAD_SCALE],
            (-sl * ex + cl * ey) / scales[AHEAD_SCALE],
        )
        j += 2
    out[lay.speed] = obs[SPEED_HI] / scales[V_SCALE]
    out[lay.command] = args.lstate[LAST_V0] / scales[V_SCALE]
    out[lay.command + 1] = args.lstate[LAST_W0] / scales[W_SCALE]
    out[lay.time_left] = 1.0 - args.lstate[K] / args.checks.steps
    # the true error, for the reward
    headings_into(true[2], true[3:], thetas)
    tx, ty = point_kernel(geo.rear, geo.front, true[0], true[1], thetas, geo.link_m, geo.backward)
    return hypot(obs[REF_X] - tx, obs[REF_Y] - ty)


@njit(cache=True)
def episodes_list(first):
    """A typed list of the worlds' kernel arguments holding ``first`` (world 0's), for
    :func:`vector_kernel`; made here, compiled and cached, so that no process compiles the typed list's
    own methods (seconds at every fresh process's first reset)."""
    episodes = typed.List()
    episodes.append(first)
    return episodes


@njit(cache=True)
def put_episode(episodes, i, item):
    """World ``i``'s kernel arguments into ``episodes`` (appended when ``i`` is its length), cached as
    :func:`episodes_list` (a process's first autoreset stalled seconds on the list's own setitem)."""
    if i == len(episodes):
        episodes.append(item)
    else:
        episodes[i] = item


@njit(cache=True)
def vector_kernel(
    episodes, actions, active, mode, gain_v, gain_w, repeat, lookahead, scales, lay, out, result
):
    """:func:`kinematic_agent_step` and :func:`observation_kernel` for every active world, in one call.

    ``episodes`` is a typed list of ``(Packed, its entries, wheel, q, angles, world face, actuator error)``,
    one per world
    (the entries: :func:`~trailersim.engines.loop.entries_for`); ``actions`` shape ``(N, 2)``; ``out`` the
    observations ``(N, d)`` laid out by ``lay``; ``result`` rows of the columns :data:`WHAT` ..
    :data:`STEP` (the last command applied and the step now).
    """
    for i in range(len(episodes)):
        if not active[i]:
            continue
        args, entries, wheel, q, angles, world_face, actuator = episodes[i]
        what, periods, saturated = kinematic_agent_step(
            args,
            entries,
            wheel,
            q,
            angles,
            world_face,
            actuator,
            actions[i, 0],
            actions[i, 1],
            mode,
            gain_v,
            gain_w,
            repeat,
        )
        err = observation_kernel(args, lookahead, scales, lay, out[i])
        row, lstate = result[i], args.lstate
        row[WHAT], row[PERIODS], row[SATURATED], row[ERROR] = what, periods, saturated, err
        row[CMD_V0], row[CMD_W0], row[STEP] = lstate[LAST_V0], lstate[LAST_W0], lstate[K]
