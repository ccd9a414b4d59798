"""The scenario keys' vocabulary: a :class:`Key`, a :class:`Derived` default or bound, the values read.

The ground floor of the package: it imports nothing of trailersim. The
schema (:mod:`trailersim.scenario.schema`) is a table of keys; each built-in
controller and estimator declares the keys it owns beside its code
(:mod:`trailersim.control.vltm`...), and the catalogue
(:mod:`trailersim.choices.catalogue`) lists them. All describe them with
these types.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

MISSING = object()  # no default: the key is required
REQUIRED = MISSING  # the key has no default
OPTIONAL = None  # the key may be absent (its value is then None)


class Values(dict):
    """The values read so far, by dotted key (``values["vehicle.trailers"]``).

    Attributes:
        stem: the scenario file's stem (the default name).
        folder: the scenario file's folder (a user's controller file is relative to it).
    """

    def __init__(self, stem: str, folder: str = ".") -> None:
        super().__init__()
        self.stem = stem
        self.folder = folder


@dataclass(frozen=True)
class Derived:
    """A default or bound computed from the keys read before it.

    Attributes:
        doc: how it is computed, for the docs (``"R_n (backward) / R_0 (forward)"``).
        fn: ``fn(values)`` gives the value; it may raise :class:`Unmet` with what is expected.
    """

    doc: str
    fn: Callable[[Values], Any]


def same_as(name: str) -> Derived:
    """A default that is the value of the key ``name`` read before it (an estimator's belief that defaults
    to what the sensors declare)."""
    return Derived(name, lambda values: values[name])


class Unmet(Exception):
    """Raised by a :class:`Derived` default that cannot be honoured; the message says what is expected."""


@dataclass(frozen=True, kw_only=True)
class Key:
    """One scenario key.

    Attributes:
        name: dotted name (``"vehicle.trailers"``); ``"section.list[].key"`` for a key of
            the tables in a list.
        type: ``number``, ``integer``, ``boolean``, ``string``, ``choice``, ``numbers`` (a number
            or a list of :attr:`count`), ``point`` (``[x, y]``), ``points`` (a list of them),
            ``tables`` (a list of tables with the keys :attr:`items`).
        doc: one line: what the key means.
        default: the value when absent: a value, a :class:`Derived`, :data:`REQUIRED` or
            :data:`OPTIONAL`.
        unit: unit of the value (``"m"``, ``"deg"``), or ``""``.
        gt, ge, lt, le: bounds of a number (each coordinate of a point or list).
        choices: the values of a ``choice``.
        count: length of a ``numbers`` list: ``"n"`` (one per trailer) or ``"n+1"`` (one per body).
        kinds: the values of :attr:`selector` under which the key exists (empty: always).
        selector: the key of the same table that chooses (default ``kind``).
        items: the keys of each table of a ``tables`` key.
        check: extra test ``check(value, values)`` returning what was expected, or None.
        words: strings a ``number`` key takes besides numbers (``("auto",)``); its check sees them too.
    """

    name: str
    type: str
    doc: str
    default: Any = REQUIRED
    unit: str = ""
    gt: float | Derived | None = None
    ge: float | Derived | None = None
    lt: float | Derived | None = None
    le: float | Derived | None = None
    choices: tuple[str, ...] = ()
    count: str = ""
    kinds: tuple[str, ...] = ()
    selector: str = "kind"
    items: tuple[Key, ...] = ()
    check: Callable[[Any, Values], str | None] | None = None
    words: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.words and self.type != "number":  # a schema bug
            raise ValueError(f"{self.name}: words are for number keys, not {self.type}")

    @property
    def section(self) -> str:
        return self.name.rpartition(".")[0]

    @property
    def leaf(self) -> str:
        return self.name.rpartition(".")[2]

    @property
    def selected_by(self) -> str:
        """Dotted name of the selecting key (``"path.kind"``)."""
        return f"{self.section}.{self.selector}"

    def applies(self, values: Values) -> bool:
        """Whether the key exists under the choices read so far."""
        return not self.kinds or values[self.selected_by] in self.kinds

    def bounds(self, values: Values) -> dict[str, float]:
        out = {}
        for b in ("gt", "ge", "lt", "le"):
            v = getattr(self, b)
            if v is not None:
                out[b] = v.fn(values) if isinstance(v, Derived) else v
        return out
