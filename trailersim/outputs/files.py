"""Output files of a run: ``summary.json`` and one ``ENGINE.csv`` per engine.

Files are written to a temporary name and renamed into place, so a run that
fails midway leaves no half-written file behind.
"""

from __future__ import annotations

import io
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from trailersim.engines.loop import Trace

CSV_FORMAT = "%.12g"  # 12 significant digits: far below every tolerance, stable bytes


def _jsonable(value: Any) -> Any:
    """NaN and inf become null (JSON has neither); NumPy scalars become Python ones."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def write_json_atomic(path: Path, value: Any) -> None:
    """``value`` as JSON (NaN as null) at ``path``, renamed into place."""
    _write_atomic(Path(path), json.dumps(_jsonable(value), indent=2, allow_nan=False) + "\n")


def csv_text(trace: Trace) -> str:
    """The trace as CSV text: a header row, then one row per control step."""
    buf = io.StringIO()
    np.savetxt(buf, trace.data, fmt=CSV_FORMAT, delimiter=",", header=",".join(trace.columns), comments="")
    return buf.getvalue()


def write_run(out_dir: str | Path, summary: Mapping[str, Any], traces: Mapping[str, Trace]) -> list[Path]:
    """Write ``summary.json`` and ``ENGINE.csv`` files into ``out_dir``; return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for engine, trace in traces.items():
        path = out / f"{engine}.csv"
        _write_atomic(path, csv_text(trace))
        written.append(path)
    path = out / "summary.json"
    write_json_atomic(path, summary)
    written.append(path)
    return written


def read_trace_csv(path: str | Path) -> tuple[tuple[str, ...], np.ndarray]:
    """Read an ``ENGINE.csv`` back: column names and the rows, shape ``(nrow, ncol)``."""
    with open(path, encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return tuple(header), data
