"""White noise for the compiled sensor kernels: standard normal draws of a seeded stream, drawn ahead.

A kernel cannot take a ``numpy.random.Generator`` cheaply on every call, so
each sensor model draws its stream's standard normals ahead of use into a
buffer that the kernels read in order. The numbers are the same as drawing
them one call at a time: NumPy's ``normal(0, σ)`` is ``σ · z`` of the same
standard normal ``z``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

BLOCK = 4096  # draws added at a time when a buffer runs short


@njit(cache=True)
def draw(buf, pos, std):
    """The next draw of the buffer times ``std`` (NaN when the buffer is spent: reserve enough ahead)."""
    i = pos[0]
    if i >= buf.shape[0]:
        return np.nan
    pos[0] = i + 1
    return std * buf[i]


class NormalStream:
    """A generator's standard normals, buffered for the kernels.

    Attributes:
        buf: the draws, shape ``(m,)``; ``pos`` (int64, shape ``(1,)``) is the next one to use.
    """

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.buf = np.empty(0)
        self.pos = np.zeros(1, dtype=np.int64)

    def reserve(self, count: int) -> None:
        """Make at least ``count`` draws available from :attr:`pos` on (the stream's order is kept)."""
        start = int(self.pos[0])
        if self.buf.shape[0] - start >= count:
            return
        more = self.rng.standard_normal(max(count - (self.buf.shape[0] - start), BLOCK))
        self.buf = np.concatenate([self.buf[start:], more])
        self.pos[0] = 0
