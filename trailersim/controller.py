"""VLTM + input map + limits: measurements in, ``(v0, ω0)`` out.

The controller is MuJoCo-free and shared, unchanged, by both engines. Each
control step it:

0. updates its hitch-angle estimate: the chain model predicts ``φ`` from the
   last command, and the potentiometer readings correct the prediction with
   time constant ``hitch_filter_s``. The estimate matters: with raw readings
   a quantised or stuck potentiometer makes the estimated trailer heading turn
   rigidly with the robot, and that estimate, levered over the train's length,
   closes a fast loop of the wrong sign (an odd number of trailers inverts
   ``ω``) that the real chain does not have;
1. reconstructs the controlled point from the measured robot pose and hitch
   angles (backward: the virtual hinge ``L`` behind the last trailer's axle;
   forward: ``L`` ahead of the robot's axle);
2. forms the VLTM velocity ``u = ṡ τ(s) + k (p_d − h)`` (the feedforward
   ``ṡ τ`` can be switched off to reproduce the paper's pure form), turns it
   into the last trailer's ``(v_n, ω_n) = (e·u, −n·u / L)`` and maps that
   through the recursive input map to ``(v0, ω0)`` (forward:
   ``(e·u, +n·u / L)`` on the robot directly);
3. since ``(v0, ω0)`` is linear in ``ṡ`` for fixed measurements, picks the
   fastest reference speed (within the planned cap and acceleration) whose
   commands stay inside the speed limits: the reference slows online;
4. as a last safety layer scales ``(v0, ω0)`` by one common factor (keeping
   the curvature) and rate-limits each.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

from trailersim.geometry import (
    Vehicle,
    chain_velocities,
    controlled_point,
    headings_from_hitch,
    input_map_matrix,
)
from trailersim.paths import Path
from trailersim.reference import Limits, Reference, SpeedProfile


@dataclass(frozen=True, kw_only=True)
class ControllerParams:
    """VLTM settings.

    Attributes:
        backward: drive backward (the last trailer leads) or forward.
        gain: ``k`` [1/s] of the hinge error feedback.
        feedforward: add ``ṗ_d`` to the feedback.
        virtual_link_m: ``L`` [m] from the axle to the controlled point.
        rate_hz: control rate [Hz].
        hitch_filter_s: time constant [s] of the hitch-angle observer's
            correction towards the potentiometers; 0 uses the raw readings.
    """

    backward: bool = True
    gain: float = 1.0
    feedforward: bool = True
    virtual_link_m: float = 0.52
    rate_hz: float = 100.0
    hitch_filter_s: float = 0.3

    @property
    def period_s(self) -> float:
        return 1.0 / self.rate_hz


class Command(NamedTuple):
    """One control step's output and what it was computed from (a tuple: cheap to make every step).

    Attributes:
        v0, w0: robot speed [m/s] and yaw rate [rad/s] to apply.
        ref_x, ref_y: reference point ``p_d`` [m].
        ref_speed: reference speed ``ṡ`` chosen for this period [m/s].
        point_x, point_y: controlled point as estimated from the measurements [m].
        saturated: the safety layer changed the command.
    """

    v0: float
    w0: float
    ref_x: float
    ref_y: float
    ref_speed: float
    point_x: float
    point_y: float
    saturated: bool


def _interval(a: float, b: float, lo: float, hi: float) -> tuple[float, float]:
    """Set of x with ``lo ≤ a x + b ≤ hi`` as an interval (possibly empty: first > second)."""
    if a == 0.0:
        return (-math.inf, math.inf) if lo <= b <= hi else (math.inf, -math.inf)
    x1, x2 = (lo - b) / a, (hi - b) / a
    return (x1, x2) if a > 0 else (x2, x1)


class Controller:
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
        self._prev = (0.0, 0.0)  # the robot starts at rest
        self._alpha = self._dt / (params.hitch_filter_s + self._dt)
        self._phi: list[float] | None = None  # hitch-angle estimate

    def _estimate_hitch(self, phi_meas: Sequence[float]) -> list[float]:
        """Predict ``φ`` with the chain model under the last command, correct towards the readings."""
        if self._phi is None:
            self._phi = list(phi_meas)
            return self._phi
        _, w = chain_velocities(self.vehicle, self._prev[0], self._prev[1], self._phi)
        a, dt = self._alpha, self._dt
        predicted = [p + (w[i] - w[i + 1]) * dt for i, p in enumerate(self._phi)]
        self._phi = [p + a * (m - p) for p, m in zip(predicted, phi_meas, strict=True)]
        return self._phi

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

    def step(self, pose: Sequence[float], phi: Sequence[float]) -> Command:
        """Compute the command for the next control period.

        Args:
            pose: measured robot pose ``(x0, y0, θ0)`` [m, m, rad].
            phi: measured hitch angles ``φ_1..φ_n`` [rad], shape ``(n,)``.
        """
        p, lim, dt = self.params, self.limits, self._dt
        phi = self._estimate_hitch(phi)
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
        v, w = ff[0] * speed + fb[0], ff[1] * speed + fb[1]

        # Safety layer: one common scale for the speed limits, then the rate limits.
        pv, pw = self._prev
        dv, dw = lim.dv_max_mps2 * dt, lim.dw_max_radps2 * dt
        scale = min(
            1.0,
            lim.v_max_mps / abs(v) if v else math.inf,
            lim.w_max_radps / abs(w) if w else math.inf,
        )
        v_cmd = min(max(v * scale, pv - dv), pv + dv)
        w_cmd = min(max(w * scale, pw - dw), pw + dw)
        saturated = abs(v_cmd - v) > 1e-12 or abs(w_cmd - w) > 1e-12
        self._prev = (v_cmd, w_cmd)
        self.reference.advance(speed, dt)
        return Command(
            v0=v_cmd,
            w0=w_cmd,
            ref_x=rx,
            ref_y=ry,
            ref_speed=speed,
            point_x=hx,
            point_y=hy,
            saturated=saturated,
        )
