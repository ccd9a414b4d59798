"""Batches and sweeps of scenario runs, on a local process pool or a Ray cluster.

A *sweep file* (TOML) names a base scenario and a grid over scenario keys::

    base = "circle_r2.toml"          # relative to the sweep file
    seeds = 3                        # seeds per grid point (default 1)
    engines = ["kinematic", "physics"]  # default: both
    [set]                            # fixed overrides for every run
    duration_s = 60.0
    [grid]                           # every combination is run
    "vehicle.trailers" = [1, 2, 3]
    "sensors.pot_noise_deg" = [0.0, 1.0]

Seed ``k`` of a sweep is drawn from ``numpy.random.SeedSequence(base_seed)``
(its k-th spawned child), the same for every grid point, so every run is
reproducible on its own with ``trailersim run BASE --seed N`` and the grid
points share their noise (common random numbers).

Every run becomes one row per engine: the scenario, every swept value, the
seed, the engine, status and reason, every summary metric flattened to a
column (``tracking.settled_rms_m``, ``hitch.final_rad.2``, ...), the
comparison, and versions. Runs are independent and deterministic, so the
rows do not depend on the number of workers or the backend; only
``wall_time_s`` does. A run that raises or times out is a row with status
``error`` and its message. Each finished run is saved in ``OUT/runs/ID.json``
as it completes, so a rerun with the same ``--out`` skips the runs already
done (runs that ended in ``error`` are tried again).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import signal
import traceback
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from trailersim import output
from trailersim.scenario import ScenarioError, _Table, load_scenario, read_scenario_file

SWEEP_KEYS = ("base", "seeds", "engines", "set", "grid")


@dataclass(frozen=True)
class RunSpec:
    """One run of a batch: a scenario file, the overrides to apply, the engines to run.

    Attributes:
        run_id: stable identifier (file-name safe), unique in the batch.
        scenario: path of the scenario file.
        overrides: dotted scenario keys to set, the seed included.
        swept: the swept values of this run (dotted key → value), for the table.
        engines: engines to run.
    """

    run_id: str
    scenario: str
    overrides: Mapping[str, Any]
    swept: Mapping[str, Any] = field(default_factory=dict)
    engines: tuple[str, ...] = ("kinematic", "physics")


def _value_text(v: Any) -> str:
    return json.dumps(v, separators=(",", ":")) if isinstance(v, list | dict) else str(v)


def _run_id(stem: str, swept: Mapping[str, Any], seed_index: int) -> str:
    parts = (
        [stem] + [f"{k.split('.')[-1]}={_value_text(v)}" for k, v in swept.items()] + [f"seed{seed_index}"]
    )
    text = "__".join(parts)
    safe = "".join(c if c.isalnum() or c in "._=-" else "_" for c in text)
    if len(safe) > 120 or safe != text:  # keep names short and unambiguous
        safe = f"{safe[:100]}_{hashlib.sha1(text.encode()).hexdigest()[:10]}"
    return safe


def derived_seeds(base_seed: int, count: int) -> list[int]:
    """``count`` seeds spawned from ``SeedSequence(base_seed)``, as scenario seeds (uint32)."""
    return [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(base_seed).spawn(count)]


def is_sweep(raw: Mapping[str, Any]) -> bool:
    """A sweep file has a ``base`` or a ``grid``; a scenario file may have neither."""
    return "base" in raw or "grid" in raw


def load_sweep(path: str | Path) -> list[RunSpec]:
    """Expand a sweep file into its runs, validating every combination as a scenario.

    Raises:
        ScenarioError: bad sweep file (unknown key, empty grid, wrong types) or
            a grid point that is not a valid scenario; the message names the
            sweep file and the key.
    """
    path = Path(path)
    raw = read_scenario_file(path)
    top = _Table(str(path), "", raw)
    base_name = top.string("base")
    base = (path.parent / base_name).resolve()
    if not base.is_file():
        raise top.error("base", "a scenario file (relative to the sweep file)", base_name)
    seeds = top.integer("seeds", 1, ge=1, le=100000)
    engines = top._get("engines", ["kinematic", "physics"])
    if (
        not isinstance(engines, list)
        or not engines
        or not set(engines) <= {"kinematic", "physics"}
        or len(set(engines)) != len(engines)
    ):
        raise top.error("engines", 'a non-empty list of "kinematic" and "physics"', engines)
    fixed = top.table("set").data
    grid_table = top.table("grid")
    grid = grid_table.data
    top.done()
    if "grid" in raw and not grid:
        raise grid_table.error("", "at least one key with a non-empty list of values", {})
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise grid_table.error(key, "a non-empty list of values", values)
    base_raw = read_scenario_file(base)
    base_seed = (
        load_scenario(base, fixed, raw=base_raw).seed if fixed else load_scenario(base, raw=base_raw).seed
    )
    seed_values = derived_seeds(base_seed, seeds)
    keys = list(grid)
    specs = []
    for combo in itertools.product(*(grid[k] for k in keys)):
        swept = dict(zip(keys, combo, strict=True))
        overrides = {**fixed, **swept}
        try:
            load_scenario(base, overrides, raw=base_raw)
        except ScenarioError as err:
            where = ", ".join(f"{k} = {_value_text(v)}" for k, v in swept.items()) or "set"
            detail = str(err).split(": ", 1)[-1]
            raise ScenarioError(f"{path}: grid point {where}: {detail}") from None
        for k, seed in enumerate(seed_values):
            specs.append(
                RunSpec(
                    run_id=_run_id(base.stem, swept, k),
                    scenario=str(base),
                    overrides={**overrides, "seed": seed},
                    swept=swept,
                    engines=tuple(engines),
                )
            )
    return specs


def collect_runs(inputs: Sequence[str | Path], engines: Sequence[str] | None = None) -> list[RunSpec]:
    """Runs of scenario files, folders of scenario files (sorted) and sweep files, in order."""
    specs: list[RunSpec] = []
    for item in inputs:
        p = Path(item)
        files = sorted(p.glob("*.toml")) if p.is_dir() else [p]
        if p.is_dir() and not files:
            raise ScenarioError(f"{p}: no .toml files in this folder")
        for f in files:
            raw = read_scenario_file(f)
            if is_sweep(raw):
                found = load_sweep(f)
                if engines is not None:
                    found = [replace(s, engines=tuple(engines)) for s in found]
                specs.extend(found)
            else:
                load_scenario(f, raw=raw)  # validate now, not in a worker
                specs.append(
                    RunSpec(
                        run_id=_run_id(f.stem, {}, 0).removesuffix("__seed0"),
                        scenario=str(f),
                        overrides={},
                        engines=tuple(engines or ("kinematic", "physics")),
                    )
                )
    ids = [s.run_id for s in specs]
    dupes = sorted({i for i in ids if ids.count(i) > 1})
    if dupes:
        raise ScenarioError(f"{dupes[0]}: the same run appears twice in this batch")
    return specs


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if isinstance(value, Mapping):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(value, list | tuple) and all(isinstance(v, int | float) or v is None for v in value):
        for i, v in enumerate(value, start=1):
            out[f"{prefix}.{i}"] = v
    else:
        out[prefix] = value


class RunTimeout(Exception):
    """A run took longer than the batch's per-run time limit."""


