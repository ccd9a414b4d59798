"""The compiled hot path: the same numbers whichever way the loop is driven, and with the JIT switched off."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from trailersim.build import initial_configuration, make_loop
from trailersim.engines.kinematic import MAX_SUBSTEP_S, MAX_TURN_RAD, integrate
from trailersim.engines.loop import run_closed_loop
from trailersim.engines.physics import PhysicsPlant
from trailersim.jit_cache import STAMP, refresh
from trailersim.kinematics.chain import Vehicle, state_derivative
from trailersim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
NOISY = {"duration_s": 3.0, "sensors.pot_noise_deg": 1.0, "sensors.loc_noise_m": 0.005}  # Kalman + EKF


def _python_driven(loop):
    """The loop driven from Python a step at a time, the controller called through its ``step``."""
    while True:
        obs = loop.observe()
        if loop.apply(*loop.stack.decide(obs)):
            return loop.trace()


@pytest.mark.parametrize("kind", ["vltm", "lq_path", "pursuit_lq"])
@pytest.mark.parametrize("engine", ["kinematic", "physics"])
def test_the_compiled_loop_and_the_python_driven_loop_give_the_same_bits(kind, engine):
    sc = load_scenario(ROOT / "scenarios" / "circle_r2.toml", {**NOISY, "controller.kind": kind})
    compiled = make_loop(sc, engine)
    assert compiled.compiled()
    a = run_closed_loop(compiled)
    b = _python_driven(make_loop(sc, engine))
    assert a.status == b.status == "ok"
    assert np.array_equal(a.data, b.data)  # one implementation: not even the last bit differs


class _SamePlant(PhysicsPlant):
    """A subclass that changes nothing: the loop then steps MuJoCo through ``advance`` from Python."""

    def advance(self, v0, w0, dt, steps=None):
        return super().advance(v0, w0, dt, steps)


def test_the_physics_kernel_steps_mujoco_exactly_as_the_python_bindings_do():
    sc = load_scenario(ROOT / "scenarios" / "circle_r2.toml", NOISY)
    a = run_closed_loop(make_loop(sc, "physics"))
    plant = _SamePlant(sc.physics, initial_configuration(sc), sc.controller.period_s)
    b = run_closed_loop(make_loop(sc, "physics", plant=plant))
    assert np.array_equal(a.data, b.data)


def _rk4_reference(vehicle, q, v0, w0, dt, substeps):
    """An obvious, slow RK4 of the chain ODE in plain Python (the recursion of docs/design.md)."""

    def f(q):
        th = q[2:]
        v, w = [v0], [w0]
        for i in range(1, len(th)):
            p = th[i - 1] - th[i]
            r, fr = vehicle.hitch_rear_m[i - 1], vehicle.hitch_front_m[i - 1]
            v.append(v[-1] * math.cos(p) + r * w[-1] * math.sin(p))
            w.append((v[-2] * math.sin(p) - r * w[-1] * math.cos(p)) / fr)
        return [v0 * math.cos(q[2]), v0 * math.sin(q[2]), *w]

    h = dt / substeps
    for _ in range(substeps):
        k1 = f(q)
        k2 = f([a + h / 2 * b for a, b in zip(q, k1, strict=True)])
        k3 = f([a + h / 2 * b for a, b in zip(q, k2, strict=True)])
        k4 = f([a + h * b for a, b in zip(q, k3, strict=True)])
        q = [a + h / 6 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(q, k1, k2, k3, k4, strict=True)]
    return q


@pytest.mark.parametrize("n", [1, 3, 5])
@pytest.mark.parametrize(("v0", "w0"), [(-0.08, 0.03), (-2.0, 1.0)])
def test_the_rk4_kernel_is_the_textbook_rk4_on_the_substeps_its_error_bound_asks(n, v0, w0):
    rng = np.random.default_rng(n)
    vehicle = Vehicle(
        hitch_rear_m=tuple(rng.uniform(0.2, 0.8, n + 1)), hitch_front_m=tuple(rng.uniform(0.2, 0.8, n))
    )
    q = [0.3, -0.2, *rng.uniform(-0.5, 0.5, n + 1)]
    # the bound: no heading turns by more than MAX_TURN_RAD per substep (at the rates of the period's start)
    fastest = max(abs(r) for r in state_derivative(vehicle, q, v0, w0)[2:])
    substeps = max(round(0.01 / MAX_SUBSTEP_S), math.ceil(fastest * 0.01 / MAX_TURN_RAD))
    assert (substeps == 4) == (abs(v0) < 1)  # the PSR2's speeds take four of 2.5 ms, a fast run more
    got = integrate(vehicle, q, v0, w0, 0.01)
    assert got == pytest.approx(_rk4_reference(vehicle, q, v0, w0, 0.01, substeps), abs=1e-15)
    # and the result holds: a reference on a hundred times finer steps agrees (the kernel's docstring)
    fine = _rk4_reference(vehicle, q, v0, w0, 0.01, 100 * substeps)
    assert got == pytest.approx(fine, abs=1e-14 if substeps == 4 else 1e-11)  # round-off at 4


JIT_OFF_SCRIPT = """
import json, sys
import numpy as np
from trailersim.runs.single import run_engine
from trailersim.scenario import load_scenario
out = {}
for kind in ("vltm", "lq_path", "pursuit_lq"):
    for engine in ("kinematic", "physics"):
        sc = load_scenario(sys.argv[1], {**json.loads(sys.argv[2]), "duration_s": 0.5, "controller.kind": kind})
        out[f"{kind}_{engine}"] = run_engine(sc, engine).trace.data
