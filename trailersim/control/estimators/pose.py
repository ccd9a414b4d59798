"""Robot pose estimators: localisation fixes and wheel odometry in, ``(x̂0, ŷ0, θ̂0)`` out.

Fixes arrive at the localisation rate (``None`` in between); the odometry is
``(v0, ω0)`` over the last control period from the wheel encoders (the
commanded wheel speeds in the kinematic engine, which has no wheels). Each
estimator has ``predict(odometry, dt)`` and ``update(fix) -> estimate``; the
first fix (at ``t = 0``) initialises.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from trailersim.kinematics.drive import unicycle_step

Odometry = tuple[float, float] | None


class RawPose:
    """The last fix, held until the next one.

    Assumptions: fixes are exact and the robot barely moves between them.
    """

    def __init__(self) -> None:
        self.pose: list[float] | None = None

    def predict(self, odometry: Odometry, dt: float) -> None:
        """Nothing to propagate: the fix is held."""

    def update(self, fix: Sequence[float] | None) -> list[float]:
        if fix is not None:
            self.pose = list(fix)
        return list(self.pose)


class DeadReckoning:
    """Each fix resets the estimate; between fixes the odometry carries it (exact unicycle steps).

    Assumptions: fixes are exact; the odometry is exact over the time between
    two fixes. A noisy fix passes straight into the estimate.
    """

    def __init__(self) -> None:
        self.pose: list[float] | None = None

    def predict(self, odometry: Odometry, dt: float) -> None:
        if self.pose is not None and odometry is not None:
            self.pose = unicycle_step(self.pose, odometry[0], odometry[1], dt)

    def update(self, fix: Sequence[float] | None) -> list[float]:
        if fix is not None:
            self.pose = list(fix)
        return list(self.pose)


def _wrap(a: float) -> float:
    return math.remainder(a, 2.0 * math.pi)


class PoseEKF:
    """An extended Kalman filter fusing the fixes with the wheel odometry.

    State ``x = (x0, y0, θ0)`` [m, m, rad], covariance ``P`` (3 × 3). Prediction:
    the exact unicycle step under the odometry ``(v, ω)``, whose errors are
    white with std ``odometry_v_std`` [m/s] and ``odometry_w_std`` [rad/s] over
    each period. Update: a fix ``z = x + e`` with ``e`` white, std ``fix_std``
    [m] per axis and ``fix_heading_std`` [rad] (the heading innovation is
    wrapped to ``(−π, π]``).

    Assumptions: odometry and fix errors are white and independent; wheel slip
    shows as odometry error within its std.

    Args:
        fix_std: fix position noise std [m].
        fix_heading_std: fix heading noise std [rad].
        odometry_v_std: odometry speed error std [m/s].
        odometry_w_std: odometry yaw-rate error std [rad/s].
    """

    def __init__(
        self, *, fix_std: float, fix_heading_std: float, odometry_v_std: float, odometry_w_std: float
    ) -> None:
        self._r = np.diag([fix_std**2, fix_std**2, fix_heading_std**2])
        self._m = np.diag([odometry_v_std**2, odometry_w_std**2])
        self.x: np.ndarray | None = None
        self.P: np.ndarray | None = None

    @property
    def pose(self) -> list[float] | None:
        return None if self.x is None else self.x.tolist()

    def predict(self, odometry: Odometry, dt: float) -> None:
        if self.x is None or odometry is None:
            return
        v, w = odometry
        th = self.x[2]
        mid = th + 0.5 * w * dt
        # Jacobians of the step w.r.t. the state and the odometry (midpoint form: exact to O(w dt)²)
        f = np.array(
            [[1.0, 0.0, -v * dt * math.sin(mid)], [0.0, 1.0, v * dt * math.cos(mid)], [0.0, 0.0, 1.0]]
        )
        g = np.array(
            [
                [dt * math.cos(mid), -0.5 * v * dt * dt * math.sin(mid)],
                [dt * math.sin(mid), 0.5 * v * dt * dt * math.cos(mid)],
                [0.0, dt],
            ]
        )
        self.x = np.array(unicycle_step(self.x.tolist(), v, w, dt))
        self.P = f @ self.P @ f.T + g @ self._m @ g.T

    def update(self, fix: Sequence[float] | None) -> list[float]:
        if fix is None:
            return self.pose
        z = np.asarray(fix, dtype=float)
        if self.x is None:
            self.x, self.P = z.copy(), self._r.copy()
            return self.pose
        y = z - self.x
        y[2] = _wrap(y[2])
        s = self.P + self._r
        k = np.linalg.solve(s, self.P).T  # P S⁻¹ (both symmetric)
        self.x = self.x + k @ y
        ikh = np.eye(3) - k
        self.P = ikh @ self.P @ ikh.T + k @ self._r @ k.T
        return self.pose
