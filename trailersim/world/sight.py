"""What a camera on the robot sees of the trailers behind it: flat line-of-sight geometry.

The camera sits on the robot's rear edge, on its centre line, looking straight back. Each trailer carries
a marker (a fiducial board) across its front edge, on its centre line, facing forward; reading it gives
the trailer's yaw relative to the robot. A trailer is *seen* when its marker

- lies within the camera's field of view (its bearing off the optical axis at most half the field) and
  range,
- faces the camera: the line of sight meets the board within :data:`VIEW_MAX_RAD` of head-on (a board seen
  edge-on cannot be read), and
- is not hidden: the line of sight crosses no other trailer's footprint rectangle (the trailers ahead of
  it; and one behind that overlaps it, as a semitrailer's front overhangs the dolly it sits on).

So on a straight train of separate trailers only the first is seen: each hides the ones behind it, which
come into view only as the train bends. Everything is in the robot's frame, so it depends on the hitch
angles alone.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trailersim.kinematics.chain import axle_kernel, headings_into
from trailersim.world.geometry import rects_into

VIEW_MAX_RAD = math.radians(75.0)  # [rad] a marker is read up to this far off head-on


@njit(cache=True)
def segment_crosses(rect, ax, ay, bx, by):
    """Whether the segment from ``(ax, ay)`` to ``(bx, by)`` [m] meets the rectangle ``rect``
    ``(cx, cy, half_length, half_width, yaw)`` (clipped against its sides: Liang and Barsky)."""
    cx, cy, hl, hw, yaw = rect[0], rect[1], rect[2], rect[3], rect[4]
    c, s = math.cos(yaw), math.sin(yaw)
    px, py = c * (ax - cx) + s * (ay - cy), -s * (ax - cx) + c * (ay - cy)
    qx, qy = c * (bx - cx) + s * (by - cy), -s * (bx - cx) + c * (by - cy)
    dx, dy = qx - px, qy - py
    t0, t1 = 0.0, 1.0
    for pk, qk in ((-dx, px + hl), (dx, hl - px), (-dy, py + hw), (dy, hw - py)):
        if pk == 0.0:
            if qk < 0.0:
                return False  # parallel to this side and outside it
        else:
            r = qk / pk
            if pk < 0.0:
                t0 = max(t0, r)
            else:
                t1 = min(t1, r)
            if t0 > t1:
                return False
    return True


@njit(cache=True)
def sight_into(rear, front, footprints, phi, fov_half_rad, range_m, dist, seen):
    """Each trailer's marker as the camera sees it, for the hitch angles ``phi`` (shape ``(n,)``) [rad].

    Args:
        rear, front: ``R_0..R_n`` and ``F_1..F_n`` [m].
        footprints: rows ``(width, front, rear)`` [m] per body 0..n, shape ``(n + 1, 3)``.
        fov_half_rad: half the camera's field of view [rad].
        range_m: the farthest marker it reads [m].
        dist: out, shape ``(n,)``: the distance from the camera to each trailer's marker [m].
        seen: out, shape ``(n,)``: 1.0 for a trailer seen (see the module), else 0.0.
    """
    n = phi.shape[0]
    thetas = np.empty(n + 1)
    headings_into(0.0, phi, thetas)
    rects = np.empty((n + 1, 5))
    rects_into(rear, front, footprints, 0.0, 0.0, thetas, rects)
    cam_x, cam_y = -footprints[0, 2], 0.0
    facing_min = math.cos(VIEW_MAX_RAD)
    for i in range(1, n + 1):
        ax, ay = axle_kernel(rear, front, 0.0, 0.0, thetas, i)
        c, s = math.cos(thetas[i]), math.sin(thetas[i])
        mx, my = ax + footprints[i, 1] * c, ay + footprints[i, 1] * s
        dx, dy = mx - cam_x, my - cam_y
        d = math.hypot(dx, dy)
        dist[i - 1] = d
        bearing = math.atan2(dy, -dx)  # off the optical axis, which points straight back
        facing = -(dx * c + dy * s) / d if d > 0.0 else 1.0  # the board's normal against the line of sight
        visible = abs(bearing) <= fov_half_rad and d <= range_m and facing >= facing_min
        for j in range(1, n + 1):
            if not visible:
                break
            if j != i and segment_crosses(rects[j], cam_x, cam_y, mx, my):
                visible = False
        seen[i - 1] = 1.0 if visible else 0.0
