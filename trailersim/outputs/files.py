"""Output files of a run: ``summary.json`` and one ``ENGINE.csv`` per engine.

Files are written to a temporary name and renamed into place, so a run that
fails midway leaves no half-written file behind.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from trailersim.engines.loop import Trace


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


RUN_FILES = (
    "summary.json",
    "kinematic.csv",
    "physics.csv",
    "video.mp4",
    "run.rrd",
    "run.mcap",
    "report.html",
)  # what a run may leave
PLOT_FILES = ("inputs.png", "hitch.png", "xy.png", "error.png")


class OutputError(OSError):
    """An output folder or file cannot be written (the message names it and why)."""


def _file_mode() -> int:
    """The mode of a file created the usual way (0666 less the process's umask), not mkstemp's 0600."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


FILE_MODE = _file_mode()


def write_whole(path: Path, write: Callable[[str], None]) -> None:
    """Have ``write(tmp)`` write a unique temporary file beside ``path``, then rename it into place.

    Concurrent writers never share a temporary name, and a reader never sees half a file.

    Raises:
        OutputError: the write failed (a full disk, no permission); no temporary file is left.
    """
    path = Path(path)
    if path.exists() and not path.is_file():  # never replace a folder, a device or a pipe by a file
        raise OutputError(f"{path}: is not a regular file")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
    except OSError as err:
        raise OutputError(f"{path}: cannot write: {err.strerror or err}") from None
    try:
        write(tmp)
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except OSError as err:
        Path(tmp).unlink(missing_ok=True)
        raise OutputError(f"{path}: cannot write: {err.strerror or err}") from None
    except BaseException:  # Ctrl-C or an error while writing: no temporary file stays behind
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(path: Path, text: str) -> None:
    """``text`` at ``path`` (UTF-8), renamed into place (see :func:`write_whole`)."""
    write_whole(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def writable_folder(out: str | Path) -> Path:
    """Create ``out`` if needed and check that files can be written in it.

    Raises:
        OutputError: ``out`` is not a folder, cannot be created or cannot be written.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-test.", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise OutputError(f"{out}: cannot write the output folder: {err.strerror or err}") from None
    return out


def check_outputs(out: Path, files: tuple[str, ...] = (), folders: tuple[str, ...] = ()) -> None:
    """That the files and folders a command will write in ``out`` can be: none is in the way as the wrong
    kind (a folder where a file goes, a file where a folder goes). Checked before the first run.

    Raises:
        OutputError: naming the path and what it should be.
    """
    for name in files:
        path = out / name
        if path.exists() and not path.is_file():
            raise OutputError(f"{path}: is in the way: it should be a file (this command writes it)")
    for name in folders:
        path = out / name
        if path.exists() and not path.is_dir():
            raise OutputError(f"{path}: is in the way: it should be a folder (this command writes into it)")


def prepare_run_folder(out: str | Path, keep: str | Path | None = None, plots: bool = False) -> Path:
    """:func:`writable_folder`, then clear the files an earlier run left in it.

    Raises:
        OutputError: one of those files is ``keep`` (the scenario file itself).
    """
    out = writable_folder(out)
    check_outputs(out, RUN_FILES, ("plots",) if plots else ())
    if plots:
        check_outputs(out / "plots", PLOT_FILES)
    for name in RUN_FILES:
        if keep is not None and (out / name).resolve() == Path(keep).resolve():
            raise OutputError(
                f"{out / name}: is the scenario file: a run would overwrite it (choose another --out)"
            )
    clear_run_files(out)  # an earlier run's files would sit beside this run's as if they were its own
    return out


def clear_run_files(out: Path) -> None:
    """Remove the files a run writes (:data:`RUN_FILES`, the plots) from ``out``, if there."""
    for name in RUN_FILES:
        (out / name).unlink(missing_ok=True)
    for name in PLOT_FILES:
        (out / "plots" / name).unlink(missing_ok=True)


def write_json_atomic(path: Path, value: Any) -> None:
    """``value`` as JSON (NaN as null) at ``path``, renamed into place."""
    write_text_atomic(Path(path), json.dumps(_jsonable(value), indent=2, allow_nan=False) + "\n")


def write_trace_csv(path: str | Path, trace: Trace) -> None:
    """The trace as CSV at ``path`` (renamed into place): a header row, then one row per control step.

    pyarrow's writer, about 3× faster than ``numpy.savetxt``; every value is written in the shortest
    form that reads back to the same double (NaN as ``nan``), so a reader gets the trace exactly.
    """
    import pyarrow as pa
    import pyarrow.csv as pa_csv

    table = pa.table(
        [pa.array(trace.data[:, i]) for i in range(len(trace.columns))], names=list(trace.columns)
    )

    def write(tmp: str) -> None:
        with open(tmp, "wb") as fh:
            fh.write((",".join(trace.columns) + "\n").encode())  # unquoted, as every reader expects
            pa_csv.write_csv(table, fh, pa_csv.WriteOptions(include_header=False))

    write_whole(Path(path), write)


def write_run(out_dir: str | Path, summary: Mapping[str, Any], traces: Mapping[str, Trace]) -> list[Path]:
    """Write ``summary.json`` and ``ENGINE.csv`` files into ``out_dir``; return their paths."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"{out}: cannot create the output folder: {err.strerror or err}") from None
    written = []
    try:
        for engine, trace in traces.items():
            path = out / f"{engine}.csv"
            write_trace_csv(path, trace)
            written.append(path)
        path = out / "summary.json"
        write_json_atomic(path, summary)
        written.append(path)
    except OutputError:  # all or nothing: a run's files without its summary would look like a result
        for path in written:
            path.unlink(missing_ok=True)
        raise
    return written


def read_trace_csv(path: str | Path) -> tuple[tuple[str, ...], np.ndarray]:
    """Read an ``ENGINE.csv`` back: column names and the rows, shape ``(nrow, ncol)``."""
    with open(path, encoding="utf-8") as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return tuple(header), data
