"""VLTM with its online reference speed: the estimated state in, a proposed ``(v0, ω0)`` out.

The controller is MuJoCo-free and shared, unchanged, by both engines. Each
control step it:

1. reconstructs the controlled point from the estimated robot pose and hitch
   angles (backward: the virtual hinge ``L`` behind the last trailer's axle;
   forward: ``L`` ahead of the robot's axle);
2. forms the VLTM velocity ``u = ṡ τ(s) + k (p_d − h)`` (the feedforward
   ``ṡ τ`` can be switched off to reproduce the paper's pure form), turns it
   into the last trailer's ``(v_n, ω_n) = (e·u, −n·u / L)`` and maps that
   through the recursive input map to ``(v0, ω0)`` (forward:
   ``(e·u, +n·u / L)`` on the robot directly);
3. since ``(v0, ω0)`` is linear in ``ṡ`` for fixed estimates, picks the
   fastest reference speed (within the planned cap and acceleration) whose
   commands stay inside the speed limits: the reference slows online.

It is a controller of the plug-in protocol (:mod:`trailersim.control.protocol`)
like any other: the estimates come from the estimators, and the proposal
passes the safety layer before the plant.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from trailersim.control.protocol import Context, Observation, Proposal
from trailersim.keys import Key
from trailersim.kinematics.chain import Vehicle, headings_into, input_map_kernel, point_kernel
from trailersim.kinematics.limits import Limits


@njit(cache=True, inline="always")
def interval(a, b, lo, hi):
    """Set of x with ``lo ≤ a x + b ≤ hi`` as an interval (possibly empty: first > second)."""
    if a == 0.0:
        return (-math.inf, math.inf) if lo <= b <= hi else (math.inf, -math.inf)
    x1, x2 = (lo - b) / a, (hi - b) / a
    return (x1, x2) if a > 0 else (x2, x1)


class VLTMFace(NamedTuple):
    """:class:`VLTMController`'s compiled settings.

    Attributes:
        link_m: ``L`` [m], from the leading axle to the controlled point.
        gain: ``k`` [1/s].
        feedforward: add ``ṗ_d``.
        backward: the last trailer leads.
        v_max, w_max: the speed limits the reference speed keeps the commands in [m/s, rad/s].
    """

    link_m: float
    gain: float
    feedforward: bool
    backward: bool
    v_max: float
    w_max: float


def idle_face() -> VLTMFace:
    """The face the compiled loop carries while another controller is chosen (never read)."""
    return VLTMFace(0.0, 0.0, False, False, 0.0, 0.0)


@njit(cache=True, inline="always")
def vltm_kernel(face, rear, front, pose, phi, rx, ry, psi, lo, hi):
    """One VLTM step (see :meth:`VLTMController.step`): ``(v0, ω0, ref_speed)``.

    ``face`` is :class:`VLTMFace`; ``pose`` (shape ``(3,)``) and ``phi`` (shape ``(n,)``) the
    estimates; ``(rx, ry, psi)`` the reference point and heading; ``(lo, hi)`` the reference speeds
    allowed.
    """
    L, gain, feedforward, backward = face.link_m, face.gain, face.feedforward, face.backward
    v_max, w_max = face.v_max, face.w_max
    n = phi.shape[0]
    thetas = np.empty(n + 1)
    headings_into(pose[2], phi, thetas)
    hx, hy = point_kernel(rear, front, pose[0], pose[1], thetas, L, backward)
    # the linear map from the controlled point's velocity u to (v0, ω0), as (a, b, c, d)
    if not backward:  # (v0, ω0) = (e·u, n·u / L) on the robot
        co, si = math.cos(thetas[0]), math.sin(thetas[0])
        a, b, c, d = co, si, -si / L, co / L
    else:  # (v_n, ω_n) = (e·u, −n·u / L) on the last trailer, then the input map
        co, si = math.cos(thetas[n]), math.sin(thetas[n])
        a0, b0, c0, d0 = input_map_kernel(rear, front, phi)
        a, b, c, d = (
            a0 * co + b0 * si / L,
            a0 * si - b0 * co / L,
            c0 * co + d0 * si / L,
            c0 * si - d0 * co / L,
        )
    ex, ey = gain * (rx - hx), gain * (ry - hy)
    fb0, fb1 = a * ex + b * ey, c * ex + d * ey
    tx, ty = (math.cos(psi), math.sin(psi)) if feedforward else (0.0, 0.0)
    ff0, ff1 = a * tx + b * ty, c * tx + d * ty

    # Fastest admissible reference speed: commands ff·ṡ + fb inside the speed limits.
    # (The rate limits are left to the safety layer: sensor noise moves fb from
    # step to step, and no choice of ṡ can undo that.)
    f_lo, f_hi = lo, hi
    i_lo, i_hi = interval(ff0, fb0, -v_max, v_max)
    f_lo, f_hi = max(f_lo, i_lo), min(f_hi, i_hi)
    i_lo, i_hi = interval(ff1, fb1, -w_max, w_max)
    f_lo, f_hi = max(f_lo, i_lo), min(f_hi, i_hi)
    if f_lo <= f_hi:
        speed = f_hi
    elif f_lo > hi:  # only a faster reference would do: as fast as allowed
        speed = hi
    else:  # no speed would do: as slow as allowed, the safety layer scales
        speed = lo
    return ff0 * speed + fb0, ff1 * speed + fb1, speed


class VLTMController:
    """The VLTM controller; it governs the reference speed.

    Args:
        vehicle: link geometry.
        limits: input limits (the online reference speed keeps the commands inside the speed limits).
        backward: the last trailer leads.
        link_m: ``L`` [m], from the leading axle to the controlled point.
        gain: ``k`` [1/s] of the hinge error feedback.
        feedforward: add ``ṗ_d`` to the feedback.

    Attributes:
        face: the compiled settings (:class:`VLTMFace`).
    """

    def __init__(
        self,
        vehicle: Vehicle,
        limits: Limits,
        *,
        backward: bool,
        link_m: float,
        gain: float,
        feedforward: bool,
    ) -> None:
        if backward:
            vehicle.require_input_map()
        self.vehicle = vehicle
        self.limits = limits
        self.backward = backward
        self.link_m = link_m
        self.gain = gain
        self.feedforward = feedforward
        self.face = VLTMFace(
            float(link_m),
            float(gain),
            bool(feedforward),
            bool(backward),
            limits.v_max_mps,
            limits.w_max_radps,
        )

    def step(self, obs: Observation) -> Proposal:
        """The proposal for the next control period, with the reference speed chosen for it."""
        rx, ry, psi, _ = obs.ref
        lo, hi = obs.ref_speed_bounds
        v = self.vehicle
        return Proposal(
            *vltm_kernel(
                self.face,
                v.rear,
                v.front,
                np.asarray(obs.pose, dtype=float),
                np.asarray(obs.hitch, dtype=float),
                float(rx),
                float(ry),
                float(psi),
                float(lo),
                float(hi),
            )
        )


def make(context: Context) -> VLTMController:
    """The factory of ``kind = "vltm"`` (keys ``gain``, ``feedforward``)."""
    p = context.params
    return VLTMController(
        context.vehicle,
        context.limits,
        backward=context.backward,
        link_m=context.point_link_m,
        gain=p["gain"],
        feedforward=p["feedforward"],
    )


# -- the scenario keys it owns (the catalogue, trailersim.choices.catalogue, lists them) ----------------


GAIN = Key(
    name="controller.gain",
    type="number",
    doc="k of the hinge error feedback",
    default=1.0,
    unit="1/s",
    gt=0.0,
    le=1000.0,
)
FEEDFORWARD = Key(
    name="controller.feedforward",
    type="boolean",
    doc="add the reference velocity ṗ_d to the feedback (false: the paper's pure form)",
    default=True,
)
