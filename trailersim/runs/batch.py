"""Batches of scenario runs: skip what is done, run the rest on a backend, write the tables.

Runs are independent and deterministic, so the rows do not depend on the
number of workers or the backend; only ``wall_time_s`` does. See
:mod:`trailersim.runs.sweep` for the inputs, :mod:`trailersim.runs.execute`
for the rows, :mod:`trailersim.runs.backends` for where they run,
:mod:`trailersim.runs.store` for resuming and :mod:`trailersim.outputs.tables`
for the tables.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from trailersim.outputs.tables import write_tables
from trailersim.runs.backends import run_local, run_ray
from trailersim.runs.store import RunStore
from trailersim.runs.sweep import RunSpec


@dataclass(frozen=True)
class BatchResult:
    """The rows of a batch in run order, and where they were written.

    Attributes:
        rows: one per run and engine, in run order.
        skipped: saved runs reused (same identity).
        recomputed: saved runs run again because what made them changed.
        files: the tables written.
    """

    rows: list[dict]
    skipped: int
    recomputed: int
    files: list[Path]


def run_batch(
    specs: Sequence[RunSpec],
    out_dir: str | Path,
    *,
    workers: int | None = None,
    backend: str = "process",
    address: str | None = None,
    timeout_s: float | None = None,
    per_run: bool = False,
    progress: bool = False,
) -> BatchResult:
    """Run ``specs`` (skipping those already done in ``out_dir``) and write the tables.

    Writes ``out_dir/results.parquet`` and ``out_dir/results.csv`` (one row per
    run and engine, in run order) and keeps ``out_dir/runs/ID.json`` per run.
    """
    from tqdm import tqdm

    out = Path(out_dir)
    store = RunStore(out / "runs")
    done, stale = store.finished(specs)
    if per_run:  # a reused run must have its per-run files; a run made again starts from an empty folder
        for run_id in [i for i in done if not (store.folder / i / "summary.json").is_file()]:
            del done[run_id]
    todo = [s for s in specs if s.run_id not in done]
    if per_run:
        for spec in todo:
            folder = store.folder / spec.run_id
            if folder.is_dir():
                shutil.rmtree(folder)
    skipped = len(specs) - len(todo)
    bar = tqdm(
        total=len(specs), initial=skipped, desc="batch", unit="run", disable=None if progress else True
    )

    def on_done(spec: RunSpec, rows: list[dict]) -> None:
        store.save(spec, rows)
        done[spec.run_id] = rows
        bar.update(1)

    per_run_dir = str(store.folder) if per_run else None
    try:
        if backend == "ray":
            run_ray(todo, address, timeout_s, per_run_dir, on_done)
        else:
            run_local(todo, max(1, workers or os.cpu_count() or 1), timeout_s, per_run_dir, on_done)
    finally:
        bar.close()
    rows = [row for spec in specs for row in done.get(spec.run_id, [])]
    files = write_tables(out, rows)
    return BatchResult(rows=rows, skipped=skipped, recomputed=stale, files=files)
