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
        pot_compliance_s: time constant of the coupler's torsional compliance [s] (0: stiff).
        adc_bits: ADC resolution over the pot's range; 0 disables quantisation.
        pot_range_rad: electrical range of a potentiometer [rad], centred on 0.
        loc_noise_m: localisation position noise std per axis [m].
        loc_heading_noise_rad: localisation heading noise std [rad].
        loc_rate_hz: localisation fix rate [Hz].
        encoder_ticks_per_rev: wheel encoder resolution (0: exact angles).
        encoder_scale_std: std of each driven wheel's odometry scale error (fraction).
        hitch_sensed: which hitches carry a sensor, shape ``(n,)`` (empty: all).
        hitch_range_rad: the hitch sensors' readable range either way [rad] (inf: no limit).
        hitch_range_drop: beyond the range no reading (else the range's edge).
        hitch_dropout_prob: the share of readings missing, in bursts.
        hitch_dropout_burst_s: the bursts' mean length [s].
        hitch_latency_s: how late a reading arrives [s] (whole control periods).
        hitch_rate_hz: readings per second (0: one per control period).
        camera: a rear camera on the robot reads each trailer's yaw (:mod:`trailersim.sensors.camera`).
        camera_fov_deg: its full field of view [deg].
        camera_range_m: the farthest marker it reads [m].
        camera_noise_deg_per_m: the std of a reading per metre of the marker's distance [deg/m].
        camera_rate_hz: frames per second (0: one per control period).
        camera_latency_s: how late a frame is given [s] (whole control periods).
    """

    pot_noise_rad: float
    pot_bias_rad: tuple[float, ...]
    pot_backlash_rad: float
    pot_compliance_s: float
    adc_bits: int
    pot_range_rad: float
    loc_noise_m: float
    loc_heading_noise_rad: float
    loc_rate_hz: float
    encoder_ticks_per_rev: int
    encoder_scale_std: float
    hitch_sensed: tuple[bool, ...] = ()
    hitch_range_rad: float = float("inf")
    hitch_range_drop: bool = False
    hitch_dropout_prob: float = 0.0
    hitch_dropout_burst_s: float = 0.2
    hitch_latency_s: float = 0.0
    hitch_rate_hz: float = 0.0
    camera: bool = False
    camera_fov_deg: float = 120.0
    camera_range_m: float = 20.0
    camera_noise_deg_per_m: float = 0.0
    camera_rate_hz: float = 0.0
    camera_latency_s: float = 0.0
