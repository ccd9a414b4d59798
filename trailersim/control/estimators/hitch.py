"""Hitch-angle estimators: the potentiometer readings in, the estimate ``φ̂_1..φ̂_n`` out.

Why not the raw readings: a quantised or stuck potentiometer makes the
estimated trailer heading turn rigidly with the robot, and that estimate,
levered over the train's length, closes a fast loop of the wrong sign (an odd
number of trailers inverts ``ω``) that the real chain does not have. The
chain model under the robot's motion knows how the angles move; the
estimators below use it to different degrees.

Each has ``predict(v0, w0, dt)`` (how the robot moved over the last period:
the odometry times the scales the pose EKF learns, or the applied command)
and ``update(readings) -> estimate``; the first reading initialises. Their
compiled settings are one NamedTuple each (:class:`ObserverFace`,
:class:`KalmanFace`), their state one :class:`HitchState`; the loop reaches
them through :mod:`trailersim.control.catalogue`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numba import njit

from trailersim.control.estimators.small import congruence, gain, mat_mul_t, mat_vec
from trailersim.keys import Derived, Key, Values, same_as
from trailersim.kinematics.chain import Vehicle, velocities_into

FD_STEP_RAD = 1e-7  # finite-difference step of the Kalman filter's Jacobian


@njit(cache=True, inline="always")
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


UNREAD_VAR = 0.25  # [rad²] the variance of an angle not read at the start (0.5 rad either way)


class HitchState(NamedTuple):
    """A hitch estimator's state, updated in place by its kernels.

    Attributes:
        x: shape ``(4n,)``: ``φ̂_1..φ̂_n`` first (the estimate); the Kalman filter adds the shafts
            ``s``, the offsets ``b`` (which ``P`` covers) and the couplers ``c``.
        P: the Kalman filter's covariance of ``(φ, s, b)``, shape ``(3n, 3n)`` (unused by the others).
        started: ``(1,)`` once the first reading arrived.
        phi: the estimate ``φ̂``, a view of ``x[:n]``.
    """

    x: np.ndarray
    P: np.ndarray
    started: np.ndarray
    phi: np.ndarray

    @classmethod
    def zeros(cls, n: int) -> HitchState:
        x = np.zeros(4 * n)
        return cls(x, np.zeros((3 * n, 3 * n)), np.zeros(1), x[:n])


class ObserverFace(NamedTuple):
    """:class:`HitchObserver`'s compiled settings.

    Attributes:
        alpha: the correction step towards the readings per period (1: follow them).
    """

    alpha: float


def idle_observer() -> ObserverFace:
    """The observer's face while another hitch estimator is chosen (never read)."""
    return ObserverFace(0.0)


class KalmanFace(NamedTuple):
    """:class:`HitchKalman`'s compiled settings.

    Attributes:
        lag: the shafts' step towards the couplers per period (1: no compliance).
        meas_var: a reading's error variance [rad²].
        process_var: each angle's process-noise intensity [rad²/s].
        bias_walk_var: each offset's random-walk intensity [rad²/s].
        bias_prior_var: each offset's initial variance [rad²].
        half_play: half the couplers' dead band [rad] (0: none).
        delay: control periods a reading arrives late (0: at once): the filter applies it to its state of
            when it was taken and predicts again to now (:func:`kalman_step`).
        edge: the sensors' readable range either way [rad]: a reading at its edge (saturated) says only
            that the angle is beyond, and is not taken as a reading (π: no edge).
        xs, Ps, us: the replay's buffers over the last ``delay + 1`` periods: the predicted state and
            covariance of each, and the input ``(v0, ω0)`` it was predicted with; ``ring`` (int64, ``(1,)``)
            counts the periods.
    """

    lag: float
    meas_var: float
    process_var: float
    bias_walk_var: float
    bias_prior_var: float
    half_play: float
    delay: int
    edge: float
    xs: np.ndarray
    Ps: np.ndarray
    us: np.ndarray
    ring: np.ndarray


