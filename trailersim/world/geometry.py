"""The flat geometry both engines share: footprints, their contact with the obstacles, clearance, sweep.

A body's footprint is a rectangle on its axle (:class:`~trailersim.world.records.Footprint`),
``(cx, cy, half_length, half_width, yaw)``; an obstacle's is a rectangle (walls, boxes) or a disc
(cylinders), a shape row ``(kind, cx, cy, a, b, yaw)`` (:mod:`trailersim.world.elements`). Two
rectangles touch when no axis of either separates them (the separating axis theorem); apart, their
distance is the least distance from a corner of one to an edge of the other. A disc's distance is its
centre's distance to the rectangle less its radius. The kinematic engine checks the footprints against
the obstacles, and the footprints of bodies that are not neighbours in the chain against each other
(a fold), after every control period (:func:`check_kernel`). The summary's figures come from a run's
trace (:func:`world_figures`).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from trailersim.kinematics.chain import axle_kernel
from trailersim.kinematics.paths import Path, foot_kernel
from trailersim.outcomes import COLLISION, FOLD
from trailersim.outcomes import CONTINUE as CLEAR  # what check_kernel finds: nothing, an obstacle, a fold
from trailersim.world.elements import DISC
from trailersim.world.records import Footprint, World, footprint_array, obstacle_array

EDGE_SAMPLES = 8  # points per footprint edge for the swept band: 0.5 mm of sag on a 0.6 m edge at 1.5 m
FOOT_STEPS = 8  # Newton steps to a point's foot on the path (from the axle's, or a train's length away)
SWEPT_STRIDE = 10  # rows between the swept band's samples (0.1 s at 100 Hz: 5 mm at 0.05 m/s)


class WorldFace(NamedTuple):
    """What the kinematic engine checks, as its kernel reads it.

    Attributes:
        footprints: rows ``(width, front, rear)`` [m] per body 0..n, shape ``(n + 1, 3)``.
        obstacles: shape rows ``(kind, cx, cy, a, b, yaw)`` per obstacle, shape ``(m, 6)``.
        found: what the last check found: ``(what, body, other)`` (other: the obstacle's index, or the
            other body's), int64 shape ``(3,)``.
    """

    footprints: np.ndarray
    obstacles: np.ndarray
    found: np.ndarray


def world_face(world: World, footprints: tuple[Footprint, ...]) -> WorldFace:
    return WorldFace(footprint_array(footprints), obstacle_array(world), np.zeros(3, dtype=np.int64))


@njit(cache=True, inline="always")
def footprint_rect(x, y, heading, width, front, rear):
    """``(cx, cy, half_length, half_width, yaw)`` of a footprint on the axle ``(x, y)`` of that heading."""
    shift = 0.5 * (front - rear)
    return (
        x + shift * math.cos(heading),
        y + shift * math.sin(heading),
        0.5 * (front + rear),
        0.5 * width,
        heading,
    )


@njit(cache=True)
def corners_into(rect, out):
    """The four corners of ``rect`` into ``out``, shape ``(4, 2)``, in order around it."""
    cx, cy, hl, hw, yaw = rect
    c, s = math.cos(yaw), math.sin(yaw)
    k = 0
    for a, b in ((1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)):
        out[k, 0] = cx + a * hl * c - b * hw * s
        out[k, 1] = cy + a * hl * s + b * hw * c
        k += 1


@njit(cache=True)
def _separated(pa, pb, yaw):
    """Whether the axes of a rectangle of heading ``yaw`` separate the corner sets ``pa`` and ``pb``."""
    for axis in range(2):
        ux, uy = (math.cos(yaw), math.sin(yaw)) if axis == 0 else (-math.sin(yaw), math.cos(yaw))
        lo_a, hi_a, lo_b, hi_b = math.inf, -math.inf, math.inf, -math.inf
        for k in range(4):
            da = pa[k, 0] * ux + pa[k, 1] * uy
            db = pb[k, 0] * ux + pb[k, 1] * uy
            lo_a, hi_a = min(lo_a, da), max(hi_a, da)
            lo_b, hi_b = min(lo_b, db), max(hi_b, db)
        if hi_a < lo_b or hi_b < lo_a:
            return True
    return False


@njit(cache=True)
def _point_segment(px, py, ax, ay, bx, by):
    dx, dy = bx - ax, by - ay
    t = ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)
    t = min(max(t, 0.0), 1.0)
    return math.hypot(px - ax - t * dx, py - ay - t * dy)


@njit(cache=True)
def rect_distance(a, b):
    """The distance [m] between two rectangles (0 when they touch or overlap)."""
    pa, pb = np.empty((4, 2)), np.empty((4, 2))
    corners_into(a, pa)
    corners_into(b, pb)
    if not (_separated(pa, pb, a[4]) or _separated(pa, pb, b[4])):
        return 0.0
    best = math.inf
    for p, q in ((pa, pb), (pb, pa)):
        for k in range(4):
            for e in range(4):
                f = (e + 1) % 4
                best = min(best, _point_segment(p[k, 0], p[k, 1], q[e, 0], q[e, 1], q[f, 0], q[f, 1]))
    return best


@njit(cache=True)
def disc_distance(rect, cx, cy, radius):
    """The distance [m] between a rectangle and a disc of ``radius`` [m] centred at ``(cx, cy)`` (0 when
    they touch or overlap)."""
    rx, ry, hl, hw, yaw = rect
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = cx - rx, cy - ry
    u, v = abs(c * dx + s * dy) - hl, abs(-s * dx + c * dy) - hw  # the centre beyond each half side
    outside = math.hypot(max(u, 0.0), max(v, 0.0))
    return max(outside - radius, 0.0)


@njit(cache=True)
def shape_distance(rect, shape):
    """The distance [m] between a footprint rectangle and an obstacle's shape row ``(kind, cx, cy, a, b,
    yaw)`` (0 when they touch or overlap)."""
    if shape[0] == DISC:
        return disc_distance(rect, shape[1], shape[2], shape[3])
    return rect_distance(rect, shape[1:])


@njit(cache=True)
def rects_into(rear, front, footprints, x0, y0, thetas, out):
    """Every body's footprint rectangle into ``out``, shape ``(n + 1, 5)``."""
    for i in range(thetas.shape[0]):
        x, y = axle_kernel(rear, front, x0, y0, thetas, i)
        fp = footprints[i]
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4] = footprint_rect(
            x, y, thetas[i], fp[0], fp[1], fp[2]
        )


