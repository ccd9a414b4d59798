"""Shared fixtures: the scenario files and short runs of them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from trailersim.scenario import Scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))


def pytest_sessionstart(session):
    """Compile the kernels once, before the workers start (pytest-xdist): both engines and the
    environment's kernels side by side; each worker then loads them instead of compiling its own."""
    if hasattr(session.config, "workerinput"):  # a worker: the controller has done it
        return
    from trailersim.envs.warmup import compile_env
    from trailersim.runs.warmup import ENGINES, engine_tasks, uncompiled, warm_up

    tasks = engine_tasks(uncompiled(ENGINES))
    if uncompiled(["env"]):
        tasks["env"] = compile_env
    if tasks:  # the step's parts side by side, then the loops (`trailersim warmup`'s default)
        warm_up(tasks)


def scenario_ids(paths):
    return [p.stem for p in paths]


@pytest.fixture(params=SCENARIOS, ids=scenario_ids(SCENARIOS))
def scenario_file(request) -> Path:
    """Every file in scenarios/."""
    return request.param


def defaults(**overrides) -> Scenario:
    """The default scenario (the PSR2 on the 2 m circle), with dotted keys overridden.

    Tests take parameter objects from here (``defaults().limits``), so the
    schema stays the one place that holds the defaults.
    """
    return scenario_from_dict({}, overrides={k.replace("__", "."): v for k, v in overrides.items()})


READING_COLUMNS = (
    "phi_meas_",
    "psi_cam_",
)  # NaN where nothing was read (an unsensed hitch, a hidden trailer)


def assert_finite_trace(trace) -> None:
    """Every state, estimate and command of a trace is finite; a reading is finite or NaN (none), never
    infinite."""
    readings = np.array([c.startswith(READING_COLUMNS) for c in trace.columns])
    assert np.all(np.isfinite(trace.data[:, ~readings]))
    assert not np.any(np.isinf(trace.data[:, readings]))
