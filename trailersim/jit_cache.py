"""Keeping numba's on-disk cache of the compiled kernels in step with the sources.

The kernels are ``@njit(cache=True)``: a process loads their machine code from
``__pycache__`` instead of compiling (tens of seconds for the loops). Numba
checks a cached function only against the file it is defined in, but the
loops call kernels from many files: after an edit elsewhere in a source
checkout they would run the old code. :func:`refresh`, run when the package
is imported, drops the package's cached kernels whenever a source file that
defines kernels or the NamedTuples they read changed (by size and modification
time, as numba's own check); editing any other file (the command line, the
plots) costs no recompile. An installed package is rewritten whole on
upgrade, so there it does nothing.
"""

from __future__ import annotations

import hashlib
import os
import pickle
from pathlib import Path

STOP = pickle.STOP  # the last byte of every pickle
STAMP = "numba-sources.txt"  # in the package's __pycache__: the sources the cached kernels were built from


# a file with any of these may change what a compiled kernel does: it defines kernels, the NamedTuples they
# read, or constants they compile in (the kernel codes, the outcome codes), marked so in a comment
KERNEL_MARKS = (b"njit", b"NamedTuple", b"compiled into the kernels")


def kernel_sources(package: Path) -> list[Path]:
    """The package's source files that define kernels or the NamedTuples the kernels read."""
    here = Path(__file__).resolve()  # it names the marks, and defines no kernel
    return [
        p
        for p in sorted(package.rglob("*.py"))
        if p.resolve() != here and any(mark in p.read_bytes() for mark in KERNEL_MARKS)
    ]


def sources_digest(package: Path) -> str:
    """A digest of the path, size and modification time of every kernel source of the package."""
    h = hashlib.sha256()
    for path in kernel_sources(package):
        st = path.stat()
        h.update(f"{path.relative_to(package)}:{st.st_size}:{st.st_mtime_ns}\n".encode())
    return h.hexdigest()


def _whole(cached: Path) -> bool:
    """Whether a cached kernel file (a pickle) ends with pickle's STOP opcode, as a file cut short by a killed
    process or a full disk does not."""
    try:
        with cached.open("rb") as f:
            f.seek(-1, os.SEEK_END)
            return f.read(1) == STOP
    except OSError:
        return False


def intact(package: Path) -> bool:
    """Whether every cached kernel file under ``package`` is whole (:func:`_whole`; unpickling them would
    import numba: this costs a few reads, not a third of a second)."""
    try:
        return all(_whole(cached) for cached in package.rglob("__pycache__/*.nb[ic]"))
    except OSError:
        return False


def drop_broken(cache_dir: Path) -> int:
    """In a cache folder outside the package (``NUMBA_CACHE_DIR``: a read-only install), delete the cached
    kernels of every folder that holds a broken file (they are compiled again); returns the files deleted."""
    dropped = 0
    try:
        folders = {cached.parent for cached in cache_dir.rglob("*.nb[ic]") if not _whole(cached)}
        for folder in folders:
            for cached in folder.glob("*.nb[ic]"):
                cached.unlink(missing_ok=True)
                dropped += 1
    except OSError:
        pass
    return dropped


def refresh(package: Path) -> None:
    """Delete the cached kernels under ``package`` if its sources changed since they were cached, or if a
    cached file is broken (then they are compiled again); with ``NUMBA_CACHE_DIR`` set, the broken ones
    there too."""
    elsewhere = os.environ.get("NUMBA_CACHE_DIR")
    if elsewhere:
        drop_broken(Path(elsewhere))
    try:
        digest = sources_digest(package)
        stamp = package / "__pycache__" / STAMP
        if stamp.is_file() and stamp.read_text() == digest and intact(package):
            return
        for cached in package.rglob("__pycache__/*.nb[ic]"):
            cached.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_name(f"{STAMP}.{os.getpid()}")
        tmp.write_text(digest)
        os.replace(tmp, stamp)
    except OSError:  # a read-only install: numba caches elsewhere, and its files change together
        pass


def cold(package: Path, part: str = "engines") -> bool:
    """Whether no compiled kernel of ``part`` (a subpackage: the engines', the environments') is cached
    under ``package`` yet (where numba can write its cache).

    A read-only install caches elsewhere: then this says False (nothing to announce).
    """
    folder = package / part / "__pycache__"
    try:
        if not os.access(package, os.W_OK):
            return False
        return not any(folder.glob("*.nbi"))
    except OSError:
        return False