@njit(cache=True)
def check_kernel(face, rear, front, q):
    """The kinematic state ``q = (x0, y0, θ0..θn)`` against the world: :data:`CLEAR`, :data:`COLLISION`
    (a footprint touches an obstacle) or :data:`FOLD` (two bodies that are not neighbours touch); what
    was found is in ``face.found``."""
    m = face.obstacles.shape[0]
    n1 = q.shape[0] - 2
    if face.footprints.shape[0] == 0:  # no footprints declared: nothing to check
        return CLEAR
    rects = np.empty((n1, 5))
    rects_into(rear, front, face.footprints, q[0], q[1], q[2:], rects)
    for i in range(n1):
        for j in range(m):
            if shape_distance(rects[i], face.obstacles[j]) == 0.0:
                face.found[0], face.found[1], face.found[2] = COLLISION, i, j
                return COLLISION
    for i in range(n1):
        for j in range(i + 2, n1):
            if rect_distance(rects[i], rects[j]) == 0.0:
                face.found[0], face.found[1], face.found[2] = FOLD, i, j
                return FOLD
    return CLEAR


MAX_SWEEP_CHECKS = 100_000  # checks of one period's motion at most (20 m/s at 2 Hz past 1 cm walls: 2000)


@njit(cache=True)
def sweep_checks(face, rear, front, q_start, q_end):
    """How many checks a period's motion needs so that no obstacle is passed between two of them: the
    largest displacement of any footprint's corner (a rigid body's largest) from ``q_start`` to ``q_end``,
    twice over the thinnest obstacle's extent, rounded up (1: the period's end alone suffices)."""
    m = face.obstacles.shape[0]
    n1 = q_end.shape[0] - 2
    if m == 0 or face.footprints.shape[0] == 0:
        return 1
    thinnest = math.inf
    for j in range(m):
        row = face.obstacles[j]
        thinnest = min(thinnest, 2.0 * row[3] if row[0] == DISC else 2.0 * min(row[3], row[4]))
    before, after = np.empty((n1, 5)), np.empty((n1, 5))
    rects_into(rear, front, face.footprints, q_start[0], q_start[1], q_start[2:], before)
    rects_into(rear, front, face.footprints, q_end[0], q_end[1], q_end[2:], after)
    a, b = np.empty((4, 2)), np.empty((4, 2))
    moved = 0.0
    for i in range(n1):
        corners_into(before[i], a)
        corners_into(after[i], b)
        for c in range(4):
            moved = max(moved, math.hypot(b[c, 0] - a[c, 0], b[c, 1] - a[c, 1]))
    if not math.isfinite(moved):
        return 1
    return min(MAX_SWEEP_CHECKS, max(1, math.ceil(2.0 * moved / thinnest)))


def body_name(i: int) -> str:
    return "the robot" if i == 0 else f"trailer {i}"


def check_reason(face: WorldFace, world: World) -> str:
    """What :func:`check_kernel` found, in words (without the time)."""
    what, i, j = (int(v) for v in face.found)
    if what == COLLISION:
        return f"{body_name(i)} touched {world.obstacles[j][0]}"
    return f"{body_name(i)} and {body_name(j)} touched (a fold)"