def _replay_buffers(delay: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rows = delay + 1
    return np.zeros((rows, 4 * n)), np.zeros((rows, 3 * n, 3 * n)), np.zeros((rows, 2)), np.zeros(1, np.int64)


def idle_kalman() -> KalmanFace:
    """The EKF's face while another hitch estimator is chosen (never read)."""
    return KalmanFace(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, math.pi, *_replay_buffers(0, 0))


@njit(cache=True, inline="always")
def raw_update(state, z):
    """The readings ``z`` (shape ``(n,)``) [rad] are the estimate; a missing one (NaN: late, dropped,
    unsensed) keeps the last (0 before the first)."""
    n = z.shape[0]
    state.started[0] = 1.0
    state.x[n:] = 0.0
    for i in range(n):
        if z[i] == z[i]:
            state.x[i] = z[i]


@njit(cache=True, inline="always")
def observer_predict(face, state, rear, front, v0, w0, dt):
    """:class:`HitchObserver`'s prediction: Euler over ``dt`` [s] of the chain under ``(v0, ω0)``."""
    n = front.shape[0]
    if state.started[0] == 0.0 or n == 0:
        return
    x = state.x
    rates = np.empty(n)
    rates_into(rear, front, v0, w0, x[:n], rates)
    for i in range(n):
        x[i] = x[i] + rates[i] * dt


@njit(cache=True, inline="always")
def observer_update(face, state, z):
    """:class:`HitchObserver`'s correction towards the readings ``z``; the first initialises."""
    if state.started[0] == 0.0:
        raw_update(state, z)
        return
    x = state.x
    for i in range(z.shape[0]):
        if z[i] == z[i]:  # a missing reading: the prediction alone
            x[i] = x[i] + face.alpha * (z[i] - x[i])


@njit(cache=True)
def kalman_predict(face, state, rear, front, v0, w0, dt):
    """:class:`HitchKalman`'s prediction over ``dt`` [s] under ``(v0, ω0)``: ``x ← f(x)``,
    ``P ← F P Fᵀ + Q``."""
    n = front.shape[0]
    if state.started[0] == 0.0 or n == 0:
        return
    x, P = state.x, state.P
    phi = x[:n]  # read before any write below
    rates = np.empty(n)
    rates_into(rear, front, v0, w0, phi, rates)
    a = face.lag
    half_play = face.half_play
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
    # Q: the angles' noise (reaching the shafts through the lag) and the offsets' walk, single products
    new = congruence(f, P)
    qd, qb = face.process_var * dt, face.bias_walk_var * dt
    for i in range(n):
        new[i, i] += qd * 1.0
        new[i, n + i] += qd * a
        new[n + i, i] += qd * a
        new[n + i, n + i] += qd * (a * a)
        new[2 * n + i, 2 * n + i] += qb * 1.0
    P[:, :] = new


@njit(cache=True)
def kalman_update(face, state, z):
    """:class:`HitchKalman`'s update with the readings ``z`` (shape ``(n,)``) [rad]; the first initialises.

    A missing reading (NaN) has no row in the update: its angle is predicted, and learnt only through
    the chain's coupling to the angles that are read; an angle missing at the start starts at 0 with
    the variance :data:`UNREAD_VAR`."""
    n = z.shape[0]
    x, P = state.x, state.P
    r2 = face.meas_var
    rows = np.empty(n, dtype=np.int64)  # the hitches read this period
    p = 0
    for i in range(n):
        if z[i] == z[i]:
            rows[p] = i
            p += 1
    if state.started[0] == 0.0:  # φ = s = z − b at the start, the couplers centred
        if p == 0 and n > 0:
            return  # nothing read yet: the train is taken as straight
        raw_update(state, z)
        x[n : 2 * n] = x[:n]
        x[3 * n :] = x[:n]
        vs, sb = r2 + face.bias_prior_var, face.bias_prior_var
        block = np.array([[vs, vs, -sb], [vs, vs, -sb], [-sb, -sb, sb]])
        P[:, :] = np.kron(block, np.eye(n))
        for i in range(n):
            if z[i] != z[i]:  # unread: the angle and its shaft, together, unknown
                for a in (i, n + i):
                    for b in (i, n + i):
                        P[a, b] += UNREAD_VAR
        return
    if p == 0:
        return
    # h = [0 I I] on the rows read: the reading is shaft plus offset. P hᵀ, h P hᵀ and h x are sums of
    # two terms: loops
    m = 3 * n
    ph = np.empty((m, p))
    for i in range(m):
        for j in range(p):
            ph[i, j] = P[i, n + rows[j]] + P[i, 2 * n + rows[j]]
    s = np.empty((p, p))
    innovation = np.empty(p)
    for i in range(p):
        ri = rows[i]
        for j in range(p):
            s[i, j] = ph[n + ri, j] + ph[2 * n + ri, j] + (r2 if i == j else 0.0)
        innovation[i] = z[ri] - (x[n + ri] + x[2 * n + ri])
    k = gain(s, ph)  # K = P hᵀ S⁻¹
    x[:m] += mat_vec(k, innovation)
    ikh = np.eye(m)
    for i in range(m):
        for j in range(p):
            ikh[i, n + rows[j]] -= k[i, j]
            ikh[i, 2 * n + rows[j]] -= k[i, j]
    new = congruence(ikh, P)
    kk = mat_mul_t(k, k)
    for i in range(m):
        for j in range(m):
            P[i, j] = new[i, j] + r2 * kk[i, j]  # Joseph form: stays symmetric positive


@njit(cache=True)
def kalman_step(face, state, rear, front, v0, w0, dt, z):
    """:class:`HitchKalman`'s period: the prediction under ``(v0, ω0)``, then the update with the readings
    ``z``. A reading at the sensors' edge is left out (censored); with a latency of ``face.delay`` periods
    the readings were taken that long ago, so the update is made on the state predicted for then, and the
    prediction is run again from there to now with the inputs of each period since (the state and
    covariance of every period kept in ``face``'s buffers)."""
    n = z.shape[0]
    if face.edge < math.pi:
        censored = z.copy()
        for i in range(n):
            if abs(censored[i]) >= face.edge - 1e-12:
                censored[i] = np.nan
        z = censored
    d = face.delay
    kalman_predict(face, state, rear, front, v0, w0, dt)
    if d == 0:
        kalman_update(face, state, z)
        return
    rows = d + 1
    k = face.ring[0]
    face.ring[0] = k + 1
    slot = k % rows
    face.xs[slot, :] = state.x
    face.Ps[slot, :, :] = state.P
    face.us[slot, 0], face.us[slot, 1] = v0, w0
    read = False
    for i in range(n):
        if z[i] == z[i]:
            read = True
    if k < d or not read:
        return  # nothing taken then (or nothing read): the prediction stands
    back = (k - d) % rows
    state.x[:] = face.xs[back]
    state.P[:, :] = face.Ps[back]
    kalman_update(face, state, z)
    for j in range(k - d + 1, k + 1):
        s = j % rows
        kalman_predict(face, state, rear, front, face.us[s, 0], face.us[s, 1], dt)
        face.xs[s, :] = state.x
        face.Ps[s, :, :] = state.P


class HitchEstimatorBase:
    """What the built-in hitch estimators share: their state, ``predict`` and ``update``.

    Attributes:
        state: :class:`HitchState` (its arrays are what the compiled loop updates).
        face: the compiled settings (None for the raw readings).
    """

    face = None

    def __init__(self, vehicle: Vehicle | None) -> None:
        self.vehicle = vehicle
        self.n = vehicle.trailers if vehicle is not None else 0
        self.state = HitchState.zeros(self.n)

    @property
    def phi(self) -> list[float] | None:
        """The angle estimate ``φ̂`` [rad], None before the first reading."""
        return self.state.x[: self.n].tolist() if self.state.started[0] else None

    def _predict(self, rear: np.ndarray, front: np.ndarray, v0: float, w0: float, dt: float) -> None:
        """The kernel of the prediction (nothing by default)."""

    def _update(self, z: np.ndarray) -> None:
        raw_update(self.state, z)

    def predict(self, v0: float, w0: float, dt: float) -> None:
        """Propagate the estimate over ``dt`` [s] under the robot's ``(v0 [m/s], ω0 [rad/s])``."""
        if self.vehicle is not None:
            v = self.vehicle
            self._predict(v.rear, v.front, float(v0), float(w0), float(dt))

    def update(self, readings: Sequence[float]) -> list[float]:
        """Take the readings ``φ_1..φ_n`` [rad]; the first initialises. Returns ``φ̂``."""
        if self.vehicle is None and not self.state.started[0]:  # a raw estimator made without the train
            self.n = len(readings)
            self.state = HitchState.zeros(self.n)
        self._update(np.asarray(readings, dtype=float))
        return self.phi


class RawHitch(HitchEstimatorBase):
    """The readings as they are.

    Assumptions: the readings are exact. Kept as the baseline (and to show why
    it is not enough).
    """

    def __init__(self, vehicle: Vehicle | None = None) -> None:
        super().__init__(vehicle)


class HitchObserver(HitchEstimatorBase):
    """A complementary filter: the chain model predicts ``φ``, the readings pull it back.

    Assumptions: the robot's motion over the last period is known exactly (no
    wheel slip), and the reading error averages out over the time constant
    (white noise does; a bias or a backlash offset does not: they pass through).

    Args:
        vehicle: link geometry (for the chain model).
        period_s: control period [s] (the step of the discrete correction).
        time_constant_s: correction time constant [s]; 0 follows the readings.
    """

    def __init__(self, vehicle: Vehicle, period_s: float, time_constant_s: float) -> None:
        super().__init__(vehicle)
        self.face = ObserverFace(alpha=period_s / (time_constant_s + period_s))

    def _predict(self, rear, front, v0, w0, dt) -> None:
        observer_predict(self.face, self.state, rear, front, v0, w0, dt)

    def _update(self, z: np.ndarray) -> None:
        observer_update(self.face, self.state, z)


class HitchKalman(HitchEstimatorBase):
    """An extended Kalman filter on the chain model and the potentiometer shafts, offsets as states.

    State ``x = (φ_1..φ_n, s_1..s_n, b_1..b_n, c_1..c_n)``, shape ``(4n,)``: the
    hitch angles, the potentiometer shaft angles, the reading offsets and the
    couplers; covariance ``P`` of the first three, shape ``(3n, 3n)``.
    Prediction: ``φ̇ = ω_{i−1} − ω_i`` of the chain under the robot's motion
    (the odometry times the pose EKF's scales) (Euler over the period, Jacobian by finite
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

    Assumptions: the robot's motion moves the chain as the kinematic model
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
        latency_s: how late a reading arrives [s] (whole periods): replayed, see :func:`kalman_step`.
        range_rad: the sensors' readable range either way [rad]: a reading at its edge is left out.
    """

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
        latency_s: float = 0.0,
        range_rad: float = math.pi,
    ) -> None:
        super().__init__(vehicle)
        delay = round(latency_s / period_s)
        xs, ps, us, ring = _replay_buffers(delay, self.n)
        self.face = KalmanFace(
            lag=1.0 - math.exp(-period_s / compliance_s) if compliance_s > 0 else 1.0,
            meas_var=meas_std**2,
            process_var=process_std**2,
            bias_walk_var=bias_walk_std**2,
            bias_prior_var=bias_prior_std**2,
            half_play=0.5 * backlash,
            delay=delay,
            edge=min(range_rad, math.pi),
            xs=xs,
            Ps=ps,
            us=us,
            ring=ring,
        )

    def _predict(self, rear, front, v0, w0, dt) -> None:
        kalman_predict(self.face, self.state, rear, front, v0, w0, dt)

    def _update(self, z: np.ndarray) -> None:
        kalman_update(self.face, self.state, z)

    @property
    def bias(self) -> list[float] | None:
        """The offset estimate ``b̂`` [rad]."""
        return self.state.x[2 * self.n : 3 * self.n].tolist() if self.state.started[0] else None


