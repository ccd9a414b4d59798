"""``trailersim warmup`` compiles what a run needs: after it, a run of either engine only loads kernels
from the cache (numba's own cache log says so), the step's parts are compiled once for the types the loops
call them with, the stages keep their order, and the command refuses bad input."""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from pathlib import Path

import pytest

from trailersim.cli import main
from trailersim.runs import warmup

ROOT = Path(__file__).resolve().parents[1]


def _trailersim(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "trailersim", *args],
        cwd=ROOT,
        env={**os.environ, **(env or {})},
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.mark.parametrize("engine", ["kinematic", "physics"])
def test_after_the_warmup_a_run_compiles_nothing(tmp_path, engine):
    warm = _trailersim("warmup", "--engine", engine, "--quiet")
    assert warm.returncode == 0, warm.stderr[-2000:]
    run = _trailersim(
        "run",
        "scenarios/rectangle.toml",  # another scenario than the warm-up's: the kernels' types are the same
        "--engine",
        engine,
        "--duration",
        "2",
        "--out",
        str(tmp_path / "out"),
        "--quiet",
        env={"NUMBA_DEBUG_CACHE": "1"},
    )
    assert run.returncode == 0, run.stderr[-2000:]
    log = run.stdout + run.stderr
    assert "[cache] data loaded" in log  # it did use the cache
    assert "[cache] data saved" not in log  # and compiled nothing new


def test_warmup_refuses_bad_workers(capsys):
    assert main(["warmup", "--workers", "0"]) == 2
    assert "--workers: expected an integer from 1 to 64" in capsys.readouterr().err


def test_the_engines_loops_wait_only_for_the_setup_the_env_for_every_part(monkeypatch):
    """The engines' loops call the step's parts by address: they compile beside them, after the set-up's
    kernels (which building a run needs); the environment's task runs steps, after every part."""
    monkeypatch.setattr(warmup, "uncompiled", lambda tasks=(): list(tasks))  # a cold cache
    tasks, waits = warmup.staged({**warmup.engine_tasks(), "env": float}, after={"env": "kinematic"})
    assert list(tasks)[: len(warmup.STEP_PARTS)] == list(warmup.STEP_PARTS)
    for loop in ("kinematic", "physics"):
        assert waits[loop] == ("setup",)
    assert set(warmup.STEP_PARTS) <= set(waits["env"])
    assert "kinematic" in waits["env"]
    assert set(waits["observe"]) == {"setup", "hitch", "pose"}
    assert "setup" not in waits and "hitch" not in waits and "pose" not in waits
    order = list(tasks)  # the order a single process compiles in: each task after what it waits for
    for name, needs in waits.items():
        assert all(order.index(n) < order.index(name) for n in needs), name


def test_a_warm_cache_adds_no_step_parts(monkeypatch):
    monkeypatch.setattr(warmup, "uncompiled", lambda tasks=(): [])
    tasks, waits = warmup.staged(warmup.engine_tasks())
    assert list(tasks) == [*warmup.ENGINES, "runs"]  # the loops, then the tiny runs of them
    assert waits == {"runs": warmup.ENGINES}


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.parametrize("given", ["in order", "reversed"])  # the order tasks are given in does not matter
def test_tasks_finish_after_what_they_wait_for(monkeypatch, workers, given):
    monkeypatch.setattr(warmup, "uncompiled", lambda tasks=(): [])  # only these tasks
    names = ["a", "b", "c", "d"]
    order = names if given == "in order" else names[::-1]
    tasks = {n: functools.partial(float, str(names.index(n))) for n in order}  # picklable, instant
    after = {"c": ("a", "b"), "d": "c"}
    finished = []
    seconds = warmup.warm_up(tasks, after=after, workers=workers, on_done=lambda n, s: finished.append(n))
    assert seconds == {n: float(i) for i, n in enumerate(names)}
    assert sorted(finished) == names
    assert finished.index("c") > max(finished.index("a"), finished.index("b"))
    assert finished.index("d") > finished.index("c")


def test_tasks_that_wait_for_one_another_are_refused(monkeypatch):
    monkeypatch.setattr(warmup, "uncompiled", lambda tasks=(): [])
    tasks = {n: functools.partial(float, "0") for n in "abc"}
    with pytest.raises(ValueError, match="in a circle"):
        warmup.warm_up(tasks, after={"a": "b", "b": "a"}, workers=1)


def _signatures(dispatcher) -> int:
    """How many signatures ``dispatcher`` has in its on-disk cache (numba's index file)."""
    return len(dispatcher._cache._cache_file._load_index())


def test_each_step_part_is_compiled_for_one_signature():
    """The warm-up's stage 1 calls the estimators' kernels on faces of its own: were their types not the
    loop's, the loop would compile a second signature (and the stage would save nothing)."""
    from trailersim.control.estimators import hitch, pose
    from trailersim.engines import loop

    parts = [hitch.kalman_predict, hitch.kalman_update, pose.ekf_predict, pose.ekf_update]
    parts += [entry for _, entry, _, _ in loop.LINKED_PARTS.values()]
    for kernel in parts:
        assert _signatures(kernel) == 1, kernel.py_func.__qualname__
