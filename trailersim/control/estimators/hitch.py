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
from trailersim.kinematics.angles import wrap_pi
from trailersim.kinematics.chain import Vehicle, velocities_into
from trailersim.world.sight import sight_into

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
        cam_var_per_m2: a camera reading's error variance per square metre of the marker's distance
            [rad²/m²] (:mod:`trailersim.sensors.camera`).
        cam_delay: control periods a camera frame arrives late.
        footprints: rows ``(width, front, rear)`` [m] per body 0..n, shape ``(n + 1, 3)``: where the camera
            and the markers sit (the distance of each, for its variance).
        xs, Ps, us: the replay's buffers over the last ``max(delay, cam_delay) + 1`` periods: the predicted
            state and covariance of each, and the input ``(v0, ω0)`` it was predicted with; ``began``
            whether the filter had started then (1.0); ``zs``, ``zcs`` the potentiometer and camera readings
            taken in each (NaN: none, or not arrived yet); ``ring`` (int64, ``(1,)``) counts the periods.
    """

    lag: float
    meas_var: float
    process_var: float
    bias_walk_var: float
    bias_prior_var: float
    half_play: float
    delay: int
    edge: float
    cam_var_per_m2: float
    cam_delay: int
    footprints: np.ndarray
    xs: np.ndarray
    Ps: np.ndarray
    us: np.ndarray
    began: np.ndarray
    zs: np.ndarray
    zcs: np.ndarray
    ring: np.ndarray


CAM_VAR_FLOOR = math.radians(0.05) ** 2  # [rad²] the least variance a camera reading is given (as a pot's)


def _replay_buffers(depth: int, n: int) -> dict[str, np.ndarray]:
    rows = depth + 1
    return {
        "xs": np.zeros((rows, 4 * n)),
        "Ps": np.zeros((rows, 3 * n, 3 * n)),
        "us": np.zeros((rows, 2)),
        "began": np.zeros(rows),
        "zs": np.full((rows, n), np.nan),
        "zcs": np.full((rows, n), np.nan),
        "ring": np.zeros(1, np.int64),
    }


def idle_kalman() -> KalmanFace:
    """The EKF's face while another hitch estimator is chosen (never read)."""
    return KalmanFace(
        lag=1.0,
        meas_var=0.0,
        process_var=0.0,
        bias_walk_var=0.0,
        bias_prior_var=0.0,
        half_play=0.0,
        delay=0,
        edge=math.pi,
        cam_var_per_m2=0.0,
        cam_delay=0,
        footprints=np.zeros((0, 3)),
        **_replay_buffers(0, 0),
    )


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
    ``P ← F P Fᵀ + Q``.

    An angle that no reading informs (behind the last sensed hitch, or a trailer out of the camera's
    view) grows uncertain as the reversing chain model runs it open loop; its variance is capped at
    :data:`UNREAD_VAR` (a hitch's physical spread), its row and column (and its shaft's) scaled down
    together. Unbounded, a later reading would meet a covariance of many rad² and, with the chain's
    angles periodic in 2π, throw the estimate whole turns away."""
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
    for i in range(n):  # an angle no reading informs is at most as uncertain as one never read
        if new[i, i] > UNREAD_VAR:
            c = math.sqrt(UNREAD_VAR / new[i, i])
            for row in (i, n + i):  # the angle and its shaft, together (row and column: stays positive)
                for j in range(3 * n):
                    new[row, j] *= c
                    new[j, row] *= c
    P[:, :] = new


@njit(cache=True)
def kalman_update(face, state, rear, front, z, zc):
    """:class:`HitchKalman`'s update with the potentiometer readings ``z`` and the camera readings ``zc``
    (shapes ``(n,)``) [rad]; the first reading initialises.

    A missing reading (NaN) has no row in the update: its angle is predicted, and learnt only through
    the chain's coupling to the angles that are read; an angle missing at the start starts at 0 with
    the variance :data:`UNREAD_VAR`. A potentiometer reads its shaft plus its offset; the camera reads
    trailer i's yaw relative to the robot, ``φ_1 + … + φ_i``, with a variance that grows with the
    square of the marker's distance (from the estimate, :func:`~trailersim.world.sight.sight_into`)."""
    n = z.shape[0]
    x, P = state.x, state.P
    r2 = face.meas_var
    rows = np.empty(n, dtype=np.int64)  # the hitches read this period
    p = 0
    for i in range(n):
        if z[i] == z[i]:
            rows[p] = i
            p += 1
    cams = np.empty(n, dtype=np.int64)  # the trailers the camera read (none without the bodies' footprints)
    q = 0
    for i in range(n if face.footprints.shape[0] == n + 1 else 0):
        if zc[i] == zc[i]:
            cams[q] = i
            q += 1
    if state.started[0] == 0.0:  # φ = s = z − b at the start, the couplers centred
        if p == 0 and q == 0 and n > 0:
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
        if q == 0:
            return
        p = 0  # the potentiometers' readings made the start: the camera's rows follow
    if p + q == 0:
        return
    var = np.empty(p + q)  # each row's reading variance
    var[:p] = r2
    if q:
        dist, seen = np.empty(n), np.empty(n)
        sight_into(rear, front, face.footprints, x[:n], math.pi, math.inf, dist, seen)
        for j in range(q):
            var[p + j] = max(face.cam_var_per_m2 * dist[cams[j]] ** 2, CAM_VAR_FLOOR)
    # h: [0 I I] on the potentiometer rows (shaft plus offset), [1 … 1 0 …] (the first i + 1 angles) on the
    # camera's. P hᵀ, h P hᵀ and h x are sums: loops
    m = 3 * n
    t = p + q
    ph = np.empty((m, t))
    for i in range(m):
        for j in range(p):
            ph[i, j] = P[i, n + rows[j]] + P[i, 2 * n + rows[j]]
        for j in range(q):
            acc = 0.0
            for col in range(cams[j] + 1):
                acc += P[i, col]
            ph[i, p + j] = acc
    s = np.empty((t, t))
    innovation = np.empty(t)
    for i in range(p):
        ri = rows[i]
        for j in range(t):
            s[i, j] = ph[n + ri, j] + ph[2 * n + ri, j] + (r2 if i == j else 0.0)
        innovation[i] = z[ri] - (x[n + ri] + x[2 * n + ri])
    for i in range(p, t):
        ci = cams[i - p]
        predicted = 0.0
        for col in range(ci + 1):
            predicted += x[col]
        for j in range(t):
            acc = 0.0
            for col in range(ci + 1):
                acc += ph[col, j]
            s[i, j] = acc + (var[i] if i == j else 0.0)
        innovation[i] = wrap_pi(zc[ci] - predicted)
    k = gain(s, ph)  # K = P hᵀ S⁻¹
    x[:m] += mat_vec(k, innovation)
    ikh = np.eye(m)
    for i in range(m):
        for j in range(p):
            ikh[i, n + rows[j]] -= k[i, j]
            ikh[i, 2 * n + rows[j]] -= k[i, j]
        for j in range(q):
            for col in range(cams[j] + 1):
                ikh[i, col] -= k[i, p + j]
    new = congruence(ikh, P)
    if q == 0:
        kk = mat_mul_t(k, k)
        for i in range(m):
            for j in range(m):
                P[i, j] = new[i, j] + r2 * kk[i, j]  # Joseph form: stays symmetric positive
        return
    scaled = np.empty((m, t))  # K R^½: R is diagonal
    for i in range(m):
        for j in range(t):
            scaled[i, j] = k[i, j] * math.sqrt(var[j])
    kk = mat_mul_t(scaled, scaled)
    for i in range(m):
        for j in range(m):
            P[i, j] = new[i, j] + kk[i, j]