# -- the scenario keys it owns (the catalogue, trailersim.choices.catalogue, lists them) ----------------


def _pot_noise_deg(values: Values) -> float:
    """The reading error the sensors declare: white noise, the ADC step, and the backlash.

    The backlash error is not white (it sticks, then flips when the turn does); counting the whole
    band as one standard deviation keeps the filter from chasing it.
    """
    quantum = (
        values["sensors.pot_range_deg"] / 2 ** values["sensors.adc_bits"]
        if values["sensors.adc_bits"]
        else 0.0
    )
    var = values["sensors.pot_noise_deg"] ** 2 + quantum**2 / 12 + values["sensors.pot_backlash_deg"] ** 2
    return min(max(math.sqrt(var), 0.05), 90.0)  # within the key's own bound


def _bias_prior_deg(values: Values) -> float:
    """The offset a potentiometer may read with: its declared bias, or where the coupler sits in its band."""
    bias = max((abs(b) for b in values["sensors.pot_bias_deg"]), default=0.0)
    return max(bias, values["sensors.pot_backlash_deg"] / 2, 0.01)


HITCH_FILTER_S = Key(
    name="estimator.hitch_filter_s",
    type="number",
    doc="time constant of the observer's pull towards the readings (0: raw readings)",
    default=0.3,
    unit="s",
    ge=0.0,
    le=100.0,
)
HITCH_NOISE_DEG = Key(
    name="estimator.hitch_noise_deg",
    type="number",
    doc="the filter's std of a reading's error",
    default=Derived("from [sensors]: √(noise² + backlash² + ADC step²/12), at least 0.05°", _pot_noise_deg),
    unit="deg",
    gt=0.0,
    le=90.0,
)
HITCH_COMPLIANCE_S = Key(
    name="estimator.hitch_compliance_s",
    type="number",
    doc="the filter's lag of the potentiometer shafts behind the kingpins",
    default=same_as("sensors.pot_compliance_s"),
    unit="s",
    ge=0.0,
    le=100.0,
)
HITCH_BACKLASH_DEG = Key(
    name="estimator.hitch_backlash_deg",
    type="number",
    doc="the filter's dead band of the potentiometer couplers "
    "(how far the kingpin turns back before the shaft follows)",
    default=same_as("sensors.pot_backlash_deg"),
    unit="deg",
    ge=0.0,
    le=90.0,
)
HITCH_LATENCY_S = Key(
    name="estimator.hitch_latency_s",
    type="number",
    doc="how late the filter takes each reading to be: it updates its state of then and predicts again "
    "to now",
    default=same_as("sensors.hitch_latency_s"),
    unit="s",
    ge=0.0,
    le=5.0,
    check=lambda value, v: (
        None
        if abs(value * v["controller.rate_hz"] - round(value * v["controller.rate_hz"])) < 1e-6
        else "a whole number of control periods (1 / controller.rate_hz)"
    ),
)
HITCH_RANGE_DEG = Key(
    name="estimator.hitch_range_deg",
    type="number",
    doc="the filter leaves out readings at this range's edge (a saturated sensor says only 'beyond')",
    default=Derived(
        "sensors.hitch_range_deg (180: none)",
        lambda v: 180.0 if v["sensors.hitch_range_deg"] is None else v["sensors.hitch_range_deg"],
    ),
    unit="deg",
    gt=0.0,
    le=180.0,
)
HITCH_PROCESS_DEGPS = Key(
    name="estimator.hitch_process_degps",
    type="number",
    doc="the filter's process noise of each angle (model error, slip) per √s: worse readings, more model",
    default=Derived(
        "0.15 deg²/√s ÷ estimator.hitch_noise_deg", lambda v: 0.15 / v["estimator.hitch_noise_deg"]
    ),
    unit="deg/√s",
    gt=0.0,
    le=100.0,
)
BIAS_PRIOR_DEG = Key(
    name="estimator.bias_prior_deg",
    type="number",
    doc="the filter's initial std of each potentiometer's bias",
    default=Derived("the declared bias or half the backlash, at least 0.01°", _bias_prior_deg),
    unit="deg",
    gt=0.0,
    le=90.0,
)
BIAS_WALK_DEGPS = Key(
    name="estimator.bias_walk_degps",
    type="number",
    doc="the filter's random walk of each bias (a backlash offset drifts), std per √s",
    default=0.0,
    unit="deg/√s",
    ge=0.0,
    le=100.0,
)
