"""Settings of the control stack (the scenario's ``[controller]`` table)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, kw_only=True)
class ControllerParams:
    """VLTM and control-loop settings.

    Attributes:
        backward: drive backward (the last trailer leads) or forward.
        gain: ``k`` [1/s] of the hinge error feedback.
        feedforward: add ``ṗ_d`` to the feedback.
        virtual_link_m: ``L`` [m] from the axle to the controlled point.
        rate_hz: control rate [Hz].
        hitch_filter_s: time constant [s] of the hitch-angle observer's
            correction towards the potentiometers; 0 uses the raw readings.
    """

    backward: bool
    gain: float
    feedforward: bool
    virtual_link_m: float
    rate_hz: float
    hitch_filter_s: float

    @property
    def period_s(self) -> float:
        """Control period [s]."""
        return 1.0 / self.rate_hz