@njit(cache=True)
def kalman_step(face, state, rear, front, v0, w0, dt, z, zc):
    """:class:`HitchKalman`'s period: the prediction under ``(v0, ω0)``, then the update with the
    potentiometer readings ``z`` and the camera readings ``zc``. A potentiometer reading at the sensors'
    edge is left out (censored). With a latency (``face.delay`` periods for the potentiometers,
    ``face.cam_delay`` for the camera) a reading was taken that long ago: it is kept with the period it
    was taken in, and the filter goes back to its state predicted for the earliest period given a reading
    now, updates it with every reading kept for that period, and predicts again to now, period by period
    with the inputs of each and the readings kept for each (the state, covariance, input and readings of
    every period kept in ``face``'s buffers)."""
    n = z.shape[0]
    if face.edge < math.pi:
        censored = z.copy()
        for i in range(n):
            if abs(censored[i]) >= face.edge - 1e-12:
                censored[i] = np.nan
        z = censored
    kalman_predict(face, state, rear, front, v0, w0, dt)
    rows = face.xs.shape[0]
    if rows == 1:
        kalman_update(face, state, rear, front, z, zc)
        return
    k = face.ring[0]
    face.ring[0] = k + 1
    slot = k % rows
    face.xs[slot, :] = state.x
    face.Ps[slot, :, :] = state.P
    face.us[slot, 0], face.us[slot, 1] = v0, w0
    face.began[slot] = state.started[0]
    face.zs[slot, :] = np.nan
    face.zcs[slot, :] = np.nan
    first = k + 1  # the earliest period given a reading now
    for source in range(2):
        readings, delay = (z, face.delay) if source == 0 else (zc, face.cam_delay)
        read = False
        for i in range(n):
            if readings[i] == readings[i]:
                read = True
        if read and k >= delay:
            kept = face.zs if source == 0 else face.zcs
            kept[(k - delay) % rows, :] = readings
            first = min(first, k - delay)
    if first > k:
        return  # nothing taken then (or nothing read): the prediction stands
    back = first % rows
    state.x[:] = face.xs[back]
    state.P[:, :] = face.Ps[back]
    state.started[0] = face.began[back]
    kalman_update(face, state, rear, front, face.zs[back], face.zcs[back])
    for j in range(first + 1, k + 1):
        s = j % rows
        kalman_predict(face, state, rear, front, face.us[s, 0], face.us[s, 1], dt)
        face.xs[s, :] = state.x
        face.Ps[s, :, :] = state.P
        face.began[s] = state.started[0]
        kalman_update(face, state, rear, front, face.zs[s], face.zcs[s])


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

    def _update(self, z: np.ndarray, zc: np.ndarray) -> None:
        raw_update(self.state, z)

    def predict(self, v0: float, w0: float, dt: float) -> None:
        """Propagate the estimate over ``dt`` [s] under the robot's ``(v0 [m/s], ω0 [rad/s])``."""
        if self.vehicle is not None:
            v = self.vehicle
            self._predict(v.rear, v.front, float(v0), float(w0), float(dt))

    def update(self, readings: Sequence[float], camera: Sequence[float] | None = None) -> list[float]:
        """Take the readings ``φ_1..φ_n`` [rad] (NaN: none) and, where a camera reads, its ``ψ_1..ψ_n``
        [rad] (the Kalman filter's alone: the others leave them); the first reading initialises. Returns
        ``φ̂``."""
        if self.vehicle is None and not self.state.started[0]:  # a raw estimator made without the train
            self.n = len(readings)
            self.state = HitchState.zeros(self.n)
        zc = np.full(len(readings), np.nan) if camera is None else np.asarray(camera, dtype=float)
        self._check_camera(zc)
        self._update(np.asarray(readings, dtype=float), zc)
        return self.phi

    def _check_camera(self, zc: np.ndarray) -> None:
        """Camera readings need the bodies' footprints (where the camera and the markers sit)."""
        face = self.face
        if np.isfinite(zc).any() and (face is None or getattr(face, "footprints", np.zeros((0, 3))).shape[0]
                                      != self.n + 1):  # fmt: skip
            raise ValueError(
                f"{type(self).__name__}: camera readings need the footprints of the robot and its {self.n} "
                "trailers (HitchKalman(..., footprints=...), or Context.footprints); only the Kalman filter "
                "fuses them"
            )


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

    def _update(self, z: np.ndarray, zc: np.ndarray) -> None:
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
    Measurement: ``z = s + b + e``; a rear camera's reading of trailer i is its yaw relative to the
    robot, ``ψ_i = φ_1 + … + φ_i`` plus white noise of std ``camera_noise_per_m`` times the marker's
    distance (:mod:`trailersim.sensors.camera`).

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
        camera_noise_per_m: a camera reading's std per metre of the marker's distance [rad/m].
        camera_latency_s: how late a camera frame arrives [s] (whole periods): replayed as the readings.
        footprints: rows ``(width, front, rear)`` [m] per body 0..n (where the camera and the markers sit);
            empty without a camera.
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
        camera_noise_per_m: float = 0.0,
        camera_latency_s: float = 0.0,
        footprints: np.ndarray | None = None,
    ) -> None:
        super().__init__(vehicle)
        delay, cam_delay = round(latency_s / period_s), round(camera_latency_s / period_s)
        self.face = KalmanFace(
            lag=1.0 - math.exp(-period_s / compliance_s) if compliance_s > 0 else 1.0,
            meas_var=meas_std**2,
            process_var=process_std**2,
            bias_walk_var=bias_walk_std**2,
            bias_prior_var=bias_prior_std**2,
            half_play=0.5 * backlash,
            delay=delay,
            edge=min(range_rad, math.pi),
            cam_var_per_m2=camera_noise_per_m**2,
            cam_delay=cam_delay,
            footprints=np.zeros((0, 3))
            if footprints is None
            else np.ascontiguousarray(footprints, dtype=float).reshape(-1, 3),
            **_replay_buffers(max(delay, cam_delay), self.n),
        )

    def _predict(self, rear, front, v0, w0, dt) -> None:
        kalman_predict(self.face, self.state, rear, front, v0, w0, dt)

    def _update(self, z: np.ndarray, zc: np.ndarray) -> None:
        v = self.vehicle
        kalman_update(self.face, self.state, v.rear, v.front, z, zc)

    def step(
        self,
        v0: float,
        w0: float,
        dt: float,
        readings: Sequence[float],
        camera: Sequence[float] | None = None,
    ) -> list[float] | None:
        """One period as the loop makes it (:func:`kalman_step`): :meth:`predict` under ``(v0, ω0)`` over
        ``dt`` [s], then the update with the readings given now (NaN: none), late ones replayed from when
        they were taken. Returns ``φ̂`` (None before the first reading)."""
        v, z = self.vehicle, np.asarray(readings, dtype=float)
        zc = np.full(z.shape[0], np.nan) if camera is None else np.asarray(camera, dtype=float)
        self._check_camera(zc)
        kalman_step(self.face, self.state, v.rear, v.front, float(v0), float(w0), float(dt), z, zc)
        return self.phi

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


