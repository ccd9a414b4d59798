"""The rear camera (``sensors.hitch_sensor = "camera"``): what it sees against a slow line-of-sight
reference, what it reads, its frame rate and latency; the Kalman filter fusing it with a potentiometer
(the angles behind converge on the steady circle, where without the camera they do not); late frames
replayed exactly as a filter given them on time; what the summary says and what is refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailersim.control.estimators.hitch import UNREAD_VAR, HitchKalman, rates_into
from trailersim.kinematics.chain import Vehicle, axle_positions, headings_from_hitch, steady_circle
from trailersim.runs.single import run_scenario
from trailersim.scenario import ScenarioError, load_scenario, scenario_from_dict
from trailersim.sensors.camera import Camera
from trailersim.world.geometry import footprint_rect
from trailersim.world.records import footprint_array
from trailersim.world.sight import VIEW_MAX_RAD, segment_crosses, sight_into

PERIOD_S = 0.01
VEHICLE = Vehicle(hitch_rear_m=(0.52,) * 4, hitch_front_m=(0.52,) * 3)  # the PSR2's train
FOOTPRINTS = np.array([[0.45, 0.3, 0.3]] + [[0.36, 0.25, 0.25]] * 3)  # the PSR2's bodies (width, front, rear)
# the steady circle of radius 2 m (the rear hinge point's), reversing: every φ_i = 2 atan(R / r) ≈ 0.526 rad
STEADY = steady_circle(VEHICLE, 2.0, 0.0)
PHI_SS = np.array(STEADY.hitch_rad)


def _sees(phi, fov_deg=120.0, range_m=20.0) -> list[bool]:
    dist, seen = np.empty(len(phi)), np.empty(len(phi))
    sight_into(VEHICLE.rear, VEHICLE.front, FOOTPRINTS, np.asarray(phi, float), math.radians(fov_deg) / 2, range_m,
               dist, seen)  # fmt: skip
    return [bool(s) for s in seen]


def _inside(rect, x, y) -> bool:
    cx, cy, hl, hw, yaw = rect
    c, s = math.cos(yaw), math.sin(yaw)
    u, v = c * (x - cx) + s * (y - cy), -s * (x - cx) + c * (y - cy)
    return abs(u) <= hl and abs(v) <= hw


def _crosses_by_sampling(rect, a, b, samples=4001) -> bool:
    return any(_inside(rect, *(np.asarray(a) + t * (np.asarray(b) - a))) for t in np.linspace(0, 1, samples))


def test_a_segment_meets_a_rectangle_as_dense_sampling_says():
    """Against the obvious test: sample the segment densely and ask whether a point lies inside. Cases
    within a millimetre of touching are left out (the sampling cannot tell them)."""
    rng = np.random.default_rng(7)
    compared = 0
    for _ in range(400):
        rect = (*rng.uniform(-1, 1, 2), *rng.uniform(0.05, 0.6, 2), rng.uniform(-math.pi, math.pi))
        a, b = rng.uniform(-1.5, 1.5, 2), rng.uniform(-1.5, 1.5, 2)
        grown = (*rect[:2], rect[2] + 1e-3, rect[3] + 1e-3, rect[4])
        shrunk = (*rect[:2], rect[2] - 1e-3, rect[3] - 1e-3, rect[4])
        truth = _crosses_by_sampling(shrunk, a, b)
        if truth != _crosses_by_sampling(grown, a, b):
            continue
        assert segment_crosses(np.array(rect), a[0], a[1], b[0], b[1]) == truth
        compared += 1
    assert compared > 350


def test_each_trailer_hides_the_ones_behind_it_until_the_train_bends():
    """Straight, only the first trailer's marker is in sight; on the steady circle the third comes out
    from behind the first two (the second stays behind the first); a bend the other way is a mirror."""
    assert _sees([0.0, 0.0, 0.0]) == [True, False, False]
    assert _sees(PHI_SS) == [True, False, True]
    assert _sees(-PHI_SS) == [True, False, True]


def _sees_slowly(phi, fov_deg, range_m, margin=0.0) -> list[bool | None]:
    """The rules of :mod:`trailersim.world.sight` written out: positions from the chain's axle positions,
    occlusion by any other trailer by sampling the line of sight; None where a test lies within
    ``margin`` of its edge."""
    thetas = headings_from_hitch(0.0, phi)
    axles = axle_positions(VEHICLE, 0.0, 0.0, thetas)
    rects = [footprint_rect(*axles[i], thetas[i], *FOOTPRINTS[i]) for i in range(4)]
    cam = np.array([-FOOTPRINTS[0, 2], 0.0])
    out: list[bool | None] = []
    for i in range(1, 4):
        normal = np.array([math.cos(thetas[i]), math.sin(thetas[i])])
        marker = np.asarray(axles[i]) + FOOTPRINTS[i, 1] * normal
        d = marker - cam
        dist = float(np.linalg.norm(d))
        slack = [
            math.radians(fov_deg) / 2 - abs(math.atan2(d[1], -d[0])),  # in the field of view
            range_m - dist,  # in range
            VIEW_MAX_RAD - math.acos(min(1.0, float(-d @ normal) / dist)),  # facing the camera
        ]
        others = [rects[j] for j in range(1, 4) if j != i]  # every other trailer may hide it
        hidden = [_crosses_by_sampling(r, cam, marker) for r in others]
        grown = [(*r[:2], r[2] + margin, r[3] + margin, r[4]) for r in others]
        shrunk = [(*r[:2], r[2] - margin, r[3] - margin, r[4]) for r in others]
        unsure = any(abs(x) < margin for x in slack) or any(
            _crosses_by_sampling(g, cam, marker) != _crosses_by_sampling(s, cam, marker)
            for g, s in zip(grown, shrunk, strict=True)
        )
        out.append(None if unsure else all(x > 0 for x in slack) and not any(hidden))
    return out


def test_what_the_camera_sees_follows_its_rules_written_out():
    """Field of view, range, the marker's facing and occlusion, against the slow reference, over random
    bends of the train and cameras (cases within 2 mm or 2 mrad of an edge left out)."""
    rng = np.random.default_rng(11)
    compared = {True: 0, False: 0}
    for _ in range(150):
        phi = rng.uniform(-1.2, 1.2, 3)
        fov, reach = rng.uniform(30.0, 180.0), rng.uniform(0.3, 3.0)
        fast = _sees(phi, fov, reach)
        for i, slow in enumerate(_sees_slowly(phi, fov, reach, margin=2e-3)):
            if slow is not None:
                assert fast[i] == slow, (phi, fov, reach, i)
                compared[slow] += 1
    assert min(compared.values()) > 50


def _camera(**kw) -> Camera:
    settings = {"on": True, "fov_deg": 120.0, "noise_deg_per_m": 0.0, "rate_hz": 0.0, "latency_s": 0.0} | kw
    return Camera(FOOTPRINTS, np.random.default_rng(3), PERIOD_S, **settings)


def test_the_camera_reads_each_seen_trailers_yaw_with_noise_growing_with_its_distance():
    """Exact, a reading is ``ψ_i = φ_1 + … + φ_i``; with noise, its std over many frames is the declared
    one times the marker's distance (trailer 3 is about five times as far as trailer 1)."""
    exact = _camera().measure(VEHICLE.rear, VEHICLE.front, PHI_SS)
    assert exact[0] == pytest.approx(PHI_SS[0], abs=1e-15)
    assert math.isnan(exact[1])
    assert exact[2] == pytest.approx(PHI_SS.sum(), abs=1e-15)
    noisy = _camera(noise_deg_per_m=0.5)
    readings = np.array([noisy.measure(VEHICLE.rear, VEHICLE.front, PHI_SS) for _ in range(20_000)])
    dist, seen = np.empty(3), np.empty(3)
    sight_into(VEHICLE.rear, VEHICLE.front, FOOTPRINTS, PHI_SS, math.pi / 3, 20.0, dist, seen)
    for i in (0, 2):
        expected = math.radians(0.5) * dist[i]
        assert np.std(readings[:, i]) == pytest.approx(expected, rel=0.03)  # 20 000 draws: 0.5 % std error
        assert np.mean(readings[:, i]) == pytest.approx(np.cumsum(PHI_SS)[i], abs=3 * expected / 100)


