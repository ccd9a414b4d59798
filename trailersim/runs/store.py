"""The resume store of a batch: ``OUT/runs/ID.json`` holds each finished run's rows and identity.

A run is saved as it completes, so a batch that is stopped and started again
with the same ``--out`` skips the runs already done. A saved run is reused
only when its identity (the resolved scenario's fingerprint and the engines:
see :attr:`trailersim.runs.sweep.RunSpec.identity`) matches the run asked for:
an edited scenario, another file with the same name, another ``--engine`` or
another sweep ``[set]`` are run again. Runs that ended in ``error`` are tried
again.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

from trailersim.engines import Status
from trailersim.outputs.files import write_json_atomic
from trailersim.runs.sweep import RunSpec


class RunStore:
    """The finished runs kept under ``folder`` (created if missing)."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)

    def _file(self, run_id: str) -> Path:
        return self.folder / f"{run_id}.json"

    def finished(self, specs: Iterable[RunSpec]) -> tuple[dict[str, list[dict]], int]:
        """The saved rows of every spec that finished without error with the same identity, by run id;
        and how many saved runs did not match (stale: their inputs changed)."""
        done, stale = {}, 0
        for spec in specs:
            f = self._file(spec.run_id)
            if not f.is_file():
                continue
            try:
                saved = json.loads(f.read_text())
            except (OSError, ValueError):
                saved = None
            ok = isinstance(saved, dict) and saved.get("identity") == spec.identity
            rows = saved.get("rows") if ok else None
            if ok and rows and all(r.get("status") != Status.ERROR for r in rows):
                done[spec.run_id] = rows
            elif not ok:
                stale += 1
        return done, stale

    def save(self, spec: RunSpec, rows: list[dict]) -> None:
        """Keep a run's rows and identity (written whole, renamed into place)."""
        write_json_atomic(self._file(spec.run_id), {"identity": spec.identity, "rows": rows})
