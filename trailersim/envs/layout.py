"""The observation vectors' layout: named parts, each a slice of the vector."""

from __future__ import annotations

from collections.abc import Mapping


def parts(sizes: Mapping[str, int]) -> tuple[dict[str, slice], int]:
    """Each part's slice of the vector, in the order of ``sizes``, and the vector's length."""
    out: dict[str, slice] = {}
    at = 0
    for name, size in sizes.items():
        out[name] = slice(at, at + size)
        at += size
    return out, at
