"""The resume store of a batch: ``OUT/runs/ID.json`` holds each finished run's rows.

A run is saved as it completes, so a batch that is stopped and started again
with the same ``--out`` skips the runs already done; runs that ended in
``error`` are tried again.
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

    def finished(self, specs: Iterable[RunSpec]) -> dict[str, list[dict]]:
        """The saved rows of every spec that finished without error, by run id."""
        done = {}
        for spec in specs:
            f = self._file(spec.run_id)
            if f.is_file():
                rows = json.loads(f.read_text())
                if rows and all(r.get("status") != Status.ERROR for r in rows):
                    done[spec.run_id] = rows
        return done

    def save(self, spec: RunSpec, rows: list[dict]) -> None:
        """Keep a run's rows (written whole, renamed into place)."""
        write_json_atomic(self._file(spec.run_id), rows)
