"""Estimators against a simulated truth with known noise: errors consistent with their covariance, biases recovered."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailersim.control.estimators.hitch import HitchKalman, HitchObserver, RawHitch
from trailersim.control.estimators.pose import DeadReckoning, PoseEKF, RawPose
from trailersim.engines.kinematic import integrate
from trailersim.kinematics.chain import Vehicle, steady_circle
from trailersim.kinematics.drive import unicycle_step

DT = 0.01  # [s] control period
DEG = math.pi / 180
CHI2_99_6DOF = 16.812  # 99 % quantile of χ² with 6 degrees of freedom


def _forward_arc(vehicle, steps, rng):
    """Truth: the robot drives forward on an arc from a straight train (stable chain), a little varied."""
    q = [0.0, 0.0, 0.0] + [0.0] * vehicle.trailers
    for k in range(steps):
        v0, w0 = 0.1, 0.05 + 0.03 * math.sin(2 * math.pi * k * DT / 40.0)
        thetas = q[2:]
        yield (v0, w0), [thetas[i - 1] - thetas[i] for i in range(1, len(thetas))]
        q = integrate(vehicle, q, v0, w0, DT)


def test_hitch_kalman_recovers_the_biases_and_its_errors_fit_its_covariance():
    vehicle = Vehicle.uniform(3)
    rng = np.random.default_rng(11)
    sigma, bias = 1.0 * DEG, np.array([1.0, -1.0, 0.5]) * DEG
    kf = HitchKalman(
        vehicle, meas_std=sigma, process_std=0.01 * DEG, bias_prior_std=2.0 * DEG, bias_walk_std=0.0
    )
    nees, last = [], None
    for k, ((v0, w0), phi) in enumerate(_forward_arc(vehicle, 30000, rng)):
        if last is not None:
            kf.predict(*last, DT)
        kf.update(np.asarray(phi) + bias + rng.normal(0.0, sigma, 3))
        last = (v0, w0)
        if k > 3000:  # past the first transient
            idx = np.r_[0:3, 6:9]  # the angles and the offsets (the shafts are the angles: no compliance)
            err = kf.state.x[idx] - np.concatenate([phi, bias])
            nees.append(err @ np.linalg.solve(kf.state.P[np.ix_(idx, idx)], err))
    # 6 states: the normalised error squared is χ²(6) if the filter is consistent
    nees = np.array(nees)
    assert np.mean(nees > CHI2_99_6DOF) < 0.05
    assert kf.bias == pytest.approx(bias.tolist(), abs=0.1 * DEG)  # recovered to a tenth of a degree
    assert np.sqrt(np.diag(kf.state.P)[6:]).max() < 0.1 * DEG


def test_hitch_kalman_with_the_compliance_modelled_does_not_lag():
    """Readings lag the kingpins (τ = 0.5 s): modelled, the estimate does not; ignored, it lags."""
    vehicle, tau = Vehicle.uniform(2), 0.5
    a = 1 - math.exp(-DT / tau)
    kw = {
        "meas_std": 0.1 * DEG,
        "process_std": 0.05 * DEG,
        "bias_prior_std": 0.01 * DEG,
        "bias_walk_std": 0.0,
    }
    modelled = HitchKalman(vehicle, compliance_s=tau, period_s=DT, **kw)
    ignored = HitchKalman(vehicle, **kw)
    shaft, last, errs = None, None, {"modelled": [], "ignored": []}
    for (v0, w0), phi in _forward_arc(vehicle, 3000, np.random.default_rng(0)):
        shaft = list(phi) if shaft is None else [s + a * (p - s) for s, p in zip(shaft, phi, strict=True)]
        for name, kf in (("modelled", modelled), ("ignored", ignored)):
            if last is not None:
                kf.predict(*last, DT)
            errs[name].append(np.abs(np.asarray(kf.update(shaft)) - phi).max())
        last = (v0, w0)
    assert max(errs["modelled"][500:]) < 0.2 * max(errs["ignored"][500:])


def test_hitch_kalman_is_unbiased_on_a_steady_reversing_arc_without_sensor_error():
    """Backward on the steady circle: exact readings, exact commands: the estimate stays on the truth."""
    vehicle = Vehicle.uniform(3)
    ss = steady_circle(vehicle, 2.0, 0.52)
    phi = list(ss.hitch_rad)
    kf = HitchKalman(
        vehicle, meas_std=0.1 * DEG, process_std=0.01 * DEG, bias_prior_std=1.0 * DEG, bias_walk_std=0.0
    )
    v0 = -0.05 * ss.robot_speed_ratio
    w0 = v0 / ss.axle_radius_m[0]
    kf.update(phi)
    for _ in range(2000):
        kf.predict(v0, w0, DT)
        kf.update(phi)
    assert kf.phi == pytest.approx(phi, abs=1e-6) and kf.bias == pytest.approx([0.0] * 3, abs=1e-6)


def _play(coupler, phi, half):
    """The coupler's play operator, written out: it moves only once the kingpin is ``half`` away."""
    return [min(max(c, p - half), p + half) for c, p in zip(coupler, phi, strict=True)]


