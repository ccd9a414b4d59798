"""Sensor models against slow, obvious references."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from trailersim.kinematics.drive import unicycle_step
from trailersim.sensors.localisation import Localisation
from trailersim.sensors.potentiometers import Potentiometers

from .conftest import defaults

IDEAL = defaults(**{"vehicle.trailers": 2}).sensors


def SensorParams(**kw):
    """The ideal sensors of a 2-trailer scenario with some settings changed."""
    return replace(IDEAL, **kw)


def _pots(**kw):
    return Potentiometers(SensorParams(adc_bits=0, **kw), 2, np.random.default_rng(0))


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
    )
    q = 2 * math.pi / 1024
    for x in np.linspace(-1, 1, 101):
        m = p.measure([x, x])
        assert m[0] == pytest.approx(round((x + 0.01) / q) * q, abs=1e-12)
        assert m[1] == pytest.approx(round((x - 0.02) / q) * q, abs=1e-12)


def test_noise_has_the_stated_std_and_is_seeded():
    sigma = math.radians(1.0)
    a = _pots(pot_noise_rad=sigma)
    b = Potentiometers(SensorParams(adc_bits=0, pot_noise_rad=sigma), 2, np.random.default_rng(0))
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


def test_localisation_fixes_at_its_rate_and_dead_reckons_between():
    params = SensorParams(loc_noise_m=0.01, loc_rate_hz=10.0)
    loc = Localisation(params, np.random.default_rng(3))
    dt, cmd = 0.01, (0.1, 0.05)
    truth = [0.0, 0.0, 0.0]
    fixes = 0
    est_prev = None
    for k in range(100):
        est = loc.measure(k * dt, truth, cmd, dt)
        if est_prev is not None:
            predicted = unicycle_step(est_prev, *cmd, dt)
            if est != pytest.approx(predicted, abs=1e-12):
                fixes += 1
        else:
            fixes += 1
        est_prev = est
        truth = unicycle_step(truth, *cmd, dt)
    assert fixes == 10  # one fix every 0.1 s over 1 s
    held = Localisation(SensorParams(loc_rate_hz=10.0, loc_dead_reckoning=False), np.random.default_rng(0))
    first = held.measure(0.0, [1.0, 2.0, 0.3], cmd, dt)
    assert held.measure(0.05, [5.0, 5.0, 1.0], cmd, dt) == first
