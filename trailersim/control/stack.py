"""The control stack of one run: estimators → controller → safety layer, and the framework's reference.

The engine's loop (:mod:`trailersim.engines.loop`) steps the estimators with
the raw measurements and the applied command, asks the controller
(:meth:`ControlStack.decide`, or the controller's compiled kernel), moves the
reference on and passes the command through the safety layer; the stack holds
the components and their state.
"""

from __future__ import annotations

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


def _describe(kind: str, t: float, err: Exception) -> str:
    frame = err.__traceback__
    where = ""
    while frame is not None:
        where = f" ({frame.tb_frame.f_code.co_filename}:{frame.tb_lineno})"
        frame = frame.tb_next
    return f"controller {kind!r} failed at t = {t:.2f} s: {type(err).__name__}: {err}{where}"
