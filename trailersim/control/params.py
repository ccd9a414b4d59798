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
    """The estimators and their settings.

    Attributes:
        hitch: a built-in hitch estimator's name (``trailersim controllers``), or user code
            (``"package.module:factory"``, ``"file.py:factory"``).
        pose: the same for the pose.
        folder: the folder a ``file.py`` is relative to (the scenario file's).
        params: the chosen built-ins' own keys by dotted name, in the scenario's units
            (``"estimator.hitch_noise_deg"``); their catalogue entries
            (:mod:`trailersim.control.catalogue`) read them.
    """

    hitch: str
    pose: str
    folder: str = "."
    params: Mapping[str, Any] = field(default_factory=dict)
