"""The robot's input limits and the jackknife threshold (the scenario's ``[limits]``)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, kw_only=True)
class Limits:
    """Robot input limits and the jackknife threshold.

    Attributes:
        v_max_mps: bound on ``|v0|`` [m/s].
        w_max_radps: bound on ``|ω0|`` [rad/s].
        dv_max_mps2: bound on ``|dv0/dt|`` [m/s²].
        dw_max_radps2: bound on ``|dω0/dt|`` [rad/s²].
        hitch_max_rad: ``|φ_i|`` beyond it ends a run as a jackknife [rad].
    """

    v_max_mps: float
    w_max_radps: float
    dv_max_mps2: float
    dw_max_radps2: float
    hitch_max_rad: float
