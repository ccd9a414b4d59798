"""The control stack of one run: estimators → controller → safety layer, and the framework's reference.

The engine's loop (:mod:`trailersim.engines.loop`) steps the estimators with
the raw measurements and the robot's motion (built-ins in its compiled
kernels, user code through :meth:`ControlStack.estimate_hitch` and
:meth:`ControlStack.estimate_pose`), asks the controller
(:meth:`ControlStack.decide`, or the built-in's compiled kernel), moves the
reference on and passes the command through the safety layer; the stack holds
the components and their state.
"""

from __future__ import annotations

import itertools
import math
import numbers
from typing import Any, NamedTuple

from trailersim.control.protocol import Controller, Estimator, EstimatorObservation, Observation, Proposal
from trailersim.control.safety import SafetyLayer
from trailersim.control.user_code import users_error
from trailersim.kinematics.reference import Reference


class ControllerError(RuntimeError):
    """User code (a controller or an estimator) raised, or returned something else than its protocol
    says: the message says where."""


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
        hitch: hitch-angle estimator: a built-in (:mod:`trailersim.control.estimators.hitch`) or user code
            with ``step(observation)`` (:class:`trailersim.control.protocol.Estimator`).
        pose: pose estimator, the same way.
        controller: any object with ``step(observation)`` (the plug-in protocol).
        safety: the safety layer.
        reference: the framework's moving reference point.
        period_s: control period [s].
        kind: the controller's name, for error messages.
        hitch_kind, pose_kind: the estimators' names, for error messages.
    """

    def __init__(
        self,
        *,
        hitch: Any,
        pose: Any,
        controller: Controller,
        safety: SafetyLayer,
        reference: Reference,
        period_s: float,
        kind: str,
        hitch_kind: str = "",
        pose_kind: str = "",
    ) -> None:
        self.hitch = hitch
        self.pose = pose
        self.controller = controller
        self.safety = safety
        self.reference = reference
        self.period_s = period_s
        self.kind = kind
        self.hitch_kind, self.pose_kind = hitch_kind, pose_kind

    def decide(self, obs: Observation) -> tuple[float, float, float | None]:
        """The controller's ``(v0, w0, ref_speed or None)`` for an observation.

        Raises:
            ControllerError: the controller raised or returned something else than ``(v0, w0)``.
        """
        try:
            out = self.controller.step(obs)
            if isinstance(out, Proposal):
                v, w, ref_speed = out.v0, out.w0, out.ref_speed
            else:
                values = tuple(out)
                if len(values) != 2:
                    raise TypeError(f"expected (v0, w0) or a Proposal, got {len(values)} values")
                (v, w), ref_speed = values, None
            return (
                _real(v, "v0"),
                _real(w, "w0"),
                None if ref_speed is None else _real(ref_speed, "ref_speed"),
            )
        except BaseException as err:  # user code must not end the program, whatever it raises
            if not users_error(err):
                raise
            raise ControllerError(_describe(f"controller {self.kind!r}", obs.t, err)) from err

    def estimate_hitch(self, obs: EstimatorObservation, trailers: int) -> list[float]:
        """A user hitch estimator's ``φ̂_1..φ̂_n`` [rad] (``trailers`` finite numbers).

        Raises:
            ControllerError: it raised or returned something else.
        """
        return _estimate(self.hitch, obs, trailers, f"hitch estimator {self.hitch_kind!r}")

    def estimate_pose(self, obs: EstimatorObservation) -> list[float]:
        """A user pose estimator's ``(x̂0, ŷ0, θ̂0)`` [m, m, rad].

        Raises:
            ControllerError: it raised or returned something else.
        """
        return _estimate(self.pose, obs, 3, f"pose estimator {self.pose_kind!r}")


def _real(value: object, name: str) -> float:
    """``value`` as a float, if it is a real number (not a string, not a complex number)."""
    if not isinstance(value, numbers.Real):
        raise TypeError(f"expected a real number for {name}, got {value!r}")
    return float(value)


def _estimate(estimator: Estimator, obs: EstimatorObservation, count: int, what: str) -> list[float]:
    try:
        values = estimator.step(obs)
        # at most one more value than wanted: an endless iterable is refused, not followed
        out = [_real(x, "an estimate") for x in itertools.islice(values, count + 1)]
        if len(out) != count or not all(map(math.isfinite, out)):
            shown = f"{out!r}" if len(out) <= count else f"more than {count} values"
            raise ValueError(f"expected {count} finite numbers, got {shown}")
        return out
    except BaseException as err:  # user code must not end the program, whatever it raises
        if not users_error(err):
            raise
        raise ControllerError(_describe(what, obs.t, err)) from err


def _describe(what: str, t: float, err: BaseException) -> str:
    frame = err.__traceback__
    where = ""
    while frame is not None:
        where = f" ({frame.tb_frame.f_code.co_filename}:{frame.tb_lineno})"
        frame = frame.tb_next
    return f"{what} failed at t = {t:.2f} s: {type(err).__name__}: {err}{where}"