def _alarm(signum, frame):  # pragma: no cover - called by the OS
    raise RunTimeout()


def execute_run(spec: RunSpec, timeout_s: float | None = None, per_run_dir: str | None = None) -> list[dict]:
    """Run one spec and return its table rows (one per engine). Never raises.

    Runs in a worker process (or Ray worker); the model is built there.
    """
    from trailersim.experiment import run_scenario

    base = {
        "run_id": spec.run_id,
        "scenario_file": spec.scenario,
        **{f"swept.{k}": v for k, v in spec.swept.items()},
    }
    use_alarm = timeout_s is not None and timeout_s > 0
    if use_alarm:
        try:
            signal.signal(signal.SIGALRM, _alarm)
            signal.setitimer(signal.ITIMER_REAL, timeout_s)
        except ValueError:  # not the main thread of the worker: no per-run time limit
            use_alarm = False
    try:
        sc = load_scenario(spec.scenario, spec.overrides)
        out_dir = Path(per_run_dir) / spec.run_id if per_run_dir else None
        result = run_scenario(sc, spec.engines, out_dir=out_dir)
        rows = []
        for engine, run in result.runs.items():
            row = {**base, "scenario": sc.name, "seed": sc.seed, "engine": engine}
            _flatten("", run.summary, row)
            _flatten("comparison", result.summary.get("comparison", {}), row)
            _flatten("versions", result.summary["versions"], row)
            rows.append(row)
        return rows
    except RunTimeout:
        message = f"timed out after {timeout_s:g} s"
    except Exception as err:  # a run that raises is a row, the batch goes on
        message = f"{type(err).__name__}: {err}".strip()
        message += " | " + traceback.format_exc(limit=-1).strip().splitlines()[-2].strip()
    finally:
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
    seed = spec.overrides.get("seed")
    return [
        {
            **base,
            "scenario": Path(spec.scenario).stem,
            "seed": seed,
            "engine": e,
            "status": "error",
            "reason": message,
        }
        for e in spec.engines
    ]


