"""Where a batch's runs execute: a local process pool, or a Ray cluster.

A backend calls :func:`~trailersim.runs.execute.execute_run` for every spec
and hands each run's rows to ``on_done`` as soon as they arrive (in any
order). A worker that dies costs its run: its rows are error rows.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from trailersim.runs.execute import error_rows, execute_run
from trailersim.runs.sweep import RunSpec

OnDone = Callable[[RunSpec, list[dict]], None]
BACKENDS = ("process", "ray")


class BackendError(RuntimeError):
    """The backend cannot run here (for example Ray is not installed)."""


def _die_with_parent(parent: int) -> None:  # pragma: no cover - runs in the worker
    """Ask the kernel to kill this worker when the batch's main process dies (Linux; elsewhere a no-op).

    If the main process died before the request was made (a worker imports for a while first), the
    worker ends at once.
    """
    import os
    import signal

    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:
        os._exit(1)


def _file_choices(path: str, cache: dict) -> dict[str, str] | None:
    """The choices a scenario file makes (None: it is no valid scenario alone), read once per file."""
    from trailersim.runs.single import choices_of
    from trailersim.scenario import ScenarioError, load_scenario

    if path not in cache:
        try:
            cache[path] = choices_of(load_scenario(path))
        except ScenarioError:
            cache[path] = None
    return cache[path]


def _names_user_code(spec: RunSpec, cache: dict | None = None) -> bool:
    """Whether a run's controller or estimators are user code (which may end its process, ``os._exit``,
    or keep state in its module): the file's choices (read once per file with ``cache``) under the run's
    overrides of them."""
    from trailersim.runs.single import USER_CHOICES, choices_of, user_code
    from trailersim.scenario import ScenarioError, load_scenario

    chosen = _file_choices(spec.scenario, {} if cache is None else cache)
    if chosen is None:  # valid only with its overrides (a sweep's base): read whole
        try:
            chosen = choices_of(load_scenario(spec.scenario, spec.overrides))
        except ScenarioError:
            return False  # execute_run reports it
    chosen = {**chosen, **{k: v for k, v in spec.overrides.items() if k in USER_CHOICES}}
    return bool(user_code(chosen))


def compile_kernels_once() -> None:
    """With the kernel cache cold, compile the kernels here before workers start, so that they load them.

    Otherwise every worker compiles the same kernels at once (about a minute of CPU each). The two
    engines compile side by side (:func:`trailersim.runs.warmup.warm_up`). With a warm cache this does
    nothing.
    """
    from trailersim.runs.warmup import ENGINES, uncompiled, warm_up

    missing = uncompiled(ENGINES)
    if missing:
        warm_up(missing)


WATCH_S = 1.0  # [s] how often a pool with a time limit looks for runs that overran it
GRACE_S = 5.0  # [s] beyond twice the limit, before a worker is killed


def _pool_round(
    specs, workers, timeout_s, per_run_dir, on_done, hung: set[str], fresh: bool = False
) -> list[RunSpec]:
    """Run ``specs`` on a fresh pool; the specs left unfinished when a worker died, in submission order.

    With a time limit, a run that overruns it (its code swallowed the alarm) has its worker killed, and
    its id goes into ``hung``. With ``fresh``, each run has a worker process of its own (user code's
    module state never carries from one run to the next).
    """
    import multiprocessing
    import os
    import time
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    ctx = multiprocessing.get_context("spawn")
    broken: list[RunSpec] = []
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=ctx,
        initializer=_die_with_parent,
        initargs=(os.getpid(),),
        max_tasks_per_child=1 if fresh else None,
    )
    try:
        futures = {pool.submit(execute_run, spec, timeout_s, per_run_dir): spec for spec in specs}
        pending, started = set(futures), {}
        while pending:
            done, pending = wait(pending, timeout=WATCH_S, return_when=FIRST_COMPLETED)
            for fut in done:
                spec = futures[fut]
                try:
                    rows = fut.result()
                except BrokenProcessPool:
                    broken.append(spec)
                    continue
                on_done(spec, rows)
            if timeout_s is not None and pending:
                # a run's own alarm can be swallowed by its code: past twice the limit (a queued run waits
                # for at most one before it), its worker is killed and the pool rebuilt
                now = time.monotonic()
                for fut in pending:
                    if fut.running():
                        started.setdefault(fut, now)
                overdue = [f for f in pending if f in started and now - started[f] > 2 * timeout_s + GRACE_S]
                if overdue:
                    hung.update(futures[f].run_id for f in overdue)
                    for process in list(getattr(pool, "_processes", {}).values()):
                        process.kill()
    except BaseException:  # Ctrl-C (or an error here): the workers are killed, not waited for
        for process in list(getattr(pool, "_processes", {}).values()):
            process.kill()
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    order = {s.run_id: i for i, s in enumerate(specs)}
    return sorted(broken, key=lambda s: order[s.run_id])


def _death(spec: RunSpec, timeout_s: float | None, hung: set[str]) -> str:
    """Why a run's worker died (``hung``: the runs killed for overrunning the time limit)."""
    if spec.run_id in hung:
        return f"timed out after {timeout_s:g} s (its code ignored the time limit: its worker was killed)"
    return "its worker process died (killed, user code that ended it, or a crash in native code)"


