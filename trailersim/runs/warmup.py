"""Compiling the kernels ahead of time: both engines at once, in their own processes, on a cold cache.

The simulation kernels are numba's, cached on disk beside the sources (numba's ``cache=True``). The first
run of a fresh install compiles them; every later process loads them. A tiny run of the default
scenario compiles everything a run of its engine needs (the kernels' types do not depend on the
scenario), and the two engines' loops are separate compilations, so on two cores they compile side by
side, in two processes (spawned: each its own numba), in about the time of the longer one.
``trailersim warmup`` does it with a progress bar (and, with ``--env``, the environment's kernels, a task
of :mod:`trailersim.envs.warmup` that the command line adds); ``trailersim run`` and batches do it first
when the cache is cold.
"""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

ENGINES = ("kinematic", "physics")
WARM_DURATION_S = 0.05  # [s] of the default scenario: five control steps, every kernel of a run


# the kernel whose cached index says a task's kernels are compiled (the outermost one it calls)
OUTERMOST = {
    "kinematic": "engines/__pycache__/kinematic.kinematic_kernel-*.nbi",
    "physics": "engines/__pycache__/physics.physics_kernel-*.nbi",
    "env": "envs/__pycache__/kernels.vector_kernel-*.nbi",
}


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


def engine_tasks(engines: Sequence[str] = ENGINES) -> dict[str, Callable[[], float]]:
    """The warm-up task of each engine (picklable: a spawned process runs it)."""
    return {engine: functools.partial(compile_engine, engine) for engine in engines}


def warm_up(
    tasks: Mapping[str, Callable[[], float]] | Sequence[str] = ENGINES,
    *,
    after: Mapping[str, str] | None = None,
    workers: int | None = None,
    on_done: Callable[[str, float], None] | None = None,
) -> dict[str, float]:
    """Compile the kernels of ``tasks`` in parallel processes.

    Args:
        tasks: name → a picklable function that compiles (or loads) and returns its seconds; or engine
            names (:func:`engine_tasks`). A layer above adds its own (the environment's, from
            :mod:`trailersim.envs.warmup`).
        after: name → the task it waits for (its kernels call the other's: it loads them, not compiles).
        workers: processes (default: one per task, at most the cores); 1 compiles here, in turn.
        on_done: called with each task's name and seconds as it finishes.

    Returns:
        Each task's seconds (its process's time to compile or load, not counting the process's start).
    """
    if not isinstance(tasks, Mapping):
        unknown = [t for t in tasks if t not in ENGINES]
        if unknown:
            raise ValueError(f"unknown engines {unknown}: expected some of {list(ENGINES)}")
        tasks = engine_tasks(tasks)
    workers = workers or max(1, min(len(tasks), os.cpu_count() or 1))
    seconds: dict[str, float] = {}
    if workers == 1 or len(tasks) == 1:
        for name in tasks:
            seconds[name] = tasks[name]()
            if on_done is not None:
                on_done(name, seconds[name])
        return seconds
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    after = {k: v for k, v in (after or {}).items() if k in tasks and v in tasks}
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        pending = {pool.submit(tasks[name]): name for name in tasks if name not in after}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                name = pending.pop(fut)
                seconds[name] = fut.result()
                if on_done is not None:
                    on_done(name, seconds[name])
                for waiting, needs in list(after.items()):
                    if needs == name:
                        pending[pool.submit(tasks[waiting])] = waiting
                        del after[waiting]
    return {name: seconds[name] for name in tasks}
