"""The plug-in protocols: what a controller (or an estimator) is given once, and what it sees each step.

A controller is made by a factory, ``factory(context) -> controller``, and has
``step(observation) -> (v0, w0)`` [m/s, rad/s]. Whatever it returns passes the
same safety layer (speed scaling, rate limits) before the plant. The built-in
controllers are listed by ``trailersim controllers``; a user's is named in the
scenario as ``[controller] kind = "package.module:factory"``.

A controller may also return a :class:`Proposal`, whose ``ref_speed`` sets how
fast the framework's reference point moves on over the next period (within
``observation.ref_speed_bounds``); a plain ``(v0, w0)`` leaves it at the
planned speed (the upper bound).

An estimator of user code (``[estimator] hitch = "file.py:make"``, or ``pose``)
is made by the same kind of factory, ``factory(context)``, and has
``step(observation) -> estimate`` (:class:`Estimator`,
:class:`EstimatorObservation`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

from trailersim.kinematics.chain import Vehicle
from trailersim.kinematics.limits import Limits
from trailersim.kinematics.paths import Path
from trailersim.kinematics.reference import SpeedProfile
from trailersim.world.records import Footprint


@dataclass(frozen=True, kw_only=True)
class Context:
    """What a controller factory is given.

    Attributes:
        vehicle: link geometry: ``trailers``, ``hitch_front_m`` (F_1..F_n), ``hitch_rear_m`` (R_0..R_n).
        limits: the input limits (the safety layer enforces them anyway).
        path: the reference path, arc-length parametrised: ``path.evaluate(s) -> (x, y, heading,
            curvature)``, ``path.length``, ``path.closed``.
        profile: the planned cap on the reference speed along the path (``profile.cap(s)``).
        period_s: control period [s].
        backward: the last trailer leads (True) or the robot (False).
        point_link_m: the tracked point lies this far behind the last trailer's axle
            (backward; forward: ahead of the robot's axle) [m].
        params: the scenario's ``[controller]`` keys other than the framework's
            (``kind``, ``direction``, ``rate_hz``, ``virtual_link_m``).
        footprints: each body's rectangle on its axle, robot first (where a rear camera and the trailers'
            markers sit); empty when not given.
    """

    vehicle: Vehicle
    limits: Limits
    path: Path
    profile: SpeedProfile
    period_s: float
    backward: bool
    point_link_m: float
    params: Mapping[str, Any]
    footprints: tuple[Footprint, ...] = ()


class Observation(NamedTuple):
    """What a controller sees at one control step (estimates, raw readings, the reference).

    Attributes:
        t: time [s].
        pose: estimated robot pose ``(x0, y0, θ0)`` [m, m, rad].
        hitch: estimated hitch angles ``φ_1..φ_n`` [rad].
        hitch_meas: raw potentiometer readings ``φ_1..φ_n`` [rad].
        ref: the framework's reference point now: ``(x, y, heading, curvature)`` [m, m, rad, 1/m].
        ref_s: its arc length along the path [m].
        ref_speed_bounds: the reference speeds ``(lo, hi)`` [m/s] admissible for the next period.
    """

    t: float
    pose: tuple[float, float, float]
    hitch: list[float]
    hitch_meas: list[float]
    ref: tuple[float, float, float, float]
    ref_s: float
    ref_speed_bounds: tuple[float, float]


class EstimatorObservation(NamedTuple):
    """What an estimator of user code sees at one control step (``[estimator] hitch`` or ``pose``).

    Attributes:
        t: time [s].
        hitch_meas: the potentiometer readings ``φ_1..φ_n`` [rad] (NaN: none this period).
        fix: the localisation fix ``(x0, y0, θ0)`` [m, m, rad] that arrived at this step, or None.
        odometry: the wheel odometry ``(v0, ω0)`` [m/s, rad/s] over the last period (None at ``t = 0``).
        camera_meas: a rear camera's readings of each trailer's yaw relative to the robot,
            ``ψ_i = φ_1 + … + φ_i`` [rad] (NaN: not seen, or no frame this period); None without a camera.
    """

    t: float
    hitch_meas: list[float]
    fix: tuple[float, float, float] | None
    odometry: tuple[float, float] | None
    camera_meas: list[float] | None = None


class Estimator(Protocol):
    """Anything with this ``step``: a hitch estimator returns ``φ̂_1..φ̂_n`` [rad], a pose estimator
    ``(x̂0, ŷ0, θ̂0)`` [m, m, rad]; what it returns is what the controller sees."""

    def step(self, observation: EstimatorObservation) -> Sequence[float]:
        """The estimate at this step."""


class Proposal(NamedTuple):
    """A controller's answer: the command and, optionally, the reference speed for the next period.

    Attributes:
        v0, w0: robot speed [m/s] and yaw rate [rad/s], before the safety layer.
        ref_speed: reference speed ``ṡ`` [m/s] for the next period (None: the planned one).
    """

    v0: float
    w0: float
    ref_speed: float | None = None


class Controller(Protocol):
    """Anything with this ``step``."""

    def step(self, observation: Observation) -> tuple[float, float] | Proposal:
        """The command for the next control period."""