def _run_local(todo, workers, timeout_s, per_run_dir, on_done) -> None:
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
                rows = [
                    {"run_id": spec.run_id, "engine": e, "status": "error", "reason": f"worker failed: {err}"}
                    for e in spec.engines
                ]
            on_done(spec, rows)


def _run_ray(todo, address, timeout_s, per_run_dir, on_done) -> None:
    try:
        import ray
    except ImportError:
        raise ScenarioError("--backend ray: Ray is not installed (pip install 'trailersim[ray]')") from None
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
                    rows = [
                        {
                            "run_id": spec.run_id,
                            "engine": e,
                            "status": "error",
                            "reason": f"worker failed: {err}",
                        }
                        for e in spec.engines
                    ]
                on_done(spec, rows)
    finally:
        if started:
            ray.shutdown()


@dataclass(frozen=True)
class BatchResult:
    """The rows of a batch in run order, and where they were written."""

    rows: list[dict]
    skipped: int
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
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    done: dict[str, list[dict]] = {}
    for spec in specs:
        f = runs_dir / f"{spec.run_id}.json"
        if f.is_file():
            rows = json.loads(f.read_text())
            if rows and all(r.get("status") != "error" for r in rows):
                done[spec.run_id] = rows
    todo = [s for s in specs if s.run_id not in done]
    skipped = len(specs) - len(todo)
    bar = tqdm(
        total=len(specs), initial=skipped, desc="batch", unit="run", disable=None if progress else True
    )

    def on_done(spec: RunSpec, rows: list[dict]) -> None:
        output.write_json_atomic(runs_dir / f"{spec.run_id}.json", rows)
        done[spec.run_id] = rows
        bar.update(1)

    per_run_dir = str(runs_dir) if per_run else None
    try:
        if backend == "ray":
            _run_ray(todo, address, timeout_s, per_run_dir, on_done)
        else:
            _run_local(todo, max(1, workers or os.cpu_count() or 1), timeout_s, per_run_dir, on_done)
    finally:
        bar.close()
    rows = [row for spec in specs for row in done.get(spec.run_id, [])]
    files = write_tables(out, rows)
    return BatchResult(rows=rows, skipped=skipped, files=files)


def table_columns(rows: Iterable[Mapping[str, Any]]) -> list[str]:
    """Column order: identity first, then everything else in order of first appearance."""
    first = ["run_id", "scenario", "scenario_file", "seed", "engine", "status", "reason"]
    seen: dict[str, None] = {}
    for r in rows:
        for k in r:
            seen.setdefault(k, None)
    swept = sorted(k for k in seen if k.startswith("swept."))
    return [c for c in first if c in seen] + swept + [c for c in seen if c not in first and c not in swept]


