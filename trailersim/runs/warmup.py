"""Compiling the kernels ahead of time, in parallel processes, on a cold cache.

The simulation kernels are numba's, cached on disk beside the sources (numba's ``cache=True``). The first
run of a fresh install compiles them; every later process loads them. The work:

1. the control step's parts (:data:`STEP_PARTS`): the set-up's kernels and the hitch and pose
   estimators' side by side, then the three that every loop calls, each a compiled function of its own
   (sensors and estimators, the built-in controllers, the safety layer and the log), each compiled for
   the types the loops' calls have;
2. beside them, once the set-up's kernels are in (building a run needs them), the engines' loops: a loop
   calls the step's parts by address (:mod:`trailersim.engines.linked`), so it compiles only its own code
   and needs none of the parts compiled;
3. last, tiny runs of the engines (``runs``: they load all of that, and compile the rest of what a run
   calls, its figures), and with ``--env`` the environment's agent step.

Each task runs in a process of its own (spawned: each its own numba). ``trailersim warmup`` does it with a
progress bar (the environment's task comes from :mod:`trailersim.envs.warmup`, which the command line
adds); ``trailersim run`` and batches do it first when the cache is cold.
"""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

ENGINES = ("kinematic", "physics")
# the control step's compiled parts (stage 1): the set-up's kernels (planning, the start's checks) beside
# the hitch and pose estimators' kernels, then the sensors and estimators that call those, the built-in
# controllers, the safety layer and the log
STEP_PARTS = ("setup", "hitch", "pose", "observe", "control", "apply")
PART_NEEDS = {"observe": ("setup", "hitch", "pose"), "control": ("setup",), "apply": ("setup",)}
# the engines' loops call the parts through their addresses: building a run to compile one needs only the
# set-up's kernels (every other task, the environment's, runs steps: it waits for all the parts)
PART_NEEDS.update(kinematic=("setup",), physics=("setup",))
PART_NEEDS["runs"] = (*STEP_PARTS, *ENGINES)  # tiny runs: everything they call is compiled before them
WARM_DURATION_S = 0.05  # [s] of the default scenario: five control steps, every kernel of a run
# [s] roughly what each task takes cold here (2 cores): the order tasks start in, the longest chain first
COST_S = {"setup": 4, "hitch": 18, "pose": 6, "observe": 13, "control": 7, "apply": 4}
COST_S.update(kinematic=10, physics=6, runs=6, env=23)


# the kernel whose cached index says a task's kernels are compiled (the outermost one it calls)
OUTERMOST = {
    "setup": "kinematics/__pycache__/reference.brake_kernel-*.nbi",
    "hitch": "control/estimators/__pycache__/hitch.kalman_step-*.nbi",
    "pose": "control/estimators/__pycache__/pose.ekf_update-*.nbi",
    "observe": "engines/__pycache__/loop.observe_entry-*.nbi",
    "control": "engines/__pycache__/loop.control_entry-*.nbi",
    "apply": "engines/__pycache__/loop.apply_entry-*.nbi",
    "kinematic": "engines/__pycache__/kinematic.kinematic_kernel-*.nbi",
    "physics": "engines/__pycache__/physics.physics_kernel-*.nbi",
    "runs": "world/__pycache__/geometry.figures_kernel-*.nbi",  # a run's figures, after its loop
    "env": "envs/__pycache__/kernels.vector_kernel-*.nbi",
}


def _tiny():
    """The default scenario cut to :data:`WARM_DURATION_S` (the kernels' types do not depend on it)."""
    from trailersim.scenario import scenario_from_dict

    return scenario_from_dict({}, overrides={"duration_s": WARM_DURATION_S})


def uncompiled(tasks: Sequence[str] = tuple(OUTERMOST)) -> list[str]:
    """The tasks whose kernels are not in the package's cache yet (none where the package is read-only:
    numba caches elsewhere then, and says nothing here)."""
    import trailersim

    package = Path(trailersim.__file__).parent
    if not os.access(package, os.W_OK):
        return []
    return [t for t in tasks if not any(package.glob(OUTERMOST[t]))]


def compile_engine(engine: str) -> float:
    """Compile (or load) ``engine``'s loop for a tiny run's arguments, without running it; the seconds it
    took. The loop calls the control step's parts through their addresses
    (:mod:`trailersim.engines.linked`): it needs only the set-up's kernels (to build the run), not the
    parts, which compile beside it."""
    from trailersim.build import make_loop

    start = time.perf_counter()
    make_loop(_tiny(), engine).compile_loop()
    return time.perf_counter() - start


def compile_step_part(part: str) -> float:
    """Compile (or load) one of the control step's parts (:data:`STEP_PARTS`), by calls with the types the
    loop's own calls have; the seconds it took.

    ``setup`` builds a tiny run's loop (not run); the estimators' kernels are called on faces made here
    (the set-up's kernels not needed); the others on the packed arguments of the tiny run's loop.
    """
    import numpy as np

    from trailersim.control.estimators import hitch, pose

    start = time.perf_counter()
    if part == "hitch":  # as the loop's estimate_hitch calls them: an idle face, on a fresh state
        n, face, state = 2, hitch.idle_kalman(), hitch.HitchState.zeros(2)
        z, zc = np.zeros(n), np.full(n, np.nan)
        hitch.kalman_step(face, state, np.zeros(n + 1), np.ones(n), 0.0, 0.0, 0.1, z, zc)
        return time.perf_counter() - start
    if part == "pose":  # as the loop's estimate_pose calls them
        face, state = pose.idle_ekf(), pose.PoseState.initial()
        pose.ekf_predict(face, state, False, 0.0, 0.0, 0.1)
        pose.ekf_update(face, state, False, np.zeros(3))
        return time.perf_counter() - start
    if part not in STEP_PARTS:
        raise ValueError(f"unknown step part {part!r}: expected one of {list(STEP_PARTS)}")
    from trailersim.build import make_loop
    from trailersim.engines import loop

    args = make_loop(_tiny(), "kinematic").packed()
    if part in loop.LINKED_PARTS:
        loop.part_address(part, args)
    return time.perf_counter() - start


