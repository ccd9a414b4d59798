"""Typed, range-checked reading of TOML tables, with one-line errors that name the file and the key.

Scenario files (through :mod:`trailersim.scenario.schema`) and sweep files
(:mod:`trailersim.runs.sweep`) are read with :class:`Table`.
"""

from __future__ import annotations

import copy
import math
import stat
import tomllib
from collections.abc import Mapping
from pathlib import Path as FsPath
from typing import Any

from trailersim.keys import MISSING


class ScenarioError(ValueError):
    """Bad input: the message names the file, the key and what was expected."""


class Table:
    """Typed, range-checked access to one TOML table; :meth:`done` rejects leftovers."""

    def __init__(self, source: str, section: str, data: Any) -> None:
        self.source = source
        self.section = section
        if not isinstance(data, dict):
            raise self.error("", "a table", data)
        self.data = dict(data)
        self._used: set[str] = set()

    def name(self, key: str) -> str:
        """The dotted name of ``key`` in this table, as error messages show it."""
        return f"{self.section}.{key}" if self.section and key else (key or self.section)

    def error(self, key: str, expected: str, got: Any = MISSING) -> ScenarioError:
        got_text = "" if got is MISSING else f", got {_show(got)}"
        return ScenarioError(f"{self.source}: {self.name(key)}: expected {expected}{got_text}")

    def value(self, key: str, default: Any = MISSING) -> Any:
        """The raw value of ``key`` (or ``default``), marking the key as used."""
        self._used.add(key)
        if key in self.data:
            return self.data[key]
        if default is MISSING:
            raise self.error(key, "a value (the key is required)")
        return default

    def has(self, key: str) -> bool:
        return key in self.data

    def number(self, key: str, default: Any = MISSING, **bounds: float) -> float:
        return self.check_number(key, self.value(key, default), **bounds)

    def check_number(self, key: str, value: Any, *, gt=None, ge=None, lt=None, le=None) -> float:
        """``value`` as a finite float within the bounds, or an error naming ``key``."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(key, f"a number{bounds_text(gt, ge, lt, le)}", value)
        value = float(value)
        if not math.isfinite(value):
            raise self.error(key, "a finite number", value)
        if (
            (gt is not None and not value > gt)
            or (ge is not None and not value >= ge)
            or (lt is not None and not value < lt)
            or (le is not None and not value <= le)
        ):
            raise self.error(key, f"a number{bounds_text(gt, ge, lt, le)}", value)
        return value

    def integer(
        self, key: str, default: Any = MISSING, *, ge: int | None = None, le: int | None = None
    ) -> int:
        value = self.value(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"an integer{bounds_text(None, ge, None, le)}", value)
        if (ge is not None and value < ge) or (le is not None and value > le):
            raise self.error(key, f"an integer{bounds_text(None, ge, None, le)}", value)
        return value

    def boolean(self, key: str, default: Any = MISSING) -> bool:
        value = self.value(key, default)
        if not isinstance(value, bool):
            raise self.error(key, "true or false", value)
        return value

    def choice(self, key: str, default: Any, choices: tuple[str, ...]) -> str:
        value = self.value(key, default)
        if value not in choices:
            raise self.error(key, "one of " + ", ".join(f'"{c}"' for c in choices), value)
        return value

    def string(self, key: str, default: Any = MISSING) -> str:
        value = self.value(key, default)
        if not isinstance(value, str) or not value.strip():
            raise self.error(key, "a non-empty string", value)
        return value

    def numbers(self, key: str, default: Any, count: int, **bounds: float) -> tuple[float, ...]:
        """A number (repeated ``count`` times) or a list of exactly ``count`` numbers."""
        value = self.value(key, default)
        if isinstance(value, list):
            if len(value) != count:
                raise self.error(key, f"a number or a list of {count} numbers", value)
            return tuple(self.check_number(key, v, **bounds) for v in value)
        return (self.check_number(key, value, **bounds),) * count

    def booleans(self, key: str, default: Any, count: int) -> tuple[bool, ...]:
        """true or false (repeated ``count`` times) or a list of exactly ``count`` of them."""
        value = self.value(key, default)
        if isinstance(value, list):
            if len(value) != count or not all(isinstance(v, bool) for v in value):
                raise self.error(key, f"true, false or a list of {count} of them", value)
            return tuple(value)
        if not isinstance(value, bool):
            raise self.error(key, f"true, false or a list of {count} of them", value)
        return (value,) * count

    def point(self, key: str, default: Any = MISSING, **bounds: float) -> tuple[float, float]:
        value = self.value(key, default)
        if not isinstance(value, list) or len(value) != 2:
            raise self.error(key, "a list of two numbers [x, y]", value)
        return (self.check_number(key, value[0], **bounds), self.check_number(key, value[1], **bounds))

    def points(self, key: str, default: Any = MISSING) -> tuple[tuple[float, float], ...]:
        """A list of ``[x, y]`` points."""
        value = self.value(key, default)
        if not isinstance(value, list) or not all(isinstance(p, list) and len(p) == 2 for p in value):
            raise self.error(key, "a list of [x, y] points", value)
        return tuple((self.check_number(key, p[0]), self.check_number(key, p[1])) for p in value)

    def table(self, key: str) -> Table:
        return Table(self.source, self.name(key), self.value(key, {}))

    def tables(self, key: str) -> list[Table]:
        value = self.value(key, [])
        if not isinstance(value, list):
            raise self.error(key, "a list of tables", value)
        return [Table(self.source, f"{self.name(key)}[{i}]", v) for i, v in enumerate(value)]

    def unused(self) -> list[str]:
        """The keys not read so far, sorted."""
        return sorted(set(self.data) - self._used)

    def done(
        self, moved: Mapping[str, str] | None = None, elsewhere: Mapping[str, str] | None = None
    ) -> None:
        """Reject the keys not read (naming where a moved key went, or under which choice a key exists)."""
        unknown = self.unused()
        if unknown:
            name = self.name(unknown[0])
            hint = f" (it moved: use {moved[name]})" if moved and name in moved else ""
            if elsewhere and name in elsewhere:
                hint = f" here (it exists only with {elsewhere[name]})"
            raise ScenarioError(f"{self.source}: {name}: unknown key{hint}")


def bounds_text(gt=None, ge=None, lt=None, le=None) -> str:
    parts = []
    if gt is not None:
        parts.append(f"> {gt:g}")
    if ge is not None:
        parts.append(f">= {ge:g}")
    if lt is not None:
        parts.append(f"< {lt:g}")
    if le is not None:
        parts.append(f"<= {le:g}")
    return (" " + " and ".join(parts)) if parts else ""


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


MAX_FILE_BYTES = 1 << 20  # a scenario or sweep file is a few hundred bytes; refuse anything over 1 MiB


def read_toml_file(path: str | FsPath) -> dict[str, Any]:
    """Parse a TOML file into a dict, turning I/O and syntax errors into :class:`ScenarioError`.

    Only regular files of at most :data:`MAX_FILE_BYTES` are read (a FIFO would block, ``/dev/zero``
    would never end); a UTF-8 byte-order mark is allowed.
    """
    path = FsPath(path)
    try:
        info = path.stat()
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such file") from None
    except OSError as err:
        raise ScenarioError(f"{path}: cannot read: {err.strerror or err}") from None
    if stat.S_ISDIR(info.st_mode):
        raise ScenarioError(f"{path}: is a directory, expected a scenario file")
    if not stat.S_ISREG(info.st_mode):
        raise ScenarioError(
            f"{path}: not a regular file (a device, pipe or socket), expected a scenario file"
        )
    if info.st_size > MAX_FILE_BYTES:
        raise ScenarioError(
            f"{path}: {info.st_size} bytes, expected a scenario file of at most {MAX_FILE_BYTES}"
        )
    try:
        with path.open("rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
        return tomllib.loads(data.decode("utf-8-sig"))
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ScenarioError(f"{path}: is a directory, expected a scenario file") from None
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{path}: invalid TOML: {err}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(f"{path}: cannot read: {err}") from None


def apply_overrides(raw: Mapping[str, Any], overrides: Mapping[str, Any], source: str) -> dict[str, Any]:
    """A copy of ``raw`` with dotted keys (``"vehicle.trailers"``; ``"world.bumps.0.height_m"`` for a key of
    the first table of a list) set to new values."""
    out = copy.deepcopy(dict(raw))
    for dotted, value in overrides.items():
        node: Any = out
        *parents, last = dotted.split(".")
        for part in parents:
            if isinstance(node, list):  # "world.bumps.0.height_m": an element of a list of tables
                node = _element(node, part, dotted, source)
                continue
            child = node.setdefault(part, {})
            if not isinstance(child, dict | list):
                raise ScenarioError(f"{source}: {dotted}: cannot set a key inside a non-table")
            node = child
        if isinstance(node, list):
            raise ScenarioError(f"{source}: {dotted}: expected a key of a table, not an element of a list")
        node[last] = value
    return out


def _element(items: list, part: str, dotted: str, source: str) -> dict:
    if not part.isdigit() or int(part) >= len(items) or not isinstance(items[int(part)], dict):
        raise ScenarioError(
            f"{source}: {dotted}: expected the index of one of the list's {len(items)} tables, got {part!r}"
        )
    return items[int(part)]