# -- the figures of a run ---------------------------------------------------------------------------------


@njit(cache=True)
def figures_kernel(rear, front, footprints, obstacles, path, states, ref_s, settled, backward, stride):
    """Per run: the clearance to the obstacles and, over the settled rows, the swept band and each
    axle's off-tracking from the path.

    ``states`` (shape ``(rows, n + 3)``) are ``(x0, y0, θ0..θn)``; ``ref_s`` the reference's arc length of
    each row (where the search along the path starts, moved back along the train for each body). The
    clearance is of every row, the swept band and the off-tracking of every ``stride``-th settled row.

    Returns ``(clearance [m], its row, its body, its obstacle, swept band (lo, hi) [m], off-tracking per
    axle [m], shape (n + 1,))``.
    """
    rows, n1 = states.shape[0], states.shape[1] - 2
    rects = np.empty((n1, 5))
    corners = np.empty((4, 2))
    best, best_row, best_body, best_obstacle = math.inf, -1, -1, -1
    lo, hi = math.inf, -math.inf
    offtracking = np.zeros(n1)
    # along the straight train, from each axle to the last one: where each body's search starts, behind
    # the reference (the leading body's axle) by that much
    behind = np.zeros(n1)
    for i in range(n1 - 2, -1, -1):
        behind[i] = behind[i + 1] + rear[i] + front[i]
    for r in range(rows):
        q = states[r]
        thetas = q[2:]
        rects_into(rear, front, footprints, q[0], q[1], thetas, rects)
        for i in range(n1):
            for j in range(obstacles.shape[0]):
                d = shape_distance(rects[i], obstacles[j])
                if d < best:
                    best, best_row, best_body, best_obstacle = d, r, i, j
        if not settled[r] or r % stride:
            continue
        for i in range(n1):
            guess = ref_s[r] - (behind[i] if backward else behind[0] - behind[i])
            ax, ay = axle_kernel(rear, front, q[0], q[1], thetas, i)
            s_axle, lateral = foot_kernel(path, guess, ax, ay, FOOT_STEPS)[:2]
            offtracking[i] = max(offtracking[i], abs(lateral))
            corners_into(rects[i], corners)
            for e in range(4):
                f = (e + 1) % 4
                for k in range(EDGE_SAMPLES):
                    u = k / EDGE_SAMPLES
                    px = corners[e, 0] + u * (corners[f, 0] - corners[e, 0])
                    py = corners[e, 1] + u * (corners[f, 1] - corners[e, 1])
                    offset = foot_kernel(path, s_axle, px, py, FOOT_STEPS)[1]
                    lo, hi = min(lo, offset), max(hi, offset)
    return best, best_row, best_body, best_obstacle, lo, hi, offtracking


def world_figures(
    states: np.ndarray,
    t: np.ndarray,
    *,
    rear: np.ndarray,
    front: np.ndarray,
    footprints: tuple[Footprint, ...],
    world: World,
    path: Path,
    ref_s: np.ndarray,
    settle_after_s: float,
    backward: bool,
) -> dict[str, Any]:
    """``clearance``, ``swept`` and ``offtracking_m`` of a run's rows: ``states`` their configurations
    ``(x0, y0, θ0..θn)``, shape ``(rows, n + 3)`` (:meth:`~trailersim.engines.trace.Trace.configurations`),
    ``t`` their times [s].

    The clearance's figures are None without obstacles; the swept band and the off-tracking are
    None without settled rows.
    """
    if not len(states):
        return {
            "clearance": {"min_m": None, "t_s": None, "body": None, "obstacle": None},
            "swept": {"width_m": None, "band_m": None},
            "offtracking_m": None,
        }
    settled = t >= settle_after_s
    best, row, body, obstacle, lo, hi, off = figures_kernel(
        rear,
        front,
        footprint_array(footprints),
        obstacle_array(world),
        path.arrays,
        np.ascontiguousarray(states),
        np.ascontiguousarray(ref_s, dtype=float),
        settled,
        backward,
        SWEPT_STRIDE,
    )
    clearance = {"min_m": None, "t_s": None, "body": None, "obstacle": None}
    if world.obstacles:
        clearance = {
            "min_m": float(best),
            "t_s": float(t[row]),
            "body": body_name(int(body)),
            "obstacle": world.obstacles[obstacle][0],
        }
    if not settled.any():
        return {"clearance": clearance, "swept": {"width_m": None, "band_m": None}, "offtracking_m": None}
    return {
        "clearance": clearance,
        "swept": {"width_m": float(hi - lo), "band_m": [float(lo), float(hi)]},
        "offtracking_m": [float(x) for x in off],
    }