def staged(
    tasks: Mapping[str, Callable[[], float]], after: Mapping[str, str | Sequence[str]] | None = None
) -> tuple[dict[str, Callable[[], float]], dict[str, tuple[str, ...]]]:
    """``tasks`` with the step's parts that are not compiled yet first, as tasks of their own, and what
    waits for what: a part for the parts it calls, an engine's loop for the set-up's kernels, every other
    task for all the parts (and each task for what ``after`` names)."""
    parts = {p: functools.partial(compile_step_part, p) for p in uncompiled(STEP_PARTS) if p not in tasks}
    everything = {**parts, **tasks}
    waits: dict[str, tuple[str, ...]] = {}
    for name in everything:
        named = (after or {}).get(name, ())
        needs = (named,) if isinstance(named, str) else tuple(named)
        needs = (*PART_NEEDS.get(name, () if name in STEP_PARTS else parts), *needs)
        needs = tuple(dict.fromkeys(n for n in needs if n in everything and n != name))
        if needs:
            waits[name] = needs
    return everything, waits


def _priorities(tasks: Sequence[str], waits: Mapping[str, Sequence[str]]) -> dict[str, float]:
    """Each task's critical path: its cost and the longest chain of tasks waiting on it (list scheduling:
    the longest chain starts first)."""
    memo: dict[str, float] = {}
    visiting: set[str] = set()

    def path(name: str) -> float:
        if name not in memo:
            if name in visiting:
                raise ValueError(f"tasks that wait for one another in a circle: {sorted(visiting)}")
            visiting.add(name)
            later = [path(w) for w, needs in waits.items() if name in needs]
            memo[name] = COST_S.get(name, 30) + max(later, default=0.0)
            visiting.discard(name)
        return memo[name]

    return {name: path(name) for name in tasks}


def compile_runs(engines: Sequence[str]) -> float:
    """A tiny run of each of ``engines`` (their loops and the step's parts compiled: it loads them), which
    compiles the rest of what a run calls (its figures, its summary) once; the seconds it took."""
    from trailersim.runs.single import run_engine

    start = time.perf_counter()
    for engine in engines:
        run_engine(_tiny(), engine)
    return time.perf_counter() - start


def engine_tasks(engines: Sequence[str] = ENGINES) -> dict[str, Callable[[], float]]:
    """The warm-up task of each engine's loop, then (``runs``) tiny runs of them (picklable: a spawned
    process runs each); none without engines."""
    tasks = {engine: functools.partial(compile_engine, engine) for engine in engines}
    if tasks:
        tasks["runs"] = functools.partial(compile_runs, tuple(engines))
    return tasks


def warm_up(
    tasks: Mapping[str, Callable[[], float]] | Sequence[str] = ENGINES,
    *,
    after: Mapping[str, str | Sequence[str]] | None = None,
    workers: int | None = None,
    on_done: Callable[[str, float], None] | None = None,
) -> dict[str, float]:
    """Compile the kernels of ``tasks`` in parallel processes, the step's parts first (:func:`staged`).

    Args:
        tasks: name → a picklable function that compiles (or loads) and returns its seconds; or engine
            names (:func:`engine_tasks`). A layer above adds its own (the environment's, from
            :mod:`trailersim.envs.warmup`).
        after: name → the task or tasks it waits for (its kernels call the other's: it loads them, not
            compiles them).
        workers: processes (default: one per task of the larger stage, at most the cores); 1 compiles
            here, in turn.
        on_done: called with each task's name and seconds as it finishes (the step's parts included).

    Returns:
        Each task's seconds (its process's time to compile or load, not counting the process's start),
        the step's parts it compiled included.
    """
    if not isinstance(tasks, Mapping):
        unknown = [t for t in tasks if t not in ENGINES]
        if unknown:
            raise ValueError(f"unknown engines {unknown}: expected some of {list(ENGINES)}")
        tasks = engine_tasks(tasks)
    tasks, waits = staged(tasks, after)
    first = [name for name in tasks if name not in waits]
    rest = len(tasks) - len(first)
    workers = workers or max(1, min(max(len(first), rest), os.cpu_count() or 1))
    priority = _priorities(list(tasks), waits)
    seconds: dict[str, float] = {}
    ready = list(first)

    def finished(name: str, took: float) -> None:
        """``name`` is done: the tasks that waited only for what is done now are ready."""
        seconds[name] = took
        if on_done is not None:
            on_done(name, took)
        for waiting, needs in list(waits.items()):
            if all(n in seconds for n in needs):
                ready.append(waiting)
                del waits[waiting]

    if workers == 1 or len(tasks) == 1:  # here, in turn: the longest chain first, as a pool would
        while ready:
            ready.sort(key=lambda name: -priority[name])
            name = ready.pop(0)
            finished(name, tasks[name]())
    else:
        import multiprocessing
        from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

        pending: dict = {}
        with ProcessPoolExecutor(
            max_workers=workers, mp_context=multiprocessing.get_context("spawn")
        ) as pool:
            while ready or pending:
                ready.sort(key=lambda name: -priority[name])
                while ready and len(pending) < workers:  # no more at once than processes: the longest first
                    name = ready.pop(0)
                    pending[pool.submit(tasks[name])] = name
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    finished(pending.pop(fut), fut.result())
    return {name: seconds[name] for name in tasks}
