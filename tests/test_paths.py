"""Reference paths: continuity, arc length, curvature and shapes against direct geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailersim.kinematics import paths

RECT = [[0.0, 0.0], [6.0, 0.0], [6.0, -4.0], [0.0, -4.0]]


def all_paths():
    return {
        "line": paths.line([1.0, 2.0], 0.3, 5.0),
        "circle_cw": paths.circle([0.5, -1.0], 2.0, True, 0.7),
        "circle_ccw": paths.circle([0.0, 0.0], 1.5, False, 0.0),
        "rectangle": paths.polyline(RECT, 1.5, closed=True),
        "open_polyline": paths.polyline([[0, 0], [3, 0], [3, 3], [6, 3]], 0.5, closed=False),
        "segments": paths.segments([0, 0], 0.0, [(2.0, 0.0), (2.0, 0.5), (1.0, 0.0), (3.0, -1 / 3)]),
    }


@pytest.fixture(params=list(all_paths()), ids=list(all_paths()))
def path(request):
    return all_paths()[request.param]


def test_points_and_headings_are_continuous(path):
    s = np.linspace(0.0, path.length, 20001)
    pts = path.sample(s)
    steps = np.hypot(np.diff(pts[:, 0]), np.diff(pts[:, 1]))
    ds = s[1] - s[0]
    assert np.all(steps <= ds * (1 + 1e-9))  # no jump: a point never moves more than ds
    assert np.max(np.abs(np.diff(np.unwrap(pts[:, 2])))) < 1e-2  # heading has no jump


def test_arc_length_is_the_length_of_the_polyline_through_fine_samples(path):
    s = np.linspace(0.0, path.length, 50001)
    pts = path.sample(s)
    chord_sum = np.sum(np.hypot(np.diff(pts[:, 0]), np.diff(pts[:, 1])))
    assert chord_sum == pytest.approx(path.length, rel=1e-6)


def test_tangent_and_curvature_are_derivatives_of_the_point(path):
    h = 1e-6
    for s in np.linspace(0.05, path.length - 0.05, 37):
        x1, y1, *_ = path.evaluate(s - h)
        x2, y2, *_ = path.evaluate(s + h)
        _, _, psi, kappa = path.evaluate(s)
        chord = math.atan2(y2 - y1, x2 - x1)
        assert math.remainder(chord - psi, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)
        _, _, p1, _ = path.evaluate(s - 1e-4)
        _, _, p2, _ = path.evaluate(s + 1e-4)
        if not any(abs(s - b) < 2e-4 for b, _ in path.curvature_breaks()):
            assert (p2 - p1) / 2e-4 == pytest.approx(kappa, abs=1e-6)


def test_closed_paths_wrap_and_open_paths_clamp(path):
    a = path.evaluate(0.25 * path.length)
    b = path.evaluate(1.25 * path.length)
    if path.closed:
        assert b[:2] == pytest.approx(a[:2], abs=1e-9)
        assert path.evaluate(path.length)[:2] == pytest.approx(path.evaluate(0.0)[:2], abs=1e-9)
    else:
        assert b[:2] == pytest.approx(path.evaluate(path.length)[:2], abs=1e-12)


def test_circle_points_lie_on_the_circle_in_the_stated_direction():
    c = paths.circle([0.5, -1.0], 2.0, True, 0.7)
    pts = c.sample(np.linspace(0, c.length, 100))
    assert np.hypot(pts[:, 0] - 0.5, pts[:, 1] + 1.0) == pytest.approx(np.full(100, 2.0), abs=1e-12)
    assert pts[0, :2] == pytest.approx([0.5 + 2 * math.cos(0.7), -1.0 + 2 * math.sin(0.7)])
    angle = np.unwrap(np.arctan2(pts[:, 1] + 1.0, pts[:, 0] - 0.5))
    assert np.all(np.diff(angle) < 0)  # clockwise
    assert c.length == pytest.approx(4 * math.pi)


def test_rectangle_with_rounded_corners_follows_the_edges():
    r = 1.5
    rect = paths.polyline(RECT, r, closed=True)
    # perimeter minus the four cut corners (2r each) plus four quarter circles
    assert rect.length == pytest.approx(2 * (6 + 4) - 4 * 2 * r + 4 * (math.pi / 2) * r)
    pts = rect.sample(np.linspace(0, rect.length, 4000))
    x, y = pts[:, 0], pts[:, 1]
    assert x.min() == pytest.approx(0.0, abs=1e-9) and x.max() == pytest.approx(6.0, abs=1e-9)
    assert y.min() == pytest.approx(-4.0, abs=1e-9) and y.max() == pytest.approx(0.0, abs=1e-9)
    # every point is on an edge or on a corner arc of radius r
    on_edge = (np.abs(x) < 1e-9) | (np.abs(x - 6) < 1e-9) | (np.abs(y) < 1e-9) | (np.abs(y + 4) < 1e-9)
    centers = np.array([[r, -r], [6 - r, -r], [6 - r, -4 + r], [r, -4 + r]])
    d = np.min(np.abs(np.hypot(x[:, None] - centers[:, 0], y[:, None] - centers[:, 1]) - r), axis=1)
    assert np.all(on_edge | (d < 1e-9))
    assert sorted(k for _, k in rect.curvature_breaks()) == pytest.approx([1 / r] * 8)


def test_corner_radius_that_does_not_fit_is_rejected():
    with pytest.raises(paths.PathError, match="does not fit"):
        paths.polyline(RECT, 2.5, closed=True)


def test_reversal_is_rejected():
    with pytest.raises(paths.PathError, match="reverses"):
        paths.polyline([[0, 0], [2, 0], [1, 0]], 0.2, closed=False)
