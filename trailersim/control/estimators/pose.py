"""Robot pose estimators: localisation fixes and wheel odometry in, ``(x̂0, ŷ0, θ̂0)`` out.

Fixes arrive at the localisation rate (``None`` in between); the odometry is
``(v0, ω0)`` over the last control period from the wheel encoders (the
commanded wheel speeds in the kinematic engine, which has no wheels). Each
estimator has ``predict(odometry, dt)`` and ``update(fix) -> estimate``; the
first fix (at ``t = 0``) initialises. Their state is one :class:`PoseState`,
the EKF's settings one :class:`EKFFace`; the loop reaches them through
:mod:`trailersim.engines.dispatch`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numba import njit

from trailersim.control.estimators.small import congruence, gain, mat_vec
from trailersim.keys import Derived, Key
from trailersim.kinematics.angles import wrap_pi
from trailersim.kinematics.drive import unicycle_kernel

Odometry = tuple[float, float] | None


class PoseState(NamedTuple):
    """A pose estimator's state, updated in place by its kernels.

    Attributes:
        x: ``(x̂0, ŷ0, θ̂0, k̂_v, k̂_ω)``, shape ``(5,)``: the pose, then the scales the robot's motion
            is of the odometry (1 but in the EKF).
        P: the EKF's covariance, shape ``(5, 5)``.
        started: ``(1,)`` once the first fix arrived.
        pose, scales: the estimate ``(x̂0, ŷ0, θ̂0)`` and the scales ``(k̂_v, k̂_ω)``, views of ``x``.
    """

    x: np.ndarray
    P: np.ndarray
    started: np.ndarray
    pose: np.ndarray
    scales: np.ndarray

    @classmethod
    def initial(cls) -> PoseState:
        x = np.array([0.0, 0.0, 0.0, 1.0, 1.0])
        return cls(x, np.zeros((5, 5)), np.zeros(1), x[:3], x[3:])


class EKFFace(NamedTuple):
    """:class:`PoseEKF`'s compiled settings (variances).

    Attributes:
        fix_var: a fix's ``(σ_x², σ_y², σ_θ²)`` [m², m², rad²], shape ``(3,)``.
        odometry_var: the odometry's ``(σ_v², σ_ω²)`` over a period [m²/s², rad²/s²], shape ``(2,)``.
        scale_var: the scales' prior variance.
        scale_walk_var: the scales' random-walk intensity [1/s].
    """

    fix_var: np.ndarray
    odometry_var: np.ndarray
    scale_var: float
    scale_walk_var: float


def idle_ekf() -> EKFFace:
    """The EKF's face while another pose estimator is chosen (never read)."""
    return EKFFace(np.zeros(3), np.zeros(2), 0.0, 0.0)


@njit(cache=True, inline="always")
def reset_update(state, has_fix, fix):
    """A fix ``(x0, y0, θ0)`` (when ``has_fix``) is the estimate; the scales are 1."""
    if not has_fix:
        return
    x = state.x
    state.started[0] = 1.0
    x[:3] = fix
    x[3], x[4] = 1.0, 1.0


@njit(cache=True, inline="always")
def dead_reckoning_predict(state, has_odometry, v, w, dt):
    """Carry the pose over ``dt`` [s] by the exact unicycle step of the odometry ``(v, ω)``."""
    if state.started[0] == 0.0 or not has_odometry:
        return
    x = state.x
    x[0], x[1], x[2] = unicycle_kernel(x[0], x[1], x[2], v, w, dt)


@njit(cache=True)
def ekf_predict(face, state, has_odometry, v, w, dt):
    """:class:`PoseEKF`'s prediction over ``dt`` [s] with the odometry ``(v, ω)`` (when ``has_odometry``)."""
    if state.started[0] == 0.0 or not has_odometry:
        return
    x, P = state.x, state.P
    th = x[2]
    kv, kw = x[3], x[4]
    v, w, nv, nw = kv * v, kw * w, v, w  # the robot's motion: the odometry times its scales
    mid = th + 0.5 * w * dt
    co, si = math.cos(mid), math.sin(mid)
    # Jacobians of the step w.r.t. the state and the odometry's noise (midpoint form: exact to O(w dt)²)
    f = np.eye(5)
    f[0, 2], f[1, 2] = -v * dt * si, v * dt * co
    f[0, 3], f[1, 3] = nv * dt * co, nv * dt * si
    f[0, 4], f[1, 4], f[2, 4] = -0.5 * v * dt * dt * si * nw, 0.5 * v * dt * dt * co * nw, nw * dt
    g = np.zeros((5, 2))
    g[0, 0], g[1, 0] = dt * co * kv, dt * si * kv
    g[0, 1], g[1, 1], g[2, 1] = -0.5 * v * dt * dt * si * kw, 0.5 * v * dt * dt * co * kw, dt * kw
    m = np.diag(face.odometry_var)
    P[:, :] = congruence(f, P) + congruence(g, m)
    P[3, 3] += face.scale_walk_var * dt
    P[4, 4] += face.scale_walk_var * dt
    x[0], x[1], x[2] = unicycle_kernel(x[0], x[1], th, v, w, dt)


