"""The kinematic engine against a slow reference integrator, and its logs against re-integration."""

from __future__ import annotations

import math

import pytest

from trailersim.engines.kinematic import integrate
from trailersim.kinematics.chain import Vehicle, headings_from_hitch, state_derivative
from trailersim.outputs.files import read_trace_csv
from trailersim.runs.single import run_scenario
from trailersim.scenario import load_scenario


def _euler_midpoint(vehicle, q, v0, w0, dt, steps=20000):
    """The obvious slow reference: explicit midpoint rule on tiny steps."""
    h = dt / steps
    q = list(q)
    for _ in range(steps):
        k1 = state_derivative(vehicle, q, v0, w0)
        mid = [a + 0.5 * h * b for a, b in zip(q, k1, strict=True)]
        k2 = state_derivative(vehicle, mid, v0, w0)
        q = [a + h * b for a, b in zip(q, k2, strict=True)]
    return q


@pytest.mark.parametrize("n", [1, 3, 5])
def test_rk4_substeps_match_a_fine_reference(n):
    vehicle = Vehicle(hitch_rear_m=tuple(0.4 + 0.05 * i for i in range(n + 1)), hitch_front_m=(0.5,) * n)
    q0 = [0.1, 0.2, *headings_from_hitch(0.3, [0.4 * (-1) ** i for i in range(n)])]
    for v0, w0 in [(-0.1, 0.1), (0.1, -0.1)]:
        q = integrate(vehicle, q0, v0, w0, 0.01)
        ref = _euler_midpoint(vehicle, q0, v0, w0, 0.01)
        assert q == pytest.approx(ref, abs=1e-12)


def test_logged_commands_reproduce_the_next_logged_state(tmp_path):
    """Re-integrate each logged command from the logged state: the next row's state comes out."""
    sc = load_scenario("scenarios/rectangle.toml", {"duration_s": 40.0})
    run_scenario(sc, ["kinematic"], out_dir=tmp_path)
    cols, data = read_trace_csv(tmp_path / "kinematic.csv")
    c = {name: i for i, name in enumerate(cols)}
    n = sc.vehicle.trailers
    phi_cols = [c[f"phi_{i}"] for i in range(1, n + 1)]
    worst = 0.0
    for k in range(0, len(data) - 1, 7):
        row, nxt = data[k], data[k + 1]
        q = [row[c["x0"]], row[c["y0"]], *headings_from_hitch(row[c["theta0"]], row[phi_cols])]
        q1 = _euler_midpoint(sc.vehicle, q, row[c["v0_cmd"]], row[c["w0_cmd"]], 0.01, steps=50)
        got = [nxt[c["x0"]], nxt[c["y0"]], nxt[c["theta0"]], *nxt[phi_cols]]
        want = [q1[0], q1[1], q1[2], *(q1[2 + i - 1] - q1[2 + i] for i in range(1, n + 1))]
        worst = max(worst, max(abs(a - b) for a, b in zip(got, want, strict=True)))
    assert worst < 1e-9  # CSV keeps 12 significant digits; the engine's own error is far below


def test_open_loop_reversing_is_unstable_at_rate_v_over_f():
    """docs/design.md, facts: reversing straight without feedback, a hitch angle grows like exp(|v| t / F)."""
    vehicle = Vehicle.uniform(1)
    eps = 1e-6
    q = [0.0, 0.0, *headings_from_hitch(0.0, [eps])]
    q = integrate(vehicle, q, -0.1, 0.0, 10.0)
    growth = (q[2] - q[3]) / eps
    # linearised: φ' = (|v|/F) φ − ... for R = F the hitch angle grows with rate |v| / F
    assert math.log(growth) / 10.0 == pytest.approx(0.1 / 0.52, rel=1e-3)