def test_hitch_kalman_with_the_backlash_modelled_reads_through_the_dead_band():
    """Readings through a 2° dead band that the turn keeps reversing: modelled, the error is a fraction of the
    band; treated as noise, the estimate follows the coupler, half a band off after every reversal."""
    vehicle, band = Vehicle.uniform(3), 2.0 * DEG
    rng = np.random.default_rng(4)
    kw = {
        "meas_std": 0.3 * DEG,
        "process_std": 0.02 * DEG,
        "bias_prior_std": 0.01 * DEG,
        "bias_walk_std": 0.0,
    }
    modelled = HitchKalman(vehicle, backlash=band, **kw)
    ignored = HitchKalman(vehicle, **kw)
    coupler, last, errs = None, None, {"modelled": [], "ignored": []}
    for (v0, w0), phi in _forward_arc(vehicle, 12000, rng):
        coupler = list(phi) if coupler is None else _play(coupler, phi, band / 2)
        z = np.asarray(coupler) + rng.normal(0.0, 0.3 * DEG, 3)
        for name, kf in (("modelled", modelled), ("ignored", ignored)):
            if last is not None:
                kf.predict(*last, DT)
            errs[name].append(np.asarray(kf.update(z)) - phi)
        last = (v0, w0)
    rms = {name: np.sqrt(np.mean(np.square(e[2000:]))) for name, e in errs.items()}
    assert rms["ignored"] > 0.3 * DEG  # the band's offset passes through
    assert rms["modelled"] < 0.3 * rms["ignored"]


def test_observer_passes_a_bias_through_and_averages_white_noise():
    """Its stated assumption: white noise averages out over the time constant, a bias does not."""
    vehicle = Vehicle.uniform(2)
    rng = np.random.default_rng(2)
    obs = HitchObserver(vehicle, DT, 0.3)
    errs = []
    for (v0, w0), phi in _forward_arc(vehicle, 5000, rng):
        obs.predict(v0, w0, DT)
        est = obs.update(np.asarray(phi) + 0.02 + rng.normal(0.0, 1.0 * DEG, 2))
        errs.append(np.asarray(est) - phi)
    errs = np.array(errs[1000:])
    assert errs.mean(axis=0) == pytest.approx([0.02, 0.02], abs=0.2 * DEG)  # the bias passes through
    # first-order filter with gain a on white noise: std σ sqrt(a / (2 − a)), a = dt / (τ + dt)
    a = DT / (0.3 + DT)
    assert errs.std(axis=0) == pytest.approx([DEG * math.sqrt(a / (2 - a))] * 2, rel=0.25)


def test_raw_hitch_is_the_readings():
    raw = RawHitch()
    raw.predict(0.1, 0.1, DT)
    assert raw.update([0.1, -0.2]) == [0.1, -0.2]


def _pose_truth(steps, rng, v_std, w_std):
    """Truth and odometry: a unicycle on a wavy path; the odometry has white errors of the stated std."""
    pose = [0.0, 0.0, 0.3]
    for k in range(steps):
        v, w = 0.08, 0.1 * math.sin(2 * math.pi * k * DT / 30.0)
        yield pose, (v + rng.normal(0.0, v_std), w + rng.normal(0.0, w_std))
        pose = unicycle_step(pose, v, w, DT)


def test_pose_ekf_errors_fit_its_covariance_and_beat_the_fixes():
    rng = np.random.default_rng(5)
    fix_std, head_std, v_std, w_std = 0.005, 0.3 * DEG, 0.002, 0.005
    ekf = PoseEKF(fix_std=fix_std, fix_heading_std=head_std, odometry_v_std=v_std, odometry_w_std=w_std)
    nees, pos_err, fix_err, odometry = [], [], [], None
    for k, (truth, odo) in enumerate(_pose_truth(20000, rng, v_std, w_std)):
        ekf.predict(odometry, DT)
        fix = None
        if k % 10 == 0:  # 10 Hz fixes
            fix = [
                truth[0] + rng.normal(0, fix_std),
                truth[1] + rng.normal(0, fix_std),
                truth[2] + rng.normal(0, head_std),
            ]
            fix_err.append(math.hypot(fix[0] - truth[0], fix[1] - truth[1]))
        est = ekf.update(fix)
        odometry = odo
        if k > 500:
            err = np.asarray(est) - truth
            nees.append(err @ np.linalg.solve(ekf.state.P[:3, :3], err))
            pos_err.append(math.hypot(err[0], err[1]))
    assert 2.0 < np.mean(nees) < 4.5  # χ²(3) has mean 3
    assert np.sqrt(np.mean(np.square(pos_err))) < 0.6 * np.sqrt(np.mean(np.square(fix_err)))


