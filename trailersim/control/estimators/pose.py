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
from numba import njit

from trailersim.kinematics.angles import wrap_pi
from trailersim.kinematics.drive import unicycle_kernel

Odometry = tuple[float, float] | None
RAW, DEAD_RECKONING, EKF = 0, 1, 2  # the kernels' codes of the estimators


@njit(cache=True)
def pose_predict(kind, prm, x, P, started, has_odometry, v, w, dt):
    """Propagate a pose estimator over ``dt`` [s] with the odometry ``(v, ω)`` (when ``has_odometry``).

    ``prm`` is :attr:`PoseEstimatorBase.prm`; ``x`` (shape ``(3,)``), ``P`` (shape ``(3, 3)``, the EKF's)
    and ``started`` (shape ``(1,)``) its state, updated in place.
    """
    if kind == RAW or started[0] == 0.0 or not has_odometry:
        return
    th = x[2]
    if kind == EKF:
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
        m = np.diag(prm[3:5])
        P[:, :] = f @ P @ f.T + g @ m @ g.T
    x[0], x[1], x[2] = unicycle_kernel(x[0], x[1], th, v, w, dt)


@njit(cache=True)
def pose_update(kind, prm, x, P, started, has_fix, fix):
    """Take a fix ``(x0, y0, θ0)`` (when ``has_fix``); the estimate is then ``x``."""
    if not has_fix:
        return
    if kind != EKF or started[0] == 0.0:
        started[0] = 1.0
        x[:] = fix
        P[:, :] = 0.0
        for i in range(3):
            P[i, i] = prm[i]
        return
    r = np.diag(prm[:3])
    y = fix - x
    y[2] = wrap_pi(y[2])
    s = P + r
    k = np.asfortranarray(np.linalg.solve(s, P.copy()).T)  # P S⁻¹ (both symmetric), NumPy's layout
    x[:] = x + k @ y
    ikh = np.eye(3) - k
    P[:, :] = ikh @ P @ ikh.T + k @ r @ k.T


class PoseEstimatorBase:
    """What the three pose estimators share: their state for the kernels, ``predict`` and ``update``.

    Attributes:
        kind: the kernels' code (:data:`RAW`, :data:`DEAD_RECKONING`, :data:`EKF`).
        prm: the EKF's ``(σ_x², σ_y², σ_θ², σ_v², σ_ω²)`` of fixes and odometry, shape ``(5,)``.
        x: the estimate ``(x̂0, ŷ0, θ̂0)``, shape ``(3,)``.
        P: the EKF's covariance, shape ``(3, 3)``.
        started: ``(1,)`` once the first fix arrived.
    """

    kind = RAW

    def __init__(self, prm: Sequence[float] = (0.0,) * 5) -> None:
        self.prm = np.array(prm, dtype=float)
        self.x = np.zeros(3)
        self.P = np.zeros((3, 3))
        self.started = np.zeros(1)

    @property
    def pose(self) -> list[float] | None:
        """The estimate ``(x̂0, ŷ0, θ̂0)``, None before the first fix."""
        return self.x.tolist() if self.started[0] else None

    def predict(self, odometry: Odometry, dt: float) -> None:
        """Propagate over ``dt`` [s] with the odometry ``(v0, ω0)`` of the period (or None)."""
        v, w = odometry if odometry is not None else (0.0, 0.0)
        pose_predict(
            self.kind,
            self.prm,
            self.x,
            self.P,
            self.started,
            odometry is not None,
            float(v),
            float(w),
            float(dt),
        )

    def update(self, fix: Sequence[float] | None) -> list[float] | None:
        """Take a fix ``(x0, y0, θ0)`` (or None between fixes); returns the estimate."""
        z = np.zeros(3) if fix is None else np.asarray(fix, dtype=float)
        pose_update(self.kind, self.prm, self.x, self.P, self.started, fix is not None, z)
        return self.pose


class RawPose(PoseEstimatorBase):
    """The last fix, held until the next one.

    Assumptions: fixes are exact and the robot barely moves between them.
    """

    kind = RAW


class DeadReckoning(PoseEstimatorBase):
    """Each fix resets the estimate; between fixes the odometry carries it (exact unicycle steps).

    Assumptions: fixes are exact; the odometry is exact over the time between
    two fixes. A noisy fix passes straight into the estimate.
    """

    kind = DEAD_RECKONING


class PoseEKF(PoseEstimatorBase):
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

    kind = EKF

    def __init__(
        self, *, fix_std: float, fix_heading_std: float, odometry_v_std: float, odometry_w_std: float
    ) -> None:
        super().__init__((fix_std**2, fix_std**2, fix_heading_std**2, odometry_v_std**2, odometry_w_std**2))