def test_frames_come_at_the_frame_rate_and_as_late_as_declared():
    angles = np.column_stack([np.linspace(0, 0.5, 60)] * 3)
    on_time = np.array([_camera(rate_hz=25.0).measure(VEHICLE.rear, VEHICLE.front, a) for a in angles[:1]])
    cam = _camera(rate_hz=25.0)
    every = np.array([cam.measure(VEHICLE.rear, VEHICLE.front, a) for a in angles])[:, 0]
    assert np.all(np.isfinite(every[::4])) and np.all(np.isnan(np.delete(every, np.s_[::4])))
    assert every[0] == on_time[0, 0]
    late = _camera(rate_hz=25.0, latency_s=0.05)
    delayed = np.array([late.measure(VEHICLE.rear, VEHICLE.front, a) for a in angles])[:, 0]
    assert np.all(np.isnan(delayed[:5]))
    np.testing.assert_array_equal(delayed[5:], every[:-5])


def _steady_inputs(speed_mps=0.05) -> tuple[float, float]:
    """``(v0, ω0)`` that keep the steady circle's angles still, reversing (``dφ/dt = 0``)."""
    v0 = -speed_mps * STEADY.robot_speed_ratio
    for w0 in (v0 / STEADY.axle_radius_m[0], -v0 / STEADY.axle_radius_m[0]):
        rates = np.empty(3)
        rates_into(VEHICLE.rear, VEHICLE.front, v0, w0, PHI_SS, rates)
        if np.abs(rates).max() < 1e-12:
            return v0, w0
    raise AssertionError("no steady input found")