@njit(cache=True)
def ekf_update(face, state, has_fix, fix):
    """:class:`PoseEKF`'s update with a fix ``(x0, y0, θ0)`` (when ``has_fix``); the first initialises."""
    if not has_fix:
        return
    x, P = state.x, state.P
    if state.started[0] == 0.0:
        reset_update(state, has_fix, fix)
        P[:, :] = 0.0
        for i in range(3):
            P[i, i] = face.fix_var[i]
        P[3, 3], P[4, 4] = face.scale_var, face.scale_var
        return
    r = np.diag(face.fix_var)
    y = fix - x[:3]
    y[2] = wrap_pi(y[2])
    s = P[:3, :3] + r
    k = gain(s, P[:, :3].copy())  # K = P Hᵀ S⁻¹, shape (5, 3)
    x[:] = x + mat_vec(k, y)
    ikh = np.eye(5)
    ikh[:, :3] -= k
    P[:, :] = congruence(ikh, P) + congruence(k, r)


class PoseEstimatorBase:
    """What the built-in pose estimators share: their state, ``predict`` and ``update``.

    Attributes:
        state: :class:`PoseState` (its arrays are what the compiled loop updates).
        face: the compiled settings (None but for the EKF).
    """

    face = None

    def __init__(self) -> None:
        self.state = PoseState.initial()

    @property
    def pose(self) -> list[float] | None:
        """The estimate ``(x̂0, ŷ0, θ̂0)``, None before the first fix."""
        return self.state.x[:3].tolist() if self.state.started[0] else None

    def _predict(self, has_odometry: bool, v: float, w: float, dt: float) -> None:
        """The kernel of the prediction (nothing by default: the last fix is held)."""

    def _update(self, has_fix: bool, fix: np.ndarray) -> None:
        reset_update(self.state, has_fix, fix)

    def predict(self, odometry: Odometry, dt: float) -> None:
        """Propagate over ``dt`` [s] with the odometry ``(v0, ω0)`` of the period (or None)."""
        v, w = odometry if odometry is not None else (0.0, 0.0)
        self._predict(odometry is not None, float(v), float(w), float(dt))

    def update(self, fix: Sequence[float] | None) -> list[float] | None:
        """Take a fix ``(x0, y0, θ0)`` (or None between fixes); returns the estimate."""
        z = np.zeros(3) if fix is None else np.asarray(fix, dtype=float)
        self._update(fix is not None, z)
        return self.pose


class RawPose(PoseEstimatorBase):
    """The last fix, held until the next one.

    Assumptions: fixes are exact and the robot barely moves between them.
    """


class DeadReckoning(PoseEstimatorBase):
    """Each fix resets the estimate; between fixes the odometry carries it (exact unicycle steps).

    Assumptions: fixes are exact; the odometry is exact over the time between
    two fixes. A noisy fix passes straight into the estimate.
    """

    def _predict(self, has_odometry: bool, v: float, w: float, dt: float) -> None:
        dead_reckoning_predict(self.state, has_odometry, v, w, dt)


