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


def run_local(
    todo: Sequence[RunSpec], workers: int, timeout_s: float | None, per_run_dir: str | None, on_done: OnDone
) -> None:
    """Run ``todo`` in this process (one worker) or on a pool of ``workers`` spawned processes."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    if workers == 1:
        for spec in todo:
            on_done(spec, execute_run(spec, timeout_s, per_run_dir))
        return
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = {pool.submit(execute_run, spec, timeout_s, per_run_dir): spec for spec in todo}
        for fut in as_completed(futures):
            spec = futures[fut]
            try:
                rows = fut.result()
            except Exception as err:  # the worker process itself died
                rows = error_rows(spec, f"worker failed: {err}")
            on_done(spec, rows)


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