def write_tables(out: Path, rows: list[dict]) -> list[Path]:
    """``results.parquet`` and ``results.csv`` of the rows (missing values are null)."""
    import pyarrow as pa
    import pyarrow.csv as pa_csv
    import pyarrow.parquet as pq

    cols = table_columns(rows)
    data = {}
    for c in cols:
        values = [r.get(c) for r in rows]
        values = [None if isinstance(v, float) and not math.isfinite(v) else v for v in values]
        kinds = {type(v) for v in values if v is not None}
        if kinds == {int, float}:  # a metric that is sometimes integral
            values = [None if v is None else float(v) for v in values]
        elif len(kinds) > 1 or kinds & {list, dict}:  # swept lists, or mixed: as JSON text
            values = [None if v is None else _value_text(v) for v in values]
        data[c] = values
    table = pa.table(data)
    parquet, csv = out / "results.parquet", out / "results.csv"
    tmp = out / "results.parquet.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, parquet)
    tmp = out / "results.csv.tmp"
    pa_csv.write_csv(table, tmp)
    os.replace(tmp, csv)
    return [parquet, csv]


def format_batch_table(rows: Sequence[Mapping[str, Any]], limit: int = 40) -> str:
    """End-of-batch table: one line per run and engine (the first ``limit``), then status counts."""
    swept = sorted({k for r in rows for k in r if k.startswith("swept.")})
    head = ["run", "engine", "status", "settled rms [mm]", "max|phi| [rad]"]
    lines = []
    for r in rows[:limit]:
        rms = r.get("tracking.settled_rms_m")
        phis = [v for k, v in r.items() if k.startswith("hitch.max_abs_rad.") and v is not None]
        lines.append(
            [
                r.get("run_id", "?"),
                r.get("engine", "?"),
                r.get("status", "?"),
                "-" if rms is None else f"{1e3 * rms:.2f}",
                "-" if not phis else f"{max(phis):.3f}",
            ]
        )
    widths = [max(len(h), *(len(x[i]) for x in lines)) if lines else len(h) for i, h in enumerate(head)]
    text = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
    text += ["  ".join(x.ljust(w) for x, w in zip(line, widths, strict=True)) for line in lines]
    if len(rows) > limit:
        text.append(f"... {len(rows) - limit} more rows in results.csv")
    counts: dict[str, int] = {}
    for r in rows:
        counts[r.get("status", "?")] = counts.get(r.get("status", "?"), 0) + 1
    text.append("status: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    if swept:
        text.append("swept: " + ", ".join(k.removeprefix("swept.") for k in swept))
    return "\n".join(text)


def plot_metric(out: Path, rows: Sequence[Mapping[str, Any]], metric: str, key: str) -> Path:
    """Mean (and min–max over the other swept values and seeds) of ``metric`` against swept ``key``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    col = f"swept.{key}"
    fig, ax = plt.subplots(figsize=(7, 4))
    for engine in sorted({r["engine"] for r in rows}):
        pts: dict[Any, list[float]] = {}
        for r in rows:
            v = r.get(metric)
            if r["engine"] == engine and col in r and isinstance(v, int | float) and math.isfinite(v):
                pts.setdefault(r[col], []).append(float(v))
        if not pts:
            continue
        xs = sorted(pts)
        mean = [np.mean(pts[x]) for x in xs]
        lo = [np.min(pts[x]) for x in xs]
        hi = [np.max(pts[x]) for x in xs]
        positions = xs if all(isinstance(x, int | float) for x in xs) else list(range(len(xs)))
        ax.plot(positions, mean, marker="o", label=engine)
        ax.fill_between(positions, lo, hi, alpha=0.2)
        if positions is not xs:
            ax.set_xticks(positions, [str(x) for x in xs])
    ax.set_xlabel(key)
    ax.set_ylabel(metric)
    ax.set_title(f"{metric} against {key} (line: mean; band: min-max)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path = out / f"plot_{metric.replace('.', '_')}_vs_{key.replace('.', '_')}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
