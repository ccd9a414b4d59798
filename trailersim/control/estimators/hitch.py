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

from trailersim.kinematics.chain import Vehicle, chain_velocities


class RawHitch:
    """The readings as they are.

    Assumptions: the readings are exact. Kept as the baseline (and to show why
    it is not enough).
    """

    def __init__(self) -> None:
        self.phi: list[float] | None = None

    def predict(self, v0: float, w0: float, dt: float) -> None:
        """Nothing to propagate."""

    def update(self, readings: Sequence[float]) -> list[float]:
        self.phi = list(readings)
        return self.phi


class HitchObserver:
    """A complementary filter: the chain model predicts ``φ``, the readings pull it back.

    Assumptions: the command applied over the last period is known exactly (no
    wheel slip), and the reading error averages out over the time constant
    (white noise does; a bias or a backlash offset does not: they pass through).

    Args:
        vehicle: link geometry (for the chain model).
        period_s: control period [s] (the step of the discrete correction).
        time_constant_s: correction time constant [s]; 0 follows the readings.

    Attributes:
        phi: the estimate ``φ_1..φ_n`` [rad], None before the first reading.
    """

    def __init__(self, vehicle: Vehicle, period_s: float, time_constant_s: float) -> None:
        self.vehicle = vehicle
        self._alpha = period_s / (time_constant_s + period_s)
        self.phi: list[float] | None = None

    def predict(self, v0: float, w0: float, dt: float) -> None:
        """Propagate the estimate over ``dt`` [s] under the applied ``(v0 [m/s], ω0 [rad/s])``."""
        if self.phi is None:
            return
        _, w = chain_velocities(self.vehicle, v0, w0, self.phi)
        self.phi = [p + (w[i] - w[i + 1]) * dt for i, p in enumerate(self.phi)]

    def update(self, readings: Sequence[float]) -> list[float]:
        """Correct towards the readings ``φ_1..φ_n`` [rad]; the first reading initialises."""
        if self.phi is None:
            self.phi = list(readings)
        else:
            a = self._alpha
            self.phi = [p + a * (m - p) for p, m in zip(self.phi, readings, strict=True)]
        return self.phi


def hitch_rates(vehicle: Vehicle, v0: float, w0: float, phi: Sequence[float]) -> np.ndarray:
    """``dφ_i/dt = ω_{i−1} − ω_i`` [rad/s] under ``(v0, ω0)``, shape ``(n,)``."""
    _, w = chain_velocities(vehicle, v0, w0, phi)
    return np.asarray(w[:-1]) - np.asarray(w[1:])


