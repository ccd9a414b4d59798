"""VLTM with its reference generator: the estimated state in, a proposed ``(v0, ω0)`` out.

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

The hitch angles come from :mod:`trailersim.control.observer`, and the
proposal passes :mod:`trailersim.control.safety` before the plant.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from trailersim.control.params import ControllerParams
from trailersim.kinematics.chain import Vehicle, controlled_point, headings_from_hitch, input_map_matrix
from trailersim.kinematics.limits import Limits
from trailersim.kinematics.paths import Path
from trailersim.kinematics.reference import Reference, SpeedProfile


class Proposal(NamedTuple):
    """One control step's proposal and what it was computed from (a tuple: cheap to make every step).

    Attributes:
        v0, w0: proposed robot speed [m/s] and yaw rate [rad/s], before the safety layer.
        ref_x, ref_y: reference point ``p_d`` [m].
        ref_speed: reference speed ``ṡ`` chosen for this period [m/s].
        point_x, point_y: controlled point as estimated [m].
    """

    v0: float
    w0: float
    ref_x: float
    ref_y: float
    ref_speed: float
    point_x: float
    point_y: float


def _interval(a: float, b: float, lo: float, hi: float) -> tuple[float, float]:
    """Set of x with ``lo ≤ a x + b ≤ hi`` as an interval (possibly empty: first > second)."""
    if a == 0.0:
        return (-math.inf, math.inf) if lo <= b <= hi else (math.inf, -math.inf)
    x1, x2 = (lo - b) / a, (hi - b) / a
    return (x1, x2) if a > 0 else (x2, x1)


class VLTMController:
    """The VLTM controller with its reference generator.

    Args:
        vehicle: link geometry.
        params: VLTM settings.
        limits: input limits.
        path: path of the controlled point.
        profile: the planned speed profile of the reference on ``path``.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        params: ControllerParams,
        limits: Limits,
        path: Path,
        profile: SpeedProfile,
    ) -> None:
        if params.backward:
            vehicle.require_input_map()
        self.vehicle = vehicle
        self.params = params
        self.limits = limits
        self.reference = Reference(path, profile)
        self._dt = params.period_s

    def _velocity_map(self, thetas: Sequence[float], phi: Sequence[float]) -> tuple[float, ...]:
        """The linear map from the controlled point's velocity ``u`` to ``(v0, ω0)``, as ``(a, b, c, d)``."""
        L = self.params.virtual_link_m
        if not self.params.backward:  # (v0, ω0) = (e·u, n·u / L) on the robot
            co, si = math.cos(thetas[0]), math.sin(thetas[0])
            return co, si, -si / L, co / L
        # (v_n, ω_n) = (e·u, −n·u / L) on the last trailer, then the input map
        co, si = math.cos(thetas[-1]), math.sin(thetas[-1])
        a, b, c, d = input_map_matrix(self.vehicle, phi)
        return (a * co + b * si / L, a * si - b * co / L, c * co + d * si / L, c * si - d * co / L)

    def step(self, pose: Sequence[float], phi: Sequence[float]) -> Proposal:
        """Propose the command for the next control period.

        Args:
            pose: estimated robot pose ``(x0, y0, θ0)`` [m, m, rad].
            phi: estimated hitch angles ``φ_1..φ_n`` [rad], shape ``(n,)``.
        """
        p, lim, dt = self.params, self.limits, self._dt
        thetas = headings_from_hitch(pose[2], phi)
        hx, hy = controlled_point(self.vehicle, pose[0], pose[1], thetas, p.virtual_link_m, p.backward)
        rx, ry, psi, _ = self.reference.point()
        a, b, c, d = self._velocity_map(thetas, phi)
        ex, ey = p.gain * (rx - hx), p.gain * (ry - hy)
        fb = (a * ex + b * ey, c * ex + d * ey)
        tx, ty = (math.cos(psi), math.sin(psi)) if p.feedforward else (0.0, 0.0)
        ff = (a * tx + b * ty, c * tx + d * ty)

        # Fastest admissible reference speed: commands ff·ṡ + fb inside the speed limits.
        # (The rate limits are left to the safety layer: sensor noise moves fb from
        # step to step, and no choice of ṡ can undo that.)
        lo, hi = self.reference.speed_bounds(dt)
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
        self.reference.advance(speed, dt)
        return Proposal(ff[0] * speed + fb[0], ff[1] * speed + fb[1], rx, ry, speed, hx, hy)
