"""Chain kinematics against independent references: rolling constraints, inversion, steady circles."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trailersim.engines.kinematic import integrate
from trailersim.kinematics.chain import (
    DirectHookedError,
    Vehicle,
    axle_positions,
    chain_velocities,
    headings_from_hitch,
    input_map,
    state_derivative,
    steady_circle,
)

lengths = st.floats(0.2, 1.2)
angles = st.floats(-1.2, 1.2)


@st.composite
def chains(draw, max_trailers=6):
    n = draw(st.integers(1, max_trailers))
    vehicle = Vehicle(
        hitch_rear_m=tuple(draw(lengths) for _ in range(n + 1)),
        hitch_front_m=tuple(draw(lengths) for _ in range(n)),
    )
    phi = [draw(angles) for _ in range(n)]
    return vehicle, phi


@settings(max_examples=300, deadline=None)
@given(chains(), st.floats(-0.2, 0.2), st.floats(-0.3, 0.3))
def test_input_map_inverts_chain_kinematics(chain, v0, w0):
    vehicle, phi = chain
    v, w = chain_velocities(vehicle, v0, w0, phi)
    back = input_map(vehicle, phi, v[-1], w[-1])
    assert back == pytest.approx((v0, w0), abs=1e-9, rel=1e-7)


@settings(max_examples=100, deadline=None)
@given(chains(), st.floats(-0.2, 0.2), st.floats(-0.3, 0.3), st.floats(-math.pi, math.pi))
def test_every_axle_rolls_without_sideslip(chain, v0, w0, theta0):
    """Differentiate the axle positions numerically along dq/dt: each axle moves along its heading at v_i."""
    vehicle, phi = chain
    q = [0.3, -0.2, *headings_from_hitch(theta0, phi)]
    dq = state_derivative(vehicle, q, v0, w0)
    h = 1e-6  # [s] central-difference step

    def axles(dt):
        qq = [a + dt * b for a, b in zip(q, dq, strict=True)]
        return axle_positions(vehicle, qq[0], qq[1], qq[2:])

    plus, minus = axles(h), axles(-h)
    v, _ = chain_velocities(vehicle, v0, w0, phi)
    for i, ((xp, yp), (xm, ym)) in enumerate(zip(plus, minus, strict=True)):
        vx, vy = (xp - xm) / (2 * h), (yp - ym) / (2 * h)
        th = q[2 + i]
        lateral = -math.sin(th) * vx + math.cos(th) * vy
        forward = math.cos(th) * vx + math.sin(th) * vy
        assert lateral == pytest.approx(0.0, abs=1e-6)
        assert forward == pytest.approx(v[i], abs=1e-6)


def _paper_eq_1b(vehicle, phi, v0, w0):
    """The paper's Eq. (1b) as printed: θ̇_i = (−1)^{i−1}/F_i (v0 sin ψ_i − ω0 R_0 cos ψ_i)."""
    out = []
    for i in range(1, len(phi) + 1):
        psi = sum((-1) ** (k - 1) * phi[k - 1] for k in range(1, i + 1))
        f = vehicle.hitch_front_m[i - 1]
        out.append((-1) ** (i - 1) / f * (v0 * math.sin(psi) - w0 * vehicle.hitch_rear_m[0] * math.cos(psi)))
    return out


def test_paper_equation_1b_agrees_with_equal_links():
    """With every R_i = F_i = R_0 the printed Eq. (1b) and the iterative model coincide."""
    vehicle = Vehicle.uniform(4)
    phi, v0, w0 = [0.3, -0.4, 0.2, 0.6], 0.1, 0.05
    _, w = chain_velocities(vehicle, v0, w0, phi)
    assert w[1:] == pytest.approx(_paper_eq_1b(vehicle, phi, v0, w0), abs=1e-12)


def test_paper_equation_1b_is_wrong_beyond_the_first_trailer_for_unequal_links():
    """docs/design.md, kinematics: for general R_i, F_i Eq. (1b) holds for i = 1 only."""
    vehicle = Vehicle(hitch_rear_m=(0.52, 0.3, 0.7, 0.5), hitch_front_m=(0.52, 0.4, 0.6))
    phi, v0, w0 = [0.3, -0.4, 0.2], 0.1, 0.05
    _, w = chain_velocities(vehicle, v0, w0, phi)
    paper = _paper_eq_1b(vehicle, phi, v0, w0)
    assert w[1] == pytest.approx(paper[0], abs=1e-12)
    assert abs(w[2] - paper[1]) > 1e-3


def test_direct_hooked_chain_has_no_backward_input_map():
    vehicle = Vehicle(hitch_rear_m=(0.52, 0.0, 0.52), hitch_front_m=(0.52, 0.52))
    with pytest.raises(DirectHookedError, match="R_1 = 0"):
        vehicle.require_input_map()


@pytest.mark.parametrize("n", [1, 2, 3, 5])
@pytest.mark.parametrize("radius", [1.5, 2.0, -3.0])
def test_equal_links_steady_state_is_two_atan(n, radius):
    """R = F: every axle on one circle r, φ = 2 atan(R / r), hinge on sqrt(r² + R²)."""
    R = 0.52
    ss = steady_circle(Vehicle.uniform(n), radius, R)
    r = math.sqrt(radius**2 - R**2)
    for phi in ss.hitch_rad:
        assert phi == pytest.approx(math.copysign(2 * math.atan(R / r), radius), abs=1e-12)
    assert 2 * math.atan(0.52 / 2.0) == pytest.approx(0.509, abs=5e-4)  # the paper's "about 0.5 rad"


@settings(max_examples=40, deadline=None)
@given(chains(max_trailers=5), st.floats(2.0, 6.0), st.booleans())
def test_steady_circle_is_an_equilibrium_of_the_chain(chain, radius, backward):
    """Place the train in the closed-form steady state, drive it: the hitch angles do not move."""
    vehicle, _ = chain
    link = 0.5
    ss = steady_circle(vehicle, radius, link, backward=backward)
    omega = 0.02  # [rad/s] common yaw rate
    q = [0.0, 0.0, *headings_from_hitch(0.4, ss.hitch_rad)]
    q = integrate(vehicle, q, omega * ss.axle_radius_m[0], omega, 20.0)
    th = q[2:]
    drift = [th[i - 1] - th[i] - ss.hitch_rad[i - 1] for i in range(1, len(th))]
    assert max(map(abs, drift)) < 1e-6