def run_local(
    todo: Sequence[RunSpec], workers: int, timeout_s: float | None, per_run_dir: str | None, on_done: OnDone
) -> None:
    """Run ``todo`` in this process (one worker) or on a pool of ``workers`` spawned processes.

    A run that names user code runs in a worker process of its own, whatever the number of workers: user
    code may end its process (``os._exit``), which must cost only its run, and its module state must not
    carry over from the runs before it (the rows would depend on the worker count).

    A worker that dies (killed, out of memory, a crash in native code) breaks the pool. A run whose
    worker was killed for overrunning the time limit is an error row at once; the others that may have
    been in flight (the first ``workers + 1`` unfinished, as the pool dispatches in order) are then run
    again one at a time, each in a pool of its own: one that kills its worker again becomes an error row
    with its scenario, seed and reason; the rest go back to a new pool.
    Workers die with the main process.
    """
    hung: set[str] = set()  # the runs whose worker was killed for ignoring the time limit
    if workers == 1:
        if timeout_s is not None:
            compile_kernels_once()  # compiling a cold cache is no part of the first run's time
        files: dict = {}
        for spec in todo:
            if not _names_user_code(spec, files):
                on_done(spec, execute_run(spec, timeout_s, per_run_dir))
            elif _pool_round([spec], 1, timeout_s, per_run_dir, on_done, hung):  # it may end its process
                on_done(spec, error_rows(spec, _death(spec, timeout_s, hung)))
        return
    compile_kernels_once()
    # a run of user code has a process of its own with any number of workers, as with one: its module state
    # (a counter, a cache) then never depends on which runs a worker ran before
    files: dict = {}
    user = {s.run_id for s in todo if _names_user_code(s, files)}
    for fresh in (False, True):
        pending: list[RunSpec] = [s for s in todo if (s.run_id in user) == fresh]
        while pending:
            broken = _pool_round(pending, workers, timeout_s, per_run_dir, on_done, hung, fresh)
            for spec in (s for s in broken if s.run_id in hung):  # overran the limit: not tried again
                on_done(spec, error_rows(spec, _death(spec, timeout_s, hung)))
            broken = [s for s in broken if s.run_id not in hung]
            suspects, pending = broken[: workers + 1], broken[workers + 1 :]
            for spec in suspects:
                if _pool_round([spec], 1, timeout_s, per_run_dir, on_done, hung):
                    on_done(spec, error_rows(spec, _death(spec, timeout_s, hung)))


def run_ray(
    todo: Sequence[RunSpec],
    address: str | None,
    timeout_s: float | None,
    per_run_dir: str | None,
    on_done: OnDone,
) -> None:
    """Run ``todo`` as Ray tasks (on the cluster at ``address``, or a local Ray instance)."""
    try:
        import ray
    except ImportError:
        raise BackendError("--backend ray: Ray is not installed (pip install 'trailersim[ray]')") from None
    compile_kernels_once()  # local workers load them; remote ones compile unless they share the cache
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, include_dashboard=False, log_to_driver=False, configure_logging=False)
    try:
        remote = ray.remote(execute_run)
        pending = {remote.remote(spec, timeout_s, per_run_dir): spec for spec in todo}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                spec = pending.pop(ref)
                try:
                    rows = ray.get(ref)
                except Exception as err:
                    rows = error_rows(spec, f"worker failed: {err}")
                on_done(spec, rows)
    finally:
        if started:
            ray.shutdown()