def _kalman(**kw) -> HitchKalman:
    settings = {"meas_std": math.radians(0.05), "process_std": math.radians(0.3), "bias_prior_std": 1e-4,
                "bias_walk_std": 0.0, "period_s": PERIOD_S, "footprints": FOOTPRINTS} | kw  # fmt: skip
    return HitchKalman(VEHICLE, **settings)


def _steady_filter_errors(camera: bool, noise_deg_per_m=0.0, seconds=60.0) -> np.ndarray:
    """The filter on the steady circle with hitch 1's potentiometer (and the camera every fourth period),
    its φ̂_2, φ̂_3 started 0.05 rad off: its error each period, shape ``(periods, 3)``."""
    v0, w0 = _steady_inputs()
    kf = _kalman(camera_noise_per_m=math.radians(noise_deg_per_m))
    cam = _camera(rate_hz=25.0, noise_deg_per_m=noise_deg_per_m)
    pot = np.array([PHI_SS[0], np.nan, np.nan])
    kf.update(pot)
    kf.state.x[1:3] += 0.05  # the angles behind, wrong
    kf.state.x[4:6] += 0.05  # and their shafts with them
    errors = []
    for _ in range(round(seconds / PERIOD_S)):
        kf.predict(v0, w0, PERIOD_S)
        seen = cam.measure(VEHICLE.rear, VEHICLE.front, PHI_SS) if camera else [np.nan] * 3
        kf.update(pot, seen)
        errors.append(np.abs(np.array(kf.phi) - PHI_SS))
    return np.array(errors)


def test_with_the_camera_the_angles_behind_the_sensed_hitch_converge_on_the_steady_circle():
    """Hitch 1 read by its potentiometer, trailer 3 seen by the camera (trailer 2 stays hidden): φ̂_2 and
    φ̂_3, started 0.05 rad off, converge to the closed-form angles; with the camera's noise (0.5°/m: a
    reading of trailer 3, 2.35 m away, has a std of 21 mrad) their error is well under one reading's."""
    exact = _steady_filter_errors(camera=True, seconds=30.0)
    assert exact[-1].max() < 1e-6
    noisy = _steady_filter_errors(camera=True, noise_deg_per_m=0.5)
    one_reading = math.radians(0.5) * 2.354  # [rad] the std of one frame's reading of trailer 3
    assert np.sqrt(np.mean(noisy[-3000:] ** 2, axis=0)).max() < 0.6 * one_reading  # the last 30 s


def test_without_the_camera_the_angles_behind_do_not_converge():
    """Hitch 1 alone informs φ_1 only: the chain model runs φ̂_2, φ̂_3 open loop, and reversing it drives
    an error away (here out of the 0.05 rad it started with)."""
    error = _steady_filter_errors(camera=False, seconds=20.0)[-1]
    assert error[0] < 1e-6
    assert error[1:].max() > 0.05


