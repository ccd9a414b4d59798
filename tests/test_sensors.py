"""Sensor models against slow, obvious references."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from trailersim.kinematics.drive import unicycle_step, wheel_speeds
from trailersim.sensors.encoders import Encoders
from trailersim.sensors.localisation import Localisation
from trailersim.sensors.potentiometers import Potentiometers

from .conftest import defaults

IDEAL = defaults(**{"vehicle.trailers": 2}).sensors


def SensorParams(**kw):
    """The ideal sensors of a 2-trailer scenario with some settings changed."""
    return replace(IDEAL, **kw)


PERIOD_S = 0.01


def _pots(**kw):
    return Potentiometers(SensorParams(adc_bits=0, **kw), 2, np.random.default_rng(0), PERIOD_S)


def test_backlash_is_a_dead_band_play_operator():
    band = math.radians(2.0)
    pots = _pots(pot_backlash_rad=band)
    xs = np.concatenate([np.linspace(0, 0.1, 50), np.linspace(0.1, 0.05, 50), np.linspace(0.05, 0.2, 50)])
    out, y = [], 0.0
    for x in xs:
        out.append(pots.measure([x, -x])[0])
        # reference: the output moves only when the input is more than half the band away
        if x - y > band / 2:
            y = x - band / 2
        elif y - x > band / 2:
            y = x + band / 2
        assert out[-1] == pytest.approx(y, abs=1e-15)
    assert max(abs(o - x) for o, x in zip(out, xs, strict=True)) == pytest.approx(band / 2)


def test_bias_and_quantisation():
    p = Potentiometers(
        SensorParams(pot_bias_rad=(0.01, -0.02), adc_bits=10, pot_range_rad=2 * math.pi),
        2,
        np.random.default_rng(0),
        PERIOD_S,
    )
    q = 2 * math.pi / 1024
    for x in np.linspace(-1, 1, 101):
        m = p.measure([x, x])
        assert m[0] == pytest.approx(round((x + 0.01) / q) * q, abs=1e-12)
        assert m[1] == pytest.approx(round((x - 0.02) / q) * q, abs=1e-12)


def test_noise_has_the_stated_std_and_is_seeded():
    sigma = math.radians(1.0)
    a = _pots(pot_noise_rad=sigma)
    b = Potentiometers(SensorParams(adc_bits=0, pot_noise_rad=sigma), 2, np.random.default_rng(0), PERIOD_S)
    xa = np.array([a.measure([0.0, 0.0]) for _ in range(20000)])
    xb = np.array([b.measure([0.0, 0.0]) for _ in range(20000)])
    assert np.array_equal(xa, xb)
    assert xa.std() == pytest.approx(sigma, rel=0.03)


def test_unicycle_step_is_exact_against_fine_euler():
    pose = [0.3, -0.1, 0.7]
    for v, w in [(0.1, 0.0), (-0.08, 0.1), (0.05, -0.3)]:
        ref = list(pose)
        h = 1e-5
        for _ in range(round(0.5 / h)):
            ref = [
                ref[0] + h * v * math.cos(ref[2] + 0.5 * h * w),
                ref[1] + h * v * math.sin(ref[2] + 0.5 * h * w),
                ref[2] + h * w,
            ]
        assert unicycle_step(pose, v, w, 0.5) == pytest.approx(ref, abs=1e-9)


def test_compliance_is_a_first_order_lag_of_the_coupler():
    """A kingpin step through stiff backlash-free coupling: the reading approaches it as 1 − exp(−t/τ)."""
    tau = 0.5
    pots = _pots(pot_compliance_s=tau)
    pots.measure([0.0, 0.0])  # at rest at zero
    for k in range(1, 201):
        reading = pots.measure([0.1, -0.1])
        assert reading[0] == pytest.approx(0.1 * (1 - math.exp(-k * PERIOD_S / tau)), rel=1e-12)
        assert reading[1] == pytest.approx(-reading[0], rel=1e-12)


def test_compliance_after_backlash_gives_a_hysteretic_slowly_varying_error():
    """Sweeping the kingpin up and down: the error's sign follows the direction, never the noise."""
    pots = _pots(pot_backlash_rad=math.radians(2.0), pot_compliance_s=0.3)
    xs = np.concatenate([np.linspace(0.0, 0.3, 1000), np.linspace(0.3, 0.0, 1000)])
    err = np.array([pots.measure([x, x])[0] - x for x in xs])
    assert np.all(err[200:1000] < 0) and np.all(
        err[1200:] > 0
    )  # lags behind while rising, ahead while falling
    assert np.max(np.abs(np.diff(err))) < math.radians(0.05)  # slowly varying: no step-to-step jumps


def test_localisation_fixes_at_its_rate_with_the_stated_noise():
    params = SensorParams(loc_noise_m=0.01, loc_rate_hz=10.0)
    loc = Localisation(params, np.random.default_rng(3))
    fixes = [loc.fix(k * 0.01, [1.0, 2.0, 0.3]) for k in range(10000)]
    got = np.array([f for f in fixes if f is not None])
    assert len(got) == 1000  # one fix every 0.1 s over 100 s, the first at t = 0
    assert fixes[0] is not None and all(f is None for f in fixes[1:10])
    assert got[:, 0].std() == pytest.approx(0.01, rel=0.1) and got[:, 0].mean() == pytest.approx(
        1.0, abs=1e-3
    )
    assert np.all(got[:, 2] == 0.3)  # no heading noise declared


def test_ideal_encoders_give_the_commanded_odometry_and_ticks_quantise():
    params = SensorParams()
    enc = Encoders(params, 0.1, 0.5, np.random.default_rng(0))
    left, right = wheel_speeds(0.08, 0.05, 0.1, 0.5)
    assert enc.odometry((0.0, 0.0), 0.01) is None  # nothing counted yet
    v, w = enc.odometry((left * 0.01, right * 0.01), 0.01)
    assert (v, w) == pytest.approx((0.08, 0.05), rel=1e-12)
    coarse = Encoders(SensorParams(encoder_ticks_per_rev=100), 0.1, 0.5, np.random.default_rng(0))
    coarse.odometry((0.0, 0.0), 0.01)
    tick = 2 * math.pi / 100
    v, w = coarse.odometry((1.5 * tick, 2.5 * tick), 0.01)  # counts 1 and 2 ticks
    assert v == pytest.approx(0.5 * 0.1 * 3 * tick / 0.01) and w == pytest.approx(0.1 * tick / 0.01 / 0.5)


def test_encoder_scale_errors_are_drawn_from_the_seed():
    params = SensorParams(encoder_scale_std=0.01)
    a, b = (Encoders(params, 0.1, 0.5, np.random.default_rng(s)) for s in (7, 7))
    for enc in (a, b):
        enc.odometry((0.0, 0.0), 0.01)
    assert a.odometry((1.0, 1.0), 0.01) == b.odometry((1.0, 1.0), 0.01) != pytest.approx((10.0, 0.0))
