"""The control stack of one run: estimators → controller → safety layer, and the framework's reference.

Each control step the engine's loop hands over the raw measurements (the
potentiometer readings, a localisation fix or None, the odometry of the last
period) and the command applied over it: :meth:`ControlStack.observe` updates
the estimators and returns what a controller sees, :meth:`ControlStack.decide`
asks the controller, and :meth:`ControlStack.apply` moves the reference on and
passes the command through the safety layer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple, Protocol

from trailersim.control.protocol import Controller, Observation
from trailersim.control.safety import SafetyLayer
from trailersim.kinematics.reference import Reference


class ControllerError(RuntimeError):
    """The controller raised, or returned something other than ``(v0, w0)``: the message says where."""


class HitchEstimator(Protocol):
    def predict(self, v0: float, w0: float, dt: float) -> None: ...
    def update(self, readings: Sequence[float]) -> list[float]: ...


class PoseEstimator(Protocol):
    def predict(self, odometry: tuple[float, float] | None, dt: float) -> None: ...
    def update(self, fix: Sequence[float] | None) -> list[float]: ...


class StepRecord(NamedTuple):
    """One control step of the stack (a tuple: cheap to make every step).

    Attributes:
        ref_x, ref_y: the reference point ``p_d`` [m].
        ref_speed: the reference speed chosen for this period [m/s].
        pose: the pose estimate ``(x0, y0, θ0)``.
        hitch: the hitch-angle estimate ``φ̂_1..φ̂_n`` [rad].
        v0, w0: the command, after the safety layer [m/s, rad/s].
        saturated, speed_limited, rate_limited: what the safety layer did.
    """

    ref_x: float
    ref_y: float
    ref_speed: float
    pose: list[float]
    hitch: list[float]
    v0: float
    w0: float
    saturated: bool
    speed_limited: bool
    rate_limited: bool


class ControlStack:
    """Estimators, a controller, the safety layer and the reference point, stepped together.

    Args:
        hitch: hitch-angle estimator.
        pose: pose estimator.
        controller: any object with ``step(observation)`` (the plug-in protocol).
        safety: the safety layer.
        reference: the framework's moving reference point.
        period_s: control period [s].
        kind: the controller's name, for error messages.
    """

    def __init__(
        self,
        *,
        hitch: HitchEstimator,
        pose: PoseEstimator,
        controller: Controller,
        safety: SafetyLayer,
        reference: Reference,
        period_s: float,
        kind: str,
    ) -> None:
        self.hitch = hitch
        self.pose = pose
        self.controller = controller
        self.safety = safety
        self.reference = reference
        self.period_s = period_s
        self.kind = kind

    def observe(
        self,
        t: float,
        readings: Sequence[float],
        fix: Sequence[float] | None,
        odometry: tuple[float, float] | None,
        applied: tuple[float, float],
    ) -> Observation:
        """Update the estimators with this step's measurements; what a controller sees now.

        Args:
            t: time [s].
            readings: potentiometer readings ``φ_1..φ_n`` [rad].
            fix: a localisation fix ``(x0, y0, θ0)``, or None between fixes.
            odometry: ``(v0, ω0)`` measured over the last period, or None (at the start).
            applied: the command applied over the last period.
        """
        dt = self.period_s
        self.hitch.predict(applied[0], applied[1], dt)
        phi = self.hitch.update(readings)
        self.pose.predict(odometry, dt)
        pose = self.pose.update(fix)
        ref = self.reference
        return Observation(t, pose, phi, list(readings), ref.point(), ref.s, ref.speed_bounds(dt))

    def decide(self, obs: Observation) -> tuple[float, float, float | None]:
        """The controller's ``(v0, w0, ref_speed or None)`` for an observation.

        Raises:
            ControllerError: the controller raised or returned something else than ``(v0, w0)``.
        """
        try:
            out = self.controller.step(obs)
            return float(out[0]), float(out[1]), getattr(out, "ref_speed", None)
        except Exception as err:
            raise ControllerError(_describe(self.kind, obs.t, err)) from err

    def apply(self, obs: Observation, v: float, w: float, ref_speed: float | None = None) -> StepRecord:
        """Move the reference on and pass ``(v [m/s], w [rad/s])`` through the safety layer."""
        lo, hi = obs.ref_speed_bounds
        speed = hi if ref_speed is None or not math.isfinite(ref_speed) else min(max(ref_speed, lo), hi)
        self.reference.advance(speed, self.period_s)
        cmd = self.safety.apply(v, w)
        return StepRecord(obs.ref[0], obs.ref[1], speed, obs.pose, obs.hitch, *cmd)


def _describe(kind: str, t: float, err: Exception) -> str:
    frame = err.__traceback__
    where = ""
    while frame is not None:
        where = f" ({frame.tb_frame.f_code.co_filename}:{frame.tb_lineno})"
        frame = frame.tb_next
    return f"controller {kind!r} failed at t = {t:.2f} s: {type(err).__name__}: {err}{where}"
