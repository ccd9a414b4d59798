"""A rear camera on the robot reading each trailer's yaw off a marker on its front (``sensors.hitch_sensor``).

One camera on the robot's rear edge looks back at the train; each trailer carries a marker across its
front edge. A frame comes every few control periods (the camera's frame rate) and is given whole control
periods late (its latency). In a frame, each trailer the camera sees (:mod:`trailersim.world.sight`: within
the field of view and range, its marker facing the camera, not hidden by another trailer) reads as its
yaw relative to the robot, ``ψ_i = θ_0 − θ_i = φ_1 + … + φ_i``, plus white noise whose std grows with the
marker's distance (``noise_per_m · d``: a marker's pose is read worse the smaller it looks). A trailer not
seen, a period without a frame, or a frame not yet arrived reads NaN. The hitch Kalman filter fuses these
readings with the potentiometers' (:mod:`trailersim.control.estimators.hitch`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from trailersim.sensors.latency import delay_kernel
from trailersim.sensors.noise import NormalStream, draw
from trailersim.world.sight import sight_into


class CameraFace(NamedTuple):
    """The camera's settings and state, as the compiled loop reads them (by name).

    Attributes:
        on: a camera is declared (else every reading is NaN and nothing runs).
        fov_half: half its field of view [rad].
        range_m: the farthest marker it reads [m].
        noise_per_m: the std of a reading per metre of the marker's distance [rad/m].
        footprints: rows ``(width, front, rear)`` [m] per body 0..n, shape ``(n + 1, 3)`` (where the camera
            and the markers sit, and what hides them).
        every: control periods between frames; ``tick`` (int64, ``(1,)``) counts the periods.
        history: the frames' readings, the last ``delay + 1`` periods, shape ``(delay + 1, n)``, row
            ``period % (delay + 1)``; a frame is given ``delay`` periods late.
        noise: the white noise drawn ahead (standard normals); ``noise_pos`` (int64, ``(1,)``) the next.
    """

    on: bool
    fov_half: float
    range_m: float
    noise_per_m: float
    footprints: np.ndarray
    every: int
    tick: np.ndarray
    history: np.ndarray
    noise: np.ndarray
    noise_pos: np.ndarray


@njit(cache=True)
def camera_kernel(cam, rear, front, phi, out):
    """This period's camera readings ``ψ̃_1..ψ̃_n`` [rad] into ``out`` (shape ``(n,)``; NaN: none) from the
    true hitch angles ``phi``; the state of ``cam`` (:class:`CameraFace`) is updated in place."""
    n = phi.shape[0]
    if not cam.on:
        for i in range(n):
            out[i] = np.nan
        return
    k = cam.tick[0]  # this period's number
    cam.tick[0] = k + 1
    if k % cam.every == 0:
        dist, seen = np.empty(n), np.empty(n)
        sight_into(rear, front, cam.footprints, phi, cam.fov_half, cam.range_m, dist, seen)
        psi = 0.0
        for i in range(n):
            psi += phi[i]
            if seen[i] == 0.0:
                out[i] = np.nan
            elif cam.noise_per_m:
                out[i] = psi + draw(cam.noise, cam.noise_pos, cam.noise_per_m * dist[i])
            else:
                out[i] = psi
    else:
        for i in range(n):
            out[i] = np.nan
    delay_kernel(cam.history, k, out)


def frame_timing(rate_hz: float, latency_s: float, period_s: float) -> tuple[int, int]:
    """A camera's control periods between frames (``rate_hz`` 0: every period) and how many periods late a
    frame is given."""
    return (round(1.0 / (rate_hz * period_s)) if rate_hz else 1), round(latency_s / period_s)


class Camera:
    """The rear camera's model (see the module).

    Args:
        footprints: rows ``(width, front, rear)`` [m] per body 0..n, shape ``(n + 1, 3)``.
        rng: the stream of its white noise.
        period_s: control period [s].
        on: whether the camera is declared (else it reads nothing).
        fov_deg: its full field of view [deg].
        range_m: the farthest marker it reads [m].
        noise_deg_per_m: the std of a reading per metre of distance [deg/m].
        rate_hz: frames per second (the control rate divided by a whole number).
        latency_s: how late a frame is given [s] (whole control periods).
    """

    def __init__(
        self,
        footprints: np.ndarray,
        rng: np.random.Generator,
        period_s: float,
        *,
        on: bool,
        fov_deg: float = 120.0,
        range_m: float = 20.0,
        noise_deg_per_m: float = 0.0,
        rate_hz: float = 0.0,
        latency_s: float = 0.0,
    ) -> None:
        footprints = np.ascontiguousarray(footprints, dtype=float).reshape(-1, 3)
        self.trailers = max(footprints.shape[0] - 1, 0)
        self.on = on and self.trailers > 0
        self.noise = NormalStream(rng)
        self.footprints = footprints
        self.fov_half = 0.5 * math.radians(fov_deg)
        self.range_m = range_m
        self.noise_per_m = math.radians(noise_deg_per_m)
        self.every, delay = frame_timing(rate_hz, latency_s, period_s)
        if rate_hz and (self.every < 1 or abs(self.every * rate_hz * period_s - 1.0) > 1e-6):
            raise ValueError(
                f"camera rate {rate_hz:g} Hz: expected the control rate ({1.0 / period_s:g} Hz) divided by a "
                "whole number"
            )
        self.history, self.tick = np.full((delay + 1, self.trailers), np.nan), np.zeros(1, np.int64)

    @property
    def arrays(self) -> CameraFace:
        """The settings and state for the compiled loop (the arrays are this object's own)."""
        return CameraFace(
            on=self.on,
            fov_half=self.fov_half,
            range_m=self.range_m,
            noise_per_m=self.noise_per_m,
            footprints=self.footprints,
            every=self.every,
            tick=self.tick,
            history=self.history,
            noise=self.noise.buf,
            noise_pos=self.noise.pos,
        )

    def reserve(self, periods: int) -> None:
        """Draw the white noise of ``periods`` more control periods ahead (a trailer a frame at most)."""
        if self.on and self.noise_per_m:
            self.noise.reserve(-(-periods // self.every) * self.trailers)

    def measure(self, rear: np.ndarray, front: np.ndarray, phi: np.ndarray) -> list[float]:
        """This period's readings ``ψ̃_1..ψ̃_n`` [rad] (NaN: none) from the true ``φ_1..φ_n``."""
        out = np.empty(len(phi))
        self.reserve(1)
        rear, front, phi = (np.asarray(a, dtype=float) for a in (rear, front, phi))
        camera_kernel(self.arrays, rear, front, phi, out)
        return out.tolist()