def test_pose_ekf_learns_the_odometry_scales_and_its_errors_fit_its_covariance():
    """The robot moves 3 % slower and turns 2 % faster than its odometry says (slip, a worn wheel)."""
    rng = np.random.default_rng(6)
    fix_std, head_std, v_std, w_std, k_true = 0.005, 0.3 * DEG, 0.002, 0.005, np.array([0.97, 1.02])
    kw = {"fix_std": fix_std, "fix_heading_std": head_std, "odometry_v_std": v_std, "odometry_w_std": w_std}
    learning, fixed = PoseEKF(scale_std=0.05, **kw), PoseEKF(**kw)
    nees, errs, odometry = [], {"learning": [], "fixed": []}, None
    pose = [0.0, 0.0, 0.3]
    for k in range(30000):
        v, w = 0.08, 0.1 * math.sin(2 * math.pi * k * DT / 30.0)
        fix = None
        if k % 10 == 0:
            fix = [
                pose[0] + rng.normal(0, fix_std),
                pose[1] + rng.normal(0, fix_std),
                pose[2] + rng.normal(0, head_std),
            ]
        for name, ekf in (("learning", learning), ("fixed", fixed)):
            ekf.predict(odometry, DT)
            errs[name].append(math.hypot(*(np.asarray(ekf.update(fix))[:2] - pose[:2])))
        if k > 5000:
            err = learning.state.x - np.concatenate([pose, k_true])
            nees.append(err @ np.linalg.solve(learning.state.P, err))
        # the odometry reports the commanded motion; the robot makes k_true of it
        odometry = (v / k_true[0] + rng.normal(0.0, v_std), w / k_true[1] + rng.normal(0.0, w_std))
        pose = unicycle_step(pose, v, w, DT)
    assert learning.scales == pytest.approx(k_true.tolist(), abs=0.003)
    assert 3.0 < np.mean(nees) < 7.5  # χ²(5) has mean 5
    assert np.sqrt(np.mean(np.square(errs["learning"][5000:]))) < 0.8 * np.sqrt(
        np.mean(np.square(errs["fixed"][5000:]))
    )


def test_dead_reckoning_is_exact_with_exact_odometry_and_raw_holds_the_fix():
    rng = np.random.default_rng(0)
    dr, raw, odometry = DeadReckoning(), RawPose(), None
    first = None
    for k, (truth, odo) in enumerate(_pose_truth(1000, rng, 0.0, 0.0)):
        dr.predict(odometry, DT)
        raw.predict(odometry, DT)
        fix = list(truth) if k % 10 == 0 else None
        first = first or fix
        assert dr.update(fix) == pytest.approx(truth, abs=1e-9)
        held = raw.update(fix)
        odometry = odo
    assert held == pytest.approx(list(truth), abs=0.02) and held != pytest.approx(list(truth), abs=1e-9)


@pytest.mark.parametrize("size", [1, 3, 5, 15])
def test_the_filters_small_products_and_gain_equal_numpys(size):
    """The loops of :mod:`~trailersim.control.estimators.small` against NumPy's BLAS and LAPACK."""
    from trailersim.control.estimators.small import congruence, gain, mat_mul, mat_mul_t, mat_vec

    rng = np.random.default_rng(size)
    a, b, v = rng.normal(size=(size, 4)), rng.normal(size=(4, size)), rng.normal(size=4)
    root = rng.normal(size=(size, size))
    p = root @ root.T + size * np.eye(size)  # symmetric positive definite
    np.testing.assert_allclose(mat_mul(a, b), a @ b, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(mat_mul_t(a, b.T), a @ b, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(mat_vec(a, v), a @ v, rtol=1e-13, atol=1e-13)
    f = rng.normal(size=(size + 2, size))
    carried = congruence(f, p)
    np.testing.assert_allclose(carried, f @ p @ f.T, rtol=1e-12, atol=1e-12)
    assert np.array_equal(carried, carried.T)  # symmetric to the bit
    pht = rng.normal(size=(3 * size, size))
    np.testing.assert_allclose(gain(p, pht), np.linalg.solve(p, pht.T).T, rtol=1e-10, atol=1e-12)
    assert np.isnan(gain(-p, pht)).all()  # not positive definite: a diverged filter, not a wrong gain


def test_a_noisy_run_gives_the_same_bits_whatever_blas_kernels_the_machine_picks():
    """OpenBLAS picks its kernels by CPU (``OPENBLAS_CORETYPE`` forces a family): the filters use none of
    them, so a run under sensor error is the same under each (with BLAS products it was not)."""
    import subprocess
    import sys

    code = (
        "from trailersim.scenario import load_scenario\n"
        "from trailersim.runs.single import run_engine\n"
        "sc = load_scenario('scenarios/circle_coupler.toml', {'duration_s': 60.0})\n"
        "print(repr(run_engine(sc, 'kinematic').summary['tracking']['settled_rms_m']))\n"
    )
    figures = set()
    for core in ("Prescott", "Haswell", "SkylakeX"):
        env = {**__import__("os").environ, "OPENBLAS_CORETYPE": core}
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
        figures.add(out.stdout.strip().splitlines()[-1])
    assert len(figures) == 1, figures
