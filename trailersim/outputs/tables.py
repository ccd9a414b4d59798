"""The tables of a batch: ``results.parquet`` and ``results.csv`` (pyarrow), and the printed summary."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from trailersim.outputs.files import write_whole


def json_text(v: Any) -> str:
    """A value as table text: lists and tables as compact JSON, the rest as ``str``."""
    return json.dumps(v, separators=(",", ":")) if isinstance(v, list | dict) else str(v)


def flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    """``value`` as table columns into ``out``: tables by dotted key (``"tracking.settled_rms_m"``), a list
    of numbers one column per element (``"offtracking_m.1"``), anything else as it is."""
    if isinstance(value, Mapping):
        for k, v in value.items():
            flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(value, list | tuple) and all(isinstance(v, int | float) or v is None for v in value):
        for i, v in enumerate(value, start=1):
            out[f"{prefix}.{i}"] = v
    else:
        out[prefix] = value


def table_columns(rows: Iterable[Mapping[str, Any]]) -> list[str]:
    """Column order: identity first, then everything else in order of first appearance."""
    first = ["run_id", "scenario", "scenario_file", "seed", "engine", "status", "reason"]
    seen: dict[str, None] = {}
    for r in rows:
        for k in r:
            seen.setdefault(k, None)
    swept = sorted(k for k in seen if k.startswith("swept."))
    return [c for c in first if c in seen] + swept + [c for c in seen if c not in first and c not in swept]


def write_tables(out: Path, rows: list[dict], stem: str = "results") -> list[Path]:
    """``STEM.parquet`` and ``STEM.csv`` of the rows (missing values are null)."""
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
            values = [None if v is None else json_text(v) for v in values]
        data[c] = values
    table = pa.table(data)
    parquet, csv = out / f"{stem}.parquet", out / f"{stem}.csv"
    write_whole(parquet, lambda tmp: pq.write_table(table, tmp))
    write_whole(csv, lambda tmp: pa_csv.write_csv(table, tmp))
    return [parquet, csv]


VERDICT = "verification.verdict_holds"  # a verified physics run's column (see trailersim.runs.verify)


def verdicts(rows: Sequence[Mapping[str, Any]]) -> tuple[int, int]:
    """How many rows' physics verdicts were checked at a finer step, and how many of those held."""
    checked = [r[VERDICT] for r in rows if isinstance(r.get(VERDICT), bool)]
    return len(checked), int(sum(bool(c) for c in checked))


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
    checked, held = verdicts(rows)
    if checked:
        text.append(
            f"verified at a finer step: {checked} physics verdicts, {held} held"
            + ("" if held == checked else " (verification.disagrees says where the others part)")
        )
    if swept:
        text.append("swept: " + ", ".join(k.removeprefix("swept.") for k in swept))
    return "\n".join(text)
