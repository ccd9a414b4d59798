"""Hitch-angle estimators: the potentiometer readings in, the estimate ``φ̂_1..φ̂_n`` out.

Why not the raw readings: a quantised or stuck potentiometer makes the
estimated trailer heading turn rigidly with the robot, and that estimate,
levered over the train's length, closes a fast loop of the wrong sign (an odd
number of trailers inverts ``ω``) that the real chain does not have. The
chain model under the applied command knows how the angles move; the
estimators below use it to different degrees.

Each has ``predict(v0, w0, dt)`` (the applied command over the last period)
and ``update(readings) -> estimate``; the first reading initialises.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from trailersim.kinematics.chain import Vehicle, velocities_into

RAW, OBSERVER, KALMAN = 0, 1, 2  # the kernels' codes of the estimators
FD_STEP_RAD = 1e-7  # finite-difference step of the Kalman filter's Jacobian


@njit(cache=True)
def rates_into(rear, front, v0, w0, phi, out):
    """``dφ_i/dt = ω_{i−1} − ω_i`` [rad/s] under ``(v0, ω0)`` into ``out``, shape ``(n,)``."""
    n = phi.shape[0]
    vw = np.empty((2, n + 1))
    v, w = vw[0], vw[1]
    velocities_into(rear, front, v0, w0, phi, v, w)
    for i in range(n):
        out[i] = w[i] - w[i + 1]


@njit(cache=True)
def jacobian_kernel(rear, front, v0, w0, phi):
    """``∂φ̇/∂φ`` [1/s], shape ``(n, n)``, by forward differences of step :data:`FD_STEP_RAD`."""
    n = phi.shape[0]
    base, shifted_rates, jac = np.empty(n), np.empty(n), np.empty((n, n))
    rates_into(rear, front, v0, w0, phi, base)
    for j in range(n):
        shifted = phi.copy()
        shifted[j] += FD_STEP_RAD
        rates_into(rear, front, v0, w0, shifted, shifted_rates)
        for i in range(n):
            jac[i, j] = (shifted_rates[i] - base[i]) / FD_STEP_RAD
    return jac


@njit(cache=True)
def hitch_predict(kind, rear, front, prm, x, P, started, v0, w0, dt):
    """Propagate a hitch estimator over ``dt`` [s] under the applied ``(v0, ω0)``.

    ``prm`` is :attr:`HitchEstimatorBase.prm`; ``x`` (shape ``(3n,)``, ``φ̂`` first), ``P`` (shape
    ``(3n, 3n)``, the Kalman filter's) and ``started`` (shape ``(1,)``) its state, updated in place.
    """
    n = front.shape[0]
    if kind == RAW or started[0] == 0.0 or n == 0:
        return
    phi = x[:n]  # read before any write below
    rates = np.empty(n)
    rates_into(rear, front, v0, w0, phi, rates)
    if kind == OBSERVER:
        for i in range(n):
            x[i] = x[i] + rates[i] * dt
        return
    a = prm[1]
    q_phi, q_bias, half_play = prm[3], prm[4], prm[6]
    a_phi = np.eye(n) + dt * jacobian_kernel(rear, front, v0, w0, phi)
    x[:n] += dt * rates
    if half_play:  # the coupler follows the kingpin once it has moved half the dead band away
        for i in range(n):
            x[3 * n + i] = min(max(x[3 * n + i], x[i] - half_play), x[i] + half_play)
        x[n : 2 * n] += a * (x[3 * n :] - x[n : 2 * n])
    else:
        x[n : 2 * n] += a * (x[:n] - x[n : 2 * n])
    f = np.eye(3 * n)
    f[:n, :n] = a_phi
    f[n : 2 * n, :n] = a * a_phi
    f[n : 2 * n, n : 2 * n] = (1.0 - a) * np.eye(n)
    # P ← F P Fᵀ + Q. The products keep BLAS (NumPy's order of sums: the bits of 0.1); Q, whose entries
    # are single products (the angles' noise reaching the shafts through the lag, the offsets' walk),
    # is added in place
    new = f @ P @ f.T
    qd, qb = q_phi * dt, q_bias * dt
    for i in range(n):
        new[i, i] += qd * 1.0
        new[i, n + i] += qd * a
        new[n + i, i] += qd * a
        new[n + i, n + i] += qd * (a * a)
        new[2 * n + i, 2 * n + i] += qb * 1.0
    P[:, :] = new


@njit(cache=True)
def hitch_update(kind, prm, x, P, started, z):
    """Take the readings ``z`` (shape ``(n,)``) [rad]; the estimate is then ``x[:n]``."""
    n = z.shape[0]
    alpha, r2, bias_var = prm[0], prm[2], prm[5]
    if kind == RAW or started[0] == 0.0:
        started[0] = 1.0
        x[:] = 0.0
        x[:n] = z
        if kind == KALMAN:  # φ = s = z − b at the start, the couplers centred
            x[n : 2 * n] = z
            x[3 * n :] = z
            vs, sb = r2 + bias_var, bias_var
            block = np.array([[vs, vs, -sb], [vs, vs, -sb], [-sb, -sb, sb]])
            P[:, :] = np.kron(block, np.eye(n))
        return
    if kind == OBSERVER:
        for i in range(n):
            x[i] = x[i] + alpha * (z[i] - x[i])
        return
    if n == 0:
        return
    # h = [0 I I]: the reading is shaft plus offset. P hᵀ, h P hᵀ and h x are sums of two terms (exact in any
    # order): loops; the products of many terms keep BLAS, in NumPy's layouts (the bits of 0.1)
    m = 3 * n
    ph = np.empty((m, n))
    for i in range(m):
        for j in range(n):
            ph[i, j] = P[i, n + j] + P[i, 2 * n + j]
    s = np.empty((n, n))
    innovation = np.empty(n)
    for i in range(n):
        for j in range(n):
            s[i, j] = ph[n + i, j] + ph[2 * n + i, j] + (r2 if i == j else 0.0)
        innovation[i] = z[i] - (x[n + i] + x[2 * n + i])
    k = np.asfortranarray(np.linalg.solve(s, ph.T.copy()).T)  # K = P hᵀ S⁻¹
    x[:m] += k @ innovation
    ikh = np.eye(m)
    for i in range(m):
        for j in range(n):
            ikh[i, n + j] -= k[i, j]
            ikh[i, 2 * n + j] -= k[i, j]
    new = ikh @ P @ ikh.T
    kk = k @ k.T
    for i in range(m):
        for j in range(m):
            P[i, j] = new[i, j] + r2 * kk[i, j]  # Joseph form: stays symmetric positive


class HitchEstimatorBase:
    """What the three hitch estimators share: their state for the kernels, ``predict`` and ``update``.

    Attributes:
        kind: the kernels' code (:data:`RAW`, :data:`OBSERVER`, :data:`KALMAN`).
        prm: ``(α, lag, r², q_φ, q_b, σ_b², h)``, shape ``(7,)``: the observer's correction step, the
            Kalman filter's shaft lag, reading variance, process and offset-walk intensities, prior
            offset variance and half the couplers' dead band.
        x: the state, shape ``(4n,)``: ``φ̂`` (then, for the Kalman filter, shafts and offsets, which
            ``P`` covers, and the couplers).
        P: the Kalman filter's covariance, shape ``(3n, 3n)`` (unused by the others).
        started: ``(1,)`` once the first reading arrived.
    """

    kind = RAW

    def __init__(self, vehicle: Vehicle | None, prm: Sequence[float] = (0.0,) * 7) -> None:
        self.vehicle = vehicle
        n = vehicle.trailers if vehicle is not None else 0
        self.n = n
        self.prm = np.array(prm, dtype=float)
        self.x = np.zeros(4 * n)
        self.P = np.zeros((3 * n, 3 * n))
        self.started = np.zeros(1)

    @property
    def phi(self) -> list[float] | None:
        """The angle estimate ``φ̂`` [rad], None before the first reading."""
        return self.x[: self.n].tolist() if self.started[0] else None

    def predict(self, v0: float, w0: float, dt: float) -> None:
        """Propagate the estimate over ``dt`` [s] under the applied ``(v0 [m/s], ω0 [rad/s])``."""
        if self.vehicle is None:  # a raw estimator: nothing to propagate
            return
        v = self.vehicle
        hitch_predict(
            self.kind,
            v.rear,
            v.front,
            self.prm,
            self.x,
            self.P,
            self.started,
            float(v0),
            float(w0),
            float(dt),
        )

    def update(self, readings: Sequence[float]) -> list[float]:
        """Take the readings ``φ_1..φ_n`` [rad]; the first initialises. Returns ``φ̂``."""
        if self.vehicle is None and not self.started[0]:  # a raw estimator made without the train
            self.n = len(readings)
            self.x, self.P = np.zeros(4 * self.n), np.zeros((3 * self.n, 3 * self.n))
        hitch_update(self.kind, self.prm, self.x, self.P, self.started, np.asarray(readings, dtype=float))
        return self.phi


class RawHitch(HitchEstimatorBase):
    """The readings as they are.

    Assumptions: the readings are exact. Kept as the baseline (and to show why
    it is not enough).
    """

    kind = RAW

    def __init__(self, vehicle: Vehicle | None = None) -> None:
        super().__init__(vehicle)


class HitchObserver(HitchEstimatorBase):
    """A complementary filter: the chain model predicts ``φ``, the readings pull it back.

    Assumptions: the command applied over the last period is known exactly (no
    wheel slip), and the reading error averages out over the time constant
    (white noise does; a bias or a backlash offset does not: they pass through).

    Args:
        vehicle: link geometry (for the chain model).
        period_s: control period [s] (the step of the discrete correction).
        time_constant_s: correction time constant [s]; 0 follows the readings.
    """

    kind = OBSERVER

    def __init__(self, vehicle: Vehicle, period_s: float, time_constant_s: float) -> None:
        super().__init__(vehicle, (period_s / (time_constant_s + period_s), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))


class HitchKalman(HitchEstimatorBase):
    """An extended Kalman filter on the chain model and the potentiometer shafts, offsets as states.

    State ``x = (φ_1..φ_n, s_1..s_n, b_1..b_n)``, shape ``(3n,)``: the hitch
    angles, the potentiometer shaft angles and the reading offsets; covariance
    ``P``, shape ``(3n, 3n)``. Prediction: ``φ̇ = ω_{i−1} − ω_i`` of the chain
    under the applied command (Euler over the period, Jacobian by finite
    differences); the shaft follows the kingpin through the coupler's
    torsional compliance, ``s ← s + a (φ − s)`` with ``a = 1 − exp(−dt/τ)``
    (``τ = 0``: ``s = φ``); the offsets are constant up to a slow random walk.
    Measurement: ``z = s + b + e``.

    With a dead band ``backlash`` (the coupler's play, a play operator), the
    shaft follows the coupler ``c`` instead of the kingpin: ``c`` moves only
    once ``φ̂`` is half the band away, ``c ← clamp(c, φ̂ − h, φ̂ + h)``
    (``x[3n:]``), so a reversal of the turn reads as the kingpin crossing the
    band, not as noise or a new offset. The filter keeps ``∂s/∂φ`` as without
    play (a correction of ``φ̂`` goes through in contact; inside the band the
    prediction carries it). Without the play modelled, the band reads as an
    offset that flips with every reversal, and the controller, fed an
    estimate that lags the reversals, closes a limit cycle on it.

    Assumptions: the applied command moves the chain as the kinematic model
    says, up to white process noise ``process_std`` [rad/√s] on each angle
    (wheel slip, model error); the shaft lags the kingpin with the time
    constant ``compliance_s``; each potentiometer reads with an offset that is
    constant up to a random walk ``bias_walk_std`` [rad/√s] (its bias; with
    the play not modelled, also where the coupler sits in its dead band),
    unknown at the start (std ``bias_prior_std`` [rad]); the rest of the
    reading error is white, std ``meas_std`` [rad]. The offsets are observable
    because the chain fixes ``φ`` from ``(v0, ω0)``: on a steady arc the angles
    must be the steady-state ones, and reversing, any offset of ``φ`` would grow.

    Args:
        vehicle: link geometry.
        meas_std: reading noise std [rad].
        process_std: process noise std of each angle [rad/√s].
        bias_prior_std: initial offset std [rad].
        bias_walk_std: offset random walk std [rad/√s].
        compliance_s: the shafts' lag behind the kingpins [s] (0: none).
        backlash: the couplers' dead band [rad] (0: none).
        period_s: control period [s] (the step of the lag).
    """

    kind = KALMAN
    FD_STEP_RAD = FD_STEP_RAD

    def __init__(
        self,
        vehicle: Vehicle,
        *,
        meas_std: float,
        process_std: float,
        bias_prior_std: float,
        bias_walk_std: float,
        compliance_s: float = 0.0,
        backlash: float = 0.0,
        period_s: float = 0.01,
    ) -> None:
        lag = 1.0 - math.exp(-period_s / compliance_s) if compliance_s > 0 else 1.0
        super().__init__(
            vehicle,
            (0.0, lag, meas_std**2, process_std**2, bias_walk_std**2, bias_prior_std**2, 0.5 * backlash),
        )

    @property
    def bias(self) -> list[float] | None:
        """The offset estimate ``b̂`` [rad]."""
        return self.x[2 * self.n : 3 * self.n].tolist() if self.started[0] else None

    def jacobian(self, v0: float, w0: float, phi: Sequence[float]) -> np.ndarray:
        """``∂φ̇/∂φ`` [1/s], shape ``(n, n)``, by forward differences."""
        v = self.vehicle
        return jacobian_kernel(v.rear, v.front, float(v0), float(w0), np.asarray(phi, dtype=float))
