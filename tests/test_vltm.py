"""VLTM + input map: the proposed inputs move the hinge at exactly the VLTM velocity u."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trailersim.control.protocol import Observation
from trailersim.control.safety import SafetyLayer
from trailersim.control.vltm import VLTMController
from trailersim.engines.kinematic import integrate
from trailersim.kinematics import paths
from trailersim.kinematics.chain import Vehicle, controlled_point, headings_from_hitch
from trailersim.kinematics.limits import Limits

from .conftest import defaults

BIG = Limits(v_max_mps=100.0, w_max_radps=100.0, dv_max_mps2=1e6, dw_max_radps2=1e6, hitch_max_rad=1.2)


def _controller(vehicle, backward, gain=1.0, feedforward=True, link=0.5):
    path = paths.line([0.0, 0.0], 0.3, 50.0)
    ctl = VLTMController(vehicle, BIG, backward=backward, link_m=link, gain=gain, feedforward=feedforward)
    return ctl, path


def _observe(path, pose, phi, s=0.0, bounds=(0.0, 0.05)):
    return Observation(0.0, pose, list(phi), list(phi), path.evaluate(s), s, bounds)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 4),
    st.lists(st.floats(-0.6, 0.6), min_size=4, max_size=4),
    st.floats(-0.3, 0.3),
    st.floats(-0.3, 0.3),
    st.booleans(),
)
def test_hinge_moves_with_the_vltm_velocity(n, phi, dx, dy, backward):
    """ḣ = u = k (p_d − h) (feedback only): check by integrating the chain a little."""
    vehicle = Vehicle(hitch_rear_m=tuple(0.4 + 0.1 * i for i in range(n + 1)), hitch_front_m=(0.5,) * n)
    ctl, path = _controller(vehicle, backward, gain=2.0, feedforward=False)
    x, y, psi, _ = path.evaluate(0.0)
    thetas = headings_from_hitch(psi + (math.pi if backward else 0.0), phi[:n])
    hx, hy = x + dx, y + dy  # put the controlled point off the reference by (dx, dy)
    h0 = controlled_point(vehicle, 0.0, 0.0, thetas, 0.5, backward)
    x0, y0 = hx - h0[0], hy - h0[1]
    cmd = ctl.step(_observe(path, (x0, y0, thetas[0]), phi[:n]))
    assert not SafetyLayer(BIG, 0.01).apply(cmd.v0, cmd.w0).saturated  # BIG limits never bind
    dt = 1e-4
    q = integrate(vehicle, [x0, y0, *thetas], cmd.v0, cmd.w0, dt)
    h1 = controlled_point(vehicle, q[0], q[1], q[2:], 0.5, backward)
    ux, uy = 2.0 * (x - hx), 2.0 * (y - hy)
    assert (h1[0] - hx) / dt == pytest.approx(ux, abs=1e-3 + 1e-3 * abs(ux))
    assert (h1[1] - hy) / dt == pytest.approx(uy, abs=1e-3 + 1e-3 * abs(uy))


def test_commands_respect_limits_from_rest():
    """From rest, far off the path: the safety layer keeps speed and rate limits."""
    sc = defaults(**{"path.kind": "line", "path.length_m": 10.0})
    vehicle, limits = sc.vehicle, sc.limits
    ctl = VLTMController(vehicle, limits, backward=True, link_m=0.52, gain=1.0, feedforward=True)
    safety = SafetyLayer(limits, sc.controller.period_s)
    prev = (0.0, 0.0)
    for _ in range(50):
        prop = ctl.step(_observe(sc.path, (3.0, 2.0, math.pi), [0.0, 0.0, 0.0]))
        cmd = safety.apply(prop.v0, prop.w0)
        assert abs(cmd.v0) <= limits.v_max_mps + 1e-12 and abs(cmd.w0) <= limits.w_max_radps + 1e-12
        assert abs(cmd.v0 - prev[0]) <= limits.dv_max_mps2 * 0.01 + 1e-12
        assert abs(cmd.w0 - prev[1]) <= limits.dw_max_radps2 * 0.01 + 1e-12
        prev = (cmd.v0, cmd.w0)
    assert cmd.saturated


def test_direct_hooked_backward_is_refused():
    vehicle = Vehicle(hitch_rear_m=(0.0, 0.5), hitch_front_m=(0.5,))
    with pytest.raises(ValueError, match="direct-hooked"):
        _controller(vehicle, backward=True)
    _controller(vehicle, backward=False)  # forward needs no input map


def test_the_reference_speed_keeps_the_proposal_inside_the_speed_limits():
    """Linear in ṡ: VLTM picks the fastest admissible ṡ, and then |v0| ≤ v_max and |ω0| ≤ ω_max."""
    sc = defaults()
    ctl = VLTMController(sc.vehicle, sc.limits, backward=True, link_m=0.52, gain=1.0, feedforward=True)
    x, y, psi, _ = sc.path.evaluate(0.0)
    thetas = headings_from_hitch(psi + math.pi, [0.2, 0.2, 0.2])
    h = controlled_point(sc.vehicle, 0.0, 0.0, thetas, 0.52, True)
    pose = (x - h[0], y - h[1], thetas[0])
    fast = ctl.step(_observe(sc.path, pose, [0.2, 0.2, 0.2], bounds=(0.0, 10.0)))
    assert 0.0 < fast.ref_speed < 10.0
    assert max(abs(fast.v0) / sc.limits.v_max_mps, abs(fast.w0) / sc.limits.w_max_radps) == pytest.approx(1.0)
    slow = ctl.step(_observe(sc.path, pose, [0.2, 0.2, 0.2], bounds=(0.0, 0.001)))
    assert slow.ref_speed == 0.001  # the planned cap binds before the limits
