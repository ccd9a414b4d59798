"""Sensor error settings (the scenario's ``[sensors]`` table, converted to radians)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, kw_only=True)
class SensorParams:
    """Sensor error settings.

    Attributes:
        pot_noise_rad: white noise std of each potentiometer [rad].
        pot_bias_rad: constant bias per potentiometer [rad], shape ``(n,)``.
        pot_backlash_rad: dead band of the flexible coupler [rad] (full width).
        adc_bits: ADC resolution over the pot's range; 0 disables quantisation.
        pot_range_rad: electrical range of a potentiometer [rad], centred on 0.
        loc_noise_m: localisation position noise std per axis [m].
        loc_heading_noise_rad: localisation heading noise std [rad].
        loc_rate_hz: localisation fix rate [Hz].
        loc_dead_reckoning: between fixes, propagate the estimate with the
            applied command (True) or hold the last fix (False).
    """

    pot_noise_rad: float
    pot_bias_rad: tuple[float, ...]
    pot_backlash_rad: float
    adc_bits: int
    pot_range_rad: float
    loc_noise_m: float
    loc_heading_noise_rad: float
    loc_rate_hz: float
    loc_dead_reckoning: bool
