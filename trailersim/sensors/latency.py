"""A sensor's latency: each period's readings held back whole control periods before they are given."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def delay_kernel(history, k, out):
    """Keep period ``k``'s readings ``out`` (shape ``(n,)``) in ``history`` (shape ``(d + 1, n)``, row
    ``period % (d + 1)``) and give, in ``out``, the readings taken ``d`` periods before (NaN before any)."""
    rows = history.shape[0]
    if rows > 1:
        n = out.shape[0]
        for i in range(n):
            history[k % rows, i] = out[i]
        for i in range(n):
            out[i] = history[(k + 1) % rows, i] if k + 1 >= rows else np.nan