def _chain_truth(steps: int) -> tuple[np.ndarray, np.ndarray]:
    """The true angles of a reversing chain under a wavering yaw rate (Euler, as the filter's model), and
    the inputs, shapes ``(steps + 1, 3)`` and ``(steps + 1, 2)``."""
    v0, w0 = _steady_inputs()
    phi, inputs, angles = PHI_SS.copy(), [], [PHI_SS.copy()]
    for k in range(steps):
        u = (v0, w0 * (1.0 + 0.3 * math.sin(0.05 * k)))
        rates = np.empty(3)
        rates_into(VEHICLE.rear, VEHICLE.front, u[0], u[1], phi, rates)
        phi = phi + PERIOD_S * rates
        inputs.append(u)
        angles.append(phi.copy())
    return np.array(angles), np.array([(0.0, 0.0), *inputs])


def _readings(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact potentiometer readings every period and the camera's every fourth period (NaN: none)."""
    cam = _camera(rate_hz=25.0)
    frames = np.array([cam.measure(VEHICLE.rear, VEHICLE.front, a) for a in angles])
    return angles.copy(), frames


def test_late_frames_and_readings_are_replayed_as_a_filter_given_them_on_time():
    """Potentiometer readings 2 periods late and camera frames 5 periods late: at every step checked, the
    filter's estimate equals (within 1e-9 rad) that of a filter run from the start on time with only the
    readings taken by then that have arrived (the slow reference: one whole run per step checked)."""
    steps, d_pot, d_cam = 160, 2, 5
    angles, inputs = _chain_truth(steps)
    pots, frames = _readings(angles)
    noise = {"camera_noise_per_m": math.radians(0.5)}
    late = _kalman(latency_s=d_pot * PERIOD_S, camera_latency_s=d_cam * PERIOD_S, **noise)
    nan = np.full(3, np.nan)
    estimates = []
    for k in range(steps + 1):  # the readings given at step k: those taken d periods before
        given = (pots[k - d_pot] if k >= d_pot else nan, frames[k - d_cam] if k >= d_cam else nan)
        estimates.append(late.step(*inputs[k], PERIOD_S, *given))
    for k in (20, 77, 160):
        ref = _kalman(**noise)
        for j in range(k + 1):
            if j:
                ref.predict(*inputs[j], PERIOD_S)
            ref.update(pots[j] if j <= k - d_pot else nan, frames[j] if j <= k - d_cam else nan)
        np.testing.assert_allclose(estimates[k], ref.phi, atol=1e-9, rtol=0)


def _line(**sensors) -> dict:
    return {
        "duration_s": 8.0,
        "path": {"kind": "line", "start": [0.0, 0.0], "heading_rad": 0.0, "length_m": 2.0, "speed_mps": 0.05},
        "sensors": sensors,
    }


def test_the_summary_says_what_the_camera_saw_and_which_angles_it_leaves_unobservable():
    """Reversing straight, the camera sees trailer 1 in every frame and never the two it hides: φ_2, φ_3
    are not observable, and said so; its readings are the trace's ``psi_cam_*`` columns."""
    run = run_scenario(scenario_from_dict(_line(hitch_sensor="camera")), ["kinematic"]).runs["kinematic"]
    estimation = run.summary["estimation"]
    assert estimation["camera_seen_fraction"] == [1.0, 0.0, 0.0]
    assert estimation["observable"] == [True, False, False]
    seen = run.trace.columns_like("psi_cam_")
    assert np.isfinite(seen[:, 0]).sum() == pytest.approx(len(seen) / 4, abs=2)  # 25 Hz of 100 Hz, 5 late
    assert np.isnan(seen[:, 1:]).all()


def test_a_semitrailer_overhanging_its_dolly_hides_the_dollys_marker():
    """The truck's semitrailer reaches 1.5 m ahead of the dolly's axle, over the dolly's front: the camera
    sees the semitrailer's marker, never the dolly's."""
    sc = load_scenario("scenarios/truck_tractor_only.toml")
    fp = footprint_array(sc.footprints)
    for phi in ([0.0, 0.0], [0.3, 0.4], [-0.2, -0.5]):
        dist, seen = np.empty(2), np.empty(2)
        sight_into(sc.vehicle.rear, sc.vehicle.front, fp, np.array(phi), math.radians(60), 20.0, dist, seen)
        assert seen.tolist() == [0.0, 1.0], phi


def test_the_python_faces_refuse_what_they_cannot_honour():
    """Camera readings given to a filter that does not know where the markers sit, and a frame rate the
    control rate does not divide, are errors, not readings silently dropped or a division by zero."""
    blind = HitchKalman(VEHICLE, meas_std=1e-3, process_std=1e-3, bias_prior_std=1e-4, bias_walk_std=0.0)
    with pytest.raises(ValueError, match="footprints"):
        blind.update([0.0, 0.0, 0.0], [0.0, np.nan, np.nan])
    for rate in (30.0, 250.0):
        with pytest.raises(ValueError, match="divided by a whole number"):
            _camera(rate_hz=rate)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"sensors": {"hitch_sensor": "camera"}, "estimator": {"hitch": "observer"}}, "sensors.hitch_sensor"),
        ({"sensors": {"hitch_sensor": "camera"}, "estimator": {"hitch": "raw"}}, "sensors.hitch_sensor"),
        ({"sensors": {"camera_fov_deg": 90.0}}, "camera_fov_deg"),
        ({"sensors": {"hitch_sensor": "camera", "camera_rate_hz": 30.0}}, "camera_rate_hz"),
        ({"sensors": {"hitch_sensor": "camera", "camera_latency_s": 0.055}}, "camera_latency_s"),
        ({"sensors": {"hitch_latency_s": 0.05}, "estimator": {"camera_latency_s": 0.05}}, "camera_latency_s"),
        (
            {"sensors": {"hitch_latency_s": 0.05}, "estimator": {"camera_noise_deg_per_m": 1.0}},
            "camera_noise",
        ),
    ],
)
def test_what_the_camera_cannot_be_is_refused_naming_the_key(data, message):
    with pytest.raises(ScenarioError, match=message):
        scenario_from_dict(_line() | data)