def _with_camera(sensor_key: str, unused: float) -> Derived:
    """A filter setting's default: the camera's own ``sensor_key``, or ``unused`` without a camera."""
    return Derived(
        f"{sensor_key} (with the camera)",
        lambda v: v[sensor_key] if v["sensors.hitch_sensor"] == "camera" else unused,
    )


def _needs_camera(value: float, values: Values, unused: float) -> str | None:
    """A camera setting of the filter means something only with the camera: without it, only its default."""
    if values["sensors.hitch_sensor"] == "camera" or value == unused:
        return None
    return f'{unused:g} (the default) without a camera: declare sensors.hitch_sensor = "camera"'


CAMERA_NOISE_DEG_PER_M = Key(
    name="estimator.camera_noise_deg_per_m",
    type="number",
    doc="the filter's std of a camera reading per metre of the marker's distance",
    default=_with_camera("sensors.camera_noise_deg_per_m", 0.5),
    unit="deg/m",
    ge=0.0,
    le=90.0,
    check=lambda value, v: _needs_camera(value, v, 0.5),
)
CAMERA_LATENCY_S = Key(
    name="estimator.camera_latency_s",
    type="number",
    doc="how late the filter takes each camera frame to be: it updates its state of then and predicts "
    "again to now",
    default=_with_camera("sensors.camera_latency_s", 0.0),
    unit="s",
    ge=0.0,
    le=5.0,
    check=lambda value, v: _needs_camera(value, v, 0.0) or HITCH_LATENCY_S.check(value, v),
)