np.savez(sys.argv[3], **out)
"""


def test_with_the_jit_disabled_the_same_source_runs_as_python_and_agrees(tmp_path):
    """NUMBA_DISABLE_JIT=1 runs every kernel as plain Python: the path for debugging and coverage must not rot."""
    scenario = ROOT / "scenarios" / "circle_r2.toml"
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = tmp_path / "python.npz"
    subprocess.run(
        [sys.executable, "-c", JIT_OFF_SCRIPT, str(scenario), json.dumps(NOISY), str(out)],
        check=True,
        env=env,
        cwd=tmp_path,
    )
    python = np.load(out)
    from trailersim.runs.single import run_engine

    for key in python.files:
        kind, engine = key.rsplit("_", 1)
        sc = load_scenario(scenario, {**NOISY, "duration_s": 0.5, "controller.kind": kind})
        compiled = run_engine(sc, engine).trace.data
        # math.hypot (the logged hinge error) is CPython's own algorithm, libm's when compiled: an ulp
        assert np.allclose(python[key], compiled, rtol=0.0, atol=1e-12), key


_INDEX = __import__("pickle").dumps("0.0") + __import__("pickle").dumps(("stamp", {}))  # a whole index file


def test_the_kernel_cache_is_dropped_when_any_kernel_source_changes_and_only_then(tmp_path):
    package = tmp_path / "pkg"
    (package / "sub" / "__pycache__").mkdir(parents=True)
    (package / "a.py").write_text("from numba import njit\nx = 1\n")
    (package / "faces.py").write_text("from typing import NamedTuple\n")
    (package / "cli.py").write_text("print('no kernels here')\n")
    (package / "sub" / "b.py").write_text("from numba import njit\ny = 2\n")
    cached = package / "sub" / "__pycache__" / "b.f-1.py311.nbi"
    cached.write_bytes(_INDEX)
    refresh(package)
    assert not cached.exists() and (package / "__pycache__" / STAMP).is_file()
    cached.write_bytes(_INDEX)
    refresh(package)  # nothing changed since
    assert cached.exists()
    (package / "cli.py").write_text("print('still no kernels, but longer')\n")
    refresh(package)  # a file without kernels: the cache stays
    assert cached.exists()
    (package / "a.py").write_text(
        "from numba import njit\nx = 10\n"
    )  # another file than the cached function's
    refresh(package)
    assert not cached.exists()
    cached.write_bytes(_INDEX)
    (package / "faces.py").write_text("from typing import NamedTuple\n\n")  # what the kernels read
    refresh(package)
    assert not cached.exists()


def test_white_noise_drawn_ahead_is_numpys_normal_stream():
    from trailersim.sensors.params import SensorParams
    from trailersim.sensors.potentiometers import Potentiometers

    params = SensorParams(
        pot_noise_rad=0.02,
        pot_bias_rad=(0.0, 0.0, 0.0),
        pot_backlash_rad=0.0,
        pot_compliance_s=0.0,
        adc_bits=0,
        pot_range_rad=2 * math.pi,
        loc_noise_m=0.0,
        loc_heading_noise_rad=0.0,
        loc_rate_hz=10.0,
        encoder_ticks_per_rev=0,
        encoder_scale_std=0.0,
    )
    pots = Potentiometers(params, 3, np.random.default_rng(7), 0.01)
    reference = np.random.default_rng(7)  # what 0.1 did: one normal(0, σ, n) call per reading
    for k in range(5000):  # beyond one block of draws ahead
        phi = [0.1 * k, -0.2, 0.3]
        expected = [p + float(e) for p, e in zip(phi, reference.normal(0.0, 0.02, 3), strict=True)]
        assert pots.measure(phi) == expected


@pytest.mark.parametrize("seed", [0, 1])
def test_scalar_kernels_give_cpythons_bits(seed):
    from trailersim.kinematics.angles import hypot, remainder, square

    rng = np.random.default_rng(seed)
    scale = 10.0 ** rng.uniform(-8, 8, 20000)
    xs, ys = rng.uniform(-1, 1, 20000) * scale, rng.uniform(-1, 1, 20000) * scale[::-1]
    for x, y in zip(xs.tolist(), ys.tolist(), strict=True):
        assert hypot(x, y) == math.hypot(x, y)
        assert square(x) == x**2  # CPython's pow, not always the rounded x * x
        assert remainder(x, 2 * math.pi) == math.remainder(x, 2 * math.pi)


def test_a_truncated_kernel_cache_is_dropped_and_compiled_again(tmp_path):
    import pickle

    package = tmp_path / "pkg"
    cache = package / "__pycache__"
    cache.mkdir(parents=True)
    (package / "k.py").write_text("from numba import njit\n")
    index = cache / "k.f-1.py311.nbi"
    index.write_bytes(pickle.dumps("0.0") + pickle.dumps(("stamp", {"key": "k.f-1.py311.1.nbc"})))
    data = cache / "k.f-1.py311.1.nbc"
    data.write_bytes(pickle.dumps({"code": b"x" * 100}))
    refresh(package)  # the first time: no stamp yet, the cache is dropped and stamped
    index.write_bytes(pickle.dumps("0.0") + pickle.dumps(("stamp", {"key": "k.f-1.py311.1.nbc"})))
    data.write_bytes(pickle.dumps({"code": b"x" * 100}))
    refresh(package)  # whole files and the same sources: kept
    assert index.exists() and data.exists()
    data.write_bytes(data.read_bytes()[:-20])  # cut short, as by a killed process
    refresh(package)
    assert not index.exists() and not data.exists()