def test_an_angle_no_reading_informs_grows_uncertain_only_to_a_hitchs_spread():
    """Ten seconds blind on φ_2, φ_3 (hitch 1 read alone), reversing: run open loop from 0.05 rad off,
    their estimates are a radian off, and their variances stop at that of an angle never read; the
    covariance stays symmetric and positive. When trailer 3 is then seen, the update agrees with the
    reading and keeps every angle within a half turn: unbounded, a covariance of many rad² let the chain's
    2π-periodic angles be thrown whole turns away."""
    v0, w0 = _steady_inputs()
    kf = _kalman(camera_noise_per_m=math.radians(0.5))
    pot = np.array([PHI_SS[0], np.nan, np.nan])
    kf.update(pot)
    kf.state.x[1:3] += 0.05
    kf.state.x[4:6] += 0.05
    for _ in range(1000):
        kf.predict(v0, w0, PERIOD_S)
        kf.update(pot)
    P = kf.state.P
    assert np.abs(np.array(kf.phi) - PHI_SS)[1:].max() > 0.5
    assert np.diag(P)[1:3].max() <= UNREAD_VAR * (1 + 1e-12)
    np.testing.assert_allclose(P, P.T, atol=1e-15)
    assert np.linalg.eigvalsh(P).min() > -1e-12
    kf.update(pot, [PHI_SS[0], np.nan, PHI_SS.sum()])
    one_reading = math.radians(0.5) * 2.354  # [rad] the std of a reading of trailer 3
    assert abs(sum(kf.phi) - PHI_SS.sum()) < 3 * one_reading
    assert np.all(np.abs(kf.phi) < math.pi)


def test_late_readings_taken_as_current_lag_as_the_latency_predicts():
    """Without the replay, a filter given exact readings 10 periods late, as if current, follows the angle
    of 10 periods before: its error is the angle's change over the latency (within a fifth of it)."""
    steps, d = 300, 10
    angles, inputs = _chain_truth(steps)
    naive = _kalman()
    for k in range(steps + 1):
        naive.step(*inputs[k], PERIOD_S, angles[k - d] if k >= d else np.full(3, np.nan))
    lag = angles[-1] - angles[-1 - d]  # what the latency predicts
    assert np.abs(lag).max() > 1e-3
    np.testing.assert_allclose(np.array(naive.phi) - angles[-1], -lag, atol=0.2 * np.abs(lag).max())
