"""Speed profile planning: caps from the steady state, reachability, feasibility."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from trailersim.kinematics import paths
from trailersim.kinematics.chain import Vehicle
from trailersim.kinematics.reference import PLAN_MARGIN, plan_speed_profile

from .conftest import defaults

LIMITS = defaults().limits

PSR2 = Vehicle.uniform(3)


def _plan(path, limits=None, speed=0.05, vehicle=PSR2):
    limits = limits or LIMITS
    return plan_speed_profile(path, vehicle, limits, nominal_speed_mps=speed, link_m=0.52, backward=True)


def test_nominal_inputs_of_the_plan_stay_inside_the_limits():
    limits = replace(LIMITS, v_max_mps=0.04, w_max_radps=0.02)
    circle = paths.circle([0, 0], 2.0, True, 0.0)
    prof = _plan(circle, limits, speed=0.5)
    # hinge circle of radius 2: axle radius r = sqrt(4 - R²), |v0| = ṡ r / 2, |ω0| = ṡ / 2
    r = math.sqrt(4.0 - 0.52**2)
    expected = min(PLAN_MARGIN * 0.04 * 2.0 / r, PLAN_MARGIN * 0.02 * 2.0)
    assert prof.speed_mps == pytest.approx(np.full_like(prof.speed_mps, expected))


def test_open_path_ends_at_rest_and_every_cap_is_reachable_by_braking():
    prof = _plan(paths.line([0, 0], 0.0, 3.0), speed=0.1)
    assert prof.speed_mps[-1] == 0.0
    decel = np.diff(prof.speed_mps**2) / (2 * np.diff(prof.s_m))
    assert np.all(decel >= -prof.accel_mps2 * (1 + 1e-9))


def test_curvature_jumps_slow_the_reference_when_the_rate_limit_would_bind():
    """At a jump Δκ the cap is sqrt(margin · dω_max · ℓ / Δκ), ℓ the shortest link; mid-leg: nominal."""
    r, dw = 2.0, 0.002
    square = paths.polyline([[0, 0], [20, 0], [20, -20], [0, -20]], r, closed=True)
    prof = _plan(square, replace(LIMITS, dw_max_radps2=dw), speed=0.05)
    s_break = 20.0 - r  # first leg ends where the first corner's arc begins
    assert prof.cap(s_break) == pytest.approx(math.sqrt(PLAN_MARGIN * dw * 0.52 / (1 / r)))
    assert prof.cap(s_break / 2) == pytest.approx(0.05)


def test_a_circle_tighter_than_the_hitch_limit_is_reported_infeasible():
    tight = _plan(paths.circle([0, 0], 0.8, True, 0.0), replace(LIMITS, hitch_max_rad=1.2))
    assert not tight.feasible
    assert "hitch" in tight.reason or "tighter" in tight.reason
    assert _plan(paths.circle([0, 0], 2.0, True, 0.0)).feasible
