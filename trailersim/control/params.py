"""Settings of the control stack (the scenario's ``[controller]`` and ``[estimator]`` tables)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True, kw_only=True)
class ControllerParams:
    """The controller and the control loop.

    Attributes:
        kind: a built-in controller's name, ``"package.module:factory"`` or ``"file.py:factory"``.
        folder: the folder a ``file.py`` kind is relative to (the scenario file's).
        backward: drive backward (the last trailer leads) or forward.
        virtual_link_m: ``L`` [m] from the leading axle to the tracked point.
        rate_hz: control rate [Hz].
        params: the kind's own keys (VLTM: ``gain`` [1/s], ``feedforward``).
    """

    kind: str
    folder: str
    backward: bool
    virtual_link_m: float
    rate_hz: float
    params: Mapping[str, Any] = field(default_factory=dict)

    @property
    def period_s(self) -> float:
        """Control period [s]."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True, kw_only=True)
class EstimatorParams:
    """The estimators and their settings (angles in radians).

    Attributes:
        hitch: ``"raw"``, ``"observer"`` or ``"kalman"``.
        pose: ``"raw"``, ``"dead_reckoning"`` or ``"ekf"``.
        hitch_filter_s: observer time constant [s].
        hitch_noise_rad, hitch_process_radps, bias_prior_rad, bias_walk_radps, hitch_compliance_s,
            hitch_backlash_rad: the hitch Kalman filter's model of the readings [rad, rad/√s, s, rad].
        fix_noise_m, fix_heading_noise_rad, odometry_v_mps, odometry_w_radps, odometry_scale_std,
            odometry_scale_walk: the pose EKF's noise model.
    """

    hitch: str
    pose: str
    hitch_filter_s: float | None = None
    hitch_noise_rad: float | None = None
    hitch_process_radps: float | None = None
    bias_prior_rad: float | None = None
    bias_walk_radps: float | None = None
    hitch_compliance_s: float | None = None
    hitch_backlash_rad: float | None = None
    fix_noise_m: float | None = None
    fix_heading_noise_rad: float | None = None
    odometry_v_mps: float | None = None
    odometry_w_radps: float | None = None
    odometry_scale_std: float | None = None
    odometry_scale_walk: float | None = None