class HitchKalman:
    """An extended Kalman filter on the chain model and the potentiometer shafts, offsets as states.

    State ``x = (φ_1..φ_n, s_1..s_n, b_1..b_n)``, shape ``(3n,)``: the hitch
    angles, the potentiometer shaft angles and the reading offsets; covariance
    ``P``, shape ``(3n, 3n)``. Prediction: ``φ̇ = ω_{i−1} − ω_i`` of the chain
    under the applied command (Euler over the period, Jacobian by finite
    differences); the shaft follows the kingpin through the coupler's
    torsional compliance, ``s ← s + a (φ − s)`` with ``a = 1 − exp(−dt/τ)``
    (``τ = 0``: ``s = φ``); the offsets are constant up to a slow random walk.
    Measurement: ``z = s + b + e``.

    Assumptions: the applied command moves the chain as the kinematic model
    says, up to white process noise ``process_std`` [rad/√s] on each angle
    (wheel slip, model error); the shaft lags the kingpin with the time
    constant ``compliance_s``; each potentiometer reads with an offset that is
    constant up to a random walk ``bias_walk_std`` [rad/√s] (its bias, and
    where the coupler sits in its dead band, which changes only when the turn
    does), unknown at the start (std ``bias_prior_std`` [rad]); the rest of the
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
        period_s: control period [s] (the step of the lag).
    """

    FD_STEP_RAD = 1e-7  # finite-difference step of the Jacobian

    def __init__(
        self,
        vehicle: Vehicle,
        *,
        meas_std: float,
        process_std: float,
        bias_prior_std: float,
        bias_walk_std: float,
        compliance_s: float = 0.0,
        period_s: float = 0.01,
    ) -> None:
        self.vehicle = vehicle
        n = vehicle.trailers
        self.n = n
        self._lag = 1.0 - math.exp(-period_s / compliance_s) if compliance_s > 0 else 1.0
        self._r2 = meas_std**2
        self._q_phi = process_std**2
        self._q_bias = bias_walk_std**2
        self._bias_var = bias_prior_std**2
        self.x: np.ndarray | None = None
        self.P: np.ndarray | None = None

    @property
    def phi(self) -> list[float] | None:
        """The angle estimate ``φ̂`` [rad]."""
        return None if self.x is None else self.x[: self.n].tolist()

    @property
    def bias(self) -> list[float] | None:
        """The offset estimate ``b̂`` [rad]."""
        return None if self.x is None else self.x[2 * self.n :].tolist()

    def jacobian(self, v0: float, w0: float, phi: Sequence[float]) -> np.ndarray:
        """``∂φ̇/∂φ`` [1/s], shape ``(n, n)``, by forward differences."""
        n, h = self.n, self.FD_STEP_RAD
        base = hitch_rates(self.vehicle, v0, w0, phi)
        jac = np.empty((n, n))
        for j in range(n):
            shifted = list(phi)
            shifted[j] += h
            jac[:, j] = (hitch_rates(self.vehicle, v0, w0, shifted) - base) / h
        return jac

    def predict(self, v0: float, w0: float, dt: float) -> None:
        """Propagate state and covariance over ``dt`` [s] under the applied command."""
        if self.x is None or not self.n:
            return
        n, a = self.n, self._lag
        phi = self.x[:n].tolist()
        a_phi = np.eye(n) + dt * self.jacobian(v0, w0, phi)
        self.x[:n] += dt * hitch_rates(self.vehicle, v0, w0, phi)
        self.x[n : 2 * n] += a * (self.x[:n] - self.x[n : 2 * n])
        f = np.eye(3 * n)
        f[:n, :n] = a_phi
        f[n : 2 * n, :n] = a * a_phi
        f[n : 2 * n, n : 2 * n] = (1.0 - a) * np.eye(n)
        g = np.vstack([np.eye(n), a * np.eye(n)])  # the angles' process noise reaches the shafts too
        q = np.zeros((3 * n, 3 * n))
        q[: 2 * n, : 2 * n] = self._q_phi * dt * (g @ g.T)
        q[2 * n :, 2 * n :] = self._q_bias * dt * np.eye(n)
        self.P = f @ self.P @ f.T + q

    def update(self, readings: Sequence[float]) -> list[float]:
        """Take the readings ``z`` [rad]; returns ``φ̂``."""
        n = self.n
        z = np.asarray(readings, dtype=float)
        if self.x is None:
            self.x = np.concatenate([z, z, np.zeros(n)])
            vs, sb = self._r2 + self._bias_var, self._bias_var
            block = np.array([[vs, vs, -sb], [vs, vs, -sb], [-sb, -sb, sb]])
            self.P = np.kron(block, np.eye(n))  # φ = s = z − b at the start
            return self.phi
        if not n:
            return []
        h = np.hstack([np.zeros((n, n)), np.eye(n), np.eye(n)])
        ph = self.P @ h.T
        s = h @ ph + np.eye(n) * self._r2
        k = np.linalg.solve(s, ph.T).T
        self.x += k @ (z - h @ self.x)
        ikh = np.eye(3 * n) - k @ h
        self.P = ikh @ self.P @ ikh.T + self._r2 * (k @ k.T)  # Joseph form: stays symmetric positive
        return self.phi
