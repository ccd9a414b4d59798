"""Compiling the kernels ahead of time: both engines at once, in their own processes, on a cold cache.

The simulation kernels are numba's, cached on disk beside the sources (``@njit(cache=True)``). The first
run of a fresh install compiles them; every later process loads them. A tiny run of the default
scenario compiles everything a run of its engine needs (the kernels' types do not depend on the
scenario), and the two engines' loops are separate compilations, so on two cores they compile side by
side, in two processes (spawned: each its own numba), in about the time of the longer one.
``trailersim warmup`` does it with a progress bar; ``trailersim run`` and batches do it first when the
cache is cold.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path

ENGINES = ("kinematic", "physics")
WARM_DURATION_S = 0.05  # [s] of the default scenario: five control steps, every kernel of a run


# the kernel whose cached index says a task's kernels are compiled (the outermost one it calls)
OUTERMOST = {
    "kinematic": "engines/__pycache__/kinematic.kinematic_kernel-*.nbi",
    "physics": "engines/__pycache__/physics.physics_kernel-*.nbi",
    "env": "envs/__pycache__/kernels.vector_kernel-*.nbi",
}


def cache_is_cold() -> bool:
    """Whether the package's kernel cache holds nothing yet (where numba can write it)."""
    import trailersim
    from trailersim.jit_cache import cold

    return cold(Path(trailersim.__file__).parent)


def uncompiled(tasks: Sequence[str] = tuple(OUTERMOST)) -> list[str]:
    """The tasks whose kernels are not in the package's cache yet (none where the package is read-only:
    numba caches elsewhere then, and says nothing here)."""
    import trailersim

    package = Path(trailersim.__file__).parent
    if not os.access(package, os.W_OK):
        return []
    return [t for t in tasks if not any(package.glob(OUTERMOST[t]))]


def compile_engine(engine: str) -> float:
    """Compile (or load) every kernel a run of ``engine`` uses, by a tiny run; the seconds it took."""
    from trailersim.runs.single import run_engine
    from trailersim.scenario import scenario_from_dict

    start = time.perf_counter()
    run_engine(scenario_from_dict({}, overrides={"duration_s": WARM_DURATION_S}), engine)
    return time.perf_counter() - start


def compile_env() -> float:
    """Compile the environment's agent step and observation (``TrailerTracking-v1``), by a reset and a
    step; the seconds it took."""
    import gymnasium as gym

    import trailersim.envs  # noqa: F401  (registers the environments)

    start = time.perf_counter()
    env = gym.make("TrailerTracking-v1")
    env.reset(seed=0)
    env.step(env.action_space.sample() * 0.0)
    env.close()
    from trailersim.envs.vector import TrailerTrackingVectorEnv

    vector = TrailerTrackingVectorEnv(2)
    vector.reset(seed=0)
    vector.step(vector.action_space.sample() * 0.0)
    vector.close()
    return time.perf_counter() - start


TASKS: dict[str, Callable[[], float]] = {
    "kinematic": lambda: compile_engine("kinematic"),
    "physics": lambda: compile_engine("physics"),
    "env": compile_env,
}


def _task(name: str) -> float:
    return TASKS[name]()


def warm_up(
    tasks: Sequence[str] = ENGINES,
    *,
    workers: int | None = None,
    on_done: Callable[[str, float], None] | None = None,
) -> dict[str, float]:
    """Compile the kernels of ``tasks`` (``"kinematic"``, ``"physics"``, ``"env"``), in parallel processes.

    Args:
        tasks: what to compile.
        workers: processes (default: one per task, at most the cores); 1 compiles here, in turn.
        on_done: called with each task's name and seconds as it finishes.

    Returns:
        Each task's seconds (its process's time to compile or load, not counting the process's start).
    """
    unknown = [t for t in tasks if t not in TASKS]
    if unknown:
        raise ValueError(f"unknown warm-up tasks {unknown}: expected some of {list(TASKS)}")
    workers = workers or max(1, min(len(tasks), os.cpu_count() or 1))
    seconds: dict[str, float] = {}
    if workers == 1 or len(tasks) == 1:
        for name in tasks:
            seconds[name] = _task(name)
            if on_done is not None:
                on_done(name, seconds[name])
        return seconds
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(_task, name): name for name in tasks}
        for fut in as_completed(futures):
            name = futures[fut]
            seconds[name] = fut.result()
            if on_done is not None:
                on_done(name, seconds[name])
    return {name: seconds[name] for name in tasks}
