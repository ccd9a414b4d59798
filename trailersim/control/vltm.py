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
from collections.abc import Sequence

from trailersim.control.protocol import Context, Observation, Proposal
from trailersim.kinematics.chain import Vehicle, controlled_point, headings_from_hitch, input_map_matrix
from trailersim.kinematics.limits import Limits


def _interval(a: float, b: float, lo: float, hi: float) -> tuple[float, float]:
    """Set of x with ``lo ≤ a x + b ≤ hi`` as an interval (possibly empty: first > second)."""
    if a == 0.0:
        return (-math.inf, math.inf) if lo <= b <= hi else (math.inf, -math.inf)
    x1, x2 = (lo - b) / a, (hi - b) / a
    return (x1, x2) if a > 0 else (x2, x1)


class VLTMController:
    """The VLTM controller; it governs the reference speed.

    Args:
        vehicle: link geometry.
        limits: input limits (the online reference speed keeps the commands inside the speed limits).
        backward: the last trailer leads.
        link_m: ``L`` [m], from the leading axle to the controlled point.
        gain: ``k`` [1/s] of the hinge error feedback.
        feedforward: add ``ṗ_d`` to the feedback.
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

    def _velocity_map(self, thetas: Sequence[float], phi: Sequence[float]) -> tuple[float, ...]:
        """The linear map from the controlled point's velocity ``u`` to ``(v0, ω0)``, as ``(a, b, c, d)``."""
        L = self.link_m
        if not self.backward:  # (v0, ω0) = (e·u, n·u / L) on the robot
            co, si = math.cos(thetas[0]), math.sin(thetas[0])
            return co, si, -si / L, co / L
        # (v_n, ω_n) = (e·u, −n·u / L) on the last trailer, then the input map
        co, si = math.cos(thetas[-1]), math.sin(thetas[-1])
        a, b, c, d = input_map_matrix(self.vehicle, phi)
        return (a * co + b * si / L, a * si - b * co / L, c * co + d * si / L, c * si - d * co / L)

    def step(self, obs: Observation) -> Proposal:
        """The proposal for the next control period, with the reference speed chosen for it."""
        lim = self.limits
        pose, phi = obs.pose, obs.hitch
        thetas = headings_from_hitch(pose[2], phi)
        hx, hy = controlled_point(self.vehicle, pose[0], pose[1], thetas, self.link_m, self.backward)
        rx, ry, psi, _ = obs.ref
        a, b, c, d = self._velocity_map(thetas, phi)
        ex, ey = self.gain * (rx - hx), self.gain * (ry - hy)
        fb = (a * ex + b * ey, c * ex + d * ey)
        tx, ty = (math.cos(psi), math.sin(psi)) if self.feedforward else (0.0, 0.0)
        ff = (a * tx + b * ty, c * tx + d * ty)

        # Fastest admissible reference speed: commands ff·ṡ + fb inside the speed limits.
        # (The rate limits are left to the safety layer: sensor noise moves fb from
        # step to step, and no choice of ṡ can undo that.)
        lo, hi = obs.ref_speed_bounds
        f_lo, f_hi = lo, hi
        for a, b, bound in ((ff[0], fb[0], lim.v_max_mps), (ff[1], fb[1], lim.w_max_radps)):
            i_lo, i_hi = _interval(a, b, -bound, bound)
            f_lo, f_hi = max(f_lo, i_lo), min(f_hi, i_hi)
        if f_lo <= f_hi:
            speed = f_hi
        elif f_lo > hi:  # only a faster reference would do: as fast as allowed
            speed = hi
        else:  # no speed would do: as slow as allowed, the safety layer scales
            speed = lo
        return Proposal(ff[0] * speed + fb[0], ff[1] * speed + fb[1], speed)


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