class PoseEKF(PoseEstimatorBase):
    """An extended Kalman filter fusing the fixes with the wheel odometry, and learning the odometry's scales.

    State ``x = (x0, y0, θ0, k_v, k_ω)`` [m, m, rad, 1, 1], covariance ``P``
    (5 × 5). The robot moves at ``(k_v v, k_ω ω)`` for the odometry ``(v, ω)``:
    the scales absorb what the odometry cannot see, wheel slip under load and a
    rolling radius other than the nominal one. Prediction: the exact unicycle
    step under the scaled odometry, whose errors are white with std
    ``odometry_v_std`` [m/s] and ``odometry_w_std`` [rad/s] over each period;
    the scales are constant up to a random walk ``scale_walk_std`` [1/√s].
    Update: a fix ``z = (x0, y0, θ0) + e`` with ``e`` white, std ``fix_std``
    [m] per axis and ``fix_heading_std`` [rad] (the heading innovation is
    wrapped to ``(−π, π]``).

    The scales are observable from the fixes: a yaw-rate scale off by 1 % turns
    the heading 0.01 ω t away from the fixes. The hitch Kalman filter moves its
    chain model with the scaled command (``x[3:5]``), so slip does not become a
    hitch-angle offset.

    Assumptions: odometry and fix errors are white and independent; the
    odometry's scale errors are constant or slowly varying (std ``scale_std``
    at the start).

    Args:
        fix_std: fix position noise std [m].
        fix_heading_std: fix heading noise std [rad].
        odometry_v_std: odometry speed error std [m/s].
        odometry_w_std: odometry yaw-rate error std [rad/s].
        scale_std: initial std of the odometry's scales (0: the odometry's scale is exact).
        scale_walk_std: random walk of the scales [1/√s].
    """

    def __init__(
        self,
        *,
        fix_std: float,
        fix_heading_std: float,
        odometry_v_std: float,
        odometry_w_std: float,
        scale_std: float = 0.0,
        scale_walk_std: float = 0.0,
    ) -> None:
        super().__init__()
        self.face = EKFFace(
            fix_var=np.array([fix_std**2, fix_std**2, fix_heading_std**2]),
            odometry_var=np.array([odometry_v_std**2, odometry_w_std**2]),
            scale_var=scale_std**2,
            scale_walk_var=scale_walk_std**2,
        )

    def _predict(self, has_odometry: bool, v: float, w: float, dt: float) -> None:
        ekf_predict(self.face, self.state, has_odometry, v, w, dt)

    def _update(self, has_fix: bool, fix: np.ndarray) -> None:
        ekf_update(self.face, self.state, has_fix, fix)

    @property
    def scales(self) -> list[float] | None:
        """The odometry's scale estimates ``(k̂_v, k̂_ω)``, None before the first fix."""
        return self.state.x[3:].tolist() if self.state.started[0] else None


# -- the scenario keys it owns (the catalogue, trailersim.choices.catalogue, lists them) ----------------


FIX_NOISE_M = Key(
    name="estimator.fix_noise_m",
    type="number",
    doc="the filter's std of a fix's position error, per axis",
    default=Derived("sensors.loc_noise_m (at least 1 mm)", lambda v: max(v["sensors.loc_noise_m"], 1e-3)),
    unit="m",
    gt=0.0,
    le=10.0,
)
FIX_HEADING_NOISE_DEG = Key(
    name="estimator.fix_heading_noise_deg",
    type="number",
    doc="the filter's std of a fix's heading error",
    default=Derived(
        "sensors.loc_heading_noise_deg (at least 0.05°)",
        lambda v: max(v["sensors.loc_heading_noise_deg"], 0.05),
    ),
    unit="deg",
    gt=0.0,
    le=90.0,
)
ODOMETRY_V_MPS = Key(
    name="estimator.odometry_v_mps",
    type="number",
    doc="the filter's std of the odometry's speed error (wheel slip, encoder)",
    default=0.002,
    unit="m/s",
    gt=0.0,
    le=10.0,
)
ODOMETRY_W_RADPS = Key(
    name="estimator.odometry_w_radps",
    type="number",
    doc="the filter's std of the odometry's yaw-rate error (wheel slip, encoder)",
    default=0.005,
    unit="rad/s",
    gt=0.0,
    le=10.0,
)
ODOMETRY_SCALE_STD = Key(
    name="estimator.odometry_scale_std",
    type="number",
    doc="the filter's initial std of the odometry's speed and yaw-rate scales (slip, rolling radius): "
    "it learns them from the fixes (0: the odometry's scale is exact)",
    default=Derived(
        "0.02, or 3 × sensors.encoder_scale_std if larger",
        lambda v: max(0.02, 3.0 * v["sensors.encoder_scale_std"]),
    ),
    ge=0.0,
    le=1.0,
)
ODOMETRY_SCALE_WALK = Key(
    name="estimator.odometry_scale_walk",
    type="number",
    doc="the filter's random walk of the odometry's scales (slip that changes with the floor), per √s",
    default=0.0002,
    unit="1/√s",
    ge=0.0,
    le=1.0,
)
