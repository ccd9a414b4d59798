"""One run of a batch, in a worker: a :class:`~trailersim.runs.sweep.RunSpec` in, table rows out.

Every run becomes one row per engine: the scenario, every swept value, the
seed, the engine, status and reason, every summary metric flattened to a
column (``tracking.settled_rms_m``, ``hitch.final_rad.2``, ...; the summary's
``swept`` band is ``swept_band.*``, as ``swept.KEY`` names a swept key), the
comparison, and versions. A run that raises or times out is a row per engine
with status ``error`` and its message (:func:`error_rows`): the batch goes on.
"""

from __future__ import annotations

import signal
import traceback
from pathlib import Path
from typing import Any

from trailersim.control.user_code import Interrupt
from trailersim.engines import Status
from trailersim.outputs.tables import flatten
from trailersim.runs.sweep import RunSpec

TABLE_BAND = "swept_band"  # the summary's `swept` block (the footprints' band) in a batch's tables


def _identity(spec: RunSpec) -> dict[str, Any]:
    return {
        "run_id": spec.run_id,
        "scenario_file": spec.scenario,
        **{f"swept.{k}": v for k, v in spec.swept.items()},
    }


def error_rows(spec: RunSpec, message: str, status: Status = Status.ERROR) -> list[dict[str, Any]]:
    """The rows of a run that did not finish (or, ``unsupported``, was not run): one per engine, with
    ``status`` and ``message``.

    They carry the run's identity, scenario and seed like a finished run's rows: the scenario's name and
    seed as it would have run (the file's stem and the overrides' seed when it cannot be read).
    """
    name, seed = Path(spec.scenario).stem, spec.overrides.get("seed")
    try:
        from trailersim.scenario import load_scenario

        sc = load_scenario(spec.scenario, spec.overrides)
        name, seed = sc.name, sc.seed
    except Exception:  # whatever made the run fail may make it unreadable: keep the stem
        pass
    return [
        {
            **_identity(spec),
            "scenario": name,
            "seed": seed,
            "engine": e.value,
            "status": status.value,
            "reason": message,
        }
        for e in spec.engines
    ]


class RunTimeout(Interrupt):
    """A run took longer than the batch's per-run time limit (an :class:`Interrupt`: no user code's error,
    even when it lands in user code)."""


def _alarm(signum, frame):  # pragma: no cover - called by the OS
    raise RunTimeout()


def execute_run(spec: RunSpec, timeout_s: float | None = None, per_run_dir: str | None = None) -> list[dict]:
    """Run one spec and return its table rows (one per engine). Never raises.

    Runs in a worker process (or Ray worker); the model is built there.
    """
    from trailersim.runs.single import run_scenario
    from trailersim.scenario import load_scenario

    use_alarm = timeout_s is not None and timeout_s > 0
    try:
        if use_alarm:  # armed inside the try: a tiny limit that fires at once is a timed-out row too
            try:
                signal.signal(signal.SIGALRM, _alarm)
                signal.setitimer(signal.ITIMER_REAL, timeout_s)
            except ValueError:  # not the main thread of the worker: no per-run time limit
                use_alarm = False
        sc = load_scenario(spec.scenario, spec.overrides)
        out_dir = Path(per_run_dir) / spec.run_id if per_run_dir else None
        result = run_scenario(sc, spec.engines, out_dir=out_dir, verify=spec.verify)
        rows = []
        for engine, run in result.runs.items():
            row = {**_identity(spec), "scenario": sc.name, "seed": sc.seed, "engine": engine.value}
            figures = dict(run.summary)
            if "swept" in figures:  # `swept.KEY` names the swept keys in the tables: the band goes aside
                figures[TABLE_BAND] = figures.pop("swept")
            flatten("", figures, row)
            flatten("comparison", result.summary.get("comparison", {}), row)
            flatten("versions", result.summary["versions"], row)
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
    return error_rows(spec, message)
